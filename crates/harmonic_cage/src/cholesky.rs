//! The real solver: the discrete Laplacian with cut-cell distances at the boundary, factorised once
//! by a sparse Cholesky decomposition and solved for every cage vertex at once.
//!
//! The system is the cut-cell Laplacian of [`crate::laplacian`].
//!
//! # Why a direct solve
//! All `n` coordinate functions share one matrix, so one factorisation serves every cage vertex
//! and a multi-column triangular solve reads the factor once for all of them. Measured on this
//! 2-core machine (README, "Benchmarks") it beats the iterative alternatives at the sizes games use
//! and reaches round-off-level residuals, which iterative refinement checks and, if needed, restores.

use std::time::Instant;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};

use crate::cage::Cage;
use crate::error::SolveError;
use crate::field::HarmonicCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid};
use crate::labels::{Label, Labels};
use crate::laplacian::{Laplacian, NONE};
use crate::progress::Progress;
use crate::solver::{SolveReport, Solver, check_tolerance};

/// The share of a whole bind the grid solve takes in [`Progress`]; binding the mesh's vertices
/// takes the rest.
pub const SOLVED: f32 = 0.9;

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

/// A sparse Cholesky factor of a system matrix, in the unknowns' own order (nested dissection
/// here; the multigrid solver factorises its coarsest level with it too).
pub(crate) struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
}

impl Factor {
    pub(crate) fn new(matrix: &SparseColMat<usize, f64>) -> Result<Self, SolveError> {
        // The unknowns are numbered in nested-dissection order already: keep that order, and
        // factorise by supernodes (dense blocks). Measured against minimum degree and against the
        // column-by-column (simplicial) factorisation at every size from 8 x 8 to 2048 x 2048, this
        // was fastest everywhere (README, "Why a direct solver").
        Self::with_ordering(
            matrix,
            SymmetricOrdering::Identity,
            SupernodalThreshold::FORCE_SUPERNODAL,
        )
    }

    /// A column-by-column factor in a fill-reducing order of faer's choosing, for the multigrid
    /// solver's small coarsest level. Its solves use no dense kernels, so the solver's threads do
    /// not each set up the dense kernels' per-thread packing buffers (hundreds of MiB of address
    /// space on this machine, sized from the cache).
    pub(crate) fn simplicial(matrix: &SparseColMat<usize, f64>) -> Result<Self, SolveError> {
        Self::with_ordering(
            matrix,
            SymmetricOrdering::Amd,
            SupernodalThreshold::FORCE_SIMPLICIAL,
        )
    }

    fn with_ordering(
        matrix: &SparseColMat<usize, f64>,
        ordering: SymmetricOrdering<'_, usize>,
        threshold: SupernodalThreshold,
    ) -> Result<Self, SolveError> {
        let failed = |e: &dyn std::fmt::Debug| SolveError::Factorisation(format!("{e:?}"));
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(matrix.symbolic(), Side::Upper, ordering, params)
                .map_err(|e| failed(&e))?;
        let mut values = Vec::new();
        values
            .try_reserve_exact(symbolic.len_val())
            .map_err(|e| failed(&e))?;
        values.resize(symbolic.len_val(), 0.0);
        let par = PAR;
        let req = symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default());
        let mut scratch = MemBuffer::try_new(req).map_err(|e| failed(&e))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                matrix.as_ref(),
                Side::Upper,
                LltRegularization::default(),
                par,
                MemStack::new(&mut scratch),
                Default::default(),
            )
            .map_err(|e| failed(&e))?;
        Ok(Self { symbolic, values })
    }

    /// Solves `A X = B` for all columns of `B` at once, in place.
    pub(crate) fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        let par = PAR;
        let req = self
            .symbolic
            .solve_in_place_scratch::<f64>(rhs.ncols(), par);
        let mut scratch = MemBuffer::new(req);
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            par,
            MemStack::new(&mut scratch),
        );
    }

    pub(crate) fn bytes(&self) -> usize {
        self.values.len() * 8
    }
}

/// One thread: on the 2-core reference machine faer's parallel supernodal factorisation was slower
/// (1.5 s against 0.88 s at 1024 x 1024) and its scratch memory up to ten times larger.
const PAR: Par = Par::Seq;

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

    fn solve(
        &self,
        cage: &Cage,
        grid: &Grid,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        self.solve_with_progress(cage, grid, &Progress::new())
    }
}

impl CholeskySolver {
    /// [`Solver::solve`], moving `progress` from 0 to [`SOLVED`] through its stages (labels,
    /// numbering, assembly, factorisation, solves, copy-out). The factorisation is one call into
    /// faer, so progress jumps across it rather than creeping.
    pub fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        check_tolerance(self.tolerance)?;
        grid.check_covers(cage)?;
        grid.check_budget(cage.len(), self.memory_budget)?;
        let started = Instant::now();
        let labels = Labels::new(cage, grid);
        progress.set(0.05 * SOLVED);
        // Border nodes are exterior (the grid covers the cage strictly), so every unknown has four
        // neighbours.
        let (ids, count) = nested_dissection(grid, &labels);
        if count == 0 {
            return Err(SolveError::NoInteriorNodes {
                spacing: grid.spacing,
            });
        }
        progress.set(0.1 * SOLVED);
        let system = Laplacian::assemble(cage, grid, &labels, &ids, count);
        let rhs = system.dense_rhs();
        progress.set(0.2 * SOLVED);
        let llt = Factor::new(&upper_matrix(&system))?;
        progress.set(0.7 * SOLVED);
        let factor_bytes = llt.bytes();
        let mut x = rhs.clone();
        llt.solve_in_place(x.as_mut());
        let mut rounds = 1;
        progress.set(0.85 * SOLVED);
        let mut residual = system.residual_norm(&rhs, &x);
        while residual > self.tolerance && rounds <= self.max_refinements {
            let mut r = system.residual(&rhs, &x);
            llt.solve_in_place(r.as_mut());
            x += &r;
            rounds += 1;
            residual = system.residual_norm(&rhs, &x);
        }
        drop((llt, rhs, system));
        if residual > self.tolerance {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        progress.set(0.9 * SOLVED);
        let field = HarmonicCoordinates::from_solution(cage.clone(), labels, &ids, &x)?;
        progress.set(SOLVED);
        let report = SolveReport {
            solver: "cholesky",
            cells: (grid.cells_x, grid.cells_y),
            interior: count,
            rounds,
            residual,
            seconds: started.elapsed().as_secs_f64(),
            factor_bytes,
        };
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
