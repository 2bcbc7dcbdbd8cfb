//! The solver interface shared by the prototype baseline and the real solver, and what a solve
//! reports.

use serde::{Deserialize, Serialize};

use crate::cage::Cage;
use crate::error::{SettingsError, SolveError};
use crate::grid::Grid;

/// What a solve did, in the figures the benchmark tables print.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// `"prototype"`, `"cholesky"` or `"multigrid"`.
    pub solver: &'static str,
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

/// A harmonic-coordinates solver: from a cage and a grid to coordinates on that grid.
///
/// Three implementations: [`crate::PrototypeSolver`] (the student prototype's Gauss-Seidel, kept as
/// a baseline), and the two real ones, [`crate::CholeskySolver`] and [`crate::MultigridSolver`].
pub trait Solver {
    /// The coordinates the solve produces.
    type Field;

    /// Solves every cage vertex's coordinate function on `grid`.
    fn solve(&self, cage: &Cage, grid: &Grid) -> Result<(Self::Field, SolveReport), SolveError>;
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
