//! Choosing the coordinates with one enum value, and binding a mesh with them in one call.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::binding::{BindError, Binding};
use crate::cage::Cage;
use crate::cholesky::CholeskySolver;
use crate::coordinates::Coordinates;
use crate::coordinates::Outside;
use crate::error::{SettingsError, SolveError};
use crate::green::GreenCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, Resolution};
use crate::mean_value::MeanValueCoordinates;
use crate::multigrid::{MULTIGRID_FROM_NODES, MultigridSolver};
use crate::progress::Progress;
use crate::solver::SolveReport;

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

/// Which solver computes harmonic coordinates on the grid. Both solve the same discrete system to
/// the same tolerance; they differ in speed and memory (README, "Benchmarks").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum GridSolver {
    /// Cholesky below [`MULTIGRID_FROM_NODES`] grid nodes, multigrid from there on. The default.
    #[default]
    Auto,
    /// [`CholeskySolver`]: fastest on small and medium grids, exact to round-off, but its factor
    /// takes about seven times the weights' memory.
    Cholesky,
    /// [`MultigridSolver`]: its peak memory is about twice the weights' own.
    Multigrid,
}

impl GridSolver {
    /// The solver this choice means on `grid`.
    pub fn resolve(self, grid: &Grid) -> GridSolver {
        match self {
            GridSolver::Auto if grid.node_count() >= MULTIGRID_FROM_NODES => GridSolver::Multigrid,
            GridSolver::Auto => GridSolver::Cholesky,
            chosen => chosen,
        }
    }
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
    /// Which grid solver (harmonic only).
    #[serde(default)]
    pub solver: GridSolver,
}

impl Default for BindSettings {
    fn default() -> Self {
        Self {
            method: Method::Harmonic,
            resolution: Resolution::Default,
            tolerance: 1e-10,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            outside: Outside::Error,
            solver: GridSolver::Auto,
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

/// What a bind did: the figures an editor shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BindReport {
    /// The method used.
    pub method: Method,
    /// The grid solve (harmonic only): cells, interior nodes, residual, seconds.
    pub solve: Option<SolveReport>,
    /// Wall-clock seconds of the whole bind (solve and look-up of every mesh vertex).
    pub seconds: f64,
}

/// Binds `rest` to `cage` with the coordinates and settings chosen.
pub fn bind(cage: &Cage, rest: &[DVec2], settings: &BindSettings) -> Result<Binding, RigError> {
    bind_with_progress(cage, rest, settings, &Progress::new()).map(|(binding, _)| binding)
}

/// [`bind`], reporting how far it got in `progress` (which another thread may read): the grid
/// solve up to [`SOLVED`](crate::SOLVED), then the mesh's vertices in chunks up to 1. Also returns
/// what the bind did.
pub fn bind_with_progress(
    cage: &Cage,
    rest: &[DVec2],
    settings: &BindSettings,
    progress: &Progress,
) -> Result<(Binding, BindReport), RigError> {
    let started = std::time::Instant::now();
    let mut solve = None;
    let binding = match settings.method {
        Method::Harmonic => {
            let grid = Grid::fit(cage, settings.resolution, settings.memory_budget)?;
            let (coordinates, report) = match settings.solver.resolve(&grid) {
                GridSolver::Multigrid => MultigridSolver {
                    tolerance: settings.tolerance,
                    memory_budget: settings.memory_budget,
                    ..MultigridSolver::default()
                }
                .solve_with_progress(cage, &grid, progress)?,
                _ => CholeskySolver {
                    tolerance: settings.tolerance,
                    memory_budget: settings.memory_budget,
                    ..CholeskySolver::default()
                }
                .solve_with_progress(cage, &grid, progress)?,
            };
            solve = Some(report);
            bind_in_chunks(&coordinates, rest, settings.outside, progress)?
        }
        Method::MeanValue => bind_in_chunks(
            &MeanValueCoordinates::new(cage.clone()),
            rest,
            settings.outside,
            progress,
        )?,
        Method::Green => {
            Binding::new_green(&GreenCoordinates::new(cage.clone()), rest, settings.outside)?
        }
    };
    progress.set(1.0);
    let report = BindReport {
        method: settings.method,
        solve,
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((binding, report))
}

/// Looks the weights up a chunk of vertices at a time, so progress moves while a big mesh binds.
fn bind_in_chunks(
    coordinates: &dyn Coordinates,
    rest: &[DVec2],
    outside: Outside,
    progress: &Progress,
) -> Result<Binding, BindError> {
    const CHUNK: usize = 4096;
    let start = progress.get();
    let mut weights = Vec::with_capacity(rest.len() * coordinates.vertex_count());
    for (c, chunk) in rest.chunks(CHUNK).enumerate() {
        let part = Binding::new(coordinates, chunk, outside).map_err(|mut e| {
            e.vertex += c * CHUNK;
            e
        })?;
        weights.extend(part.weights());
        let done = ((c + 1) * CHUNK).min(rest.len()) as f32 / rest.len() as f32;
        progress.set(start + (1.0 - start) * done);
    }
    Ok(Binding::from_weights(coordinates.vertex_count(), weights)
        .expect("rows of the coordinates' length"))
}
