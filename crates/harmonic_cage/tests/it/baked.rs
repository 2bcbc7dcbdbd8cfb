//! Baked weights: round trip, and every way a file can be wrong gives its own typed error.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    BAKED_VERSION, BakeError, Binding, CholeskySolver, Grid, Outside, Resolution, Solver, bake_key,
    read_baked, write_baked,
};

fn baked() -> (Binding, u64, Vec<u8>, usize, usize) {
    let case = common::SeedCase::load("seed_human_s6");
    let cage = case.cage();
    let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(64), u64::MAX).unwrap();
    let solver = CholeskySolver::default();
    let (coords, _) = solver.solve(&cage, &grid).unwrap();
    let rest: Vec<DVec2> = case.model.iter().map(|p| DVec2::from(*p)).collect();
    let binding = Binding::new(&coords, &rest, Outside::Error).unwrap();
    let key = bake_key(&cage, &rest, &format!("{solver:?} {grid:?}"));
    let bytes = write_baked(&binding, key).unwrap();
    (binding, key, bytes, cage.len(), rest.len())
}

#[test]
fn green_bindings_are_not_baked() {
    let case = common::SeedCase::load("seed_human_s6");
    let rest: Vec<DVec2> = case.model.iter().map(|p| DVec2::from(*p)).collect();
    let settings = harmonic_cage::BindSettings {
        method: harmonic_cage::Method::Green,
        ..Default::default()
    };
    let binding = harmonic_cage::bind(&case.cage(), &rest, &settings).unwrap();
    assert_eq!(write_baked(&binding, 0), Err(BakeError::NotBakeable));
}

#[test]
fn round_trip_is_exact() {
    let (binding, key, bytes, n, m) = baked();
    assert_eq!(read_baked(&bytes, key, n, m).unwrap(), binding);
}

#[test]
fn every_truncation_is_refused() {
    let (_, key, bytes, n, m) = baked();
    for len in 0..bytes.len() {
        let err = read_baked(&bytes[..len], key, n, m).unwrap_err();
        assert!(
            matches!(err, BakeError::Truncated { .. }),
            "length {len}: {err}"
        );
    }
}

#[test]
fn corruption_is_detected() {
    let (_, key, bytes, n, m) = baked();
    for at in [40, bytes.len() / 2, bytes.len() - 1] {
        let mut bad = bytes.clone();
        bad[at] ^= 0x10;
        assert_eq!(
            read_baked(&bad, key, n, m).unwrap_err(),
            BakeError::Corrupted,
            "byte {at}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert_eq!(
        read_baked(&longer, key, n, m).unwrap_err(),
        BakeError::Corrupted
    );
}

#[test]
fn wrong_magic_and_version_are_named() {
    let (_, key, bytes, n, m) = baked();
    let mut bad = bytes.clone();
    bad[0] = b'X';
    assert_eq!(
        read_baked(&bad, key, n, m).unwrap_err(),
        BakeError::BadMagic
    );
    let mut bad = bytes.clone();
    bad[8..12].copy_from_slice(&7u32.to_le_bytes());
    assert_eq!(
        read_baked(&bad, key, n, m).unwrap_err(),
        BakeError::UnsupportedVersion {
            found: 7,
            supported: BAKED_VERSION
        }
    );
}

#[test]
fn weights_for_other_inputs_are_refused() {
    let (_, key, bytes, n, m) = baked();
    let case = common::SeedCase::load("seed_human_s6");
    let mut cage: Vec<DVec2> = case.cage().vertices().to_vec();
    cage[3].x += 0.01;
    let moved = harmonic_cage::Cage::new(cage).unwrap();
    let rest: Vec<DVec2> = case.model.iter().map(|p| DVec2::from(*p)).collect();
    let other = bake_key(&moved, &rest, "same settings");
    assert_ne!(other, key);
    assert!(matches!(
        read_baked(&bytes, other, n, m).unwrap_err(),
        BakeError::Mismatch { .. }
    ));
    assert!(matches!(
        read_baked(&bytes, key, n, m + 1).unwrap_err(),
        BakeError::WrongShape { .. }
    ));
}
