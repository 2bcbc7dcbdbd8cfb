//! The memory-lean real solver: conjugate gradients on the cut-cell Laplacian of
//! [`crate::laplacian`], preconditioned by one geometric multigrid V-cycle, four cage vertices
//! per pass, each solution written straight into the weights table.
//!
//! # Why it exists beside the Cholesky solver
//! A sparse Cholesky factor of a 2D grid Laplacian holds O(N log N) entries: at 1024 x 1024 cells
//! it is 404 MiB for 60 MiB of weights. This solver keeps the stencils, the hierarchy's coarser
//! stencils and a few vectors per thread: 132 MiB in all at that size on one thread (README,
//! "Benchmarks"). [`crate::bind`] uses it from [`MULTIGRID_FROM_NODES`] grid nodes on; the direct
//! solve stays the default for smaller grids, where it is faster and exact to round-off.
//!
//! # The hierarchy
//! Level 0 is the solve's grid. Each coarser level keeps every other node of the one above along
//! both axes, and a coarse node is an unknown when the fine node it sits on is one. Fine and coarse
//! levels are linked by bilinear interpolation `P` (restricted to the unknowns on both sides, which
//! makes the coarse-grid correction vanish at the boundary, as the error does); the coarse operator
//! is the Galerkin product `P^T A P`, a nine-point stencil that stays symmetric positive definite
//! (each column of `P` has a 1 at its own fine node, where no other column reaches, so `P` has
//! full rank) however the cage cuts the coarse cells. Coarsening stops at a few hundred unknowns,
//! and that level is factorised (column by column: see [`Factor::simplicial`]).
//!
//! # The preconditioner
//! One V-cycle from a zero guess: [`SWEEPS`] forward Gauss-Seidel sweeps, restriction of the
//! residual (`P^T`), the cycle on the next level, interpolation of its correction, as many
//! backward sweeps. A backward sweep is the forward one's adjoint and the coarsest solve is exact,
//! so the cycle is a symmetric positive definite operator: what conjugate gradients require.
//!
//! # Precision
//! The preconditioner runs in `f32`: the hierarchy's coefficients, the V-cycle's vectors, and
//! the search direction. Conjugate gradients keep the solution and the residual in `f64`, and
//! every product with the fine operator is formed in `f64` from the stored (`f32`) search
//! direction, so the residual stays that of the `f64` system and the solve reaches any
//! tolerance `f64` can: the preconditioner only has to be a good approximate inverse, which a
//! few digits give. It halves the bytes the cycle moves, and the solve is bound by memory
//! bandwidth. (The cycle's rounding makes it very slightly non-linear; at the tolerances here
//! that costs no iterations: `tests/multigrid.rs` bounds them.)
//!
//! # Three vertices for free
//! The exact discrete weights sum to one and reproduce each node's position, so the weights of
//! three vertices spanning a wide triangle follow from the others' by a 2 x 2 solve per node
//! ([`derive_three`]): `n - 3` solves instead of `n`, none for a triangle cage.
//!
//! # Stopping, and the finish
//! Each vertex's solve stops when its *true* residual `||b - A x|| / ||b||` (recomputed, not the
//! recurrence's) is below a quarter of the tolerance. The exact discrete weights are non-negative
//! and sum to one; the iterates are within the solve's error of them, so each node's row is then
//! projected back (negative round-off set to zero, the row divided by its sum). That moves no
//! weight by more than the error already there and makes both properties hold to round-off, as
//! they do for the direct solve. The reported residual is that of the final table; if the derived
//! vertices pushed it over the tolerance, they are solved as well.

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

/// Grids with at least this many nodes are solved by multigrid in [`crate::bind`]; smaller ones
/// by the Cholesky solver (measured crossover on the 2-core reference machine: README).
pub const MULTIGRID_FROM_NODES: usize = 400 * 400;

/// Gauss-Seidel sweeps before and after each coarse-grid correction (measured: 2 take 9
/// iterations where 1 takes 11, and are a little faster overall).
const SWEEPS: usize = 2;

/// Coarsening stops at this many unknowns; that level is factorised.
const COARSEST: usize = 400;

/// Multigrid-preconditioned conjugate gradients for all cage vertices, one after another.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultigridSolver {
    /// Required relative residual `||B - A X||_F / ||B||_F` of the final weights.
    pub tolerance: f64,
    /// At most this many iterations per cage vertex.
    pub max_iterations: usize,
    /// Threads solving vertices side by side (1: the calling thread only). Each thread adds its
    /// own few vectors to the peak memory.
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

/// One level's off-diagonal couplings. Neighbour indices equal to the level's unknown count point
/// at a zero kept at the end of every vector, so the stencil loops never branch.
enum Couplings {
    /// Level 0's five-point stencil: four neighbours, each with coefficient `-1`.
    Unit(Vec<[u32; 4]>),
    /// The coarse levels' Galerkin nine-point stencils.
    Weighted {
        neighbours: Vec<[u32; 8]>,
        coefficients: Vec<[f32; 8]>,
    },
}

/// One level of the hierarchy.
struct Level {
    /// Nodes along x and y (level 0: the grid's; each coarser level about half).
    nx: usize,
    ny: usize,
    /// Per node: its unknown, or `NONE`.
    ids: Vec<u32>,
    /// Per unknown: its node `(i, j)`.
    coords: Vec<[u32; 2]>,
    /// The unknowns are numbered colour by colour; these are the colours' ranges. No two unknowns
    /// of one colour are coupled (level 0: red-black, by `(i + j) % 2`; coarser levels, whose
    /// stencils have diagonal arms: four colours by the parities of `i` and `j`), so a sweep
    /// over one colour has no chain of dependent updates and the processor overlaps them.
    colors: Vec<std::ops::Range<usize>>,
    diag: Vec<f32>,
    inverse_diag: Vec<f32>,
    couplings: Couplings,
    /// Per unknown, its parents on the next coarser level (filled when that level is built): the
    /// coarse unknowns at `(i/2, j/2)`, one to the east, one to the north and the diagonal one,
    /// the coarser level's unknown count where there is none. The interpolation weight is
    /// [`PARENT_WEIGHT`] of the node's parities.
    parents: Vec<[u32; 4]>,
    /// Per unknown, `(i & 1) | (j & 1) << 1` of its node (the node coordinates themselves are
    /// dropped once the hierarchy is built).
    parity: Vec<u8>,
}

/// The bilinear weight of every parent of a fine node, by its parity: 1 where both indices are
/// even (one parent), 1/2 where one is odd (two), 1/4 where both are (four).
const PARENT_WEIGHT: [f32; 4] = [1.0, 0.5, 0.5, 0.25];

impl Level {
    fn len(&self) -> usize {
        self.diag.len()
    }

    /// Bytes this level holds.
    fn bytes(&self) -> usize {
        use std::mem::size_of_val;
        let couplings = match &self.couplings {
            Couplings::Unit(n) => size_of_val(&n[..]),
            Couplings::Weighted {
                neighbours,
                coefficients,
            } => size_of_val(&neighbours[..]) + size_of_val(&coefficients[..]),
        };
        size_of_val(&self.ids[..])
            + size_of_val(&self.coords[..])
            + size_of_val(&self.diag[..])
            + size_of_val(&self.inverse_diag[..])
            + size_of_val(&self.parents[..])
            + size_of_val(&self.parity[..])
            + couplings
    }

    /// A Gauss-Seidel sweep colour by colour. Backwards it is the adjoint of forwards (the same
    /// ordering reversed), which keeps the V-cycle symmetric.
    fn sweep<B: Real>(&self, x: &mut [Lanes32], b: &[[B; LANES]], backwards: bool) {
        for c in 0..self.colors.len() {
            let range = self.colors[if backwards {
                self.colors.len() - 1 - c
            } else {
                c
            }]
            .clone();
            match &self.couplings {
                Couplings::Unit(nb) => {
                    for p in range {
                        let off = unit(&nb[p], x);
                        x[p] = lanes(|k| (b[p][k].to_f32() - off[k]) * self.inverse_diag[p]);
                    }
                }
                Couplings::Weighted {
                    neighbours,
                    coefficients,
                } => {
                    for p in range {
                        let off = weighted(&neighbours[p], &coefficients[p], x);
                        x[p] = lanes(|k| (b[p][k].to_f32() - off[k]) * self.inverse_diag[p]);
                    }
                }
            }
        }
    }

    /// The first forward sweep from `x = 0`. On a red-black level the red half needs no
    /// neighbour (they are all black, still zero) and the black half reads only red ones, so `x`
    /// need not be cleared first; other levels clear it and sweep.
    fn sweep_from_zero<B: Real>(&self, x: &mut [Lanes32], b: &[[B; LANES]]) {
        match (&self.couplings, &self.colors[..]) {
            (Couplings::Unit(nb), [red, black]) => {
                for p in red.clone() {
                    x[p] = lanes(|k| b[p][k].to_f32() * self.inverse_diag[p]);
                }
                for p in black.clone() {
                    let off = unit(&nb[p], x);
                    x[p] = lanes(|k| (b[p][k].to_f32() - off[k]) * self.inverse_diag[p]);
                }
            }
            _ => {
                x[..self.len()].fill([0.0; LANES]);
                self.sweep(x, b, false);
            }
        }
    }

    /// Calls `f(p, off)` for every row `p`, where `off` is `sum_{q != p} a_pq x_q`; the match on
    /// the stencil kind is outside the loop, so each loop body inlines its own stencil.
    #[inline(always)]
    fn each_row(&self, x: &[Lanes32], mut f: impl FnMut(usize, Lanes32)) {
        match &self.couplings {
            Couplings::Unit(nb) => {
                for (p, q) in nb.iter().enumerate() {
                    f(p, unit(q, x));
                }
            }
            Couplings::Weighted {
                neighbours,
                coefficients,
            } => {
                for (p, (q, a)) in neighbours.iter().zip(coefficients).enumerate() {
                    f(p, weighted(q, a, x));
                }
            }
        }
    }

    /// Level 0, from the assembled system (whose neighbour lists it takes over; the diagonal it
    /// copies in `f32`).
    fn finest(
        grid: &Grid,
        ids: Vec<u32>,
        colors: Vec<std::ops::Range<usize>>,
        system: &mut Laplacian,
    ) -> Self {
        let count = system.len();
        let mut coords = vec![[0, 0]; count];
        for (k, &id) in ids.iter().enumerate() {
            if id != NONE {
                coords[id as usize] = [(k % grid.nodes_x()) as u32, (k / grid.nodes_x()) as u32];
            }
        }
        let mut neighbours = std::mem::take(&mut system.neighbours);
        for q in neighbours.iter_mut().flatten() {
            if *q == NONE {
                *q = count as u32;
            }
        }
        Self {
            nx: grid.nodes_x(),
            ny: grid.nodes_y(),
            ids,
            coords,
            colors,
            inverse_diag: system.diag.iter().map(|d| (1.0 / d) as f32).collect(),
            diag: system.diag.iter().map(|&d| d as f32).collect(),
            couplings: Couplings::Unit(neighbours),
            parents: Vec::new(),
            parity: Vec::new(),
        }
    }

    /// The unknowns of this level with their stencil rows: `(q, a_pq)` for every coupling of `p`,
    /// the diagonal included.
    fn row(&self, p: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        out.push((p, f64::from(self.diag[p])));
        match &self.couplings {
            Couplings::Unit(neighbours) => {
                for &q in &neighbours[p] {
                    if (q as usize) < self.len() {
                        out.push((q as usize, -1.0));
                    }
                }
            }
            Couplings::Weighted {
                neighbours,
                coefficients,
            } => {
                for (&q, &a) in neighbours[p].iter().zip(&coefficients[p]) {
                    if (q as usize) < self.len() && a != 0.0 {
                        out.push((q as usize, f64::from(a)));
                    }
                }
            }
        }
    }

    /// The next coarser level (`P^T A P`), or `None` when no fine unknown sits on a coarse node.
    /// Fills this level's [`Level::parents`] towards it on the way.
    fn coarsen(&mut self) -> Option<Self> {
        let (nx, ny) = (self.nx.div_ceil(2), self.ny.div_ceil(2));
        let on_fine_unknown = |ci: usize, cj: usize| {
            let (fi, fj) = (2 * ci, 2 * cj);
            fi < self.nx && fj < self.ny && self.ids[fj * self.nx + fi] != NONE
        };
        let (ids, coords, colors) =
            number_by_color(nx, ny, 4, on_fine_unknown, |i, j| (i & 1) | ((j & 1) << 1));
        if coords.is_empty() {
            return None;
        }
        let count = coords.len();
        self.link(&ids, nx, ny, count);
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
            let w = f64::from(PARENT_WEIGHT[self.parity[u] as usize]);
            self.parents[u]
                .into_iter()
                .filter(move |&c| (c as usize) < count)
                .map(move |c| (c as usize, w))
        };
        for u in 0..self.len() {
            if parents_of(u).next().is_none() {
                continue;
            }
            self.row(u, &mut row);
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
            // The coupling seen from the other end sits in the opposite slot, `8 - s`; the two
            // sums can differ in their last bit, so both ends store their mean, rounded once:
            // the stored stencil is exactly symmetric.
            coefficients.push(std::array::from_fn(|k| {
                let (s, d) = (OFF[k], row[k] as usize);
                let across = if d < count { stencils[d][8 - s] } else { 0.0 };
                (0.5 * (stencil[s] + across)) as f32
            }));
            neighbours.push(row);
        }
        Some(Self {
            nx,
            ny,
            ids,
            coords,
            colors,
            inverse_diag: diag.iter().map(|d| (1.0 / d) as f32).collect(),
            diag: diag.iter().map(|&d| d as f32).collect(),
            couplings: Couplings::Weighted {
                neighbours,
                coefficients,
            },
            parents: Vec::new(),
            parity: Vec::new(),
        })
    }

    /// Fills [`Level::parents`] and [`Level::parity`] towards the coarser level whose node map is
    /// `ids` (`nx` x `ny` nodes, `count` unknowns).
    fn link(&mut self, ids: &[u32], nx: usize, ny: usize, count: usize) {
        let none = count as u32;
        let at = |i: usize, j: usize| {
            if i < nx && j < ny {
                let c = ids[j * nx + i];
                if c == NONE { none } else { c }
            } else {
                none
            }
        };
        self.parents = self
            .coords
            .iter()
            .map(|&[i, j]| {
                let (ci, cj) = ((i >> 1) as usize, (j >> 1) as usize);
                let (odd_i, odd_j) = (i & 1 == 1, j & 1 == 1);
                [
                    at(ci, cj),
                    if odd_i { at(ci + 1, cj) } else { none },
                    if odd_j { at(ci, cj + 1) } else { none },
                    if odd_i && odd_j {
                        at(ci + 1, cj + 1)
                    } else {
                        none
                    },
                ]
            })
            .collect();
        self.parity = self
            .coords
            .iter()
            .map(|&[i, j]| ((i & 1) | ((j & 1) << 1)) as u8)
            .collect();
    }

    /// The upper triangle of this level's matrix, for the coarsest level's factorisation.
    fn upper_matrix(&self) -> Result<SparseColMat<usize, f64>, SolveError> {
        let mut triplets = Vec::new();
        let mut row = Vec::new();
        for p in 0..self.len() {
            self.row(p, &mut row);
            triplets.extend(
                row.iter()
                    .filter(|(q, _)| *q <= p)
                    .map(|&(q, a)| Triplet::new(q, p, a)),
            );
        }
        SparseColMat::try_new_from_triplets(self.len(), self.len(), &triplets)
            .map_err(|e| SolveError::Factorisation(format!("{e:?}")))
    }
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

/// An array of lanes from a function of the lane: one value per cage vertex solved side by side.
#[inline(always)]
fn lanes<T>(f: impl FnMut(usize) -> T) -> [T; LANES] {
    std::array::from_fn(f)
}

/// The two float types the solver mixes (see the module docs, "Precision"): what a sweep reads
/// its right-hand side from (the `f64` residual on the finest level, `f32` below).
trait Real: Copy + Into<f64> {
    fn to_f32(self) -> f32;
}

impl Real for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
}

impl Real for f64 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }
}

/// The five-point stencil's off-diagonal sum.
#[inline(always)]
fn unit(q: &[u32; 4], x: &[Lanes32]) -> Lanes32 {
    let [a, b, c, d] = q.map(|q| &x[q as usize]);
    lanes(|k| -(a[k] + b[k] + c[k] + d[k]))
}

/// The nine-point stencil's off-diagonal sum.
#[inline(always)]
fn weighted(q: &[u32; 8], a: &[f32; 8], x: &[Lanes32]) -> Lanes32 {
    let mut sum = [0.0; LANES];
    for (&q, &a) in q.iter().zip(a) {
        let xq = &x[q as usize];
        for k in 0..LANES {
            sum[k] += a * xq[k];
        }
    }
    sum
}

/// The multigrid hierarchy and the coarsest level's factor.
struct Hierarchy {
    levels: Vec<Level>,
    coarsest: Factor,
    /// The finest level's diagonal in `f64`, for conjugate gradients' products with the
    /// operator (the levels keep `f32` copies for the cycle).
    fine_diag: Vec<f64>,
}

/// How many cage vertices one thread solves side by side: every stencil pass reads the
/// hierarchy's arrays once for all of them, and the lanes fill the vector unit. Measured at
/// 1024 x 1024: 4 lanes are 1.4-2x faster than 1 and faster than 8; each lane adds four vectors
/// of the grid's unknowns to the peak.
pub const LANES: usize = 4;

/// `f64` lanes: conjugate gradients' solution and residual.
type Lanes = [f64; LANES];
/// `f32` lanes: the preconditioner's vectors and the search direction.
type Lanes32 = [f32; LANES];

/// One thread's scratch vectors for one coarse level (each one entry longer than the level: the
/// zero that absent neighbours point at).
struct LevelWork {
    b: Vec<Lanes32>,
    x: Vec<Lanes32>,
}

impl Hierarchy {
    fn new(finest: Level, fine_diag: Vec<f64>) -> Result<Self, SolveError> {
        let mut levels = vec![finest];
        while let Some(last) = levels.last_mut().filter(|l| l.len() > COARSEST) {
            let Some(next) = last.coarsen() else {
                break;
            };
            levels.push(next);
        }
        // The node maps and coordinates were needed only to build the links.
        for level in &mut levels {
            level.ids = Vec::new();
            level.coords = Vec::new();
        }
        let coarsest = Factor::simplicial(&levels.last().expect("level 0").upper_matrix()?)?;
        Ok(Self {
            levels,
            coarsest,
            fine_diag,
        })
    }

    fn bytes(&self) -> usize {
        self.levels.iter().map(Level::bytes).sum::<usize>()
            + self.coarsest.bytes()
            + std::mem::size_of_val(&self.fine_diag[..])
    }

    /// Scratch for the coarse levels (level 0's vectors are the conjugate gradients').
    fn work(&self) -> Vec<LevelWork> {
        self.levels[1..]
            .iter()
            .map(|l| LevelWork {
                b: vec![[0.0; LANES]; l.len() + 1],
                x: vec![[0.0; LANES]; l.len() + 1],
            })
            .collect()
    }

    /// `x = M^-1 b`: one V-cycle on level `l` from a zero guess. `work[0]` belongs to level
    /// `l + 1`.
    fn cycle<B: Real>(
        &self,
        l: usize,
        b: &[[B; LANES]],
        x: &mut [Lanes32],
        work: &mut [LevelWork],
    ) {
        let level = &self.levels[l];
        let Some(coarse) = self.levels.get(l + 1) else {
            let mut m = Mat::<f64>::from_fn(level.len(), LANES, |p, k| b[p][k].into());
            self.coarsest.solve_in_place(m.as_mut());
            for (p, xp) in x[..level.len()].iter_mut().enumerate() {
                *xp = lanes(|k| m[(p, k)] as f32);
            }
            return;
        };
        level.sweep_from_zero(x, b);
        for _ in 1..SWEEPS {
            level.sweep(x, b, false);
        }
        let (next, below) = work
            .split_first_mut()
            .expect("one work entry per coarse level");
        let (mut cb, mut cx) = (std::mem::take(&mut next.b), std::mem::take(&mut next.x));
        // Restrict the residual, b_c = P^T (b - A x), without storing it (the entry past the
        // end collects the absent parents' shares and is cleared after).
        cb.fill([0.0; LANES]);
        level.each_row(x, |u, off| {
            let w = PARENT_WEIGHT[level.parity[u] as usize];
            let share: Lanes32 =
                lanes(|k| w * (b[u][k].to_f32() - level.diag[u] * x[u][k] - off[k]));
            for &c in &level.parents[u] {
                let target = &mut cb[c as usize];
                for k in 0..LANES {
                    target[k] += share[k];
                }
            }
        });
        cb[coarse.len()] = [0.0; LANES];
        self.cycle(l + 1, &cb, &mut cx, below);
        // Interpolate the correction: x += P x_c (absent parents read the zero past the end).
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

/// Conjugate gradients' products with the finest level's operator, formed in `f64`.
impl Hierarchy {
    fn fine_neighbours(&self) -> &[[u32; 4]] {
        match &self.levels[0].couplings {
            Couplings::Unit(nb) => nb,
            Couplings::Weighted { .. } => unreachable!("level 0 has the five-point stencil"),
        }
    }

    /// `(A v)_p`, with `v_q` given by `v(q)`: the products of conjugate gradients (from the
    /// stored vectors) and of the true residual (from the solution, wherever it is kept).
    #[inline(always)]
    fn fine_row(&self, p: usize, q: &[u32; 4], v: impl Fn(usize) -> Lanes) -> Lanes {
        let (vp, [a, b, c, d]) = (v(p), q.map(|q| v(q as usize)));
        lanes(|k| self.fine_diag[p] * vp[k] - (a[k] + b[k] + c[k] + d[k]))
    }

    /// The lanes' `p . A p`.
    fn p_dot_ap(&self, p: &[Lanes32]) -> Lanes {
        let mut dot = [0.0; LANES];
        for (u, q) in self.fine_neighbours().iter().enumerate() {
            let ap = self.fine_row(u, q, |i| widen(p[i]));
            for k in 0..LANES {
                dot[k] += f64::from(p[u][k]) * ap[k];
            }
        }
        dot
    }

    /// One conjugate-gradient step: `x += alpha p`, `r -= alpha A p`; returns the lanes' `r . r`.
    /// `A p` is formed again here, the same sums as in [`Hierarchy::p_dot_ap`], rather than
    /// stored and read back (that would move more bytes than the stencil costs).
    fn step(&self, alpha: Lanes, p: &[Lanes32], x: &mut [Lanes], r: &mut [Lanes]) -> Lanes {
        let mut r2 = [0.0; LANES];
        for (u, q) in self.fine_neighbours().iter().enumerate() {
            let ap = self.fine_row(u, q, |i| widen(p[i]));
            for k in 0..LANES {
                x[u][k] += alpha[k] * f64::from(p[u][k]);
                r[u][k] -= alpha[k] * ap[k];
                r2[k] += r[u][k] * r[u][k];
            }
        }
        r2
    }

    /// The lanes' true `||b - A x||^2`, with `x_q` given by `x(q)` (zero for the absent
    /// neighbour index, the unknown count); where `reset` is set, that lane of `r` becomes the
    /// true residual.
    fn true_residual(
        &self,
        rhs: &[(u32, Lanes)],
        x: impl Fn(usize) -> Lanes,
        mut r: Option<(&mut [Lanes], [bool; LANES])>,
    ) -> Lanes {
        let mut sum = [0.0; LANES];
        let mut next = rhs.iter().peekable();
        for (u, q) in self.fine_neighbours().iter().enumerate() {
            let b = match next.peek() {
                Some((p, b)) if *p as usize == u => {
                    next.next();
                    *b
                }
                _ => [0.0; LANES],
            };
            let ax = self.fine_row(u, q, &x);
            let res: Lanes = lanes(|k| b[k] - ax[k]);
            for k in 0..LANES {
                sum[k] += res[k] * res[k];
            }
            if let Some((r, reset)) = r.as_mut() {
                for k in (0..LANES).filter(|&k| reset[k]) {
                    r[u][k] = res[k];
                }
            }
        }
        sum
    }
}

/// What every block's solve reads.
#[derive(Clone, Copy)]
struct Context<'a> {
    hierarchy: &'a Hierarchy,
    system: &'a Laplacian,
    /// Unknowns.
    count: usize,
    /// Cage vertices (the table's row length).
    n: usize,
}

/// One thread's conjugate-gradient vectors, `LANES` cage vertices wide: the solution and the
/// residual (`f64`), the search direction and the preconditioned residual (`f32`). `A p` is
/// never stored: [`Hierarchy::step`] forms it again where it is used.
struct Krylov {
    x: Vec<Lanes>,
    r: Vec<Lanes>,
    p: Vec<Lanes32>,
    z: Vec<Lanes32>,
}

/// `f32` lanes as `f64`.
#[inline(always)]
fn widen(v: Lanes32) -> Lanes {
    v.map(f64::from)
}

/// Per-lane dot products over the first `len` entries, summed in `f64`.
fn dots<A: Real, B: Real>(a: &[[A; LANES]], b: &[[B; LANES]], len: usize) -> Lanes {
    let mut sum = [0.0; LANES];
    for (a, b) in a[..len].iter().zip(&b[..len]) {
        for k in 0..LANES {
            sum[k] += a[k].into() * b[k].into();
        }
    }
    sum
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

/// Fills the coordinates of the three vertices `derived` from the others at every unknown, using
/// the two identities the exact discrete solution satisfies: the weights sum to one, and they
/// reproduce the node's position (`sum_i w_i C_i = p`; the scheme reproduces linear functions).
/// With `C` measured from the first derived vertex, that is a 2 x 2 system for the other two, as
/// well conditioned as their triangle is wide. Three fewer solves (16 instead of 19 for a human
/// cage: four blocks of four lanes instead of five).
fn derive_three(
    table: &mut [f64],
    n: usize,
    derived: [usize; 3],
    points: impl Iterator<Item = DVec2>,
    cage: &Cage,
) {
    let v = cage.vertices();
    let origin = v[derived[0]];
    let (e1, e2) = (v[derived[1]] - origin, v[derived[2]] - origin);
    let det = e1.perp_dot(e2);
    for (row, p) in table.chunks_exact_mut(n).zip(points) {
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
        let finest = Level::finest(grid, ids.clone(), colors, &mut system);
        let hierarchy = Hierarchy::new(finest, std::mem::take(&mut system.diag))?;
        progress.set(0.15 * SOLVED);

        let n = cage.len();
        let mut table = Vec::new();
        table
            .try_reserve_exact(HarmonicCoordinates::table_len(&labels, count, n))
            .map_err(|e| SolveError::Factorisation(format!("weights table: {e}")))?;
        table.resize(count * n, 0.0);
        let derived = wide_triangle(cage);
        let solved: Vec<usize> = (0..n).filter(|c| !derived.contains(c)).collect();
        let ctx = Context {
            hierarchy: &hierarchy,
            system: &system,
            count,
            n,
        };
        let mut rounds = self.solve_columns(&ctx, &solved, &mut table, progress, (0.15, 0.9))?;
        let mut points = vec![DVec2::ZERO; count];
        for (k, &id) in ids.iter().enumerate() {
            if id != NONE {
                points[id as usize] = grid.node_position(k % grid.nodes_x(), k / grid.nodes_x());
            }
        }
        derive_three(&mut table, n, derived, points.into_iter(), cage);
        project_rows(&mut table, n);
        let mut residual = table_residual(&hierarchy, &system, &table, n);
        if residual.is_nan() || residual > self.tolerance {
            // The derived columns carry every solved column's error; where that adds up past the
            // tolerance (many vertices, or the boundary nodes' own tiny departure from linear
            // precision), solve them too.
            let again = self.solve_columns(&ctx, &derived, &mut table, progress, (0.9, 0.95))?;
            rounds = rounds.max(again);
            project_rows(&mut table, n);
            residual = table_residual(&hierarchy, &system, &table, n);
        }
        let factor_bytes = hierarchy.bytes();
        drop((hierarchy, system));
        // A NaN residual is a failure too.
        if residual.is_nan() || residual > self.tolerance {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        progress.set(0.95 * SOLVED);
        let field = HarmonicCoordinates::from_rows(cage.clone(), labels, &ids, table);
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

    /// Solves cage vertices `columns` block by block on `self.threads` threads, writing each
    /// block's solution into its columns of `table`; moves `progress` across `share` (of
    /// [`SOLVED`]). Returns the most iterations any block took.
    fn solve_columns(
        &self,
        ctx: &Context<'_>,
        columns: &[usize],
        table: &mut [f64],
        progress: &Progress,
        share: (f32, f32),
    ) -> Result<usize, SolveError> {
        let Context {
            hierarchy,
            system,
            count,
            n,
        } = *ctx;
        let shared = Mutex::new(table);
        let blocks = columns.len().div_ceil(LANES);
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let rounds = AtomicUsize::new(0);
        let failure = Mutex::new(None);
        let target = 0.25 * self.tolerance;
        let worker = || {
            let mut work = hierarchy.work();
            let mut k = Krylov {
                x: vec![[0.0; LANES]; count + 1],
                r: vec![[0.0; LANES]; count + 1],
                p: vec![[0.0; LANES]; count + 1],
                z: vec![[0.0; LANES]; count + 1],
            };
            loop {
                let block = next.fetch_add(1, Ordering::Relaxed);
                if block >= blocks || failure.lock().map_or(true, |f| f.is_some()) {
                    return;
                }
                let lanes = &columns[block * LANES..((block + 1) * LANES).min(columns.len())];
                match self.solve_lanes(hierarchy, system, lanes, target, &mut k, &mut work) {
                    Ok(iterations) => {
                        rounds.fetch_max(iterations, Ordering::Relaxed);
                        if let Ok(mut table) = shared.lock() {
                            for (row, x) in table.chunks_exact_mut(n).zip(&k.x[..count]) {
                                for (&c, value) in lanes.iter().zip(x) {
                                    row[c] = *value;
                                }
                            }
                        }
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

    /// Preconditioned conjugate gradients for cage vertices `columns` (at most `LANES`) side by side,
    /// into `k.x`; returns the iterations the slowest lane took. Each lane has its own step
    /// lengths and stops on its own (a stopped lane's steps are zero).
    fn solve_lanes(
        &self,
        hierarchy: &Hierarchy,
        system: &Laplacian,
        columns: &[usize],
        target: f64,
        k: &mut Krylov,
        work: &mut [LevelWork],
    ) -> Result<usize, SolveError> {
        let len = hierarchy.levels[0].len();
        let rhs = rhs_lanes(system, columns);
        k.r.fill([0.0; LANES]);
        for &(u, b) in &rhs {
            k.r[u as usize] = b;
        }
        let b2 = dots(&k.r, &k.r, len);
        let goal: Lanes = lanes(|l| target * target * b2[l]);
        let mut active: [bool; LANES] = std::array::from_fn(|l| b2[l] > 0.0);
        let mut restart = [true; LANES];
        k.x.fill([0.0; LANES]);
        hierarchy.cycle(0, &k.r, &mut k.z, work);
        let mut rz = dots(&k.r, &k.z, len);
        let mut beta = [0.0; LANES];
        for iteration in 1..=self.max_iterations {
            if !active.contains(&true) {
                return Ok(iteration - 1);
            }
            // p = z + beta p (beta = 0 where a lane starts or restarts).
            let step: Lanes32 = lanes(|l| {
                if restart[l] || !active[l] {
                    0.0
                } else {
                    beta[l] as f32
                }
            });
            for (p, z) in k.p[..len].iter_mut().zip(&k.z) {
                *p = lanes(|l| z[l] + step[l] * p[l]);
            }
            restart = [false; LANES];
            let pq = hierarchy.p_dot_ap(&k.p);
            let alpha: Lanes = lanes(|l| if active[l] { rz[l] / pq[l] } else { 0.0 });
            let r2 = hierarchy.step(alpha, &k.p, &mut k.x, &mut k.r);
            let candidates: [bool; LANES] = std::array::from_fn(|l| active[l] && r2[l] <= goal[l]);
            if candidates.contains(&true) {
                // The recurrence says a lane is done: check its true residual; a lane that is not
                // goes on from the true residual with a fresh direction.
                // (Every candidate lane's recurrence residual is replaced by the true one, in the
                // same pass; for the lanes that stop it is never read again.)
                let x = &k.x;
                let true_r2 = hierarchy.true_residual(&rhs, |q| x[q], Some((&mut k.r, candidates)));
                for l in (0..LANES).filter(|&l| candidates[l]) {
                    if true_r2[l] <= goal[l] {
                        active[l] = false;
                    } else {
                        restart[l] = true;
                    }
                }
            }
            hierarchy.cycle(0, &k.r, &mut k.z, work);
            let rz_next = dots(&k.r, &k.z, len);
            // Fletcher-Reeves form of beta, applied at the top of the next iteration.
            beta = lanes(|l| rz_next[l] / rz[l]);
            rz = rz_next;
        }
        if !active.contains(&true) {
            return Ok(self.max_iterations);
        }
        // Report the worst unfinished lane's true residual.
        let r2 = hierarchy.true_residual(&rhs, |q| k.x[q], None);
        let residual = (0..LANES)
            .filter(|&l| active[l])
            .map(|l| relative(r2[l], b2[l]))
            .fold(0.0, f64::max);
        Err(SolveError::NotConverged {
            residual,
            tolerance: self.tolerance,
            rounds: self.max_iterations,
        })
    }
}

/// Each row: negative round-off to zero, then divided by its sum (see the module docs).
fn project_rows(table: &mut [f64], n: usize) {
    for row in table.chunks_exact_mut(n) {
        // (`if w < 0`, not `max`: a NaN must stay NaN for the residual check to see it.)
        row.iter_mut().filter(|w| **w < 0.0).for_each(|w| *w = 0.0);
        let sum: f64 = row.iter().sum();
        if sum > 0.0 {
            row.iter_mut().for_each(|w| *w /= sum);
        }
    }
}

/// `||B - A X||_F / ||B||_F` of the final table (rows of `n`), read from the table itself.
fn table_residual(hierarchy: &Hierarchy, system: &Laplacian, table: &[f64], n: usize) -> f64 {
    let count = hierarchy.levels[0].len();
    let (mut r2, mut b2) = (0.0, 0.0);
    let all: Vec<usize> = (0..n).collect();
    for columns in all.chunks(LANES) {
        let rhs = rhs_lanes(system, columns);
        b2 += rhs
            .iter()
            .flat_map(|(_, b)| b.iter())
            .map(|b| b * b)
            .sum::<f64>();
        let x = |q: usize| -> Lanes {
            lanes(|k| match columns.get(k) {
                Some(&c) if q < count => table[q * n + c],
                _ => 0.0,
            })
        };
        r2 += hierarchy.true_residual(&rhs, x, None).iter().sum::<f64>();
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
