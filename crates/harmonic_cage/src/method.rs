//! Choosing the coordinates with one enum value, and binding a mesh with them in one call.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::binding::{BindError, Binding};
use crate::cage::Cage;
use crate::cholesky::CholeskySolver;
use crate::coordinates::Outside;
use crate::error::{SettingsError, SolveError};
use crate::green::GreenCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, Resolution};
use crate::mean_value::MeanValueCoordinates;
use crate::solver::Solver;

/// Which coordinates a binding uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Method {
    /// Harmonic coordinates (solved on a grid): non-negative and interior-local. The default.
    #[default]
    Harmonic,
    /// Mean value coordinates (closed form): no solve, but negative and non-local in concave cages.
    MeanValue,
    /// Green coordinates (closed form, with edge-normal terms): shape-preserving deformations.
    Green,
}

/// Everything a binding depends on besides the cage and the rest mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BindSettings {
    /// Which coordinates.
    pub method: Method,
    /// Grid resolution (harmonic only).
    pub resolution: Resolution,
    /// Required relative residual of the solve (harmonic only).
    pub tolerance: f64,
    /// Largest solve accepted, in bytes (harmonic only).
    pub memory_budget: u64,
    /// What to do with rest vertices outside the cage.
    pub outside: Outside,
}

impl Default for BindSettings {
    fn default() -> Self {
        Self {
            method: Method::Harmonic,
            resolution: Resolution::Default,
            tolerance: 1e-10,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            outside: Outside::Error,
        }
    }
}

/// Why [`bind`] failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RigError {
    /// A setting was refused.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The harmonic solve failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// A rest vertex could not be bound.
    #[error(transparent)]
    Bind(#[from] BindError),
}

/// Binds `rest` to `cage` with the coordinates and settings chosen.
pub fn bind(cage: &Cage, rest: &[DVec2], settings: &BindSettings) -> Result<Binding, RigError> {
    Ok(match settings.method {
        Method::Harmonic => {
            let grid = Grid::fit(cage, settings.resolution, settings.memory_budget)?;
            let solver = CholeskySolver {
                tolerance: settings.tolerance,
                memory_budget: settings.memory_budget,
                ..CholeskySolver::default()
            };
            let (coordinates, _) = solver.solve(cage, &grid)?;
            Binding::new(&coordinates, rest, settings.outside)?
        }
        Method::MeanValue => Binding::new(
            &MeanValueCoordinates::new(cage.clone()),
            rest,
            settings.outside,
        )?,
        Method::Green => {
            Binding::new_green(&GreenCoordinates::new(cage.clone()), rest, settings.outside)?
        }
    })
}
