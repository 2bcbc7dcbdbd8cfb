//! The memory-lean real solver: geometric multigrid V-cycles on the cut-cell Laplacian of
//! [`crate::solve::laplacian`], four cage vertices per pass, in mixed precision, until each vertex's true
//! residual meets the tolerance.
//!
//! # Why it exists beside the Cholesky solver
//! A sparse Cholesky factor of a 2D grid Laplacian holds O(N log N) entries: at 1024 x 1024 cells
//! it is 404 MiB for 60 MiB of weights. This solver keeps little beyond the weights themselves:
//! it solves in the weights table ([`crate::coordinates::table`]), stores no matrix for the finest grid, and
//! adds the coarser levels' stencils and their scratch vectors: 1.4x the weights in all at that
//! size (`docs/benchmarks.md`). [`crate::bind`] uses it from [`MULTIGRID_FROM_NODES`] grid nodes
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
//! solution that residual belongs to. The three derived vertices then follow from the solved
//! ones; the residual of the whole table is measured, and if the derived vertices carry it over
//! the tolerance (they add up every solved vertex's error, which rows next to the boundary, with
//! diagonals up to a billion times the others', magnify), they are solved as well. The table is
//! the solution as solved: the reported residual is that of the weights in use, and the shared
//! finish ([`GridSolve::finish`]) refuses one above the tolerance. Non-negativity and the sum of
//! one, which the exact discrete weights have and the iterates have to within the solve's error,
//! are made exact by the look-up ([`HarmonicCoordinates`]).

mod coarse;
mod cycle;
mod derived;
mod finest;
mod lanes;

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use coarse::number_by_color;
use cycle::{Hierarchy, LevelWork};
use derived::{derive_three, wide_triangle};
use finest::{Fine, Finest, Rhs};
use lanes::{Lanes, lanes};

use super::cost::multigrid_bytes;
use super::laplacian::{Laplacian, relative};
use super::{GridSolve, SolveReport, Solver, SolverKind};
use crate::cage::Cage;
use crate::coordinates::harmonic::HarmonicCoordinates;
use crate::coordinates::table::{LANES, WeightTable};
use crate::error::SolveError;
use crate::grid::labels::Label;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid};
use crate::progress::{Progress, SOLVED};

/// Grids with at least this many nodes are solved by multigrid in [`crate::bind`]; smaller ones
/// by the Cholesky solver (measured crossover on the 2-core reference machine: README).
pub const MULTIGRID_FROM_NODES: usize = 400 * 400;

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

impl Solver for MultigridSolver {
    type Field = HarmonicCoordinates;

    /// Moves `progress` as blocks of vertices are solved.
    fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(HarmonicCoordinates, SolveReport), SolveError> {
        let threads = self.threads;
        let solve = GridSolve::start(
            SolverKind::Multigrid,
            cage,
            grid,
            self.tolerance,
            &|size| multigrid_bytes(size, threads),
            self.memory_budget,
        )?;
        let labels = &solve.labels;
        let (ids, _, colors) = number_by_color(
            grid.nodes_x(),
            grid.nodes_y(),
            2,
            |i, j| labels.node(i, j) == Label::Interior,
            |i, j| (i + j) & 1,
        );
        let count = colors.last().map_or(0, |c| c.end);
        solve.check_unknowns(count)?;
        progress.check()?;
        progress.set(0.05 * SOLVED);
        let mut system = Laplacian::assemble(cage, grid, labels, &ids, count);
        let colors = [colors[0].clone(), colors[1].clone()];
        let finest = Finest::new(grid, ids, colors, &mut system);
        // The stencils now live in the hierarchy (the neighbour lists as the cut bits).
        system.neighbours = Vec::new();
        let hierarchy = Hierarchy::new(finest)?;
        progress.check()?;
        progress.set(0.15 * SOLVED);

        // The solved vertices are stored first, in blocks of lanes, so each block is solved in
        // the table itself; the derived ones last.
        let derived = wide_triangle(cage);
        let solved: Vec<usize> = (0..cage.len()).filter(|c| !derived.contains(c)).collect();
        let order = solved.iter().chain(&derived).copied().collect();
        let rows = HarmonicCoordinates::table_rows(labels, count);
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
            derive_three(row, position(u), derived, cage)
        });
        let mut residual = table_residual(&hierarchy, &system, &table);
        if !solve.converged(residual) {
            // The derived columns carry every solved column's error; where that adds up past the
            // tolerance (many vertices, or the boundary nodes' own tiny departure from linear
            // precision), solve them too.
            let again = self.solve_apart(&ctx, &derived, &mut table, progress)?;
            rounds = rounds.max(again);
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
        let report = solve.finish(count, rounds, residual, factor_bytes)?;
        progress.set(0.95 * SOLVED);
        let field = HarmonicCoordinates::from_table(cage.clone(), solve.labels, &ids, table, count);
        progress.set(SOLVED);
        Ok((field, report))
    }
}

impl MultigridSolver {
    /// Solves the table's solved vertices (its first `ctx.solved` columns) block by block on
    /// `self.threads` threads, each block in place; moves `progress` across `share` (of
    /// `SOLVED`). Returns the most cycles any block took.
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
                match self.solve_block(ctx.hierarchy, &rhs, target, x, &mut work, progress) {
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
        progress: &Progress,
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
            progress,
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
        progress: &Progress,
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
            progress.check()?;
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
