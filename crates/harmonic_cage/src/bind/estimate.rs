//! What a harmonic bind will cost, known before it runs: the grid the settings make, the solver
//! `Auto` picks there, its unknowns, its memory and its time. Tools report it (`harmonic-cage
//! validate`), and loaders refuse a file whose solve is over the budget before spending anything
//! on it.
//!
//! The estimate is not a second model of the solve: it labels the grid (or places the graded
//! mesh's points) exactly as the solver will and prices the result with the solver's own cost
//! functions ([`crate::solve::cost`]), so a file the estimate accepts the solve accepts, and a
//! refusal names the same bytes whichever of them makes it.

use std::convert::Infallible;

use serde::{Deserialize, Serialize};

use super::{BindSettings, HarmonicSolver, Method};
use crate::cage::Cage;
use crate::error::SettingsError;
use crate::solve::cost::{
    SolveSize, cholesky_bytes, cholesky_seconds, graded_seconds, multigrid_bytes, multigrid_seconds,
};
use crate::solve::graded::size_graded;
use crate::solve::{Sized, over_budget, size_grid};

/// The cost of the solve a [`BindSettings`] asks for.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SolveEstimate {
    /// The solver that will run (`Cholesky`, `Multigrid` or `Graded`, never `Auto`).
    pub solver: HarmonicSolver,
    /// Cells along x and y.
    pub cells: (u32, u32),
    /// Grid nodes or the graded mesh's points, unknowns, cage vertices. Over the budget, where
    /// counting stopped, which the solve needs at least: a uniform grid's nodes before
    /// labeling (unknowns 0), or the graded points placed when the next would not fit.
    pub size: SolveSize,
    /// Peak bytes of the solve, by the solver's own cost function (one thread).
    pub bytes: u128,
    /// Whether `bytes` is only a lower bound: counting the unknowns alone would have been over
    /// the budget, so it stopped.
    pub at_least: bool,
    /// Seconds on one core, fitted to this machine's benchmark (`docs/benchmarks.md`): a guide
    /// elsewhere.
    pub seconds: f64,
    /// Whether [`BindSettings::memory_budget`] refuses it.
    pub over_budget: bool,
}

impl BindSettings {
    /// The solve these settings ask for on `cage`, or `None` for the closed-form methods. Fails
    /// only on settings no grid can be made from (a resolution under four cells); a solve over
    /// the memory budget is an estimate with `over_budget` set, so a tool can say how far over.
    pub fn estimate(&self, cage: &Cage) -> Result<Option<SolveEstimate>, SettingsError> {
        if self.method != Method::Harmonic {
            return Ok(None);
        }
        let grid = self.grid(cage)?;
        let solver = self.solver.resolve(&grid);
        let budget = self.memory_budget;
        let size = |sized: Sized<()>| (sized.size, sized.bytes, sized.prepared.is_none());
        let (size, bytes, at_least) = match solver {
            HarmonicSolver::Graded => {
                let Ok(sized) = size_graded::<Infallible>(cage, &grid, budget, &|| Ok(()));
                size(forget(sized))
            }
            HarmonicSolver::Multigrid => size(forget(size_grid(
                cage,
                &grid,
                &|s| multigrid_bytes(s, 1),
                budget,
            ))),
            _ => size(forget(size_grid(cage, &grid, &cholesky_bytes, budget))),
        };
        let seconds = match solver {
            HarmonicSolver::Graded => graded_seconds(size),
            HarmonicSolver::Multigrid => multigrid_seconds(size),
            _ => cholesky_seconds(size),
        };
        Ok(Some(SolveEstimate {
            solver,
            cells: (grid.cells_x, grid.cells_y),
            size,
            bytes,
            at_least,
            seconds,
            over_budget: bytes > u128::from(budget),
        }))
    }

    /// Refuses settings the solve on `cage` will refuse, before any of it runs: a solve over the
    /// memory budget by [`BindSettings::estimate`], and a grid so coarse that no node (or mesh
    /// point) lies inside the cage.
    pub fn check_budget(&self, cage: &Cage) -> Result<(), SettingsError> {
        let Some(estimate) = self.estimate(cage)? else {
            return Ok(());
        };
        if estimate.over_budget {
            return Err(over_budget(
                estimate.cells,
                cage.len(),
                estimate.bytes,
                self.memory_budget,
                estimate.at_least,
            ));
        }
        if estimate.size.unknowns == 0 {
            return Err(SettingsError::NoInteriorNodes {
                spacing: self.grid(cage)?.spacing,
            });
        }
        Ok(())
    }
}

/// The sizes without what was made to count them.
fn forget<T>(sized: Sized<T>) -> Sized<()> {
    Sized {
        prepared: sized.prepared.map(drop),
        size: sized.size,
        bytes: sized.bytes,
    }
}
