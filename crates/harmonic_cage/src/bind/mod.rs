//! Binding a mesh to its cage: choosing the coordinates with one enum value ([`Method`]),
//! binding in one call ([`bind`]), the binding itself ([`Binding`]: `f32` weights laid out for
//! deformation) and baked weight files that let a game skip the solve.

pub(crate) mod baked;
pub(crate) mod binding;
pub(crate) mod estimate;

use glam::DVec2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::cage::Cage;
use crate::coordinates::green::GreenCoordinates;
use crate::coordinates::mean_value::MeanValueCoordinates;
use crate::coordinates::{Coordinates, HarmonicField, Outside};
use crate::error::{SettingsError, SolveError};
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, Resolution};
use crate::progress::Progress;
use crate::solve::cholesky::CholeskySolver;
use crate::solve::cost::cholesky_bytes;
use crate::solve::graded::GradedSolver;
use crate::solve::multigrid::{MULTIGRID_FROM_NODES, MultigridSolver};
use crate::solve::{SolveReport, Solver};
use binding::{BindError, Binding};

/// Which coordinates a binding uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum Method {
    /// Harmonic coordinates (solved on a grid): non-negative and interior-local. The default.
    #[default]
    Harmonic,
    /// Mean value coordinates (closed form): no solve, but negative and non-local in concave cages.
    MeanValue,
    /// Green coordinates (closed form, with edge-normal terms): shape-preserving deformations.
    Green,
}

/// Which discretisation and solver compute harmonic coordinates. The resolution setting sizes
/// all of them: the grid's cells, or the graded mesh's largest triangles.
///
/// `Graded`, the default, solves on a mesh graded toward the cage's corners, where the uniform
/// grid's error is largest: measured on the seed human cage and the example character
/// (`docs/benchmarks.md`, *Convergence near the corners*), its largest error at the default
/// 128 cells is under a fiftieth of the grid's (about 1e-3), and below the grid's at 512 cells,
/// for a solve of about 60 ms against the grid's 5 to 7 ms. The uniform grid's solvers (`Auto`,
/// `Cholesky`, `Multigrid`) solve one discrete system to the same tolerance and differ in speed
/// and memory; they are the choice for a very fast bind where the corners matter less.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
pub enum HarmonicSolver {
    /// On the uniform grid: Cholesky below [`MULTIGRID_FROM_NODES`] grid nodes, multigrid from
    /// there on.
    Auto,
    /// [`CholeskySolver`]: fastest on small and medium grids, exact to round-off, but its factor
    /// takes about seven times the weights' memory.
    Cholesky,
    /// [`MultigridSolver`]: its peak memory is about 1.4x the weights' own (one thread).
    Multigrid,
    /// [`GradedSolver`]: linear finite elements on a mesh graded toward the corners, the grid's
    /// cell size far from them. Accurate where characters bend, and its error falls steadily
    /// with the resolution. The default.
    #[default]
    Graded,
}

impl HarmonicSolver {
    /// The lower-case name the file format, the command-line tool and the tables use.
    pub fn name(self) -> &'static str {
        match self {
            HarmonicSolver::Auto => "auto",
            HarmonicSolver::Cholesky => "cholesky",
            HarmonicSolver::Multigrid => "multigrid",
            HarmonicSolver::Graded => "graded",
        }
    }

    /// The solver this choice means on `grid`.
    pub fn resolve(self, grid: &Grid) -> HarmonicSolver {
        match self {
            HarmonicSolver::Auto if grid.node_count() >= MULTIGRID_FROM_NODES => {
                HarmonicSolver::Multigrid
            }
            HarmonicSolver::Auto => HarmonicSolver::Cholesky,
            chosen => chosen,
        }
    }

    /// Solves harmonic coordinates on `grid` with the solver this choice means there
    /// ([`HarmonicSolver::resolve`]), set up as in `solvers`. Where `Auto` picked multigrid and it
    /// failed, the direct solver runs instead if its own estimate fits its memory budget, and
    /// the multigrid error comes back beside its result (the report names the solver that ran);
    /// a multigrid solve chosen by name fails as it is.
    pub fn solve(
        self,
        solvers: &HarmonicSolvers,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(HarmonicField, SolveReport, Option<SolveError>), SolveError> {
        let direct = || {
            let (field, report) = solvers.cholesky.solve_with_progress(cage, grid, progress)?;
            Ok((HarmonicField::Grid(field), report))
        };
        match self.resolve(grid) {
            HarmonicSolver::Multigrid => {}
            HarmonicSolver::Graded => {
                let (field, report) = solvers.graded.solve_with_progress(cage, grid, progress)?;
                return Ok((HarmonicField::Graded(field), report, None));
            }
            _ => return direct().map(|(field, report)| (field, report, None)),
        }
        let multigrid = solvers.multigrid.solve_with_progress(cage, grid, progress);
        match multigrid {
            Ok((field, report)) => Ok((HarmonicField::Grid(field), report, None)),
            // What the settings or the grid refuse, the direct solver refuses too.
            // So does a cancelled solve not want another one.
            Err(
                error @ (SolveError::Settings(_)
                | SolveError::NoInteriorNodes { .. }
                | SolveError::Cancelled),
            ) => Err(error),
            Err(error)
                if self == HarmonicSolver::Auto
                    && direct_fits(cage, grid, solvers.cholesky.memory_budget) =>
            {
                let (field, report) = direct()?;
                Ok((field, report, Some(error)))
            }
            Err(error) => Err(error),
        }
    }
}

/// The real solvers as a [`HarmonicSolver`] choice runs them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HarmonicSolvers {
    /// The direct solver (below [`MULTIGRID_FROM_NODES`], and `Auto`'s fallback).
    pub cholesky: CholeskySolver,
    /// The multigrid solver (from [`MULTIGRID_FROM_NODES`] on).
    pub multigrid: MultigridSolver,
    /// The graded mesh's solver.
    pub graded: GradedSolver,
}

impl HarmonicSolvers {
    /// Both solvers to `tolerance` within `memory_budget`, the multigrid one on `threads`.
    pub fn new(tolerance: f64, memory_budget: u64, threads: usize) -> Self {
        Self {
            cholesky: CholeskySolver {
                tolerance,
                memory_budget,
                ..CholeskySolver::default()
            },
            multigrid: MultigridSolver {
                tolerance,
                memory_budget,
                threads: threads.max(1),
                ..MultigridSolver::default()
            },
            graded: GradedSolver {
                tolerance,
                memory_budget,
                ..GradedSolver::default()
            },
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
    pub solver: HarmonicSolver,
}

impl Default for BindSettings {
    fn default() -> Self {
        Self {
            method: Method::Harmonic,
            resolution: Resolution::Default,
            tolerance: 1e-10,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            outside: Outside::Error,
            solver: HarmonicSolver::Graded,
        }
    }
}

impl BindSettings {
    /// The grid these settings fit around `cage` (for the graded mesh, it only sizes the
    /// triangles). No budget check here: each solver prices its own solve when it runs, and
    /// [`BindSettings::estimate`] says beforehand what that will be.
    pub fn grid(&self, cage: &Cage) -> Result<Grid, SettingsError> {
        Grid::fit(cage, self.resolution, u64::MAX)
    }
}

/// Why [`bind`] failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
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
    /// The grid solve (harmonic only): the solver that ran, cells, interior nodes, residual,
    /// seconds.
    pub solve: Option<SolveReport>,
    /// Why [`HarmonicSolver::Auto`] ran the direct solver although it had picked multigrid: the
    /// multigrid solve's error. `None` when the first choice solved.
    #[serde(serialize_with = "as_text")]
    pub fallback: Option<SolveError>,
    /// Wall-clock seconds of the whole bind (solve and look-up of every mesh vertex).
    pub seconds: f64,
}

fn as_text<S: serde::Serializer>(error: &Option<SolveError>, s: S) -> Result<S::Ok, S::Error> {
    match error {
        Some(e) => s.serialize_some(&e.to_string()),
        None => s.serialize_none(),
    }
}

/// Binds `rest` to `cage` with the coordinates and settings chosen.
pub fn bind(cage: &Cage, rest: &[DVec2], settings: &BindSettings) -> Result<Binding, RigError> {
    bind_with_progress(cage, rest, settings, &Progress::new()).map(|(binding, _)| binding)
}

/// [`bind`], reporting how far it got in `progress` (which another thread may read): the grid
/// solve up to 0.9, then the mesh's vertices in chunks up to 1. Also returns
/// what the bind did.
pub fn bind_with_progress(
    cage: &Cage,
    rest: &[DVec2],
    settings: &BindSettings,
    progress: &Progress,
) -> Result<(Binding, BindReport), RigError> {
    let started = web_time::Instant::now();
    progress.check()?;
    let (mut solve, mut fallback) = (None, None);
    let binding = match settings.method {
        Method::Harmonic => {
            let grid = settings.grid(cage)?;
            let solvers = HarmonicSolvers::new(settings.tolerance, settings.memory_budget, 1);
            let (coordinates, report, failed) =
                settings.solver.solve(&solvers, cage, &grid, progress)?;
            fallback = failed;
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
        fallback,
        seconds: started.elapsed().as_secs_f64(),
    };
    Ok((binding, report))
}

/// Whether the direct solver's cost fits the budget (else a fallback would only trade the
/// multigrid error for a budget one).
fn direct_fits(cage: &Cage, grid: &Grid, memory_budget: u64) -> bool {
    crate::solve::size_grid(cage, grid, &cholesky_bytes, memory_budget).bytes
        <= u128::from(memory_budget)
}

/// Looks the weights up a chunk of vertices at a time, so progress moves while a big mesh binds.
fn bind_in_chunks(
    coordinates: &dyn Coordinates,
    rest: &[DVec2],
    outside: Outside,
    progress: &Progress,
) -> Result<Binding, RigError> {
    const CHUNK: usize = 4096;
    let start = progress.get();
    let mut weights = Vec::with_capacity(rest.len() * coordinates.vertex_count());
    for (c, chunk) in rest.chunks(CHUNK).enumerate() {
        progress.check()?;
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
