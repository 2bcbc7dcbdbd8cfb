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

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

use crate::cage::Cage;
use crate::error::SolveError;
use crate::field::HarmonicCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid};
use crate::labels::{Crossing, Label, Labels};
use crate::solver::{SolveReport, Solver, check_tolerance};

const NONE: u32 = u32::MAX;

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
            // Lower triangle only: each coupling once, from the smaller index.
            for &q in nbrs {
                if q != NONE && q as usize > p {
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
        let relative = if b2 > 0.0 { (r2 / b2).sqrt() } else { r2.sqrt() };
        (r, relative)
    }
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

    fn solve(&self, cage: &Cage, grid: &Grid) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        check_tolerance(self.tolerance)?;
        grid.check_covers(cage)?;
        grid.check_budget(cage.len(), self.memory_budget)?;
        let started = Instant::now();
        let labels = Labels::new(cage, grid);
        // Unknown ids in row-major node order; border nodes are exterior (the grid covers the cage
        // strictly), so every unknown has four neighbours.
        let mut ids = vec![NONE; grid.node_count()];
        let mut count = 0usize;
        for (id, label) in ids.iter_mut().zip(labels.nodes()) {
            if *label == Label::Interior {
                *id = count as u32;
                count += 1;
            }
        }
        if count == 0 {
            return Err(SolveError::NoInteriorNodes {
                spacing: grid.spacing,
            });
        }
        let system = System::assemble(cage, grid, &labels, &ids, count);
        let llt = system
            .matrix()?
            .sp_cholesky(Side::Lower)
            .map_err(|e| SolveError::Factorisation(e.to_string()))?;
        let mut x = system.rhs.clone();
        llt.solve_in_place(x.as_mut());
        let mut rounds = 1;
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
        let field = HarmonicCoordinates::from_solution(cage.clone(), labels, &ids, &x);
        let report = SolveReport {
            solver: "cholesky",
            cells: (grid.cells_x, grid.cells_y),
            interior: count,
            rounds,
            residual,
            seconds: started.elapsed().as_secs_f64(),
        };
        Ok((field, report))
    }
}
