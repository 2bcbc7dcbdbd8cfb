//! The discrete Laplacian both real solvers solve: unknowns at the grid nodes strictly inside the
//! cage, five-point stencils whose arms end at the exact crossings of grid lines with cage edges.
//!
//! Each arm contributes a flux `(u_P - u_Q) / (h * arm)` (Gibou, Fedkiw, Cheng, Kang 2002: the
//! symmetric form of the Shortley-Weller scheme). Scaled by `h^2`, an arm to another unknown adds
//! 1 to the diagonal and -1 off it; an arm of length `theta` (in cells) to the boundary adds
//! `1 / theta` to the diagonal and moves the known boundary value, the linear interpolation along
//! the crossed edge, to the right-hand side. This gives
//! - a symmetric positive definite M-matrix: positive diagonal, non-positive off-diagonals, rows
//!   weakly diagonally dominant and strictly so next to the boundary. The discrete maximum
//!   principle holds, so the weights are non-negative and bounded by one;
//! - exact reproduction of linear functions (for linear `u`, the two arms' fluxes cancel whatever
//!   their lengths), and boundary values that sum to one, so the weights sum to one and reproduce
//!   the cage's vertex positions up to the solve's rounding;
//! - second-order accurate solutions (Gibou et al. prove it; `tests/it/convergence.rs` measures it).

use faer::Mat;

use crate::cage::Cage;
use crate::grid::labels::{Crossing, Label, Labels};
use crate::grid::{Grid, NONE};

/// Where one arm of a node's stencil ends.
enum ArmEnd {
    /// At another unknown, one cell away.
    Unknown(u32),
    /// On the boundary, at `arm` cells, on edge `edge` at parameter `t`.
    Boundary { arm: f64, edge: usize, t: f64 },
}

/// The assembled system `A X = B` (scaled by `h^2`), in stencil form.
pub(crate) struct Laplacian {
    /// Diagonal of `A`.
    pub diag: Vec<f64>,
    /// Unknown neighbours east, west, north, south (coefficient `-1`), `NONE` where the arm ends
    /// on the boundary.
    pub neighbours: Vec<[u32; 4]>,
    /// The right-hand sides, sparse: for each cage vertex, `(unknown, value)` pairs (only nodes
    /// next to the boundary have any).
    pub boundary: Vec<Vec<(u32, f64)>>,
    /// Number of unknowns (kept apart: the multigrid solver takes the stencil arrays over).
    count: usize,
}

impl Laplacian {
    /// Assembles the system for the unknowns numbered by `ids` (one entry per grid node, `NONE`
    /// for nodes that are not unknowns; `count` unknowns in all).
    pub fn assemble(cage: &Cage, grid: &Grid, labels: &Labels, ids: &[u32], count: usize) -> Self {
        let n = cage.len();
        let mut diag = vec![0.0; count];
        let mut neighbours = vec![[NONE; 4]; count];
        let mut boundary = vec![Vec::new(); n];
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
                            boundary[edge].push((p, c * (1.0 - t)));
                            boundary[(edge + 1) % n].push((p, c * t));
                        }
                    }
                }
            }
        }
        Self {
            diag,
            neighbours,
            boundary,
            count,
        }
    }

    /// Number of unknowns.
    pub fn len(&self) -> usize {
        self.count
    }

    /// The right-hand sides as a dense matrix, one column per cage vertex.
    pub fn dense_rhs(&self) -> Mat<f64> {
        let mut rhs = Mat::<f64>::zeros(self.len(), self.boundary.len());
        for (c, terms) in self.boundary.iter().enumerate() {
            for &(p, value) in terms {
                rhs[(p as usize, c)] += value;
            }
        }
        rhs
    }

    /// `||B - A X||_F / ||B||_F`, without storing the residual (a solve to round-off needs only
    /// its size; see [`Laplacian::residual`] for refining).
    pub fn residual_norm(&self, rhs: &Mat<f64>, x: &Mat<f64>) -> f64 {
        let (mut r2, mut b2) = (0.0, 0.0);
        for c in 0..x.ncols() {
            let (xc, bc) = (x.col_as_slice(c), rhs.col_as_slice(c));
            for (p, b) in bc.iter().enumerate() {
                let r = b - self.product_row(p, xc);
                r2 += r * r;
                b2 += b * b;
            }
        }
        relative(r2, b2)
    }

    /// `B - A X` for all columns (what a refinement step solves for).
    pub fn residual(&self, rhs: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
        let mut r = rhs.clone();
        for c in 0..x.ncols() {
            let xc = x.col_as_slice(c);
            for (p, r) in r.col_as_slice_mut(c).iter_mut().enumerate() {
                *r -= self.product_row(p, xc);
            }
        }
        r
    }

    /// `(A x)_p`.
    #[inline(always)]
    fn product_row(&self, p: usize, x: &[f64]) -> f64 {
        let mut ax = self.diag[p] * x[p];
        for &q in &self.neighbours[p] {
            if q != NONE {
                ax -= x[q as usize];
            }
        }
        ax
    }
}

/// `sqrt(r2 / b2)`, or `sqrt(r2)` for a zero right-hand side.
pub(crate) fn relative(r2: f64, b2: f64) -> f64 {
    if b2 > 0.0 {
        (r2 / b2).sqrt()
    } else {
        r2.sqrt()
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
