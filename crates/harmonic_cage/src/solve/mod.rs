//! Solving the discrete Laplace equation: the [`Solver`] interface, what a solve reports, and the
//! preparation and the finish that every grid solver shares.
//!
//! Both real solvers ([`CholeskySolver`], [`MultigridSolver`]) solve the same system, the
//! cut-cell Laplacian of [`laplacian`], on the same grid. What they share is not left to each:
//! [`GridSolve::start`] checks the settings (the tolerance, the grid covering the cage, the
//! solver's own memory estimate against the budget) and labels the grid, and
//! [`GridSolve::finish`] makes the final residual check, so a residual that is not a number
//! fails every solver alike, and writes the report. The prototype's cell-centred Gauss-Seidel
//! ([`PrototypeSolver`]) is a baseline with its own rules.

pub(crate) mod cholesky;
pub(crate) mod cost;
pub(crate) mod factor;
pub(crate) mod graded;
pub(crate) mod laplacian;
pub(crate) mod multigrid;
pub(crate) mod prototype;

use web_time::Instant;

use serde::{Deserialize, Serialize};

use crate::cage::Cage;
use crate::error::{SettingsError, SolveError};
use crate::grid::Grid;
use crate::grid::labels::Labels;
use crate::progress::Progress;

pub use cholesky::CholeskySolver;
pub use cost::{
    SolveSize, cholesky_bytes, cholesky_seconds, graded_bytes, graded_seconds, multigrid_bytes,
    multigrid_seconds,
};
pub use graded::GradedSolver;
pub use multigrid::{MULTIGRID_FROM_NODES, MultigridSolver};
pub use prototype::{PrototypeField, PrototypeSolver};

/// Which solver produced a solve: reports, bindings and the plugin's components carry this
/// rather than a name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
#[serde(rename_all = "lowercase")]
pub enum SolverKind {
    /// The student prototype's Gauss-Seidel ([`PrototypeSolver`]).
    Prototype,
    /// The sparse Cholesky solver ([`CholeskySolver`]).
    Cholesky,
    /// The multigrid solver ([`MultigridSolver`]).
    Multigrid,
    /// Linear finite elements on a graded mesh ([`GradedSolver`]).
    Graded,
}

impl SolverKind {
    /// The lower-case name the command-line tool and the benchmark tables use.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Prototype => "prototype",
            SolverKind::Cholesky => "cholesky",
            SolverKind::Multigrid => "multigrid",
            SolverKind::Graded => "graded",
        }
    }
}

impl std::fmt::Display for SolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a solve did, in the figures the benchmark tables print.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// The solver that ran.
    pub solver: SolverKind,
    /// Cells along x and y.
    pub cells: (u32, u32),
    /// Unknowns: interior cells (prototype) or interior nodes (real solver).
    pub interior: usize,
    /// Gauss-Seidel rounds (prototype), solves (Cholesky: one factorised solve plus refinement
    /// steps) or V-cycles of the slowest block of vertices (multigrid).
    pub rounds: usize,
    /// Relative residual `||B - A X||_F / ||B||_F` of the discrete system the solver solved.
    pub residual: f64,
    /// Wall-clock seconds of the solve (labelling and assembly included, look-up excluded).
    pub seconds: f64,
    /// Bytes of the solver's own matrices: the sparse factor (Cholesky), the hierarchy of stencils
    /// (multigrid), 0 for the prototype.
    pub factor_bytes: usize,
}

/// A harmonic-coordinates solver: from a cage and a grid (which sizes the discretisation) to
/// coordinates inside the cage.
///
/// Four implementations: [`GradedSolver`](crate::GradedSolver) (the default: linear elements on
/// a mesh graded toward the cage's corners, the grid giving its largest triangles), the two on
/// the uniform grid itself, [`CholeskySolver`] and [`MultigridSolver`], and
/// [`PrototypeSolver`] (the student prototype's Gauss-Seidel, kept as a baseline).
/// [`HarmonicSolver`](crate::HarmonicSolver) names the choice in settings and files.
///
/// A solver implements one method, the solve that reports its progress (a bind shows it, and
/// a game can watch it from another thread); [`Solver::solve`] is that solve with a handle
/// nobody reads.
pub trait Solver {
    /// The coordinates the solve produces.
    type Field;

    /// Solves every cage vertex's coordinate function on `grid`, moving `progress` from 0 to
    /// 0.9 (the solve's share of a bind) as it goes.
    fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(Self::Field, SolveReport), SolveError>;

    /// Solves every cage vertex's coordinate function on `grid`.
    fn solve(&self, cage: &Cage, grid: &Grid) -> Result<(Self::Field, SolveReport), SolveError> {
        self.solve_with_progress(cage, grid, &Progress::new())
    }
}

/// Checks that a tolerance is a positive finite number.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<(), SettingsError> {
    if tolerance.is_finite() && tolerance > 0.0 {
        Ok(())
    } else {
        Err(SettingsError::NotPositiveFinite {
            name: "tolerance",
            value: tolerance,
        })
    }
}

/// One grid solve from its checks to its report: what the real solvers share.
pub(crate) struct GridSolve {
    /// Exterior, boundary and interior nodes and cells of the grid.
    pub labels: Labels,
    kind: SolverKind,
    cells: (u32, u32),
    tolerance: f64,
    started: Instant,
}

/// A solve's sizes and its cost, with what was made to count them (the grid's labels, the
/// mesh's points) for the solve to go on with; `None` when counting alone would be over the
/// budget, and then `bytes` is the least the solve could take.
pub(crate) struct Sized<T> {
    pub prepared: Option<T>,
    pub size: SolveSize,
    pub bytes: u128,
}

impl<T> Sized<T> {
    /// The prepared part, or the refusal over `budget` (a grid of `cells`).
    pub fn within(self, cells: (u32, u32), budget: u64) -> Result<(T, SolveSize), SettingsError> {
        match self.prepared {
            Some(prepared) if self.bytes <= u128::from(budget) => Ok((prepared, self.size)),
            Some(_) => Err(over_budget(
                cells,
                self.size.vertices,
                self.bytes,
                budget,
                false,
            )),
            // Nothing prepared: over the budget by construction, by at least this.
            None => Err(over_budget(
                cells,
                self.size.vertices,
                self.bytes,
                budget,
                true,
            )),
        }
    }
}

/// The refusal of a solve of `needed` bytes (`at_least`: or more) over `budget`.
pub(crate) fn over_budget(
    cells: (u32, u32),
    vertices: usize,
    needed: u128,
    budget: u64,
    at_least: bool,
) -> SettingsError {
    let needed = needed.max(u128::from(budget) + 1);
    SettingsError::OverMemoryBudget {
        cells_x: u64::from(cells.0),
        cells_y: u64::from(cells.1),
        vertices,
        needed_bytes: needed,
        needed_human: crate::error::human_bytes(needed),
        budget_bytes: budget,
        at_least,
    }
}

/// Labels `grid` for `cage` and prices the solve by `cost`, unless the nodes alone are over
/// `budget` (then nothing per node is allocated). The solvers and the estimate both call this.
pub(crate) fn size_grid(
    cage: &Cage,
    grid: &Grid,
    cost: &dyn Fn(SolveSize) -> u128,
    budget: u64,
) -> Sized<Labels> {
    let nodes = grid.node_count();
    let least = SolveSize {
        nodes,
        unknowns: 0,
        vertices: cage.len(),
    };
    let floor = cost(least);
    if floor > u128::from(budget) {
        return Sized {
            prepared: None,
            size: least,
            bytes: floor,
        };
    }
    let labels = Labels::new(cage, grid);
    let size = SolveSize {
        unknowns: labels.interior_nodes(),
        ..least
    };
    Sized {
        prepared: Some(labels),
        size,
        bytes: cost(size),
    }
}

impl GridSolve {
    /// Checks the settings of a `kind` solve of `cage` on `grid` to `tolerance`, labels the grid
    /// and refuses the solve if its `cost` is over `memory_budget` ([`size_grid`]).
    pub fn start(
        kind: SolverKind,
        cage: &Cage,
        grid: &Grid,
        tolerance: f64,
        cost: &dyn Fn(SolveSize) -> u128,
        memory_budget: u64,
    ) -> Result<Self, SolveError> {
        check_tolerance(tolerance)?;
        grid.check_covers(cage)?;
        let cells = (grid.cells_x, grid.cells_y);
        let (labels, _) =
            size_grid(cage, grid, cost, memory_budget).within(cells, memory_budget)?;
        let started = Instant::now();
        Ok(Self {
            labels,
            kind,
            cells,
            tolerance,
            started,
        })
    }

    /// Refuses a grid without unknowns: a grid too coarse to put a node inside the cage.
    pub fn check_unknowns(&self, count: usize) -> Result<(), SolveError> {
        if count == 0 {
            return Err(SolveError::NoInteriorNodes {
                spacing: self.labels.grid().spacing,
            });
        }
        Ok(())
    }

    /// Whether `residual` meets the tolerance. `false` for a residual that is not a number.
    pub fn converged(&self, residual: f64) -> bool {
        residual <= self.tolerance
    }

    /// The final check, and the report: a residual above the tolerance, or not a number, fails
    /// with [`SolveError::NotConverged`].
    pub fn finish(
        &self,
        interior: usize,
        rounds: usize,
        residual: f64,
        factor_bytes: usize,
    ) -> Result<SolveReport, SolveError> {
        if !self.converged(residual) {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        Ok(SolveReport {
            solver: self.kind,
            cells: self.cells,
            interior,
            rounds,
            residual,
            seconds: self.started.elapsed().as_secs_f64(),
            factor_bytes,
        })
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec2;

    use super::*;
    use crate::grid::{DEFAULT_MEMORY_BUDGET, Resolution};

    /// The unit square on an 8-cell grid.
    fn square() -> (Cage, Grid) {
        let cage =
            Cage::new([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]].map(DVec2::from)).unwrap();
        let grid = Grid::fit(
            &cage,
            Resolution::CellsOnLongerSide(8),
            DEFAULT_MEMORY_BUDGET,
        )
        .unwrap();
        (cage, grid)
    }

    fn square_solve(kind: SolverKind) -> GridSolve {
        let (cage, grid) = square();
        GridSolve::start(kind, &cage, &grid, 1e-10, &|_| 0, DEFAULT_MEMORY_BUDGET).unwrap()
    }

    /// Every grid solver ends in `finish`: a residual that is not a number, or above the
    /// tolerance, fails; one within it is reported with the solver that ran.
    #[test]
    fn the_finish_refuses_a_nan_residual_for_every_grid_solver() {
        for kind in [SolverKind::Cholesky, SolverKind::Multigrid] {
            let solve = square_solve(kind);
            for bad in [f64::NAN, -f64::NAN, f64::INFINITY, 2e-10] {
                match solve.finish(10, 3, bad, 0) {
                    Err(SolveError::NotConverged {
                        residual, rounds, ..
                    }) => {
                        assert!(
                            residual.is_nan() == bad.is_nan() && rounds == 3,
                            "{kind}: {bad}"
                        );
                    }
                    other => panic!("{kind}: residual {bad} gave {other:?}"),
                }
            }
            let report = solve.finish(10, 3, 1e-12, 0).unwrap();
            assert_eq!(report.solver, kind);
        }
    }

    /// The start refuses what every grid solver must refuse, before any work.
    #[test]
    fn the_start_checks_tolerance_cover_and_budget() {
        let (cage, grid) = square();
        let start = |tolerance, needed: u128, budget| {
            GridSolve::start(
                SolverKind::Multigrid,
                &cage,
                &grid,
                tolerance,
                &|_| needed,
                budget,
            )
        };
        for tolerance in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                start(tolerance, 0, DEFAULT_MEMORY_BUDGET),
                Err(SolveError::Settings(
                    SettingsError::NotPositiveFinite { .. }
                ))
            ));
        }
        assert!(matches!(
            start(1e-8, 1 << 40, 1 << 30),
            Err(SolveError::Settings(SettingsError::OverMemoryBudget { .. }))
        ));
        let far = Cage::new([[5.0, 5.0], [6.0, 5.0], [6.0, 6.0]].map(DVec2::from)).unwrap();
        assert!(matches!(
            GridSolve::start(
                SolverKind::Cholesky,
                &far,
                &grid,
                1e-8,
                &|_| 0,
                DEFAULT_MEMORY_BUDGET
            ),
            Err(SolveError::Settings(_))
        ));
    }
}
