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
    // Bytes past the weights are named as such (once, "checksum mismatch").
    for extra in 1..9 {
        let mut longer = bytes.clone();
        longer.extend(std::iter::repeat_n(0, extra));
        assert_eq!(
            read_baked(&longer, key, n, m).unwrap_err(),
            BakeError::TrailingBytes {
                expected: bytes.len(),
                got: bytes.len() + extra
            }
        );
    }
}

/// `bytes` with weight `index` (row-major) set to `value` and the checksum recomputed: a file
/// that other code, or an editor, could write.
fn with_weight(bytes: &[u8], index: usize, value: f32) -> Vec<u8> {
    const HEADER: usize = 36;
    let mut bad = bytes.to_vec();
    let at = HEADER + 4 * index;
    bad[at..at + 4].copy_from_slice(&value.to_le_bytes());
    let checksum = xxhash_rust::xxh3::xxh3_64(&bad[HEADER..]);
    bad[28..36].copy_from_slice(&checksum.to_le_bytes());
    bad
}

#[test]
fn weights_are_checked_even_when_the_checksum_matches() {
    let (_, key, bytes, n, m) = baked();
    // Unchanged weights rewritten through the same path are accepted: the check is not the
    // rewrite.
    let weight = |i: usize| f32::from_le_bytes(bytes[36 + 4 * i..40 + 4 * i].try_into().unwrap());
    assert!(read_baked(&with_weight(&bytes, 0, weight(0)), key, n, m).is_ok());
    for index in [0, n + 1, (m / 2) * n + n - 1, m * n - 1] {
        let (vertex, cage_vertex) = (index / n, index % n);
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let err = read_baked(&with_weight(&bytes, index, value), key, n, m).unwrap_err();
            assert!(
                matches!(err, BakeError::NotFinite { vertex: v, cage_vertex: c, .. }
                    if v == vertex && c == cage_vertex),
                "{index} = {value}: {err}"
            );
        }
        // A row off one by more than round-off.
        for shift in [1e-3f32, -1e-3, 0.5, 2.0] {
            let err = read_baked(
                &with_weight(&bytes, index, weight(index) + shift),
                key,
                n,
                m,
            )
            .unwrap_err();
            assert!(
                matches!(err, BakeError::RowSum { vertex: v, .. } if v == vertex),
                "{index} + {shift}: {err}"
            );
        }
    }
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
