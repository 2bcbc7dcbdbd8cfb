//! The real solver: the discrete Laplacian with cut-cell distances at the boundary, factorised once
//! by a sparse Cholesky decomposition and solved for every cage vertex at once.
//!
//! # Discretisation
//! Unknowns are the grid nodes strictly inside the cage. Along each of the four grid directions a
//! node sees either its neighbour (distance `h`) or, if a cage edge crosses the grid line first, the
//! crossing point at distance `theta * h`, where the boundary value is known exactly: the linear
//! interpolation along that edge. Each arm contributes a flux `(u_P - u_Q) / (h * arm)`
//! (Gibou, Fedkiw, Cheng, Kang 2002: the symmetric form of the Shortley-Weller scheme). This gives
//! - a symmetric positive definite M-matrix: positive diagonal, non-positive off-diagonals, rows
//!   weakly diagonally dominant and strictly so next to the boundary. The discrete maximum
//!   principle holds, so the weights are non-negative and bounded by one;
//! - exact reproduction of linear functions (for linear `u`, the two arms' fluxes cancel whatever
//!   their lengths), and boundary values that sum to one, so the weights sum to one and reproduce
//!   the cage's vertex positions up to the solve's rounding;
//! - second-order accurate solutions (Gibou et al. prove it; `tests/convergence.rs` measures it).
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
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, Mat, MatMut, Par, Side};

use crate::cage::Cage;
use crate::error::SolveError;
use crate::field::HarmonicCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid};
use crate::labels::{Crossing, Label, Labels};
use crate::progress::Progress;
use crate::solver::{SolveReport, Solver, check_tolerance};

const NONE: u32 = u32::MAX;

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

/// Where one arm of a node's stencil ends.
enum ArmEnd {
    /// At another unknown, one cell away.
    Unknown(u32),
    /// On the boundary, at `arm` cells, on edge `edge` at parameter `t`.
    Boundary { arm: f64, edge: usize, t: f64 },
}

/// The assembled system, kept in stencil form for residual checks.
struct System {
    /// Diagonal of `A` (scaled by `h^2`).
    diag: Vec<f64>,
    /// Unknown neighbours (coefficient `-1`), `NONE` where the arm ends on the boundary.
    neighbours: Vec<[u32; 4]>,
    /// Right-hand sides, one column per cage vertex.
    rhs: Mat<f64>,
}

impl System {
    fn assemble(cage: &Cage, grid: &Grid, labels: &Labels, ids: &[u32], count: usize) -> Self {
        let n = cage.len();
        let mut diag = vec![0.0; count];
        let mut neighbours = vec![[NONE; 4]; count];
        let mut rhs = Mat::<f64>::zeros(count, n);
        for j in 0..grid.nodes_y() {
            for i in 0..grid.nodes_x() {
                let p = ids[grid.node_index(i, j)];
                if p == NONE {
                    continue;
                }
                let p_usize = p as usize;
                for (dir, end) in arms(cage, grid, labels, ids, i, j).into_iter().enumerate() {
                    match end {
                        ArmEnd::Unknown(q) => {
                            diag[p_usize] += 1.0;
                            neighbours[p_usize][dir] = q;
                        }
                        ArmEnd::Boundary { arm, edge, t } => {
                            let c = 1.0 / arm;
                            diag[p_usize] += c;
                            rhs[(p_usize, edge)] += c * (1.0 - t);
                            rhs[(p_usize, (edge + 1) % n)] += c * t;
                        }
                    }
                }
            }
        }
        Self {
            diag,
            neighbours,
            rhs,
        }
    }

    fn matrix(&self) -> Result<SparseColMat<usize, f64>, SolveError> {
        let mut triplets = Vec::with_capacity(self.diag.len() * 3);
        for (p, (d, nbrs)) in self.diag.iter().zip(&self.neighbours).enumerate() {
            triplets.push(Triplet::new(p, p, *d));
            // Upper triangle only: each coupling once, in the column of the larger index.
            for &q in nbrs {
                if q != NONE && (q as usize) < p {
                    triplets.push(Triplet::new(q as usize, p, -1.0));
                }
            }
        }
        SparseColMat::try_new_from_triplets(self.diag.len(), self.diag.len(), &triplets)
            .map_err(|e| SolveError::Factorisation(format!("{e:?}")))
    }

    /// `B - A X`, and `||B - A X||_F / ||B||_F`.
    fn residual(&self, x: &Mat<f64>) -> (Mat<f64>, f64) {
        let mut r = self.rhs.clone();
        let (mut r2, mut b2) = (0.0, 0.0);
        for c in 0..x.ncols() {
            let xc = x.col_as_slice(c);
            let bc = self.rhs.col_as_slice(c);
            let rc = r.col_as_slice_mut(c);
            for p in 0..xc.len() {
                let mut ax = self.diag[p] * xc[p];
                for &q in &self.neighbours[p] {
                    if q != NONE {
                        ax -= xc[q as usize];
                    }
                }
                rc[p] -= ax;
                r2 += rc[p] * rc[p];
                b2 += bc[p] * bc[p];
            }
        }
        let relative = if b2 > 0.0 {
            (r2 / b2).sqrt()
        } else {
            r2.sqrt()
        };
        (r, relative)
    }
}

/// A sparse Cholesky factor of the system matrix, in the unknowns' own (nested-dissection) order.
struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
}

impl Factor {
    fn new(matrix: &SparseColMat<usize, f64>) -> Result<Self, SolveError> {
        let failed = |e: &dyn std::fmt::Debug| SolveError::Factorisation(format!("{e:?}"));
        // The unknowns are numbered in nested-dissection order already: keep that order, and
        // factorise by supernodes (dense blocks). Measured against minimum degree and against the
        // column-by-column (simplicial) factorisation at every size from 8 x 8 to 2048 x 2048, this
        // was fastest everywhere (README, "Why a direct solver").
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            matrix.symbolic(),
            Side::Upper,
            SymmetricOrdering::Identity,
            params,
        )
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
    fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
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

    fn bytes(&self) -> usize {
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

/// The four arms of node `(i, j)`: east, west, north, south.
fn arms(cage: &Cage, grid: &Grid, labels: &Labels, ids: &[u32], i: usize, j: usize) -> [ArmEnd; 4] {
    let h = grid.spacing;
    let (x, y) = (grid.x(i), grid.y(j));
    let boundary = |c: Crossing, from: f64| ArmEnd::Boundary {
        arm: (c.along - from).abs() / h,
        edge: c.edge as usize,
        t: c.t,
    };
    // No crossing on the link: the neighbour is an unknown, or a boundary node (whose value is that
    // of its closest boundary point). An exterior neighbour with no crossing can only come from
    // rounding at a node within a hair of the boundary; it is treated like a boundary node.
    let neighbour = |ni: usize, nj: usize| {
        let q = ids[grid.node_index(ni, nj)];
        if q != NONE {
            ArmEnd::Unknown(q)
        } else {
            debug_assert!(labels.node(ni, nj) != Label::Interior);
            let at = cage.closest_boundary_point(grid.node_position(ni, nj));
            ArmEnd::Boundary {
                arm: 1.0,
                edge: at.edge,
                t: at.t,
            }
        }
    };
    let rows = &labels.rows;
    let cols = &labels.columns;
    [
        rows.first_after(j, x, grid.x(i + 1))
            .map_or_else(|| neighbour(i + 1, j), |c| boundary(c, x)),
        rows.last_before(j, x, grid.x(i - 1))
            .map_or_else(|| neighbour(i - 1, j), |c| boundary(c, x)),
        cols.first_after(i, y, grid.y(j + 1))
            .map_or_else(|| neighbour(i, j + 1), |c| boundary(c, y)),
        cols.last_before(i, y, grid.y(j - 1))
            .map_or_else(|| neighbour(i, j - 1), |c| boundary(c, y)),
    ]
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
        let system = System::assemble(cage, grid, &labels, &ids, count);
        progress.set(0.2 * SOLVED);
        let llt = Factor::new(&system.matrix()?)?;
        progress.set(0.7 * SOLVED);
        let factor_bytes = llt.bytes();
        let mut x = system.rhs.clone();
        llt.solve_in_place(x.as_mut());
        let mut rounds = 1;
        progress.set(0.85 * SOLVED);
        let (mut r, mut residual) = system.residual(&x);
        while residual > self.tolerance && rounds <= self.max_refinements {
            llt.solve_in_place(r.as_mut());
            x += &r;
            rounds += 1;
            (r, residual) = system.residual(&x);
        }
        drop((llt, r, system));
        if residual > self.tolerance {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        progress.set(0.9 * SOLVED);
        let field = HarmonicCoordinates::from_solution(cage.clone(), labels, &ids, &x);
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
