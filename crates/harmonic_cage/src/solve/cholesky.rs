//! The real solver: the discrete Laplacian with cut-cell distances at the boundary, factorised once
//! by a sparse Cholesky decomposition and solved for every cage vertex at once.
//!
//! The system is the cut-cell Laplacian of [`crate::solve::laplacian`].
//!
//! # Why a direct solve
//! All `n` coordinate functions share one matrix, so one factorisation serves every cage vertex
//! and a multi-column triangular solve reads the factor once for all of them. Measured on this
//! 2-core machine (`docs/benchmarks.md`) it beats the iterative alternatives at the sizes games use
//! and reaches round-off-level residuals, which iterative refinement checks and, if needed, restores.

use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use super::cost::cholesky_bytes;
use super::factor::Factor;
use super::laplacian::Laplacian;
use super::{GridSolve, SolveReport, Solver, SolverKind};
use crate::cage::Cage;
use crate::coordinates::harmonic::HarmonicCoordinates;
use crate::error::SolveError;
use crate::grid::labels::{Label, Labels};
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, NONE};
use crate::progress::{Progress, SOLVED};

/// Sparse Cholesky solve of the cut-cell Laplacian for all cage vertices at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CholeskySolver {
    /// Required relative residual `||B - A X||_F / ||B||_F`.
    pub tolerance: f64,
    /// At most this many refinement steps after the first solve.
    pub max_refinements: usize,
    /// Refuse grids whose solve would need more bytes than this.
    pub memory_budget: u64,
}

impl Default for CholeskySolver {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_refinements: 3,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }
}

impl CholeskySolver {
    /// A solver with the given relative-residual tolerance.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }
}

/// Numbers the unknowns of `labels` in geometric nested-dissection order: split the node rectangle
/// across its longer side, number both halves (recursively), then the separating grid line. On a
/// grid this is the ordering with the least fill known (O(N log N) factor entries, O(N^1.5) work),
/// several times less than minimum degree at a million unknowns. Recursion depth is the log of the
/// grid size.
fn nested_dissection(grid: &Grid, labels: &Labels) -> (Vec<u32>, usize) {
    fn number(
        grid: &Grid,
        labels: &Labels,
        ids: &mut [u32],
        next: &mut u32,
        (i0, i1): (usize, usize),
        (j0, j1): (usize, usize),
    ) {
        let (w, h) = (i1 - i0, j1 - j0);
        if w == 0 || h == 0 {
            return;
        }
        if w * h <= 64 {
            for j in j0..j1 {
                for i in i0..i1 {
                    if labels.node(i, j) == Label::Interior {
                        ids[grid.node_index(i, j)] = *next;
                        *next += 1;
                    }
                }
            }
        } else if w >= h {
            let m = i0 + w / 2;
            number(grid, labels, ids, next, (i0, m), (j0, j1));
            number(grid, labels, ids, next, (m + 1, i1), (j0, j1));
            number(grid, labels, ids, next, (m, m + 1), (j0, j1));
        } else {
            let m = j0 + h / 2;
            number(grid, labels, ids, next, (i0, i1), (j0, m));
            number(grid, labels, ids, next, (i0, i1), (m + 1, j1));
            number(grid, labels, ids, next, (i0, i1), (m, m + 1));
        }
    }
    let mut ids = vec![NONE; grid.node_count()];
    let mut next = 0;
    number(
        grid,
        labels,
        &mut ids,
        &mut next,
        (0, grid.nodes_x()),
        (0, grid.nodes_y()),
    );
    (ids, next as usize)
}

impl Solver for CholeskySolver {
    type Field = HarmonicCoordinates;

    /// Moves `progress` through the stages (labels, numbering, assembly, factorisation, solves,
    /// copy-out). The factorisation is one call into faer, so progress jumps across it rather
    /// than creeping.
    fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        let solve = GridSolve::start(
            SolverKind::Cholesky,
            cage,
            grid,
            self.tolerance,
            &cholesky_bytes,
            self.memory_budget,
        )?;
        progress.set(0.05 * SOLVED);
        // Border nodes are exterior (the grid covers the cage strictly), so every unknown has four
        // neighbours.
        let (ids, count) = nested_dissection(grid, &solve.labels);
        solve.check_unknowns(count)?;
        progress.check()?;
        progress.set(0.1 * SOLVED);
        let system = Laplacian::assemble(cage, grid, &solve.labels, &ids, count);
        let rhs = system.dense_rhs();
        progress.check()?;
        progress.set(0.2 * SOLVED);
        let llt = Factor::new(&upper_matrix(&system))?;
        progress.check()?;
        progress.set(0.7 * SOLVED);
        let factor_bytes = llt.bytes();
        let mut x = rhs.clone();
        llt.solve_in_place(x.as_mut());
        let mut rounds = 1;
        progress.check()?;
        progress.set(0.85 * SOLVED);
        let mut residual = system.residual_norm(&rhs, &x);
        while !solve.converged(residual) && rounds <= self.max_refinements {
            let mut r = system.residual(&rhs, &x);
            llt.solve_in_place(r.as_mut());
            x += &r;
            rounds += 1;
            residual = system.residual_norm(&rhs, &x);
        }
        drop((llt, rhs, system));
        let report = solve.finish(count, rounds, residual, factor_bytes)?;
        progress.set(0.9 * SOLVED);
        let field = HarmonicCoordinates::from_solution(cage.clone(), solve.labels, &ids, &x)?;
        progress.set(SOLVED);
        Ok((field, report))
    }
}

/// The upper triangle of the system matrix in faer's sparse format, built column by column (each
/// coupling once, in the column of the larger index; rows ascending, the diagonal last) rather
/// than from triplets, which faer would sort.
fn upper_matrix(system: &Laplacian) -> SparseColMat<usize, f64> {
    let n = system.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(3 * n);
    let mut values = Vec::with_capacity(3 * n);
    col_ptr.push(0);
    for (p, (d, neighbours)) in system.diag.iter().zip(&system.neighbours).enumerate() {
        let mut above = *neighbours;
        above.sort_unstable();
        for &q in above.iter().filter(|&&q| q != NONE && (q as usize) < p) {
            row_idx.push(q as usize);
            values.push(-1.0);
        }
        row_idx.push(p);
        values.push(*d);
        col_ptr.push(row_idx.len());
    }
    let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(symbolic, values)
}
