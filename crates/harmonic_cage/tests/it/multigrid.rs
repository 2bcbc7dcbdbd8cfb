//! The multigrid solver against the direct one, and its own guarantees: same discrete solution,
//! the same answer on any number of threads, exact cases, a typed error when it cannot converge,
//! and a hierarchy smaller than the weights it produces.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    BindSettings, CholeskySolver, Coordinates, Grid, HarmonicCoordinates, HarmonicSolver,
    MULTIGRID_FROM_NODES, MultigridSolver, Outside, Resolution, SolveError, SolveReport, Solver,
    bind,
};

fn grid(cage: &harmonic_cage::Cage, cells: u32) -> Grid {
    Grid::fit(
        cage,
        Resolution::CellsOnLongerSide(cells),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap()
}

/// The largest difference between two fields' node weights (both must value the same nodes).
fn node_difference(a: &HarmonicCoordinates, b: &HarmonicCoordinates) -> f64 {
    let g = a.grid();
    let mut worst = 0.0f64;
    for j in 0..g.nodes_y() {
        for i in 0..g.nodes_x() {
            match (a.node_weights(i, j), b.node_weights(i, j)) {
                (Some(x), Some(y)) => {
                    for (x, y) in x.iter().zip(y) {
                        worst = worst.max((x - y).abs());
                    }
                }
                (None, None) => {}
                _ => panic!("node ({i}, {j}) valued by one solver only"),
            }
        }
    }
    worst
}

/// The direct solve to round-off and the multigrid solve to 1e-11, on the same grid.
fn both_solves(
    cage: &harmonic_cage::Cage,
    grid: &Grid,
) -> (HarmonicCoordinates, HarmonicCoordinates, SolveReport) {
    let (direct, _) = CholeskySolver::with_tolerance(1e-13)
        .solve(cage, grid)
        .unwrap();
    let (iterative, report) = MultigridSolver::with_tolerance(1e-11)
        .solve(cage, grid)
        .unwrap();
    (direct, iterative, report)
}

#[test]
fn multigrid_solves_the_same_system_as_cholesky() {
    for (name, cage) in ["convex", "star", "U", "humanoid"]
        .into_iter()
        .zip(common::test_cages())
    {
        let grid = grid(&cage, 128);
        let (direct, iterative, report) = both_solves(&cage, &grid);
        let difference = node_difference(&direct, &iterative);
        eprintln!(
            "{name}: {} iterations, residual {:.1e}, max difference {difference:.1e}",
            report.rounds, report.residual
        );
        assert_eq!(report.solver.name(), "multigrid");
        assert!(report.residual <= 1e-11, "{name}: {}", report.residual);
        assert!(report.rounds > 1, "{name}: a real iteration");
        assert!(difference < 1e-8, "{name}: {difference:e}");
    }
}

#[test]
fn a_slit_between_two_unknowns_cuts_their_link() {
    // A square with a slit from the top, narrower than a cell and between two columns of nodes:
    // the nodes on either side are both unknowns, but the link between them crosses the cage
    // twice. Multigrid reads its finest stencil from the node map, so it must still see the cut
    // (the direct solver assembles the matrix from the same arms).
    let cage = common::cage(&[
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 4.0],
        [2.08, 4.0],
        [2.08, 1.5],
        [2.02, 1.5],
        [2.02, 4.0],
        [0.0, 4.0],
    ]);
    let grid = Grid::new(DVec2::new(-0.25, -0.25), 0.125, 36, 36).unwrap();
    let (direct, iterative, report) = both_solves(&cage, &grid);
    // Nodes x = 2.0 and x = 2.125 (columns 18 and 19) at y = 3.0 (row 26) are both valued.
    assert_eq!(grid.node_position(18, 26), DVec2::new(2.0, 3.0));
    assert!(iterative.node_weights(18, 26).is_some() && iterative.node_weights(19, 26).is_some());
    assert!(
        report.interior > 400,
        "coarse levels exist: {}",
        report.interior
    );
    let difference = node_difference(&direct, &iterative);
    assert!(difference < 1e-8, "{difference:e}");
    // Across the slit the two sides are far apart in the interior: the left side of the slit
    // top hardly sees the right one's top vertex.
    let right_top = iterative.node_weights(19, 32).unwrap()[3];
    let left_top = iterative.node_weights(18, 32).unwrap()[3];
    assert!(right_top > 5.0 * left_top, "{right_top} vs {left_top}");
}

#[test]
fn iterations_do_not_grow_with_the_grid() {
    // Multigrid's point: the work per unknown stays flat under refinement.
    let cage = common::humanoid();
    let rounds: Vec<usize> = [64, 128, 256, 512]
        .iter()
        .map(|&cells| {
            let (_, report) = MultigridSolver::with_tolerance(1e-10)
                .solve(&cage, &grid(&cage, cells))
                .unwrap();
            report.rounds
        })
        .collect();
    eprintln!("iterations at 64..512 cells: {rounds:?}");
    // Unpreconditioned CG would need about 8x more at 512 than at 64 cells.
    assert!(
        rounds.iter().max().unwrap() <= &(2 * rounds.iter().min().unwrap()),
        "{rounds:?}"
    );
    assert!(*rounds.iter().max().unwrap() <= 20, "{rounds:?}");
}

#[test]
fn threads_do_not_change_the_answer() {
    let cage = common::u_shape();
    let grid = grid(&cage, 160);
    let solve = |threads| {
        MultigridSolver {
            threads,
            ..MultigridSolver::with_tolerance(1e-10)
        }
        .solve(&cage, &grid)
        .unwrap()
        .0
    };
    // Each thread solves whole blocks of vertices, computed the same way wherever they run.
    assert_eq!(node_difference(&solve(1), &solve(2)), 0.0);
    assert_eq!(node_difference(&solve(1), &solve(3)), 0.0);
}

#[test]
fn triangle_and_rectangle_come_out_exact() {
    // A triangle has no solved vertex at all: all three are derived from partition of unity and
    // linear precision, which on a triangle is barycentric coordinates.
    let triangle = common::cage(&[[0.1, 0.2], [4.3, 0.7], [1.9, 3.6]]);
    let (field, report) = MultigridSolver::with_tolerance(1e-12)
        .solve(&triangle, &grid(&triangle, 50))
        .unwrap();
    assert_eq!(report.rounds, 0);
    let v = triangle.vertices();
    let mut rng = common::Lcg(3);
    for _ in 0..1000 {
        let (a, b) = (rng.next(), rng.next());
        let (a, b) = if a + b > 1.0 {
            (1.0 - a, 1.0 - b)
        } else {
            (a, b)
        };
        let expected = [1.0 - a - b, a, b];
        let p = v[0] * expected[0] + v[1] * expected[1] + v[2] * expected[2];
        let w = field.coordinates(p, Outside::Error).unwrap();
        for (x, y) in w.iter().zip(expected) {
            assert!((x - y).abs() < 1e-12, "{w:?} vs {expected:?} at {p}");
        }
    }
    // The rectangle's one solved vertex and its three derived ones are bilinear.
    let rectangle = common::cage(&[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]]);
    let grid = Grid::new(DVec2::new(-0.25, -0.25), 0.125, 28, 20).unwrap();
    let (field, _) = MultigridSolver::with_tolerance(1e-13)
        .solve(&rectangle, &grid)
        .unwrap();
    let mut rng = common::Lcg(7);
    for _ in 0..1000 {
        let p = DVec2::new(3.0 * rng.next(), 2.0 * rng.next());
        let (x, y) = (p.x / 3.0, p.y / 2.0);
        let expected = [(1.0 - x) * (1.0 - y), x * (1.0 - y), x * y, (1.0 - x) * y];
        let w = field.coordinates(p, Outside::Error).unwrap();
        for (a, b) in w.iter().zip(expected) {
            assert!((a - b).abs() < 1e-11, "{w:?} vs {expected:?} at {p}");
        }
    }
}

#[test]
fn too_few_iterations_is_a_typed_error() {
    let cage = common::humanoid();
    let result = MultigridSolver {
        max_iterations: 2,
        ..MultigridSolver::with_tolerance(1e-12)
    }
    .solve(&cage, &grid(&cage, 128));
    match result {
        Err(SolveError::NotConverged {
            tolerance, rounds, ..
        }) => {
            assert_eq!(tolerance, 1e-12);
            assert_eq!(rounds, 2);
        }
        other => panic!("expected NotConverged, got {:?}", other.map(|(_, r)| r)),
    }
    let bad = MultigridSolver::with_tolerance(-1.0).solve(&cage, &grid(&cage, 32));
    assert!(matches!(bad, Err(SolveError::Settings(_))), "{bad:?}");
}

#[test]
fn the_hierarchy_is_smaller_than_the_weights() {
    let cage = common::humanoid();
    let (field, report) = MultigridSolver::with_tolerance(1e-8)
        .solve(&cage, &grid(&cage, 256))
        .unwrap();
    let ratio = report.factor_bytes as f64 / field.weights_bytes() as f64;
    eprintln!(
        "hierarchy {} B, weights {} B: {ratio:.2}",
        report.factor_bytes,
        field.weights_bytes()
    );
    assert!(ratio < 0.75, "{ratio}");
    let (_, direct) = CholeskySolver::with_tolerance(1e-8)
        .solve(&cage, &grid(&cage, 256))
        .unwrap();
    assert!(direct.factor_bytes > 2 * report.factor_bytes);
}

#[test]
fn auto_picks_multigrid_for_large_grids_and_bind_uses_it() {
    let cage = common::humanoid();
    let small = grid(&cage, 64);
    let large = grid(&cage, 512);
    assert!(
        small.node_count() < MULTIGRID_FROM_NODES && large.node_count() >= MULTIGRID_FROM_NODES
    );
    assert_eq!(
        HarmonicSolver::Auto.resolve(&small),
        HarmonicSolver::Cholesky
    );
    assert_eq!(
        HarmonicSolver::Auto.resolve(&large),
        HarmonicSolver::Multigrid
    );
    assert_eq!(
        HarmonicSolver::Multigrid.resolve(&small),
        HarmonicSolver::Multigrid
    );

    let rest = [DVec2::new(0.0, 0.0), DVec2::new(0.5, 1.0)];
    for (solver, name) in [
        (HarmonicSolver::Cholesky, "cholesky"),
        (HarmonicSolver::Multigrid, "multigrid"),
    ] {
        let settings = BindSettings {
            resolution: Resolution::CellsOnLongerSide(64),
            solver,
            ..BindSettings::default()
        };
        let (_, report) = harmonic_cage::bind_with_progress(
            &cage,
            &rest,
            &settings,
            &harmonic_cage::Progress::new(),
        )
        .unwrap();
        assert_eq!(report.solve.unwrap().solver.name(), name);
        assert!(bind(&cage, &rest, &settings).is_ok());
    }
}

#[test]
fn a_budget_between_the_solvers_estimates_fits_the_grid_and_the_multigrid_solve() {
    // Multigrid's estimate is the smaller for any cage (no factor): checked on the humanoid (19
    // vertices) and the convex cage (5). A budget between the two fits the grid, which the direct
    // solve then refuses with a typed error and multigrid solves.
    let [convex, .., humanoid] = common::test_cages();
    for cage in [humanoid, convex] {
        let cells = 256u64;
        let needs = |solver| {
            let settings = harmonic_cage::BindSettings {
                solver,
                resolution: Resolution::CellsOnLongerSide(cells as u32),
                ..Default::default()
            };
            settings.estimate(&cage).unwrap().unwrap().bytes
        };
        let cholesky_needs = needs(harmonic_cage::HarmonicSolver::Cholesky);
        let multigrid_needs = needs(harmonic_cage::HarmonicSolver::Multigrid);
        assert!(multigrid_needs < cholesky_needs, "{} vertices", cage.len());
        let budget = ((multigrid_needs + cholesky_needs) / 2) as u64;
        let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(cells as u32), budget)
            .expect("the grid fits the leaner solver's budget");
        let cholesky = CholeskySolver {
            memory_budget: budget,
            ..CholeskySolver::with_tolerance(1e-8)
        }
        .solve(&cage, &grid);
        assert!(matches!(
            cholesky,
            Err(SolveError::Settings(
                harmonic_cage::SettingsError::OverMemoryBudget { .. }
            ))
        ));
        let multigrid = MultigridSolver {
            memory_budget: budget,
            ..MultigridSolver::with_tolerance(1e-8)
        };
        assert!(multigrid.solve(&cage, &grid).is_ok());
    }
}
