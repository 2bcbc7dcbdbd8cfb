//! The coarse levels: each keeps every other node of the level above, with the Galerkin
//! operator `P^T A P` as nine-point stencils in `f32`, numbered in four colours so that a
//! Gauss-Seidel sweep over one colour has no chain of dependent updates.

use std::ops::Range;

use faer::sparse::{SparseColMat, Triplet};

use super::finest::{Fine, PARENT_WEIGHT, parents_at};
use super::lanes::{Lanes32, lanes};
use crate::coordinates::table::LANES;
use crate::error::SolveError;
use crate::grid::NONE;

/// A coarse level: Galerkin nine-point stencils, in `f32`.
pub(super) struct Level {
    /// Nodes along x and y (about half the finer level's).
    pub(super) nx: usize,
    pub(super) ny: usize,
    /// Per node: its unknown, or `NONE` (dropped once the hierarchy is built).
    pub(super) ids: Vec<u32>,
    /// Per unknown: its node `(i, j)` (dropped once the hierarchy is built).
    pub(super) coords: Vec<[u32; 2]>,
    /// The unknowns are numbered colour by colour, four colours by the parities of `i` and `j`
    /// (the stencils have diagonal arms); these are the colours' ranges.
    pub(super) colors: Vec<Range<usize>>,
    pub(super) diag: Vec<f32>,
    pub(super) inverse_diag: Vec<f32>,
    /// Per unknown, its eight neighbours; indices equal to the unknown count point at a zero kept
    /// at the end of every vector, so the stencil loops never branch.
    pub(super) neighbours: Vec<[u32; 8]>,
    pub(super) coefficients: Vec<[f32; 8]>,
    /// Per unknown, its parents on the next coarser level (filled when that level is built; see
    /// [`parents_at`]) and its parity, which gives their weight.
    pub(super) parents: Vec<[u32; 4]>,
    pub(super) parity: Vec<u8>,
}

impl Level {
    /// Bytes this level holds.
    pub(super) fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.ids[..])
            + size_of_val(&self.coords[..])
            + size_of_val(&self.diag[..])
            + size_of_val(&self.inverse_diag[..])
            + size_of_val(&self.neighbours[..])
            + size_of_val(&self.coefficients[..])
            + size_of_val(&self.parents[..])
            + size_of_val(&self.parity[..])
    }

    /// `sum_{q != p} a_pq x_q`.
    #[inline(always)]
    pub(super) fn off_diagonal(&self, p: usize, x: &[Lanes32]) -> Lanes32 {
        let mut sum = [0.0; LANES];
        for (&q, &a) in self.neighbours[p].iter().zip(&self.coefficients[p]) {
            let xq = &x[q as usize];
            for k in 0..LANES {
                sum[k] += a * xq[k];
            }
        }
        sum
    }

    /// A Gauss-Seidel sweep colour by colour. Backwards it is the adjoint of forwards (the same
    /// ordering reversed).
    pub(super) fn sweep(&self, x: &mut [Lanes32], b: &[Lanes32], backwards: bool) {
        for c in 0..self.colors.len() {
            let color = if backwards {
                self.colors.len() - 1 - c
            } else {
                c
            };
            for p in self.colors[color].clone() {
                let off = self.off_diagonal(p, x);
                x[p] = lanes(|k| (b[p][k] - off[k]) * self.inverse_diag[p]);
            }
        }
    }
}

impl Fine for Level {
    fn nodes(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    fn coarsens(&self, k: usize) -> bool {
        self.ids[k] != NONE
    }

    fn len(&self) -> usize {
        self.diag.len()
    }

    fn row(&self, p: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        out.push((p, f64::from(self.diag[p])));
        for (&q, &a) in self.neighbours[p].iter().zip(&self.coefficients[p]) {
            if (q as usize) < self.len() && a != 0.0 {
                out.push((q as usize, f64::from(a)));
            }
        }
    }

    fn link(&mut self, ids: &[u32], nx: usize, count: usize) {
        let (parents, parity) = self
            .coords
            .iter()
            .map(|&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                (
                    parents_at(i, j, ids, nx, count).0,
                    ((i & 1) | ((j & 1) << 1)) as u8,
                )
            })
            .unzip();
        self.parents = parents;
        self.parity = parity;
    }

    fn parents(&self, u: usize) -> ([u32; 4], f32) {
        (self.parents[u], PARENT_WEIGHT[self.parity[u] as usize])
    }
}

/// The upper triangle of a level's matrix, for a factorisation.
pub(super) fn upper_matrix(level: &impl Fine) -> Result<SparseColMat<usize, f64>, SolveError> {
    let mut triplets = Vec::new();
    let mut row = Vec::new();
    for p in 0..level.len() {
        level.row(p, &mut row);
        triplets.extend(
            row.iter()
                .filter(|(q, _)| *q <= p)
                .map(|&(q, a)| Triplet::new(q, p, a)),
        );
    }
    SparseColMat::try_new_from_triplets(level.len(), level.len(), &triplets)
        .map_err(|e| SolveError::Factorisation(format!("{e:?}")))
}

/// The level coarser than `fine` (`P^T A P`), or `None` when no fine unknown sits on a coarse
/// node. Links `fine` to it on the way.
pub(super) fn coarsen(fine: &mut impl Fine) -> Option<Level> {
    let (fine_nx, fine_ny) = fine.nodes();
    let (nx, ny) = (fine_nx.div_ceil(2), fine_ny.div_ceil(2));
    let on_fine_unknown = |ci: usize, cj: usize| {
        let (fi, fj) = (2 * ci, 2 * cj);
        fi < fine_nx && fj < fine_ny && fine.coarsens(fj * fine_nx + fi)
    };
    let (ids, coords, colors) =
        number_by_color(nx, ny, 4, on_fine_unknown, |i, j| (i & 1) | ((j & 1) << 1));
    if coords.is_empty() {
        return None;
    }
    let count = coords.len();
    fine.link(&ids, nx, count);
    // Slot of the coupling from coarse node `c` to coarse node `d`: 3 * (dj + 1) + (di + 1).
    let slot = |c: usize, d: usize| {
        let (a, b) = (coords[c], coords[d]);
        let di = b[0] as i64 - a[0] as i64;
        let dj = b[1] as i64 - a[1] as i64;
        debug_assert!(di.abs() <= 1 && dj.abs() <= 1);
        (3 * (dj + 1) + (di + 1)) as usize
    };
    let mut stencils = vec![[0.0f64; 9]; count];
    let mut row = Vec::with_capacity(5);
    // The parents of fine unknown `u` that exist, with their bilinear weight.
    let parents_of = |u: usize| {
        let (parents, w) = fine.parents(u);
        parents
            .into_iter()
            .filter(move |&c| (c as usize) < count)
            .map(move |c| (c as usize, f64::from(w)))
    };
    for u in 0..fine.len() {
        if parents_of(u).next().is_none() {
            continue;
        }
        fine.row(u, &mut row);
        for &(g, a) in &row {
            for (d, wd) in parents_of(g) {
                for (c, wc) in parents_of(u) {
                    stencils[c][slot(c, d)] += wc * a * wd;
                }
            }
        }
    }
    let mut diag = Vec::with_capacity(count);
    let mut neighbours = Vec::with_capacity(count);
    let mut coefficients = Vec::with_capacity(count);
    const OFF: [usize; 8] = [0, 1, 2, 3, 5, 6, 7, 8];
    for (c, stencil) in stencils.iter().enumerate() {
        let [ci, cj] = coords[c].map(|v| v as i64);
        diag.push(stencil[4]);
        let row = OFF.map(|s| {
            let (i, j) = (ci + (s % 3) as i64 - 1, cj + (s / 3) as i64 - 1);
            let inside = i >= 0 && j >= 0 && (i as usize) < nx && (j as usize) < ny;
            let d = if inside {
                ids[j as usize * nx + i as usize]
            } else {
                NONE
            };
            if d == NONE { count as u32 } else { d }
        });
        // The coupling seen from the other end sits in the opposite slot, `8 - s`; the two sums
        // can differ in their last bit, so both ends store their mean, rounded once: the stored
        // stencil is exactly symmetric.
        coefficients.push(std::array::from_fn(|k| {
            let (s, d) = (OFF[k], row[k] as usize);
            let across = if d < count { stencils[d][8 - s] } else { 0.0 };
            (0.5 * (stencil[s] + across)) as f32
        }));
        neighbours.push(row);
    }
    Some(Level {
        nx,
        ny,
        ids,
        coords,
        colors,
        inverse_diag: diag.iter().map(|d| (1.0 / d) as f32).collect(),
        diag: diag.iter().map(|&d| d as f32).collect(),
        neighbours,
        coefficients,
        parents: Vec::new(),
        parity: Vec::new(),
    })
}

/// Numbers the nodes of an `nx` x `ny` grid for which `unknown(i, j)` holds, colour by colour
/// (`color(i, j) < colors`), row by row within a colour. Returns the node-to-unknown map, each
/// unknown's node, and the colours' ranges.
pub(super) fn number_by_color(
    nx: usize,
    ny: usize,
    colors: usize,
    unknown: impl Fn(usize, usize) -> bool,
    color: impl Fn(usize, usize) -> usize,
) -> (Vec<u32>, Vec<[u32; 2]>, Vec<std::ops::Range<usize>>) {
    let mut ids = vec![NONE; nx * ny];
    let mut coords = Vec::new();
    let mut ranges = Vec::with_capacity(colors);
    for c in 0..colors {
        let start = coords.len();
        for j in 0..ny {
            for i in 0..nx {
                if color(i, j) == c && unknown(i, j) {
                    ids[j * nx + i] = coords.len() as u32;
                    coords.push([i as u32, j as u32]);
                }
            }
        }
        ranges.push(start..coords.len());
    }
    (ids, coords, ranges)
}
