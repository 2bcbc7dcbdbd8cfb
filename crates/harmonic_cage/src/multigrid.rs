//! The memory-lean real solver: geometric multigrid V-cycles on the cut-cell Laplacian of
//! [`crate::laplacian`], four cage vertices per pass, in mixed precision, until each vertex's true
//! residual meets the tolerance.
//!
//! # Why it exists beside the Cholesky solver
//! A sparse Cholesky factor of a 2D grid Laplacian holds O(N log N) entries: at 1024 x 1024 cells
//! it is 404 MiB for 60 MiB of weights. This solver keeps little beyond the weights themselves:
//! it solves in the weights table ([`crate::table`]), stores no matrix for the finest grid, and
//! adds the coarser levels' stencils and their scratch vectors: 1.4x the weights in all at that
//! size (README, "Benchmarks"). [`crate::bind`] uses it from [`MULTIGRID_FROM_NODES`] grid nodes
//! on; the direct solve stays the default for smaller grids, where it is faster and exact to
//! round-off.
//!
//! # The hierarchy
//! Level 0 is the solve's grid. Its five-point stencil is not stored: an unknown's neighbours are
//! read from the grid's node map (the field keeps that map anyway), with one bit per arm saying
//! where the arm ends on the boundary instead, and its parents on level 1 from level 1's node map.
//! Each coarser level keeps every other node of the one above along both axes, and a coarse node
//! is an unknown when the fine node it sits on is one. Fine and coarse levels are linked by
//! bilinear interpolation `P` (restricted to the unknowns on both sides, which makes the
//! coarse-grid correction vanish at the boundary, as the error does); the coarse operator is the
//! Galerkin product `P^T A P`, a nine-point stencil that stays symmetric positive definite (each
//! column of `P` has a 1 at its own fine node, where no other column reaches, so `P` has full
//! rank) however the cage cuts the coarse cells. Coarsening stops at a few hundred unknowns, and
//! that level is factorised (column by column: see [`Factor::simplicial`]).
//!
//! # The cycle
//! [`SWEEPS`] red-black Gauss-Seidel sweeps on the current solution, the residual `b - A x`
//! restricted (`P^T`), a V-cycle on the coarser levels for the correction (the same sweeps,
//! four-colour on the nine-point stencils, from a zero guess), its interpolation added with the
//! step length that minimises the error's energy norm ([`step_length`]), as many sweeps in the
//! reverse colour order. The cycle works on the solution in place: the finest level keeps no
//! residual, search direction or preconditioned vector, the three vectors per thread that
//! conjugate gradients with this cycle as preconditioner need. Measured against that design at
//! 1024 x 1024 and tolerance 1e-8: 10 cycles against 8 iterations, but each cheaper, 1.2 s
//! against 1.4 s, in 35 MiB less.
//!
//! # Precision
//! The finest level runs in `f64`: its sweeps and residual are those of the `f64` system, so the
//! iteration's fixed point is the `f64` solution and it reaches any tolerance `f64` can. A sweep
//! computes each unknown's residual in `f64` and adds it times an `f32` inverse diagonal (the
//! rounding of that factor only scales the step; it does not move the fixed point). The coarse
//! levels run in `f32`: the correction they compute need only be a good approximation, which a few
//! digits give, and they move half the bytes. This is mixed-precision iterative refinement with a
//! multigrid inner solve.
//!
//! # Three vertices for free
//! The exact discrete weights sum to one and reproduce each node's position, so the weights of
//! three vertices spanning a wide triangle follow from the others' by a 2 x 2 solve per node
//! ([`derive_three`]): `n - 3` solves instead of `n`, none for a triangle cage.
//!
//! # Stopping, and the finish
//! Every cycle computes the true residual `||b - A x|| / ||b||` of each vertex's current
//! solution (not a recurrence's estimate) on its way to the coarse levels; a block of vertices
//! stops at the first cycle where all of them are below a quarter of the tolerance, with the
//! solution that residual belongs to. The exact discrete weights are non-negative and sum to
//! one; the iterates are within the solve's error of them, so each node's row is then projected
//! back (negative round-off set to zero, the row divided by its sum). That moves no weight by
//! more than the error already there and makes both properties hold to round-off, as they do for
//! the direct solve. The reported residual is that of the final table; if the derived vertices
//! pushed it over the tolerance, they are solved as well.

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};
use glam::DVec2;

use crate::cage::Cage;
use crate::cholesky::{Factor, SOLVED};
use crate::error::SolveError;
use crate::field::HarmonicCoordinates;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, check_needed, estimated_multigrid_bytes};
use crate::labels::{Label, Labels};
use crate::laplacian::{Laplacian, NONE, relative};
use crate::progress::Progress;
use crate::solver::{SolveReport, Solver, check_tolerance};
use crate::table::WeightTable;

/// Grids with at least this many nodes are solved by multigrid in [`crate::bind`]; smaller ones
/// by the Cholesky solver (measured crossover on the 2-core reference machine: README).
pub const MULTIGRID_FROM_NODES: usize = 400 * 400;

/// Gauss-Seidel sweeps before and after each coarse-grid correction (measured on the human cage,
/// 256 x 256: 1 sweep takes 21 cycles, 2 take 11, 3 and 4 take 10; 2 are the fastest).
const SWEEPS: usize = 2;

/// Coarsening stops at this many unknowns; that level is factorised.
const COARSEST: usize = 400;

/// Multigrid V-cycles for all cage vertices, four side by side, in mixed precision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultigridSolver {
    /// Required relative residual `||B - A X||_F / ||B||_F` of the final weights.
    pub tolerance: f64,
    /// At most this many V-cycles per cage vertex.
    pub max_iterations: usize,
    /// Threads solving vertices side by side (1: the calling thread only). Each thread adds its
    /// own coarse-level scratch to the peak memory (a tenth of the weights' size for 19 vertices).
    pub threads: usize,
    /// Refuse grids whose solve would need more bytes than this.
    pub memory_budget: u64,
}

impl Default for MultigridSolver {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 200,
            threads: 1,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }
}

impl MultigridSolver {
    /// A solver with the given relative-residual tolerance.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }
}

/// How many cage vertices one thread solves side by side: every stencil pass reads the
/// hierarchy's arrays once for all of them, and the lanes fill the vector unit. Measured at
/// 1024 x 1024: 4 lanes are 1.4-2x faster than 1 and faster than 8. The weights table stores
/// its columns in blocks of as many, so a block is solved where it is kept.
pub const LANES: usize = 4;

/// `f64` lanes: the finest level's solution, residual and right-hand side.
type Lanes = [f64; LANES];
/// `f32` lanes: the coarse levels' vectors.
type Lanes32 = [f32; LANES];

/// An array of lanes from a function of the lane: one value per cage vertex solved side by side.
#[inline(always)]
fn lanes<T>(f: impl FnMut(usize) -> T) -> [T; LANES] {
    std::array::from_fn(f)
}

/// The bilinear weight of every parent of a fine node, by its parity `(i & 1) | (j & 1) << 1`:
/// 1 where both indices are even (one parent), 1/2 where one is odd (two), 1/4 where both are
/// (four).
const PARENT_WEIGHT: [f32; 4] = [1.0, 0.5, 0.5, 0.25];

/// The parents of the fine node `(i, j)` on the coarser level whose node map is `ids` (`nx`
/// nodes wide, `count` unknowns): the coarse unknowns at `(i/2, j/2)`, one to the east, one to
/// the north and the diagonal one, where the node's parity gives it those, and `count` (a zero
/// kept past the end of every coarse vector) where there is none. Also their common weight.
#[inline(always)]
fn parents_at(i: usize, j: usize, ids: &[u32], nx: usize, count: usize) -> ([u32; 4], f32) {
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

/// What building the next coarser level needs of a level.
trait Fine {
    /// Nodes along x and y.
    fn nodes(&self) -> (usize, usize);
    /// Per node: its unknown, or `NONE`.
    fn node_ids(&self) -> &[u32];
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
struct Finest {
    /// Nodes along x and y. The stencil's arms east, west, north and south are the node index
    /// offsets `1, -1, nx, -nx` ([`Laplacian`]'s order).
    nx: usize,
    ny: usize,
    /// Per grid node: its unknown, or `NONE`. Handed to the field when the solve is done.
    ids: Vec<u32>,
    /// Per unknown: its grid node.
    nodes: Vec<u32>,
    /// Per unknown: bit `d` set where arm `d` ends on the boundary (the node beyond need not be
    /// exterior: a slit of the cage can pass between two unknowns).
    cut: Vec<u8>,
    /// Red unknowns (`(i + j)` even), then black ones, each in node order: no two of one colour
    /// are coupled, so a sweep over one colour has no chain of dependent updates.
    colors: [Range<usize>; 2],
    /// The diagonal, in `f64`: the finest level's operator is the `f64` system's.
    diag: Vec<f64>,
    /// `1 / diag` in `f32`: it only scales each relaxation's step.
    inverse_diag: Vec<f32>,
    /// Level 1's node map, nodes along x and unknowns (empty while level 0 is the coarsest).
    coarse_ids: Vec<u32>,
    coarse_nx: usize,
    coarse_len: usize,
}

/// Node-index offsets of the five-point stencil's arms, in [`Laplacian`]'s order.
fn arm_offsets(nx: usize) -> [isize; 4] {
    [1, -1, nx as isize, -(nx as isize)]
}

impl Finest {
    /// Level 0 from the assembled system, whose diagonal it takes over (the neighbour lists it
    /// only reads, to mark the cut arms).
    fn new(grid: &Grid, ids: Vec<u32>, colors: [Range<usize>; 2], system: &mut Laplacian) -> Self {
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
    fn neighbours(&self, p: usize) -> [usize; 4] {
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
    fn apply(&self, p: usize, x: &impl Fn(usize) -> Lanes) -> Lanes {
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
    fn sweep(&self, rhs: &Rhs, x: &mut [Lanes], reverse: bool) {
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
    fn residuals(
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
    fn residual_norm(&self, rhs: &Rhs, x: impl Fn(usize) -> Lanes) -> Lanes {
        self.residuals(rhs, x, |_, _| {})
    }

    /// Calls `f(p, parents, weight)` for every unknown in order, with its parents on level 1.
    /// (The node coordinates come from a cursor over the rows, not a division per unknown: within
    /// a colour the unknowns are in node order.)
    #[inline(always)]
    fn each_with_parents(&self, mut f: impl FnMut(usize, [u32; 4], f32)) {
        for range in self.colors.clone() {
            let (mut j, mut row) = (0, 0);
            for p in range {
                let k = self.nodes[p] as usize;
                while k >= row + self.nx {
                    row += self.nx;
                    j += 1;
                }
                let (parents, w) = parents_at(
                    k - row,
                    j,
                    &self.coarse_ids,
                    self.coarse_nx,
                    self.coarse_len,
                );
                f(p, parents, w);
            }
        }
    }

    /// Bytes this level holds (the node map included: the field keeps it).
    fn bytes(&self) -> usize {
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

    fn node_ids(&self) -> &[u32] {
        &self.ids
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

/// A coarse level: Galerkin nine-point stencils, in `f32`.
struct Level {
    /// Nodes along x and y (about half the finer level's).
    nx: usize,
    ny: usize,
    /// Per node: its unknown, or `NONE` (dropped once the hierarchy is built).
    ids: Vec<u32>,
    /// Per unknown: its node `(i, j)` (dropped once the hierarchy is built).
    coords: Vec<[u32; 2]>,
    /// The unknowns are numbered colour by colour, four colours by the parities of `i` and `j`
    /// (the stencils have diagonal arms); these are the colours' ranges.
    colors: Vec<Range<usize>>,
    diag: Vec<f32>,
    inverse_diag: Vec<f32>,
    /// Per unknown, its eight neighbours; indices equal to the unknown count point at a zero kept
    /// at the end of every vector, so the stencil loops never branch.
    neighbours: Vec<[u32; 8]>,
    coefficients: Vec<[f32; 8]>,
    /// Per unknown, its parents on the next coarser level (filled when that level is built; see
    /// [`parents_at`]) and its parity, which gives their weight.
    parents: Vec<[u32; 4]>,
    parity: Vec<u8>,
}

impl Level {
    /// Bytes this level holds.
    fn bytes(&self) -> usize {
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
    fn off_diagonal(&self, p: usize, x: &[Lanes32]) -> Lanes32 {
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
    fn sweep(&self, x: &mut [Lanes32], b: &[Lanes32], backwards: bool) {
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

    fn node_ids(&self) -> &[u32] {
        &self.ids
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
fn upper_matrix(level: &impl Fine) -> Result<SparseColMat<usize, f64>, SolveError> {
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
fn coarsen(fine: &mut impl Fine) -> Option<Level> {
    let (fine_nx, fine_ny) = fine.nodes();
    let (nx, ny) = (fine_nx.div_ceil(2), fine_ny.div_ceil(2));
    let fine_ids = fine.node_ids();
    let on_fine_unknown = |ci: usize, cj: usize| {
        let (fi, fj) = (2 * ci, 2 * cj);
        fi < fine_nx && fj < fine_ny && fine_ids[fj * fine_nx + fi] != NONE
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
fn number_by_color(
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

/// One block's right-hand sides, sparse: `(unknown, lanes)` for the unknowns next to the
/// boundary, in order (see [`rhs_lanes`]).
type Rhs = [(u32, Lanes)];

/// Reads a sparse right-hand side at increasing unknowns.
struct RhsCursor<'a> {
    terms: std::iter::Peekable<std::slice::Iter<'a, (u32, Lanes)>>,
}

impl<'a> RhsCursor<'a> {
    /// A cursor starting at unknown `p`.
    fn new(rhs: &'a Rhs, p: usize) -> Self {
        let start = rhs.partition_point(|(q, _)| (*q as usize) < p);
        Self {
            terms: rhs[start..].iter().peekable(),
        }
    }

    /// `b_p`; `p` must not decrease between calls.
    #[inline(always)]
    fn at(&mut self, p: usize) -> Lanes {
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

/// The multigrid hierarchy and the coarsest level's factor.
struct Hierarchy {
    finest: Finest,
    /// The coarse levels, finest first (none for a grid of a few hundred unknowns).
    levels: Vec<Level>,
    /// The factor of the last coarse level, or of level 0 when there is none.
    coarsest: Factor,
}

/// One thread's scratch vectors for one coarse level (each one entry longer than the level: the
/// zero that absent neighbours and parents point at).
struct LevelWork {
    b: Vec<Lanes32>,
    x: Vec<Lanes32>,
}

impl Hierarchy {
    fn new(mut finest: Finest) -> Result<Self, SolveError> {
        let mut levels: Vec<Level> = Vec::new();
        if finest.len() > COARSEST {
            levels.extend(coarsen(&mut finest));
            while let Some(last) = levels.last_mut().filter(|l| l.len() > COARSEST) {
                let Some(next) = coarsen(last) else {
                    break;
                };
                levels.push(next);
            }
        }
        // The coarse levels' node maps and coordinates were needed only to build the links.
        for level in &mut levels {
            level.ids = Vec::new();
            level.coords = Vec::new();
        }
        let coarsest = match levels.last() {
            Some(level) => Factor::simplicial(&upper_matrix(level)?)?,
            None => Factor::simplicial(&upper_matrix(&finest)?)?,
        };
        Ok(Self {
            finest,
            levels,
            coarsest,
        })
    }

    fn bytes(&self) -> usize {
        self.finest.bytes()
            + self.levels.iter().map(Level::bytes).sum::<usize>()
            + self.coarsest.bytes()
    }

    /// One thread's scratch for the coarse levels.
    fn work(&self) -> Vec<LevelWork> {
        self.levels
            .iter()
            .map(|l| LevelWork {
                b: vec![[0.0; LANES]; l.len() + 1],
                x: vec![[0.0; LANES]; l.len() + 1],
            })
            .collect()
    }

    /// One cycle on the finest level, in place on `x` (see the module docs); returns the lanes'
    /// true `||b - A x||^2` of the solution after the first sweeps. Where every lane is within
    /// `goal`, the cycle stops right there: `x` is the solution that residual belongs to.
    fn fine_cycle(&self, rhs: &Rhs, x: &mut [Lanes], work: &mut [LevelWork], goal: Lanes) -> Lanes {
        let fine = &self.finest;
        let Some((next, below)) = work.split_first_mut() else {
            return self.direct_correction(rhs, x, goal);
        };
        for _ in 0..SWEEPS {
            fine.sweep(rhs, x, false);
        }
        // The residual, its norm, and its restriction b_c = P^T (b - A x), in one pass (the entry
        // past the end collects the absent parents' shares and is cleared after).
        let (mut cb, mut cx) = (std::mem::take(&mut next.b), std::mem::take(&mut next.x));
        cb.fill([0.0; LANES]);
        let mut r2 = [0.0; LANES];
        let mut b = RhsCursor::new(rhs, 0);
        fine.each_with_parents(|u, parents, w| {
            let (bu, ax) = (b.at(u), fine.apply(u, &|q| x[q]));
            let residual: Lanes = lanes(|k| bu[k] - ax[k]);
            for k in 0..LANES {
                r2[k] += residual[k] * residual[k];
            }
            let share: Lanes32 = lanes(|k| w * residual[k] as f32);
            for c in parents {
                let target = &mut cb[c as usize];
                for k in 0..LANES {
                    target[k] += share[k];
                }
            }
        });
        if (0..LANES).all(|k| r2[k] <= goal[k]) {
            (next.b, next.x) = (cb, cx);
            return r2;
        }
        let coarse_len = self.levels[0].len();
        cb[coarse_len] = [0.0; LANES];
        self.cycle(0, &cb, &mut cx, below);
        let alpha = step_length(&self.levels[0], &cb, &cx);
        // Interpolate the correction: x += P x_c (absent parents read the zero past the end).
        fine.each_with_parents(|u, parents, w| {
            let [a, b, c, d] = parents.map(|c| &cx[c as usize]);
            for k in 0..LANES {
                x[u][k] += alpha[k] * f64::from(w * (a[k] + b[k] + c[k] + d[k]));
            }
        });
        (next.b, next.x) = (cb, cx);
        for _ in 0..SWEEPS {
            fine.sweep(rhs, x, true);
        }
        r2
    }

    /// The cycle of a hierarchy without coarse levels: the residual, and unless it is within
    /// `goal`, its exact correction by the factor (a step of iterative refinement).
    fn direct_correction(&self, rhs: &Rhs, x: &mut [Lanes], goal: Lanes) -> Lanes {
        let fine = &self.finest;
        let mut residual = Mat::<f64>::zeros(fine.len(), LANES);
        let r2 = fine.residuals(
            rhs,
            |q| x[q],
            |p, r| {
                for (k, r) in r.into_iter().enumerate() {
                    residual[(p, k)] = r;
                }
            },
        );
        if (0..LANES).all(|k| r2[k] <= goal[k]) {
            return r2;
        }
        self.coarsest.solve_in_place(residual.as_mut());
        for (p, xp) in x[..fine.len()].iter_mut().enumerate() {
            for k in 0..LANES {
                xp[k] += residual[(p, k)];
            }
        }
        r2
    }

    /// `x = M^-1 b`: one V-cycle on coarse level `l` from a zero guess. `work[0]` belongs to
    /// level `l + 1`.
    fn cycle(&self, l: usize, b: &[Lanes32], x: &mut [Lanes32], work: &mut [LevelWork]) {
        let level = &self.levels[l];
        let Some(coarse) = self.levels.get(l + 1) else {
            let mut m = Mat::<f64>::from_fn(level.len(), LANES, |p, k| f64::from(b[p][k]));
            self.coarsest.solve_in_place(m.as_mut());
            for (p, xp) in x[..level.len()].iter_mut().enumerate() {
                *xp = lanes(|k| m[(p, k)] as f32);
            }
            return;
        };
        x[..level.len()].fill([0.0; LANES]);
        for _ in 0..SWEEPS {
            level.sweep(x, b, false);
        }
        let (next, below) = work
            .split_first_mut()
            .expect("one work entry per coarse level");
        let (mut cb, mut cx) = (std::mem::take(&mut next.b), std::mem::take(&mut next.x));
        // Restrict the residual, b_c = P^T (b - A x), without storing it.
        cb.fill([0.0; LANES]);
        for u in 0..level.len() {
            let off = level.off_diagonal(u, x);
            let w = PARENT_WEIGHT[level.parity[u] as usize];
            let share: Lanes32 = lanes(|k| w * (b[u][k] - level.diag[u] * x[u][k] - off[k]));
            for &c in &level.parents[u] {
                let target = &mut cb[c as usize];
                for k in 0..LANES {
                    target[k] += share[k];
                }
            }
        }
        cb[coarse.len()] = [0.0; LANES];
        self.cycle(l + 1, &cb, &mut cx, below);
        // Interpolate the correction: x += P x_c.
        for (u, xu) in x[..level.len()].iter_mut().enumerate() {
            let w = PARENT_WEIGHT[level.parity[u] as usize];
            let [a, b, c, d] = level.parents[u].map(|c| &cx[c as usize]);
            for k in 0..LANES {
                xu[k] += w * (a[k] + b[k] + c[k] + d[k]);
            }
        }
        (next.b, next.x) = (cb, cx);
        for _ in 0..SWEEPS {
            level.sweep(x, b, true);
        }
    }
}

/// The step length that makes the coarse-grid correction `P x_c` minimise the error's energy
/// norm, per lane: `(r . P x_c) / (P x_c . A P x_c)`. With Galerkin coarse levels both are
/// coarse-level products, `b_c . x_c` and `x_c . A_c x_c` (one coarse stencil pass). It would be
/// 1 if the coarse solve were exact; the V-cycle's approximate one is measured 5-13 % short, and
/// the longer step takes 10 cycles instead of 13 at 1024 x 1024 (tolerance 1e-8, human cage).
/// A lane with no correction keeps step 1.
fn step_length(coarse: &Level, b: &[Lanes32], x: &[Lanes32]) -> Lanes {
    let (mut bx, mut xax) = ([0.0; LANES], [0.0; LANES]);
    for c in 0..coarse.len() {
        let off = coarse.off_diagonal(c, x);
        for k in 0..LANES {
            let ax = coarse.diag[c] * x[c][k] + off[k];
            bx[k] += f64::from(b[c][k]) * f64::from(x[c][k]);
            xax[k] += f64::from(x[c][k]) * f64::from(ax);
        }
    }
    lanes(|k| if xax[k] > 0.0 { bx[k] / xax[k] } else { 1.0 })
}

/// What every block's solve reads.
#[derive(Clone, Copy)]
struct Context<'a> {
    hierarchy: &'a Hierarchy,
    system: &'a Laplacian,
    /// Unknowns.
    count: usize,
    /// Vertices solved (the table's first columns; the other three are derived).
    solved: usize,
}

/// The right-hand sides of cage vertices `columns` (at most `LANES`; zero for lanes past them),
/// sparse: the unknowns next to the boundary, each once, in order.
fn rhs_lanes(system: &Laplacian, columns: &[usize]) -> Vec<(u32, Lanes)> {
    let mut terms: Vec<(u32, usize, f64)> = columns
        .iter()
        .enumerate()
        .flat_map(|(k, &c)| system.boundary[c].iter().map(move |&(p, v)| (p, k, v)))
        .collect();
    terms.sort_by_key(|&(p, k, _)| (p, k));
    let mut rhs: Vec<(u32, Lanes)> = Vec::new();
    for (p, k, v) in terms {
        match rhs.last_mut() {
            Some((q, lanes)) if *q == p => lanes[k] += v,
            _ => {
                let mut lanes = [0.0; LANES];
                lanes[k] = v;
                rhs.push((p, lanes));
            }
        }
    }
    rhs
}

/// Three cage vertices spanning a wide triangle, in O(n): the vertex with the least x, the vertex
/// farthest from it, and the vertex farthest from the line through those two. Their coordinates
/// are derived, not solved (see [`derive_three`]); a wide triangle keeps that 2 x 2 system well
/// conditioned. A valid cage has three non-collinear vertices, so the triangle is never flat.
fn wide_triangle(cage: &Cage) -> [usize; 3] {
    let v = cage.vertices();
    let farthest = |score: &dyn Fn(DVec2) -> f64| {
        (0..v.len())
            .max_by(|&i, &j| score(v[i]).total_cmp(&score(v[j])))
            .unwrap_or(0)
    };
    let a = farthest(&|p| -p.x);
    let b = farthest(&|p| p.distance_squared(v[a]));
    let c = farthest(&|p| (v[b] - v[a]).perp_dot(p - v[a]).abs());
    [a, b, c]
}

/// Fills the coordinates of the three vertices `derived` from the others in the row of a node at
/// `p`, using
/// the two identities the exact discrete solution satisfies: the weights sum to one, and they
/// reproduce the node's position (`sum_i w_i C_i = p`; the scheme reproduces linear functions).
/// With `C` measured from the first derived vertex, that is a 2 x 2 system for the other two, as
/// well conditioned as their triangle is wide. Three fewer solves (16 instead of 19 for a human
/// cage: four blocks of four lanes instead of five).
fn derive_three(row: &mut [f64], p: DVec2, derived: [usize; 3], cage: &Cage) {
    let v = cage.vertices();
    let origin = v[derived[0]];
    let (e1, e2) = (v[derived[1]] - origin, v[derived[2]] - origin);
    let det = e1.perp_dot(e2);
    let (mut sum, mut at) = (0.0, DVec2::ZERO);
    for (i, w) in row.iter().enumerate() {
        if !derived.contains(&i) {
            sum += w;
            at += *w * (v[i] - origin);
        }
    }
    let rest = p - origin - at;
    let w1 = rest.perp_dot(e2) / det;
    let w2 = e1.perp_dot(rest) / det;
    row[derived[1]] = w1;
    row[derived[2]] = w2;
    row[derived[0]] = 1.0 - sum - w1 - w2;
}

impl MultigridSolver {
    /// [`Solver::solve`], moving `progress` from 0 to [`SOLVED`] as vertices are solved.
    pub fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        check_tolerance(self.tolerance)?;
        grid.check_covers(cage)?;
        let needed = estimated_multigrid_bytes(
            grid.cells_x as u64,
            grid.cells_y as u64,
            cage.len(),
            self.threads,
        );
        check_needed(
            grid.cells_x as u64,
            grid.cells_y as u64,
            cage.len(),
            needed,
            self.memory_budget,
        )?;
        let started = Instant::now();
        let labels = Labels::new(cage, grid);
        let (ids, _, colors) = number_by_color(
            grid.nodes_x(),
            grid.nodes_y(),
            2,
            |i, j| labels.node(i, j) == Label::Interior,
            |i, j| (i + j) & 1,
        );
        let count = colors.last().map_or(0, |c| c.end);
        if count == 0 {
            return Err(SolveError::NoInteriorNodes {
                spacing: grid.spacing,
            });
        }
        progress.set(0.05 * SOLVED);
        let mut system = Laplacian::assemble(cage, grid, &labels, &ids, count);
        let colors = [colors[0].clone(), colors[1].clone()];
        let finest = Finest::new(grid, ids, colors, &mut system);
        // The stencils now live in the hierarchy (the neighbour lists as the cut bits).
        system.neighbours = Vec::new();
        let hierarchy = Hierarchy::new(finest)?;
        progress.set(0.15 * SOLVED);

        // The solved vertices are stored first, in blocks of lanes, so each block is solved in
        // the table itself; the derived ones last.
        let derived = wide_triangle(cage);
        let solved: Vec<usize> = (0..cage.len()).filter(|c| !derived.contains(c)).collect();
        let order = solved.iter().chain(&derived).copied().collect();
        let rows = HarmonicCoordinates::table_rows(&labels, count);
        let mut table = WeightTable::zeros(rows, order)?;
        let ctx = Context {
            hierarchy: &hierarchy,
            system: &system,
            count,
            solved: solved.len(),
        };
        let mut rounds = self.solve_in_table(&ctx, &mut table, progress, (0.15, 0.9))?;
        let position = |u: usize| {
            let k = hierarchy.finest.nodes[u] as usize;
            grid.node_position(k % grid.nodes_x(), k / grid.nodes_x())
        };
        table.map_rows(0..count, |u, row| {
            derive_three(row, position(u), derived, cage);
            project_row(row);
        });
        let mut residual = table_residual(&hierarchy, &system, &table);
        if residual.is_nan() || residual > self.tolerance {
            // The derived columns carry every solved column's error; where that adds up past the
            // tolerance (many vertices, or the boundary nodes' own tiny departure from linear
            // precision), solve them too.
            let again = self.solve_apart(&ctx, &derived, &mut table)?;
            rounds = rounds.max(again);
            table.map_rows(0..count, |_, row| project_row(row));
            residual = table_residual(&hierarchy, &system, &table);
        }
        let factor_bytes = hierarchy.bytes();
        let Hierarchy {
            mut finest,
            levels,
            coarsest,
        } = hierarchy;
        let ids = std::mem::take(&mut finest.ids);
        drop((finest, levels, coarsest, system));
        // A NaN residual is a failure too.
        if residual.is_nan() || residual > self.tolerance {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        progress.set(0.95 * SOLVED);
        let field = HarmonicCoordinates::from_table(cage.clone(), labels, &ids, table, count);
        progress.set(SOLVED);
        let report = SolveReport {
            solver: "multigrid",
            cells: (grid.cells_x, grid.cells_y),
            interior: count,
            rounds,
            residual,
            seconds: started.elapsed().as_secs_f64(),
            factor_bytes,
        };
        Ok((field, report))
    }

    /// Solves the table's solved vertices (its first `ctx.solved` columns) block by block on
    /// `self.threads` threads, each block in place; moves `progress` across `share` (of
    /// [`SOLVED`]). Returns the most cycles any block took.
    fn solve_in_table(
        &self,
        ctx: &Context<'_>,
        table: &mut WeightTable,
        progress: &Progress,
        share: (f32, f32),
    ) -> Result<usize, SolveError> {
        let blocks = ctx.solved.div_ceil(LANES);
        // Block `b`'s cage vertices: those stored in its columns.
        let vertices: Vec<Vec<usize>> = (0..blocks)
            .map(|b| {
                (b * LANES..((b + 1) * LANES).min(ctx.solved))
                    .map(|s| table.vertex(s))
                    .collect()
            })
            .collect();
        // Every solved block is a full block of the table (see `WeightTable`): the solved
        // columns come first and the three derived ones fill any block's spare lanes.
        let queue: Vec<_> = table
            .lane_blocks_mut(ctx.count + 1)
            .into_iter()
            .take(blocks)
            .zip(vertices)
            .collect();
        if queue.iter().any(|(x, _)| x.is_none()) {
            return Err(SolveError::Factorisation(
                "multigrid: a solved block is not a full block of the table".into(),
            ));
        }
        let queue = Mutex::new(queue);
        let done = AtomicUsize::new(0);
        let rounds = AtomicUsize::new(0);
        let failure = Mutex::new(None);
        let target = 0.25 * self.tolerance;
        let worker = || {
            let mut work = ctx.hierarchy.work();
            loop {
                let next = queue.lock().ok().and_then(|mut q| q.pop());
                let Some((Some(x), vertices)) = next else {
                    return;
                };
                if failure.lock().map_or(true, |f| f.is_some()) {
                    return;
                }
                let rhs = rhs_lanes(ctx.system, &vertices);
                match self.solve_block(ctx.hierarchy, &rhs, target, x, &mut work) {
                    Ok(cycles) => {
                        rounds.fetch_max(cycles, Ordering::Relaxed);
                        let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                        let at = share.0 + (share.1 - share.0) * finished as f32 / blocks as f32;
                        progress.set(at * SOLVED);
                    }
                    Err(e) => {
                        if let Ok(mut f) = failure.lock() {
                            f.get_or_insert(e);
                        }
                        return;
                    }
                }
            }
        };
        std::thread::scope(|scope| {
            for _ in 1..self.threads.min(blocks).max(1) {
                scope.spawn(worker);
            }
            worker();
        });
        match failure.into_inner().ok().flatten() {
            Some(e) => Err(e),
            None => Ok(rounds.into_inner()),
        }
    }

    /// Solves cage vertices `vertices` (at most [`LANES`]) on this thread into a vector of their
    /// own, then copies them into the table: the rare second solve of the derived vertices,
    /// whose columns do not make a full block of the table. Returns the cycles it took.
    fn solve_apart(
        &self,
        ctx: &Context<'_>,
        vertices: &[usize],
        table: &mut WeightTable,
    ) -> Result<usize, SolveError> {
        debug_assert!(vertices.len() <= LANES);
        let mut x = vec![[0.0; LANES]; ctx.count + 1];
        let rhs = rhs_lanes(ctx.system, vertices);
        let mut work = ctx.hierarchy.work();
        let cycles = self.solve_block(
            ctx.hierarchy,
            &rhs,
            0.25 * self.tolerance,
            &mut x,
            &mut work,
        )?;
        for (u, lanes) in x[..ctx.count].iter().enumerate() {
            for (&v, &value) in vertices.iter().zip(lanes) {
                table.set(u, v, value);
            }
        }
        Ok(cycles)
    }

    /// V-cycles for one block of cage vertices side by side (right-hand sides `rhs`, zero for
    /// lanes past the block), into `x`, until every lane's relative residual is within `target`;
    /// returns the cycles it took.
    fn solve_block(
        &self,
        hierarchy: &Hierarchy,
        rhs: &Rhs,
        target: f64,
        x: &mut [Lanes],
        work: &mut [LevelWork],
    ) -> Result<usize, SolveError> {
        let mut b2 = [0.0; LANES];
        for (_, b) in rhs {
            for k in 0..LANES {
                b2[k] += b[k] * b[k];
            }
        }
        let goal: Lanes = lanes(|k| target * target * b2[k]);
        let within = |r2: Lanes| (0..LANES).all(|k| r2[k] <= goal[k]);
        x.fill([0.0; LANES]);
        for cycles in 0..self.max_iterations {
            if within(hierarchy.fine_cycle(rhs, x, work, goal)) {
                return Ok(cycles);
            }
        }
        let r2 = hierarchy.finest.residual_norm(rhs, |q| x[q]);
        if within(r2) {
            return Ok(self.max_iterations);
        }
        // Report the worst lane's residual.
        let residual = (0..LANES)
            .map(|k| relative(r2[k], b2[k]))
            .fold(
                0.0,
                |worst: f64, r| if r.is_nan() || r > worst { r } else { worst },
            );
        Err(SolveError::NotConverged {
            residual,
            tolerance: self.tolerance,
            rounds: self.max_iterations,
        })
    }
}

/// A row: negative round-off to zero, then divided by its sum (see the module docs).
fn project_row(row: &mut [f64]) {
    // (`if w < 0`, not `max`: a NaN must stay NaN for the residual check to see it.)
    row.iter_mut().filter(|w| **w < 0.0).for_each(|w| *w = 0.0);
    let sum: f64 = row.iter().sum();
    if sum > 0.0 {
        row.iter_mut().for_each(|w| *w /= sum);
    }
}

/// `||B - A X||_F / ||B||_F` of the final table, read from the table itself.
fn table_residual(hierarchy: &Hierarchy, system: &Laplacian, table: &WeightTable) -> f64 {
    let count = hierarchy.finest.len();
    let (mut r2, mut b2) = (0.0, 0.0);
    let all: Vec<usize> = (0..table.vertices()).collect();
    for columns in all.chunks(LANES) {
        let rhs = rhs_lanes(system, columns);
        b2 += rhs
            .iter()
            .flat_map(|(_, b)| b.iter())
            .map(|b| b * b)
            .sum::<f64>();
        let x = |q: usize| -> Lanes {
            lanes(|k| match columns.get(k) {
                Some(&c) if q < count => table.get(q, c),
                _ => 0.0,
            })
        };
        r2 += hierarchy.finest.residual_norm(&rhs, x).iter().sum::<f64>();
    }
    relative(r2, b2)
}

impl Solver for MultigridSolver {
    type Field = HarmonicCoordinates;

    fn solve(
        &self,
        cage: &Cage,
        grid: &Grid,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        self.solve_with_progress(cage, grid, &Progress::new())
    }
}
