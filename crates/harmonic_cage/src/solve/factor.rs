//! A sparse Cholesky factor (faer's), in the unknowns' own order: the direct solver factorises
//! the whole system with it, the multigrid solver its coarsest level.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::SparseColMat;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par, Side};

use crate::error::SolveError;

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
        // was fastest everywhere (`docs/design.md`, "The direct solver").
        Self::with_ordering(
            matrix,
            SymmetricOrdering::Identity,
            SupernodalThreshold::FORCE_SUPERNODAL,
        )
    }

    /// A factor in a fill-reducing order of faer's choosing (minimum degree), by supernodes
    /// where faer finds them worth it: for a graded mesh's unknowns, which come in no geometric
    /// order.
    pub(crate) fn reordered(matrix: &SparseColMat<usize, f64>) -> Result<Self, SolveError> {
        Self::with_ordering(matrix, SymmetricOrdering::Amd, SupernodalThreshold::AUTO)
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
