//! Mean value coordinates: their properties, and where they fall short of harmonic coordinates.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    Cage, CholeskySolver, Coordinates, Grid, HarmonicCoordinates, MeanValueCoordinates, Outside,
    Resolution, Solver, reproduce,
};

fn harmonic(cage: &Cage) -> HarmonicCoordinates {
    let grid = Grid::fit(cage, Resolution::CellsOnLongerSide(200), u64::MAX).unwrap();
    CholeskySolver::with_tolerance(1e-12)
        .solve(cage, &grid)
        .unwrap()
        .0
}

#[test]
fn partition_of_unity_and_linear_precision() {
    for cage in common::test_cages() {
        let mvc = MeanValueCoordinates::new(cage.clone());
        for p in common::sample_points(&cage, 2000, 0.05) {
            let w = mvc.coordinates(p, Outside::Error).unwrap();
            assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-12, "{p}");
            assert!(
                reproduce(&w, cage.vertices()).distance(p) <= 1e-12 * cage.diagonal(),
                "{p}"
            );
        }
    }
}

#[test]
fn defined_outside_the_cage_with_linear_precision() {
    let cage = common::star();
    let mvc = MeanValueCoordinates::new(cage.clone());
    let mut w = vec![0.0; cage.len()];
    for p in [
        DVec2::new(6.0, 6.0),
        DVec2::new(-3.0, 4.0),
        DVec2::new(0.0, -9.0),
    ] {
        assert!(!cage.contains(p));
        mvc.evaluate(p, &mut w);
        assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
        assert!(reproduce(&w, cage.vertices()).distance(p) <= 1e-11);
    }
}

#[test]
fn negative_on_a_concave_cage_where_harmonic_is_not() {
    // The U (on the five-pointed star, whose kernel is large, the sampled mean value weights stay
    // non-negative).
    let cage = common::u_shape();
    let (mvc, hc) = (MeanValueCoordinates::new(cage.clone()), harmonic(&cage));
    let points = common::sample_points(&cage, 3000, 0.05);
    let min = |c: &dyn Coordinates| {
        points
            .iter()
            .flat_map(|p| c.coordinates(*p, Outside::Error).unwrap())
            .fold(f64::INFINITY, f64::min)
    };
    let (mvc_min, hc_min) = (min(&mvc), min(&hc));
    eprintln!("U: smallest weight, mean value {mvc_min:e}, harmonic {hc_min:e}");
    assert!(mvc_min < -1e-3, "{mvc_min}");
    assert!(hc_min >= -1e-12, "{hc_min}");
}

#[test]
fn not_interior_local_on_the_u_where_harmonic_is() {
    let cage = common::u_shape();
    let (mvc, hc) = (MeanValueCoordinates::new(cage.clone()), harmonic(&cage));
    let tip = DVec2::new(1.9, 7.8);
    let (wm, wh) = (
        mvc.coordinates(tip, Outside::Error).unwrap(),
        hc.coordinates(tip, Outside::Error).unwrap(),
    );
    // Vertices 6 and 7 are the top of the left leg.
    eprintln!(
        "left-leg weights at the right tip: mean value {:e} {:e}, harmonic {:e} {:e}",
        wm[6], wm[7], wh[6], wh[7]
    );
    assert!(wm[6].abs() + wm[7].abs() > 1e-2, "{wm:?}");
    assert!(wh[6].abs() + wh[7].abs() < 1e-3, "{wh:?}");
}
