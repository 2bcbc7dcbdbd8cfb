//! The defining properties of harmonic coordinates, checked at thousands of points on four cages,
//! including points within one cell of the boundary, on edges and on vertices, for both grid
//! solvers and the graded mesh.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    Cage, CholeskySolver, Coordinates, GradedSolver, Grid, HarmonicField, MultigridSolver, Outside,
    Resolution, Solver, reproduce,
};

#[derive(Clone, Copy, Debug)]
enum Which {
    Cholesky,
    Multigrid,
    Graded,
}

fn solve(cage: &Cage, cells: u32) -> (HarmonicField, Grid) {
    solve_with(cage, cells, Which::Cholesky)
}

fn solve_with(cage: &Cage, cells: u32, which: Which) -> (HarmonicField, Grid) {
    let grid = Grid::fit(
        cage,
        Resolution::CellsOnLongerSide(cells),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap();
    let grid_field = |(f, r)| (HarmonicField::Grid(f), r);
    let (field, report) = match which {
        Which::Cholesky => CholeskySolver::with_tolerance(1e-12)
            .solve(cage, &grid)
            .map(grid_field),
        Which::Multigrid => MultigridSolver::with_tolerance(1e-12)
            .solve(cage, &grid)
            .map(grid_field),
        Which::Graded => GradedSolver::with_tolerance(1e-12)
            .solve(cage, &grid)
            .map(|(f, r)| (HarmonicField::Graded(f), r)),
    }
    .unwrap();
    assert!(report.residual <= 1e-12, "residual {}", report.residual);
    (field, grid)
}

fn check_properties(name: &str, cage: &Cage) {
    check_properties_with(name, cage, Which::Cholesky);
}

fn check_properties_with(name: &str, cage: &Cage, which: Which) {
    let (field, grid) = solve_with(cage, 96, which);
    let points = common::sample_points(cage, 3000, grid.spacing);
    let diagonal = cage.diagonal();
    let mut w = vec![0.0; cage.len()];
    let (mut worst_sum, mut worst_min, mut worst_lin) = (0.0f64, 0.0f64, 0.0f64);
    for p in &points {
        field
            .coordinates_at(*p, Outside::Error, &mut w)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        worst_sum = worst_sum.max((w.iter().sum::<f64>() - 1.0).abs());
        worst_min = worst_min.min(w.iter().copied().fold(f64::INFINITY, f64::min));
        worst_lin = worst_lin.max(reproduce(&w, cage.vertices()).distance(*p) / diagonal);
    }
    eprintln!(
        "{name}: {} points, sum {worst_sum:e}, min {worst_min:e}, linear {worst_lin:e}",
        points.len()
    );
    assert!(points.len() > 3000);
    assert!(
        worst_sum <= 1e-12,
        "{name}: partition of unity off by {worst_sum:e}"
    );
    assert!(worst_min >= -1e-12, "{name}: weight {worst_min:e} < 0");
    assert!(
        worst_lin <= 1e-9,
        "{name}: linear precision off by {worst_lin:e} x diagonal"
    );
}

#[test]
fn convex_cage_properties() {
    check_properties("convex", &common::convex());
}

#[test]
fn star_cage_properties() {
    check_properties("star", &common::star());
}

#[test]
fn u_cage_properties() {
    check_properties("U", &common::u_shape());
}

#[test]
fn humanoid_cage_properties() {
    check_properties("humanoid", &common::humanoid());
}

#[test]
fn multigrid_convex_cage_properties() {
    check_properties_with("convex (multigrid)", &common::convex(), Which::Multigrid);
}

#[test]
fn multigrid_star_cage_properties() {
    check_properties_with("star (multigrid)", &common::star(), Which::Multigrid);
}

#[test]
fn multigrid_u_cage_properties() {
    check_properties_with("U (multigrid)", &common::u_shape(), Which::Multigrid);
}

#[test]
fn multigrid_humanoid_cage_properties() {
    check_properties_with(
        "humanoid (multigrid)",
        &common::humanoid(),
        Which::Multigrid,
    );
}

#[test]
fn graded_convex_cage_properties() {
    check_properties_with("convex (graded)", &common::convex(), Which::Graded);
}

#[test]
fn graded_star_cage_properties() {
    check_properties_with("star (graded)", &common::star(), Which::Graded);
}

#[test]
fn graded_u_cage_properties() {
    check_properties_with("U (graded)", &common::u_shape(), Which::Graded);
}

#[test]
fn graded_humanoid_cage_properties() {
    check_properties_with("humanoid (graded)", &common::humanoid(), Which::Graded);
}

#[test]
fn graded_character_cage_properties() {
    check_properties_with("character (graded)", &common::character(), Which::Graded);
}

#[test]
fn clockwise_cage_keeps_the_callers_order() {
    let ccw = common::convex();
    let cw = Cage::new(ccw.vertices().iter().rev().copied()).unwrap();
    assert!(!cw.is_counter_clockwise());
    for which in [Which::Cholesky, Which::Graded] {
        let (a, _) = solve_with(&ccw, 48, which);
        let (b, _) = solve_with(&cw, 48, which);
        let n = ccw.len();
        for p in common::sample_points(&ccw, 200, 0.1) {
            let wa = a.coordinates(p, Outside::Error).unwrap();
            let wb = b.coordinates(p, Outside::Error).unwrap();
            for i in 0..n {
                // (The graded mesh is the same mesh either way round: the same weights, to
                // the solve's round-off.)
                assert!(
                    (wa[i] - wb[n - 1 - i]).abs() < 1e-9,
                    "{which:?}: vertex {i} at {p}"
                );
            }
        }
    }
}

#[test]
fn vertices_get_unit_vectors_and_edges_linear_interpolation() {
    let cage = common::humanoid();
    for which in [Which::Cholesky, Which::Graded] {
        let (field, _) = solve_with(&cage, 64, which);
        check_boundary_values(&cage, &field);
    }
}

fn check_boundary_values(cage: &Cage, field: &HarmonicField) {
    for (i, a, b) in cage.edges() {
        let w = field.coordinates(a, Outside::Error).unwrap();
        for (k, wk) in w.iter().enumerate() {
            assert_eq!(
                *wk,
                if k == i { 1.0 } else { 0.0 },
                "vertex {i}, weight {k}"
            );
        }
        let j = (i + 1) % cage.len();
        let mid = a + (b - a) * 0.3;
        let w = field.coordinates(mid, Outside::Error).unwrap();
        assert!(
            (w[i] - 0.7).abs() < 1e-12 && (w[j] - 0.3).abs() < 1e-12,
            "edge {i}: {w:?}"
        );
    }
}

/// The graded look-up at pairs of points 1e-7 apart, every 1e-3 along lines through the star
/// (thousands of triangles' sides crossed): no jumps, as the triangles' linear pieces meet
/// along their sides.
#[test]
fn graded_lookup_is_continuous() {
    let cage = common::star();
    let (field, _) = solve_with(&cage, 40, Which::Graded);
    let step = DVec2::new(1e-7, 0.0);
    let (mut worst, mut count) = (0.0f64, 0);
    for y in [-2.9, -1.3, 0.01, 0.7, 1.9, 3.3] {
        for k in 0..10_000 {
            let p = DVec2::new(-5.0 + k as f64 * 1e-3, y);
            if !(cage.contains(p) && cage.contains(p + step)) {
                continue;
            }
            let a = field.coordinates(p, Outside::Error).unwrap();
            let b = field.coordinates(p + step, Outside::Error).unwrap();
            let jump = a
                .iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            worst = worst.max(jump);
            count += 1;
        }
    }
    assert!(count > 10_000, "{count} pairs");
    // A weight's gradient is at most a few per unit length here; a jump of 1e-4 over 1e-7 is a
    // discontinuity.
    assert!(worst < 1e-4, "weights jump by {worst:e} over 1e-7");
}

#[test]
fn lookup_is_continuous_across_cell_sides_and_the_boundary() {
    // Walk a fine polyline through the star (crossing many full and cut cells): neighbouring
    // samples 1e-7 apart must have weights within a Lipschitz-like bound.
    let cage = common::star();
    let (field, grid) = solve(&cage, 40);
    let step = 1e-7;
    let mut previous: Option<Vec<f64>> = None;
    let (mut worst, mut count) = (0.0f64, 0);
    let mut p = DVec2::new(-4.5, 1.0);
    while p.x < 4.5 {
        if cage.contains(p) {
            let w = field.coordinates(p, Outside::Error).unwrap();
            if let Some(prev) = &previous {
                let jump = w
                    .iter()
                    .zip(prev)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                worst = worst.max(jump);
                count += 1;
            }
            previous = Some(w);
        } else {
            previous = None;
        }
        // Cross cell sides often: a step of 1e-3 cells, then a hop to just past the next side.
        p.x += step;
        let cell_x = ((p.x - grid.origin.x) / grid.spacing).fract();
        if cell_x > 2e-5 && cell_x < 1.0 - 2e-5 {
            p.x += (1.0 - 2e-5 - cell_x) * grid.spacing;
            previous = None;
        }
    }
    assert!(count > 100, "{count} pairs");
    // A weight's gradient is at most a few per unit length here; a jump of 1e-4 over 1e-7 is a
    // discontinuity.
    assert!(worst < 1e-4, "weights jump by {worst:e} over {step:e}");
}

#[test]
fn outside_points_follow_the_callers_policy() {
    let cage = common::convex();
    let (field, _) = solve(&cage, 32);
    let p = DVec2::new(10.0, 10.0);
    let err = field.coordinates(p, Outside::Error).unwrap_err();
    assert!(
        matches!(err, harmonic_cage::LookupError::OutsideCage { distance, .. } if distance > 1.0)
    );
    let clamped = field.coordinates(p, Outside::Clamp).unwrap();
    let at = cage.closest_boundary_point(p);
    assert!(reproduce(&clamped, cage.vertices()).distance(at.point) < 1e-12);
    let extrapolated = field.coordinates(p, Outside::Extrapolate).unwrap();
    assert!(reproduce(&extrapolated, cage.vertices()).distance(p) < 1e-12);
    assert!(matches!(
        field.coordinates(DVec2::new(f64::NAN, 0.0), Outside::Clamp),
        Err(harmonic_cage::LookupError::NonFinitePoint { .. })
    ));
}

mod random_cages {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Random star-shaped cages (random radii at sorted angles): the properties hold everywhere,
        /// for both grid solvers and the graded mesh, and the two grid solvers agree.
        #[test]
        fn properties_hold_on_random_star_shaped_cages(
            radii in proptest::collection::vec(0.3f64..3.0, 3..14),
            jitter in proptest::collection::vec(0.0f64..0.8, 14),
        ) {
            let k = radii.len();
            let points: Vec<DVec2> = (0..k)
                .map(|i| {
                    let angle = std::f64::consts::TAU * (i as f64 + jitter[i]) / k as f64;
                    DVec2::from_angle(angle) * radii[i]
                })
                .collect();
            let cage = Cage::new(points).unwrap();
            let (direct, grid) = solve_with(&cage, 48, Which::Cholesky);
            let (iterative, _) = solve_with(&cage, 48, Which::Multigrid);
            let (graded, _) = solve_with(&cage, 48, Which::Graded);
            let (mut w, mut v, mut g) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
            for p in common::sample_points(&cage, 200, grid.spacing) {
                direct.coordinates_at(p, Outside::Error, &mut v).unwrap();
                iterative.coordinates_at(p, Outside::Error, &mut w).unwrap();
                graded.coordinates_at(p, Outside::Error, &mut g).unwrap();
                for w in [&w, &v, &g] {
                    prop_assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
                    prop_assert!(w.iter().all(|x| *x >= -1e-12));
                    prop_assert!(
                        reproduce(w, cage.vertices()).distance(p) <= 1e-9 * cage.diagonal()
                    );
                }
                let apart = w.iter().zip(&v).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                prop_assert!(apart <= 1e-8, "solvers {apart:e} apart at {p}");
            }
        }
    }
}
