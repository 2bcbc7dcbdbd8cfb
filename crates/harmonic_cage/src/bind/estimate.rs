//! What a harmonic bind will cost, known before it runs: the grid the settings make, the solver
//! `Auto` picks there, its memory and its time. Tools report it (`harmonic-cage validate`), and
//! loaders refuse a file whose solve is over the budget before spending anything on it.

use serde::{Deserialize, Serialize};

use super::{BindSettings, HarmonicSolver, Method};
use crate::cage::Cage;
use crate::error::SettingsError;
use crate::grid::{Grid, check_needed, estimated_multigrid_bytes, estimated_solve_bytes};
use crate::solve::graded::{estimated_graded_bytes, estimated_graded_points};

/// The cost of the solve a [`BindSettings`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveEstimate {
    /// The solver that will run (`Cholesky`, `Multigrid` or `Graded`, never `Auto`).
    pub solver: HarmonicSolver,
    /// Cells along x and y.
    pub cells: (u32, u32),
    /// Grid nodes, or the graded mesh's points (estimated).
    pub nodes: usize,
    /// Estimated peak bytes of the solve (the solver's own estimate, on one thread).
    pub bytes: u128,
    /// Estimated seconds on one core, fitted to the bench's rows for the 19-vertex human cage
    /// (`docs/benchmarks.md`): within a factor of about two there, a guide elsewhere.
    pub seconds: f64,
    /// Whether [`BindSettings::memory_budget`] refuses it.
    pub over_budget: bool,
}

impl BindSettings {
    /// The solve these settings ask for on `cage`, or `None` for the closed-form methods. Fails
    /// only on settings no grid can be made from (a resolution under four cells); a grid over
    /// the memory budget is an estimate with `over_budget` set, so a tool can say how far over.
    pub fn estimate(&self, cage: &Cage) -> Result<Option<SolveEstimate>, SettingsError> {
        if self.method != Method::Harmonic {
            return Ok(None);
        }
        let grid = Grid::fit(cage, self.resolution, u64::MAX)?;
        let solver = self.solver.resolve(&grid);
        let (x, y, n) = (grid.cells_x as u64, grid.cells_y as u64, cage.len());
        let (nodes, bytes) = match solver {
            HarmonicSolver::Multigrid => (grid.node_count(), estimated_multigrid_bytes(x, y, n, 1)),
            HarmonicSolver::Graded => {
                let points = estimated_graded_points(cage, grid.spacing);
                (points, estimated_graded_bytes(points, n))
            }
            _ => (grid.node_count(), estimated_solve_bytes(x, y, n)),
        };
        let over_budget = match solver {
            HarmonicSolver::Graded => bytes > u128::from(self.memory_budget),
            _ => Grid::fit(cage, self.resolution, self.memory_budget).is_err(),
        };
        Ok(Some(SolveEstimate {
            solver,
            cells: (grid.cells_x, grid.cells_y),
            nodes,
            bytes,
            seconds: estimated_seconds(solver, nodes, n),
            over_budget,
        }))
    }
}

impl BindSettings {
    /// Refuses settings whose solve on `cage` is over the memory budget by its estimate, before
    /// any of it runs: the grid's check ([`Grid::fit`]) for the grid solvers, the mesh's
    /// estimated points for the graded one (which checks its real mesh again when it runs).
    pub fn check_budget(&self, cage: &Cage) -> Result<(), SettingsError> {
        if self.method != Method::Harmonic {
            return Ok(());
        }
        let grid = self.grid(cage)?;
        if self.solver == HarmonicSolver::Graded {
            let needed =
                estimated_graded_bytes(estimated_graded_points(cage, grid.spacing), cage.len());
            check_needed(
                grid.cells_x as u64,
                grid.cells_y as u64,
                cage.len(),
                needed,
                self.memory_budget,
            )?;
        }
        Ok(())
    }
}

/// Seconds on one core. Multigrid: about ten V-cycles per vertex, linear in nodes and vertices
/// (1.7e-7 s per node and vertex at 1024 and 2048 cells). Cholesky: the factorisation, a little
/// worse than linear in nodes (nested dissection; the bench's 512 to 2048 cells fit `nodes^1.13`),
/// plus two triangular solves per vertex, counted through the same fit per 19 vertices.
/// Graded: about 3.5 microseconds per point at 19 vertices (meshing, minimum-degree ordering,
/// factorisation, solves; the bench's *Convergence* rows), the solves' share growing with the
/// vertices.
fn estimated_seconds(solver: HarmonicSolver, nodes: usize, vertices: usize) -> f64 {
    let nodes = nodes as f64;
    match solver {
        HarmonicSolver::Multigrid => 1.7e-7 * nodes * vertices as f64,
        HarmonicSolver::Graded => 3.5e-6 * nodes * (0.6 + 0.4 * vertices as f64 / 19.0),
        _ => 3.4e-7 * nodes.powf(1.13) * (0.5 + 0.5 * vertices as f64 / 19.0),
    }
}
