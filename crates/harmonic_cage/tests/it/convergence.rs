//! Convergence under refinement, and interior locality, on the uniform grid and the graded mesh.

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

fn graded(cage: &Cage, cells: u32) -> harmonic_cage::GradedCoordinates {
    let grid = Grid::fit(cage, Resolution::CellsOnLongerSide(cells), u64::MAX).unwrap();
    harmonic_cage::GradedSolver::with_tolerance(1e-12)
        .solve(cage, &grid)
        .unwrap()
        .0
}

/// The largest weight error over `points` against `reference`.
fn max_difference(a: &dyn Coordinates, b: &dyn Coordinates, points: &[DVec2]) -> f64 {
    points
        .iter()
        .map(|p| {
            let wa = a.coordinates(*p, Outside::Error).unwrap();
            let wb = b.coordinates(*p, Outside::Error).unwrap();
            wa.iter()
                .zip(&wb)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Points all over the cage, and points at 0.5 % to 5 % of the diagonal from every reflex
/// vertex, in seven directions across its angle: where the weights are least smooth.
fn points_near_the_corners(cage: &Cage) -> Vec<DVec2> {
    let mut points = common::sample_points(cage, 300, 0.0);
    let v = cage.vertices();
    let n = v.len();
    let d = cage.diagonal();
    for i in 0..n {
        let (here, back, ahead) = (v[i], v[(i + n - 1) % n] - v[i], v[(i + 1) % n] - v[i]);
        for frac in [0.005, 0.01, 0.02, 0.05] {
            for k in 1..8 {
                // Directions between the two edges, on both sides; the inside ones are kept.
                let t = k as f64 / 8.0;
                let dir = (back.normalize() * t + ahead.normalize() * (1.0 - t)).normalize();
                for p in [here + dir * frac * d, here - dir * frac * d] {
                    let clear = cage.closest_boundary_point(p).distance > 1e-3 * d;
                    if cage.contains(p) && clear {
                        points.push(p);
                    }
                }
            }
        }
    }
    points
}

/// On the humanoid (a 337-degree crotch, 290-degree armpits) and the example character (356 and
/// 335 degrees), the graded mesh's largest error falls with every step up in resolution (none
/// more than 1.2 times the one before), to under 1e-3 at the default 128 cells, while the
/// uniform grid at eight times the resolution is still far off near the corners.
#[test]
fn the_graded_error_falls_with_every_step_where_the_grid_error_does_not() {
    for (name, cage) in [
        ("humanoid", common::humanoid()),
        ("character", common::character()),
    ] {
        let points = points_near_the_corners(&cage);
        let reference = graded(&cage, 512);
        let steps = [32, 48, 64, 96, 128];
        let errors: Vec<f64> = steps
            .iter()
            .map(|&cells| max_difference(&graded(&cage, cells), &reference, &points))
            .collect();
        let grid = max_difference(&solve(&cage, 1024), &reference, &points);
        eprintln!("{name}: graded {steps:?}: {errors:?}; grid at 1024: {grid:.2e}");
        for (k, pair) in errors.windows(2).enumerate() {
            assert!(
                pair[1] <= 1.2 * pair[0],
                "{name}: {} cells {:e}, {} cells {:e}",
                steps[k],
                pair[0],
                steps[k + 1],
                pair[1]
            );
        }
        assert!(errors[0] > 4.0 * errors[4], "{name}: {errors:?}");
        assert!(errors[4] < 1e-3, "{name}: {:e} at 128 cells", errors[4]);
        assert!(
            grid > 2.0 * errors[4],
            "{name}: the grid at 1024 cells is {grid:e}"
        );
    }
}

#[test]
fn graded_u_legs_do_not_influence_each_other() {
    let cage = common::u_shape();
    let field = graded(&cage, 128);
    let tip = DVec2::new(1.9, 7.8);
    let w = field.coordinates(tip, Outside::Error).unwrap();
    eprintln!(
        "left-leg weights at the right tip (graded): {:e} {:e}",
        w[6], w[7]
    );
    assert!(w[7] < 1e-3 && w[6] < 1e-3, "{w:?}");
    assert!(w[2] + w[3] > 0.5, "{w:?}");
}
