//! The graded solver: linear finite elements on a constrained Delaunay mesh graded toward the
//! cage's corners ([`crate::mesh`]), one sparse Cholesky factorisation for every cage vertex.
//!
//! # Why
//! Every character cage has reflex corners (crotch, armpits, neck), where harmonic coordinates
//! are not smooth. On a uniform grid the error there is first order and depends on how the grid
//! happens to fall on the corner, so a finer grid can give a worse rig. The graded mesh puts its
//! resolution at the corners, and its error falls steadily with the resolution setting
//! (`docs/benchmarks.md`, *Convergence*). What makes the grid solve right carries over: boundary
//! values exactly linear along every edge (the edges' points carry them), a Delaunay mesh's
//! M-matrix (non-negative weights that sum to one), exact linear precision (linear functions are
//! harmonic and linear elements hold them), and the same budget, progress and cancellation.

use faer::Mat;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

use super::Sized;
use super::cost::{SolveSize, graded_bytes};
use super::factor::Factor;
use super::{SolveReport, Solver, SolverKind, check_tolerance};
use crate::cage::Cage;
use crate::coordinates::graded::GradedCoordinates;
use crate::error::SolveError;
use crate::grid::{DEFAULT_MEMORY_BUDGET, Grid, NONE};
use crate::mesh::sizing::Sizing;
use crate::mesh::{GradedMesh, MeshPoints};
use crate::progress::{Progress, SOLVED};

/// Linear finite elements on a graded mesh, sized by the grid's cell far from the corners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GradedSolver {
    /// Required relative residual `||B - A X||_F / ||B||_F`.
    pub tolerance: f64,
    /// At most this many refinement steps after the first solve.
    pub max_refinements: usize,
    /// Refuse meshes whose solve would need more bytes than this.
    pub memory_budget: u64,
}

impl Default for GradedSolver {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_refinements: 3,
            memory_budget: DEFAULT_MEMORY_BUDGET,
        }
    }
}

/// Places the mesh's points for `cage` at `grid`'s far size and prices the solve on them; the
/// placing stops where the next point's cost would pass the budget (so refusing costs no more
/// than the budget, and little time). The solver and the estimate both call this, so they
/// refuse alike.
pub(crate) fn size_graded<E>(
    cage: &Cage,
    grid: &Grid,
    budget: u64,
    check: &dyn Fn() -> Result<(), E>,
) -> Result<Sized<MeshPoints>, E> {
    let vertices = cage.len();
    let cost = |boundary: usize, interior: usize| {
        graded_bytes(SolveSize {
            nodes: boundary + interior,
            unknowns: interior,
            vertices,
        })
    };
    let budget = u128::from(budget);
    // The most points that fit on the boundary alone, and then inside: the cost grows with
    // both, so a binary search finds each.
    let most = |fits: &dyn Fn(usize) -> bool| {
        let (mut lo, mut hi) = (0usize, u32::MAX as usize / 2);
        if !fits(lo) {
            return None;
        }
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if fits(mid) { lo = mid } else { hi = mid }
        }
        Some(lo)
    };
    let boundary_limit = most(&|b| cost(b, 0) <= budget).unwrap_or(0);
    let room = |b: usize| most(&|i| cost(b, i) <= budget).unwrap_or(0);
    let sizing = Sizing::new(cage, grid.spacing);
    Ok(
        match MeshPoints::place(cage, &sizing, boundary_limit, &room, check)? {
            Ok(points) => {
                let size = SolveSize {
                    nodes: points.len(),
                    unknowns: points.interior(),
                    vertices,
                };
                Sized {
                    prepared: Some(points),
                    size,
                    bytes: graded_bytes(size),
                }
            }
            Err(stopped) => {
                let size = SolveSize {
                    nodes: stopped.boundary + stopped.interior,
                    unknowns: stopped.interior,
                    vertices,
                };
                Sized {
                    prepared: None,
                    size,
                    bytes: graded_bytes(size),
                }
            }
        },
    )
}

impl GradedSolver {
    /// A solver with the given relative-residual tolerance.
    pub fn with_tolerance(tolerance: f64) -> Self {
        Self {
            tolerance,
            ..Self::default()
        }
    }
}

impl Solver for GradedSolver {
    type Field = GradedCoordinates;

    /// Sizes the mesh by `grid.spacing` (the grid's cells are the largest triangles' size; its
    /// nodes are not used). Moves `progress` through the stages (mesh, assembly, factorisation,
    /// solves); the factorisation is one call into faer.
    fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        progress: &Progress,
    ) -> Result<(GradedCoordinates, SolveReport), SolveError> {
        check_tolerance(self.tolerance)?;
        let started = web_time::Instant::now();
        let n = cage.len();
        let cells = (grid.cells_x, grid.cells_y);
        let (points, _) = size_graded(cage, grid, self.memory_budget, &|| progress.check())?
            .within(cells, self.memory_budget)?;
        let mesh = GradedMesh::new(points, progress)?;
        progress.check()?;
        progress.set(0.3 * SOLVED);

        let edges: Vec<(usize, usize, f64)> = mesh.edge_weights().collect();
        let ids = number_unknowns(&mesh);
        let count = ids.iter().filter(|id| **id != NONE).count();
        if count == 0 {
            return Err(SolveError::NoInteriorNodes {
                spacing: grid.spacing,
            });
        }
        let system = System::assemble(&mesh, &edges, &ids, count, n);
        progress.check()?;
        progress.set(0.4 * SOLVED);
        let llt = Factor::reordered(&system.upper()?)?;
        progress.check()?;
        progress.set(0.7 * SOLVED);
        let factor_bytes = llt.bytes();
        let mut x = system.rhs.clone();
        llt.solve_in_place(x.as_mut());
        let mut rounds = 1;
        let mut residual = system.residual_norm(&x);
        let converged = |r: f64| r <= self.tolerance;
        while !converged(residual) && rounds <= self.max_refinements {
            progress.check()?;
            let mut r = system.residual(&x);
            llt.solve_in_place(r.as_mut());
            x += &r;
            rounds += 1;
            residual = system.residual_norm(&x);
        }
        if !converged(residual) {
            return Err(SolveError::NotConverged {
                residual,
                tolerance: self.tolerance,
                rounds,
            });
        }
        drop((llt, system));
        progress.set(0.85 * SOLVED);
        let field = GradedCoordinates::new(cage.clone(), mesh, &ids, &x)?;
        let report = SolveReport {
            solver: SolverKind::Graded,
            cells: (grid.cells_x, grid.cells_y),
            interior: count,
            rounds,
            residual,
            seconds: started.elapsed().as_secs_f64(),
            factor_bytes,
        };
        progress.set(SOLVED);
        Ok((field, report))
    }
}

/// Per mesh vertex, its unknown's number ([`NONE`] on the boundary), in the mesh's order: the
/// factorisation orders them its own way.
fn number_unknowns(mesh: &GradedMesh) -> Vec<u32> {
    let mut next = 0;
    (0..mesh.vertex_count())
        .map(|v| match mesh.on_boundary(v) {
            Some(_) => NONE,
            None => {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// The stiffness matrix on the unknowns and the right-hand sides the boundary values make.
struct System {
    /// Per unknown: its diagonal.
    diag: Vec<f64>,
    /// Couplings between two unknowns `(p, q, w)`, each once: row `p` gets `-w x_q`.
    couplings: Vec<(u32, u32, f64)>,
    /// One column per cage vertex.
    rhs: Mat<f64>,
}

impl System {
    fn assemble(
        mesh: &GradedMesh,
        edges: &[(usize, usize, f64)],
        ids: &[u32],
        count: usize,
        n: usize,
    ) -> Self {
        let mut diag = vec![0.0; count];
        let mut couplings = Vec::new();
        let mut rhs = Mat::<f64>::zeros(count, n);
        for &(a, b, w) in edges {
            let (ia, ib) = (ids[a], ids[b]);
            if ia != NONE {
                diag[ia as usize] += w;
            }
            if ib != NONE {
                diag[ib as usize] += w;
            }
            match (ia != NONE, ib != NONE) {
                (true, true) => couplings.push((ia, ib, w)),
                (true, false) => add_boundary(&mut rhs, ia as usize, mesh.on_boundary(b), w, n),
                (false, true) => add_boundary(&mut rhs, ib as usize, mesh.on_boundary(a), w, n),
                (false, false) => {}
            }
        }
        Self {
            diag,
            couplings,
            rhs,
        }
    }

    /// The matrix's upper triangle in faer's format, built column by column (each coupling in
    /// the column of its larger index, rows ascending, the diagonal last) rather than from
    /// triplets, which faer would sort.
    fn upper(&self) -> Result<SparseColMat<usize, f64>, SolveError> {
        let count = self.diag.len();
        let mut col_ptr = vec![0usize; count + 1];
        for &(p, q, _) in &self.couplings {
            col_ptr[p.max(q) as usize + 1] += 1;
        }
        for c in 0..count {
            // One more per column: the diagonal.
            col_ptr[c + 1] += col_ptr[c] + 1;
        }
        let mut fill: Vec<usize> = col_ptr[..count].to_vec();
        let mut entries = vec![(0usize, 0.0); col_ptr[count]];
        for &(p, q, w) in &self.couplings {
            let (row, col) = (p.min(q) as usize, p.max(q) as usize);
            entries[fill[col]] = (row, -w);
            fill[col] += 1;
        }
        for (c, d) in self.diag.iter().enumerate() {
            let column = &mut entries[col_ptr[c]..col_ptr[c + 1]];
            let last = column.len() - 1;
            column[last] = (c, *d);
            column[..last].sort_unstable_by_key(|(row, _)| *row);
        }
        let (rows, values): (Vec<usize>, Vec<f64>) = entries.into_iter().unzip();
        let symbolic = SymbolicSparseColMat::new_checked(count, count, col_ptr, None, rows);
        Ok(SparseColMat::new(symbolic, values))
    }

    /// `B - A X`, column `c` into `out`.
    fn residual_column(&self, x: &Mat<f64>, c: usize, out: &mut [f64]) {
        let column = |m: faer::ColRef<'_, f64>| -> Vec<f64> { m.iter().copied().collect() };
        let xs = column(x.col(c));
        out.copy_from_slice(&column(self.rhs.col(c)));
        for (p, d) in self.diag.iter().enumerate() {
            out[p] -= d * xs[p];
        }
        for &(p, q, w) in &self.couplings {
            out[p as usize] += w * xs[q as usize];
            out[q as usize] += w * xs[p as usize];
        }
    }

    /// `B - A X`.
    fn residual(&self, x: &Mat<f64>) -> Mat<f64> {
        let mut r = Mat::<f64>::zeros(self.rhs.nrows(), self.rhs.ncols());
        let mut column = vec![0.0; self.rhs.nrows()];
        for c in 0..x.ncols() {
            self.residual_column(x, c, &mut column);
            for (p, v) in column.iter().enumerate() {
                r[(p, c)] = *v;
            }
        }
        r
    }

    /// `||B - A X||_F / ||B||_F`, a column at a time (no residual matrix).
    fn residual_norm(&self, x: &Mat<f64>) -> f64 {
        let b = self.rhs.norm_l2();
        let mut column = vec![0.0; self.rhs.nrows()];
        let mut sum = 0.0;
        for c in 0..x.ncols() {
            self.residual_column(x, c, &mut column);
            sum += column.iter().map(|v| v * v).sum::<f64>();
        }
        let r = sum.sqrt();
        if b == 0.0 { r } else { r / b }
    }
}

/// Adds the contribution of a boundary neighbour at `(edge, t)` through weight `w` to row `row`.
fn add_boundary(rhs: &mut Mat<f64>, row: usize, at: Option<(usize, f64)>, w: f64, n: usize) {
    if let Some((edge, t)) = at {
        rhs[(row, edge)] += w * (1.0 - t);
        rhs[(row, (edge + 1) % n)] += w * t;
    }
}
