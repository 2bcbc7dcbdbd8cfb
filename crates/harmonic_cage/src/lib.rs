//! # harmonic_cage
//!
//! Harmonic coordinates for 2D cage deformation (Joshi, Meyer, DeRose, Green, Sanocki: *Harmonic
//! Coordinates for Character Articulation*, SIGGRAPH 2007), with no Bevy dependency.
//!
//! A character sits inside a coarse polygon, its **cage**. Every point `p` inside gets one weight
//! per cage vertex, `w_i(p)`, with `p = sum_i w_i(p) C_i`. Moving the cage to `C'` moves the point to
//! `p' = sum_i w_i(p) C'_i`. Harmonic coordinates are the solutions of Laplace's equation inside the
//! cage with boundary values that are 1 at vertex `i`, 0 at the others and linear along each edge:
//! they are non-negative, sum to one, reproduce linear functions, and are *interior-local*, so a
//! vertex on one leg barely moves the other leg even when the legs are close in space.
//!
//! ## The pipeline
//! Each stage is a plain function of plain data, so each can be tested alone:
//!
//! 1. [`Cage::new`] validates the polygon (simple, finite, non-degenerate; either orientation) and
//!    keeps the caller's vertex order: weight column `i` always belongs to the caller's vertex `i`.
//!    The simplicity test is exact and `O(n log n)` (a sweep line above 64 vertices, every pair of
//!    edges below, where that is faster), so a traced 200 000-vertex outline is accepted or
//!    refused in a fraction of a second.
//! 2. [`Grid::fit`] covers the cage with square cells, sized the prototype's way
//!    ([`Resolution::Exponent`]: `2^s` cells) or by cells along the longer side, and refuses grids
//!    beyond a memory budget with a typed error that says how much they would need.
//! 3. [`Labels::new`] labels every node and cell exterior, boundary or interior (a scanline parity
//!    test; no recursion).
//! 4. A [`Solver`] solves the discrete Laplace equation:
//!    - [`CholeskySolver`]: cut-cell boundary distances (symmetric Shortley-Weller), exact linear
//!      boundary values, one sparse Cholesky factorisation for all vertices; fastest on small and
//!      medium grids, exact to round-off;
//!    - [`MultigridSolver`]: the same system by geometric multigrid V-cycles in mixed precision,
//!      four vertices per pass, in the weights table itself; beyond the weights it keeps the
//!      coarse levels (1.4x the weights in all at 1024 x 1024 with the human cage)
//!      ([`HarmonicSolver`] picks between the two; `Auto` switches at [`MULTIGRID_FROM_NODES`]);
//!    - [`GradedSolver`]: not on the grid but on a constrained Delaunay mesh graded toward the
//!      cage's corners (the grid's cell size far from them), linear finite elements, one sparse
//!      Cholesky factorisation. Where characters bend (crotch, armpits) the uniform grid's error
//!      is first order and jumps with how the grid falls on the corner; the graded mesh's falls
//!      steadily with the resolution, to about 1e-3 at the default 128 cells on the seed
//!      human cage and the example character. The default;
//!    - [`PrototypeSolver`], the student prototype's Gauss-Seidel, reproduced exactly as a baseline.
//! 5. [`Coordinates::coordinates_at`] looks the weights up at any point, continuously: bilinear in
//!    full cells, linear over a constrained triangulation in cells the boundary cuts, the exact edge
//!    interpolation on the boundary. Points outside follow the caller's [`Outside`] policy.
//!    [`GradedCoordinates`] interpolate linearly over the graded mesh's triangles; a
//!    [`HarmonicSolver`] choice gives either as a [`HarmonicField`]. [`MeanValueCoordinates`] sit
//!    behind the same trait; [`GreenCoordinates`] (which add
//!    edge-normal terms) have their own evaluate and deform.
//! 6. [`Binding`] stores one `f32` row of weights per mesh vertex; [`Binding::deform`] is a pure
//!    function of the cage pose. [`bind`] makes one with the [`Method`] of your choice.
//! 7. [`check_rest`] and [`PoseCheck`] say when the mesh is not (or no longer) inside its cage,
//!    naming vertices, edges and triangles. For a rig played frame after frame,
//!    [`PoseCheck::for_binding`] and [`PoseCheck::check_moving`] skip the poses a clean full check
//!    proves clean (the mesh moved too little, given the binding's weights, for a triangle to
//!    flip or the mesh to reach the cage; kept in a [`Clearance`]): the same problems, found for
//!    a pass over the cage's vertices on most frames. Between two poses, [`first_cage_fault`]
//!    and [`first_triangle_fold`] find exactly when a straight-line motion (a clip between two
//!    keys) first makes the cage non-simple or folds a mesh triangle. [`write_baked`] /
//!    [`read_baked`] store a binding so a game can skip the solve.
//!
//! ```
//! use glam::DVec2;
//! use harmonic_cage::{Cage, CholeskySolver, Coordinates, Grid, Outside, Resolution, Solver};
//!
//! let cage = Cage::new([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.0, 1.0], [0.0, 3.0]].map(DVec2::from))?;
//! let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(64), harmonic_cage::DEFAULT_MEMORY_BUDGET)?;
//! let (coords, report) = CholeskySolver::with_tolerance(1e-10).solve(&cage, &grid)?;
//! assert!(report.residual <= 1e-10);
//!
//! let p = DVec2::new(1.0, 0.5);
//! let w = coords.coordinates(p, Outside::Error)?;
//! assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
//! assert!(harmonic_cage::reproduce(&w, cage.vertices()).distance(p) < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## The modules
//! The modules follow the pipeline; each depends only on those above it (and on the shared
//! `error`, `geometry` and `progress` modules):
//!
//! ```text
//! cage/           the polygon: validation, location, boundary coordinates
//!   contact         edges that meet where they must not; the all-pairs test (small cages)
//!   sweep           the sweep-line test (large cages), exact, in O(n log n)
//! grid/           the grid and the memory budget
//!   labels          exterior / boundary / interior nodes and cells
//! mesh/           the graded mesh: a constrained Delaunay triangulation of the cage's inside
//!   sizing          how large its triangles are at each point (graded toward the corners)
//!   points          its points: along the edges, and from a quadtree inside
//! coordinates/    the Coordinates trait and the outside policy
//!   table           the weights table of a grid solve (columns in blocks of four)
//!   harmonic        HarmonicCoordinates: the continuous look-up of solved weights
//!   graded          GradedCoordinates: the look-up over the graded mesh
//!   mean_value      mean value coordinates (closed form)
//!   green           Green coordinates (closed form, with edge-normal terms)
//! solve/          the Solver trait, SolveReport, what every grid solver shares
//!   laplacian       the cut-cell Laplacian both real solvers solve
//!   factor          the sparse Cholesky factor (faer)
//!   cholesky        the direct solver
//!   multigrid/      the multigrid solver: finest, coarse, cycle, derived, lanes
//!   graded          linear finite elements on the graded mesh
//!   prototype       the student prototype's Gauss-Seidel, as a baseline
//! bind/           Method, BindSettings, bind()
//!   estimate        a solve's memory and time, known before it runs
//!   binding         the f32 binding and the pure deformation
//!   baked           baked weight files
//! validate/       Problem
//!   rest            the checks at bind time
//!   pose            the per-frame PoseCheck
//!   clearance       which poses a clean check proves clean
//!   crossings       mesh edges against a polygon
//!   motion          the first fold of a straight-line motion between two poses, exactly
//! ```
//!
//! Everything public is re-exported here, at the crate root.
//!
//! ## Errors
//! Nothing here panics on user data. A bad cage is a [`CageError`] naming the vertex or the two
//! edges at fault; a bad setting a [`SettingsError`] naming the setting; a failed solve a
//! [`SolveError`]; a bad query a [`LookupError`]. The error enums are `#[non_exhaustive]`.
//!
//! ## Features
//! `bevy_reflect` derives `bevy_reflect::Reflect` for the types a Bevy app shows in an inspector
//! or sends in messages ([`Problem`], [`Method`], [`HarmonicSolver`], [`SolverKind`]), so the plugin
//! carries them as they are instead of keeping copies.

#![warn(missing_docs)]

mod bind;
mod cage;
mod coordinates;
mod error;
mod geometry;
mod grid;
mod mesh;
mod progress;
mod solve;
mod validate;

pub use bind::baked::{BAKED_VERSION, BakeError, bake_key, read_baked, write_baked};
pub use bind::binding::{BindError, Binding, DeformError};
pub use bind::estimate::SolveEstimate;
pub use bind::{
    BindReport, BindSettings, HarmonicSolver, HarmonicSolvers, Method, RigError, bind,
    bind_with_progress,
};

/// The old name of [`HarmonicSolver`]: it chooses the graded mesh too, which is no grid solver.
#[deprecated(note = "renamed `HarmonicSolver`")]
pub type GridSolver = HarmonicSolver;
/// The old name of [`HarmonicSolvers`].
#[deprecated(note = "renamed `HarmonicSolvers`")]
pub type GridSolvers = HarmonicSolvers;
pub use cage::{BoundaryPoint, Cage, Location};
pub use coordinates::graded::GradedCoordinates;
pub use coordinates::green::{GreenCoordinates, GreenWeights};
pub use coordinates::harmonic::HarmonicCoordinates;
pub use coordinates::mean_value::MeanValueCoordinates;
pub use coordinates::{BOUNDARY_TOLERANCE, Coordinates, HarmonicField, Outside, reproduce};
pub use error::{CageError, LookupError, SettingsError, SolveError, human_bytes};
pub use grid::labels::{Label, Labels};
pub use grid::{DEFAULT_MEMORY_BUDGET, Grid, Resolution};
pub use progress::Progress;
pub use solve::{
    CholeskySolver, GradedSolver, MULTIGRID_FROM_NODES, MultigridSolver, PrototypeField,
    PrototypeSolver, SolveReport, SolveSize, Solver, SolverKind, cholesky_bytes, cholesky_seconds,
    graded_bytes, graded_seconds, multigrid_bytes, multigrid_seconds,
};
pub use validate::{
    Clearance, EXTENT_SLACK, FirstFault, MeshMismatch, MotionError, MotionFault, PoseCheck,
    Problem, check_rest, first_cage_fault, first_triangle_fold, mesh_edges, outside_polygon,
};
