//! Convergence under refinement, and interior locality.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    Cage, CholeskySolver, Coordinates, Grid, HarmonicCoordinates, Outside, Resolution, Solver,
};

fn solve(cage: &Cage, cells: u32) -> HarmonicCoordinates {
    let grid = Grid::fit(
        cage,
        Resolution::CellsOnLongerSide(cells),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap();
    CholeskySolver::with_tolerance(1e-12)
        .solve(cage, &grid)
        .unwrap()
        .0
}

/// Root-mean-square difference of all weights over the points.
fn rms_difference(a: &HarmonicCoordinates, b: &HarmonicCoordinates, points: &[DVec2]) -> f64 {
    let sum: f64 = points
        .iter()
        .map(|p| {
            let wa = a.coordinates(*p, Outside::Error).unwrap();
            let wb = b.coordinates(*p, Outside::Error).unwrap();
            wa.iter()
                .zip(&wb)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
        })
        .sum();
    (sum / (points.len() * a.vertex_count()) as f64).sqrt()
}

#[test]
fn error_falls_about_fourfold_per_halving() {
    // A convex cage: the coordinates are smooth enough for the scheme's full second order.
    let cage = common::convex();
    let reference = solve(&cage, 1024);
    let points = common::sample_points(&cage, 400, 0.0);
    let errors: Vec<f64> = [32, 64, 128, 256]
        .iter()
        .map(|&cells| rms_difference(&solve(&cage, cells), &reference, &points))
        .collect();
    let ratios: Vec<f64> = errors.windows(2).map(|e| e[0] / e[1]).collect();
    let order = (errors[0] / errors[3]).log2() / 3.0;
    eprintln!("errors {errors:?}, ratios {ratios:?}, order {order:.2}");
    for r in &ratios {
        assert!(*r > 3.0 && *r < 5.5, "ratio {r} (errors {errors:?})");
    }
    assert!(order > 1.7, "measured order {order}");
}

#[test]
fn u_legs_do_not_influence_each_other() {
    let cage = common::u_shape();
    let field = solve(&cage, 256);
    // Vertex 7 is the top of the left leg; the point is near the top of the right leg, 1.4 away.
    let tip = DVec2::new(1.9, 7.8);
    let w = field.coordinates(tip, Outside::Error).unwrap();
    eprintln!("left-leg weights at the right tip: {:e} {:e}", w[6], w[7]);
    assert!(w[7] < 1e-3 && w[6] < 1e-3, "{w:?}");
    // ...while the right leg's own top vertices dominate there.
    assert!(w[2] + w[3] > 0.5, "{w:?}");
}
