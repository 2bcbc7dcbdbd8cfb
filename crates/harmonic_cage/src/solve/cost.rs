//! What a solve costs, known before it runs: peak bytes and seconds per solver as functions of
//! the sizes a solve is made of (grid nodes or mesh points, unknowns, cage vertices).
//!
//! # Why one place
//! The solvers refuse a solve over their memory budget by these functions, after labelling the
//! grid or placing the mesh's points (so the unknowns are counted, not guessed from the grid's
//! area), and [`crate::BindSettings::estimate`] calls the same preparation and the same
//! functions: a file `harmonic-cage validate` accepts is a file the solve accepts, and the
//! refusal says the same number. The coefficients are fitted to the peaks the benchmark's
//! counting allocator measures (`docs/benchmarks.md`, *Estimates against measured solves*, on
//! convex, star, comb and human cages of 4 to 2000 vertices from 16 cells to the budget's
//! edge); a test sweeps them again and fails past a factor of 1.5.

use serde::{Deserialize, Serialize};

/// The sizes a solve's cost depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SolveSize {
    /// Grid nodes, or the graded mesh's points.
    pub nodes: usize,
    /// Unknowns: nodes (or points) strictly inside the cage.
    pub unknowns: usize,
    /// Cage vertices: one right-hand side and one column of weights each.
    pub vertices: usize,
}

impl SolveSize {
    /// `(nodes, unknowns, vertices, log2 unknowns)` as floats.
    fn parts(self) -> (f64, f64, f64, f64) {
        let unknowns = self.unknowns as f64;
        (
            self.nodes as f64,
            unknowns,
            self.vertices as f64,
            unknowns.max(2.0).log2(),
        )
    }
}

/// Bytes `f` rounded up, saturating.
fn bytes(f: f64) -> u128 {
    if f.is_finite() {
        f.max(0.0).ceil() as u128
    } else {
        u128::MAX
    }
}

/// Peak bytes of a [`crate::CholeskySolver`] solve: per node the labels, numbering and the
/// copied-out weights' share; per vertex its boundary values; per unknown the sparse factor
/// (nested dissection fills `O(log)` entries per unknown) and, per vertex, the right-hand side,
/// the solution and the weights. Fitted: within 0.75 to 1.3
/// of the measured peaks over the bench's sweep.
pub fn cholesky_bytes(size: SolveSize) -> u128 {
    let (nodes, unknowns, n, log) = size.parts();
    bytes(197.1 * n + nodes * (32.06 + 0.8916 * n) + unknowns * (32.66 * log + 20.64 * n))
}

/// Seconds of a [`crate::CholeskySolver`] solve on one core: the factorisation (`U^1.5` for
/// nested dissection in 2D) and two triangular solves per vertex. Fitted to the measured times:
/// within about 1.7 times of them over the bench's sweep (the table gives each ratio).
pub fn cholesky_seconds(size: SolveSize) -> f64 {
    let (_, unknowns, n, log) = size.parts();
    1.12 * (5.19e-5 + 6.48e-7 * n + unknowns * (5.22e-9 * unknowns.sqrt() + 2.16e-9 * n * log))
}

/// Peak bytes of a [`crate::MultigridSolver`] solve on `threads` threads: per vertex its
/// boundary values; per unknown the hierarchy and the node maps and, per vertex, the weights it
/// works in; per node its labels (2 bytes); each thread past the first its own coarse-level
/// scratch (about 11 bytes per unknown, counted as 16). Fitted on one thread: within 0.75 to
/// 1.3 of the measured peaks.
pub fn multigrid_bytes(size: SolveSize, threads: usize) -> u128 {
    let (nodes, unknowns, n, _) = size.parts();
    let scratch = 16.0 * (threads.max(1) - 1) as f64;
    bytes(12_690.0 + 393.3 * n + LABELS * nodes + unknowns * (89.05 + scratch + 9.431 * n))
}

/// Bytes per grid node of its labels (a node's and a cell's), which every grid solve allocates
/// before it can count its unknowns: what a solve costs at least, however few its unknowns.
pub(crate) const LABELS: f64 = 2.0;

/// Seconds of a [`crate::MultigridSolver`] solve on one core: V-cycles for four vertices side by
/// side (three vertices are derived from the others), more cycles on larger grids. Fitted to the measured
/// times: within about 1.75 times of them (the cycles a cage's shape needs vary).
pub fn multigrid_seconds(size: SolveSize) -> f64 {
    let (_, unknowns, n, log) = size.parts();
    let lanes = ((n - 3.0).max(1.0) / 4.0).ceil();
    1.133 * (1.24e-5 + unknowns * (4.52e-7 + 8.67e-8 * lanes * (log - 5.0).max(0.0)))
}

/// Peak bytes of a [`crate::GradedSolver`] solve (`nodes`: the mesh's points): per point the
/// triangulation and, per vertex, the field's values; per unknown the matrix and the sparse
/// factor (minimum degree, `O(log)` fill) and, per vertex, the right-hand side and the
/// solution. Fitted: within 0.75 to 1.3
/// of the measured peaks over the bench's sweep.
pub fn graded_bytes(size: SolveSize) -> u128 {
    let (points, unknowns, n, log) = size.parts();
    bytes(
        12_050.0
            + 84.42 * n
            + points * (2.595 + 8.774 * n)
            + unknowns * (332.1 + 37.31 * log + 11.08 * n),
    )
}

/// Seconds of a [`crate::GradedSolver`] solve on one core: meshing and assembly per point, the
/// factorisation, and the solves per vertex. Fitted to the measured times: within about 1.4 times
/// of them.
pub fn graded_seconds(size: SolveSize) -> f64 {
    let (points, unknowns, n, log) = size.parts();
    1.048
        * (points * (1.161e-6 + 1.429e-8 * n)
            + unknowns * (9.631e-9 * unknowns.sqrt() + 2.414e-9 * n * log))
}
