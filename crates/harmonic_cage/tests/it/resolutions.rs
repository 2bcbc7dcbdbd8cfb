//! Every resolution, not a few: both grid solvers converge to the tolerance on every grid of a
//! range, on cages whose edges and vertices fall anywhere relative to the grid (the seed human,
//! the example character, a U whose gap is one cell, a spiral, a star), and on cages moved and
//! scaled by random sub-cell amounts so grid nodes land arbitrarily close to edges and vertices,
//! or exactly on them.
//!
//! CI sweeps a short range; the full sweep is an ignored test:
//! `cargo test --release -p harmonic_cage --test it -- --ignored full_resolution_sweep --nocapture`.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    Cage, CholeskySolver, Grid, HarmonicCoordinates, HarmonicSolver, HarmonicSolvers,
    MultigridSolver, Progress, Resolution, SolveError, SolveReport, Solver, SolverKind,
};
use proptest::prelude::*;

/// The tolerance users ask for (the one the failures were found at).
const TOLERANCE: f64 = 1e-8;

/// The cages of the sweep, by name; the U is made for the resolution, its gap one cell.
fn sweep_cages(cells: u32) -> Vec<(&'static str, Cage)> {
    vec![
        ("seed human", common::humanoid()),
        ("character", common::character()),
        (
            "U, one-cell gap",
            common::u_with_gap(8.0 / (cells as f64 - 2.0)),
        ),
        ("spiral", common::spiral()),
        ("star", common::star()),
    ]
}

fn fitted(cage: &Cage, cells: u32) -> Grid {
    Grid::fit(
        cage,
        Resolution::CellsOnLongerSide(cells),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap()
}

/// Both solvers on one grid; the first failure found, if any, as a line for the report.
fn check_grid(name: &str, cage: &Cage, grid: &Grid) -> Result<(), String> {
    let reports: [(&str, Result<(HarmonicCoordinates, SolveReport), SolveError>); 2] = [
        (
            "cholesky",
            CholeskySolver::with_tolerance(TOLERANCE).solve(cage, grid),
        ),
        (
            "multigrid",
            MultigridSolver::with_tolerance(TOLERANCE).solve(cage, grid),
        ),
    ];
    for (solver, result) in reports {
        let cells = grid.cells_x.max(grid.cells_y);
        match result {
            Ok((_, report)) if report.residual <= TOLERANCE => {}
            Ok((_, report)) => {
                return Err(format!(
                    "{name}, {cells} cells, {solver}: reported residual {:e} above the tolerance",
                    report.residual
                ));
            }
            Err(e) => return Err(format!("{name}, {cells} cells, {solver}: {e}")),
        }
    }
    Ok(())
}

/// Sweeps `cells` on every sweep cage; returns the grids tried and the failures.
fn sweep(cells: impl Iterator<Item = u32>) -> (usize, Vec<String>) {
    let (mut tried, mut failures) = (0, Vec::new());
    for n in cells {
        for (name, cage) in sweep_cages(n) {
            tried += 1;
            if let Err(line) = check_grid(name, &cage, &fitted(&cage, n)) {
                failures.push(line);
            }
        }
    }
    (tried, failures)
}

#[test]
fn both_solvers_converge_at_every_resolution_of_a_range() {
    let (tried, failures) = sweep(326..=346);
    assert!(
        failures.is_empty(),
        "{} of {tried} grids failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// The full sweep: every resolution from 200 to 900 cells on every sweep cage, both solvers.
#[test]
#[ignore = "minutes in a release build: run by hand (see the module docs)"]
fn full_resolution_sweep() {
    // Every core takes every `threads`-th resolution.
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
    let parts: Vec<(usize, Vec<String>)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|t| scope.spawn(move || sweep((200 + t..=900).step_by(threads as usize))))
            .collect();
        workers.into_iter().map(|w| w.join().unwrap()).collect()
    });
    let tried: usize = parts.iter().map(|(tried, _)| tried).sum();
    let failures: Vec<String> = parts.into_iter().flat_map(|(_, failed)| failed).collect();
    eprintln!("{tried} grids tried, {} failed", failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// How far from a grid line a cage vertex is put, in cells: on it, a hair off it (below the
/// labels' snap distance of 1e-9, or just above it, where a node's arm to the boundary is a
/// billionth of a cell and its diagonal a billion), or anywhere in the cell.
fn offset() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(1e-15),
        Just(-1e-15),
        Just(1e-9),
        Just(-1e-9),
        1.01e-9..1e-8f64,
        (1.01e-9..1e-8f64).prop_map(|d| -d),
        Just(1e-6),
        0.0..1.0f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// A cage scaled by a random factor and moved so that one of its vertices sits `dx`, `dy`
    /// cells from a grid node (on a grid line, a hair off it, or anywhere): both solvers converge,
    /// and so does the solve `HarmonicSolver::Auto` makes.
    #[test]
    fn nodes_at_any_distance_from_edges_and_vertices(
        which in 0usize..4,
        vertex in 0usize..64,
        scale in 0.5..2.0f64,
        dx in offset(),
        dy in offset(),
        cells in 60u32..140,
    ) {
        let base = [common::star(), common::u_shape(), common::humanoid(), common::character()];
        let base = &base[which];
        let (min, max) = base.bounds();
        let unit = (max - min).max_element();
        let spacing = unit * scale / (cells as f64 - 4.0);
        let v = base.vertices()[vertex % base.len()];
        // The grid's origin at 0; vertex `v` lands at node (2 + dx, 2 + dy) past the cage's
        // lower-left corner's cell, in cells.
        let corner = ((v - min) * scale / spacing).floor() * spacing;
        let shift = DVec2::splat(2.0 * spacing) + corner + DVec2::new(dx, dy) * spacing
            - (v - min) * scale;
        let cage = Cage::new(base.vertices().iter().map(|p| (*p - min) * scale + shift)).unwrap();
        let (_, top) = cage.bounds();
        let n = (top / spacing).ceil().max_element() as u32 + 2;
        let grid = Grid::new(DVec2::ZERO, spacing, n, n).unwrap();
        prop_assert!(check_grid("moved cage", &cage, &grid).is_ok(), "{:?}", check_grid("moved cage", &cage, &grid));
        let solvers = HarmonicSolvers::new(TOLERANCE, harmonic_cage::DEFAULT_MEMORY_BUDGET, 1);
        let (_, report, _) = HarmonicSolver::Auto
            .solve(&solvers, &cage, &grid, &Progress::new())
            .unwrap();
        prop_assert!(report.residual <= TOLERANCE);
    }
}

/// `Auto` names the solver that ran, and says why when it is not the one it picked: a multigrid
/// solve that cannot converge (here: allowed one cycle) is replaced by the direct solve; the same
/// multigrid solve chosen by name fails.
#[test]
fn auto_falls_back_to_the_direct_solver_and_says_why() {
    let cage = common::humanoid();
    let grid = fitted(&cage, 600);
    assert_eq!(
        HarmonicSolver::Auto.resolve(&grid),
        HarmonicSolver::Multigrid
    );
    let mut solvers = HarmonicSolvers::new(1e-10, harmonic_cage::DEFAULT_MEMORY_BUDGET, 1);
    solvers.multigrid.max_iterations = 1;
    let (_, report, fallback) = HarmonicSolver::Auto
        .solve(&solvers, &cage, &grid, &Progress::new())
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.solver, SolverKind::Cholesky);
    assert!(report.residual <= 1e-10);
    assert!(
        matches!(fallback, Some(SolveError::NotConverged { rounds: 1, .. })),
        "{fallback:?}"
    );
    let chosen = HarmonicSolver::Multigrid.solve(&solvers, &cage, &grid, &Progress::new());
    assert!(matches!(chosen, Err(SolveError::NotConverged { .. })));
    // Without the memory for the direct solve, Auto reports the multigrid error itself.
    let labels = harmonic_cage::Labels::new(&cage, &grid);
    let needed = harmonic_cage::cholesky_bytes(harmonic_cage::SolveSize {
        nodes: grid.node_count(),
        unknowns: labels.interior_nodes(),
        vertices: cage.len(),
    });
    solvers.cholesky.memory_budget = (needed - 1) as u64;
    let refused = HarmonicSolver::Auto.solve(&solvers, &cage, &grid, &Progress::new());
    assert!(matches!(refused, Err(SolveError::NotConverged { .. })));
}
