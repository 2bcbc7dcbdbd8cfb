//! Level 0, the solve's own grid: its five-point stencil read from the node map and one bit per
//! arm that ends on the boundary (no stored matrix), its right-hand sides kept sparse, and how a
//! fine node finds its parents on the next coarser level.

use std::ops::Range;

use super::lanes::{Lanes, lanes};
use crate::coordinates::table::LANES;
use crate::grid::{Grid, NONE};
use crate::solve::laplacian::Laplacian;

/// The bilinear weight of every parent of a fine node, by its parity `(i & 1) | (j & 1) << 1`:
/// 1 where both indices are even (one parent), 1/2 where one is odd (two), 1/4 where both are
/// (four).
pub(super) const PARENT_WEIGHT: [f32; 4] = [1.0, 0.5, 0.5, 0.25];

/// The parents of the fine node `(i, j)` on the coarser level whose node map is `ids` (`nx`
/// nodes wide, `count` unknowns): the coarse unknowns at `(i/2, j/2)`, one to the east, one to
/// the north and the diagonal one, where the node's parity gives it those, and `count` (a zero
/// kept past the end of every coarse vector) where there is none. Also their common weight.
#[inline(always)]
pub(super) fn parents_at(
    i: usize,
    j: usize,
    ids: &[u32],
    nx: usize,
    count: usize,
) -> ([u32; 4], f32) {
    let none = count as u32;
    let at = |ci: usize, cj: usize| {
        let c = if ci < nx {
            ids.get(cj * nx + ci).copied().unwrap_or(NONE)
        } else {
            NONE
        };
        if c == NONE { none } else { c }
    };
    let (ci, cj) = (i >> 1, j >> 1);
    let (odd_i, odd_j) = (i & 1 == 1, j & 1 == 1);
    let parents = [
        at(ci, cj),
        if odd_i { at(ci + 1, cj) } else { none },
        if odd_j { at(ci, cj + 1) } else { none },
        if odd_i && odd_j {
            at(ci + 1, cj + 1)
        } else {
            none
        },
    ];
    (parents, PARENT_WEIGHT[(i & 1) | ((j & 1) << 1)])
}

/// Unknowns of the finest level whose diagonal exceeds this are *stiff*: an arm ends on the
/// boundary within about a thousandth of a cell (the diagonal is `1 / arm` for such an arm, up
/// to `1 / SNAP`, a billion). The coarse-grid correction does not reach them: they have no
/// parents and sit under no coarse unknown, as if they were on the boundary. Their own
/// Gauss-Seidel update solves their row nearly exactly (the diagonal dominates it), so they need
/// no correction, and leaving them out keeps the Galerkin coarse stencils free of entries a
/// billion times the others', which the coarse levels' `f32` could not hold beside them (the
/// rounded coarsest matrix was found indefinite, a node 1e-9 of a cell from an edge).
pub(super) const STIFF: f64 = 1e3;

/// What building the next coarser level needs of a level.
pub(super) trait Fine {
    /// Nodes along x and y.
    fn nodes(&self) -> (usize, usize);
    /// Whether node `k` carries an unknown of the coarser level: it is an unknown of this level
    /// that the coarse-grid correction reaches (see [`STIFF`]).
    fn coarsens(&self, k: usize) -> bool;
    /// Unknowns.
    fn len(&self) -> usize;
    /// Row `p` of the level's matrix: `(q, a_pq)` for every coupling of `p`, the diagonal
    /// included.
    fn row(&self, p: usize, out: &mut Vec<(usize, f64)>);
    /// Links the level to the coarser one numbered by `ids` (`nx` nodes wide, `count` unknowns).
    fn link(&mut self, ids: &[u32], nx: usize, count: usize);
    /// Once linked: the parents of unknown `u` and their weight (see [`parents_at`]).
    fn parents(&self, u: usize) -> ([u32; 4], f32);
}

/// Level 0, the solve's own grid (see the module docs: its stencil is read from the node map).
pub(super) struct Finest {
    /// Nodes along x and y. The stencil's arms east, west, north and south are the node index
    /// offsets `1, -1, nx, -nx` ([`Laplacian`]'s order).
    pub(super) nx: usize,
    pub(super) ny: usize,
    /// Per grid node: its unknown, or `NONE`. Handed to the field when the solve is done.
    pub(super) ids: Vec<u32>,
    /// Per unknown: its grid node.
    pub(super) nodes: Vec<u32>,
    /// Per unknown: bit `d` set where arm `d` ends on the boundary (the node beyond need not be
    /// exterior: a slit of the cage can pass between two unknowns).
    pub(super) cut: Vec<u8>,
    /// Red unknowns (`(i + j)` even), then black ones, each in node order: no two of one colour
    /// are coupled, so a sweep over one colour has no chain of dependent updates.
    pub(super) colors: [Range<usize>; 2],
    /// The diagonal, in `f64`: the finest level's operator is the `f64` system's.
    pub(super) diag: Vec<f64>,
    /// `1 / diag` in `f32`: it only scales each relaxation's step.
    pub(super) inverse_diag: Vec<f32>,
    /// Level 1's node map, nodes along x and unknowns (empty while level 0 is the coarsest).
    pub(super) coarse_ids: Vec<u32>,
    pub(super) coarse_nx: usize,
    pub(super) coarse_len: usize,
}

/// Node-index offsets of the five-point stencil's arms, in [`Laplacian`]'s order.
fn arm_offsets(nx: usize) -> [isize; 4] {
    [1, -1, nx as isize, -(nx as isize)]
}

impl Finest {
    /// Level 0 from the assembled system, whose diagonal it takes over (the neighbour lists it
    /// only reads, to mark the cut arms).
    pub(super) fn new(
        grid: &Grid,
        ids: Vec<u32>,
        colors: [Range<usize>; 2],
        system: &mut Laplacian,
    ) -> Self {
        let count = system.len();
        let mut nodes = vec![0; count];
        for (k, &id) in ids.iter().enumerate() {
            if id != NONE {
                nodes[id as usize] = k as u32;
            }
        }
        let cut = system
            .neighbours
            .iter()
            .map(|arms| {
                arms.iter()
                    .enumerate()
                    .filter(|(_, q)| **q == NONE)
                    .fold(0u8, |bits, (d, _)| bits | 1 << d)
            })
            .collect();
        let diag = std::mem::take(&mut system.diag);
        Self {
            nx: grid.nodes_x(),
            ny: grid.nodes_y(),
            inverse_diag: diag.iter().map(|d| (1.0 / d) as f32).collect(),
            diag,
            ids,
            nodes,
            cut,
            colors,
            coarse_ids: Vec::new(),
            coarse_nx: 0,
            coarse_len: 0,
        }
    }

    /// The neighbours of unknown `p` east, west, north and south, the unknown count where an arm
    /// ends on the boundary (vectors keep a zero there).
    #[inline(always)]
    pub(super) fn neighbours(&self, p: usize) -> [usize; 4] {
        let (k, cut, none) = (self.nodes[p] as usize, self.cut[p], self.len());
        let offsets = arm_offsets(self.nx);
        std::array::from_fn(|d| {
            if cut & (1 << d) != 0 {
                none
            } else {
                // An arm that is not cut ends at an unknown, one node away: always in the map.
                self.ids[k.wrapping_add_signed(offsets[d])] as usize
            }
        })
    }

    /// `(A x)_p`.
    #[inline(always)]
    pub(super) fn apply(&self, p: usize, x: &impl Fn(usize) -> Lanes) -> Lanes {
        let [a, b, c, d] = self.neighbours(p).map(x);
        let xp = x(p);
        lanes(|k| self.diag[p] * xp[k] - (a[k] + b[k] + c[k] + d[k]))
    }

    /// One Gauss-Seidel update of unknown `p`: its `f64` residual, times the `f32` inverse
    /// diagonal, added.
    #[inline(always)]
    fn relax(&self, p: usize, b: Lanes, x: &mut [Lanes]) {
        let ax = self.apply(p, &|q| x[q]);
        let scale = f64::from(self.inverse_diag[p]);
        for k in 0..LANES {
            x[p][k] += (b[k] - ax[k]) * scale;
        }
    }

    /// A Gauss-Seidel sweep, red then black (`reverse`: black then red, the adjoint order).
    pub(super) fn sweep(&self, rhs: &Rhs, x: &mut [Lanes], reverse: bool) {
        let order = if reverse { [1, 0] } else { [0, 1] };
        for color in order {
            let range = self.colors[color].clone();
            let mut b = RhsCursor::new(rhs, range.start);
            for p in range {
                self.relax(p, b.at(p), x);
            }
        }
    }

    /// Calls `f(p, r_p)` for every unknown in order, `r = b - A x` with `x_q` given by `x(q)`
    /// (zero for `q` = the unknown count); returns the lanes' `||r||^2`.
    pub(super) fn residuals(
        &self,
        rhs: &Rhs,
        x: impl Fn(usize) -> Lanes,
        mut f: impl FnMut(usize, Lanes),
    ) -> Lanes {
        let mut sum = [0.0; LANES];
        let mut b = RhsCursor::new(rhs, 0);
        for p in 0..self.len() {
            let (bp, ax) = (b.at(p), self.apply(p, &x));
            let r: Lanes = lanes(|k| bp[k] - ax[k]);
            for k in 0..LANES {
                sum[k] += r[k] * r[k];
            }
            f(p, r);
        }
        sum
    }

    /// The lanes' true `||b - A x||^2` (see [`Finest::residuals`]).
    pub(super) fn residual_norm(&self, rhs: &Rhs, x: impl Fn(usize) -> Lanes) -> Lanes {
        self.residuals(rhs, x, |_, _| {})
    }

    /// Calls `f(p, parents, weight)` for every unknown in order, with its parents on level 1.
    /// (The node coordinates come from a cursor over the rows, not a division per unknown: within
    /// a colour the unknowns are in node order.)
    #[inline(always)]
    pub(super) fn each_with_parents(&self, mut f: impl FnMut(usize, [u32; 4], f32)) {
        for range in self.colors.clone() {
            let (mut j, mut row) = (0, 0);
            for p in range {
                let k = self.nodes[p] as usize;
                while k >= row + self.nx {
                    row += self.nx;
                    j += 1;
                }
                let (parents, w) = if self.stiff(p) {
                    ([self.coarse_len as u32; 4], 0.0)
                } else {
                    parents_at(
                        k - row,
                        j,
                        &self.coarse_ids,
                        self.coarse_nx,
                        self.coarse_len,
                    )
                };
                f(p, parents, w);
            }
        }
    }

    /// Whether unknown `p` is stiff (see [`STIFF`]).
    #[inline(always)]
    pub(super) fn stiff(&self, p: usize) -> bool {
        self.diag[p] > STIFF
    }

    /// Bytes this level holds (the node map included: the field keeps it).
    pub(super) fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.ids[..])
            + size_of_val(&self.nodes[..])
            + size_of_val(&self.cut[..])
            + size_of_val(&self.diag[..])
            + size_of_val(&self.inverse_diag[..])
            + size_of_val(&self.coarse_ids[..])
    }
}

impl Fine for Finest {
    fn nodes(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    fn coarsens(&self, k: usize) -> bool {
        self.ids[k] != NONE && !self.stiff(self.ids[k] as usize)
    }

    fn len(&self) -> usize {
        self.diag.len()
    }

    fn row(&self, p: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        out.push((p, self.diag[p]));
        out.extend(
            self.neighbours(p)
                .into_iter()
                .filter(|&q| q < self.len())
                .map(|q| (q, -1.0)),
        );
    }

    fn link(&mut self, ids: &[u32], nx: usize, count: usize) {
        self.coarse_ids = ids.to_vec();
        self.coarse_nx = nx;
        self.coarse_len = count;
    }

    fn parents(&self, u: usize) -> ([u32; 4], f32) {
        if self.stiff(u) {
            return ([self.coarse_len as u32; 4], 0.0);
        }
        let k = self.nodes[u] as usize;
        parents_at(
            k % self.nx,
            k / self.nx,
            &self.coarse_ids,
            self.coarse_nx,
            self.coarse_len,
        )
    }
}

/// One block's right-hand sides, sparse: `(unknown, lanes)` for the unknowns next to the
/// boundary, in order (see [`rhs_lanes`]).
pub(super) type Rhs = [(u32, Lanes)];

/// Reads a sparse right-hand side at increasing unknowns.
pub(super) struct RhsCursor<'a> {
    terms: std::iter::Peekable<std::slice::Iter<'a, (u32, Lanes)>>,
}

impl<'a> RhsCursor<'a> {
    /// A cursor starting at unknown `p`.
    pub(super) fn new(rhs: &'a Rhs, p: usize) -> Self {
        let start = rhs.partition_point(|(q, _)| (*q as usize) < p);
        Self {
            terms: rhs[start..].iter().peekable(),
        }
    }

    /// `b_p`; `p` must not decrease between calls.
    #[inline(always)]
    pub(super) fn at(&mut self, p: usize) -> Lanes {
        match self.terms.peek() {
            Some((q, b)) if *q as usize == p => {
                let b = *b;
                self.terms.next();
                b
            }
            _ => [0.0; LANES],
        }
    }
}
