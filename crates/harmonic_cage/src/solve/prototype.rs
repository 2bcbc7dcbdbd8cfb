//! The student prototype's algorithm, reproduced exactly as a baseline (see
//! `assets/seed-cases/README.md`): cell-centred values, boundary cells found by sampling each edge
//! at 50 points, exterior found by flood fill from the four grid corners, in-place Gauss-Seidel
//! rounds stopped when the largest per-cell mean change falls below the threshold, and look-up by
//! the cell a point falls in.
//!
//! It is here to be measured against, not used: its stopping rule measures stagnation (the residual
//! is reported beside it), its boundary values are only O(h) accurate, and its look-up is
//! piecewise constant.

use web_time::Instant;

use glam::DVec2;

use super::{SolveReport, Solver, SolverKind, check_tolerance};
use crate::cage::Cage;
use crate::coordinates::Coordinates;
use crate::error::{LookupError, SolveError};
use crate::grid::Grid;
use crate::grid::labels::Label;
use crate::progress::Progress;

/// Boundary samples per edge, as in the prototype.
const SAMPLES_PER_EDGE: usize = 50;

/// The prototype's Gauss-Seidel solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrototypeSolver {
    /// Stop when the round's largest cell change is below this.
    pub threshold: f64,
    /// Give up after this many rounds (the prototype had no limit).
    pub max_rounds: usize,
}

impl PrototypeSolver {
    /// The prototype with threshold `t` and a generous round limit.
    pub fn new(threshold: f64) -> Self {
        Self {
            threshold,
            max_rounds: 10_000_000,
        }
    }
}

/// The prototype's result: one coordinate vector per cell, rows from the top.
#[derive(Debug, Clone)]
pub struct PrototypeField {
    cage: Cage,
    grid: Grid,
    /// Cell labels, rows from the top (row 0 is the top row, as in the prototype).
    labels: Vec<Label>,
    /// `rows * cols * n` values, row-major, rows from the top.
    values: Vec<f64>,
}

impl PrototypeField {
    /// Cell `(row, col)`'s label, rows counted from the top.
    pub fn label(&self, row: usize, col: usize) -> Label {
        self.labels[row * self.grid.cells_x as usize + col]
    }

    /// Cell `(row, col)`'s coordinates, rows counted from the top.
    pub fn cell_values(&self, row: usize, col: usize) -> &[f64] {
        let n = self.cage.len();
        let k = row * self.grid.cells_x as usize + col;
        &self.values[k * n..(k + 1) * n]
    }

    /// The cell `(row, col)` a point falls in, the prototype's way, or `None` outside the grid.
    pub fn cell_of_point(&self, p: DVec2) -> Option<(usize, usize)> {
        cell_of_point(&self.grid, p)
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
}

fn cell_of_point(grid: &Grid, p: DVec2) -> Option<(usize, usize)> {
    let top = grid.origin.y + grid.spacing * grid.cells_y as f64;
    let row = ((top - p.y) / grid.spacing).floor();
    let col = ((p.x - grid.origin.x) / grid.spacing).floor();
    let inside = row >= 0.0 && col >= 0.0 && row < grid.cells_y as f64 && col < grid.cells_x as f64;
    inside.then_some((row as usize, col as usize))
}

impl Coordinates for PrototypeField {
    fn cage(&self) -> &Cage {
        &self.cage
    }

    /// The prototype's step 7: the coordinates of the cell the point falls in. Where the prototype
    /// silently used zeros (an exterior cell), this reports [`LookupError::NoValueHere`].
    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError> {
        match self.cell_of_point(p) {
            Some((row, col)) if self.label(row, col) != Label::Exterior => {
                out.copy_from_slice(self.cell_values(row, col));
                Ok(())
            }
            _ => Err(LookupError::NoValueHere { point: p }),
        }
    }
}

impl Solver for PrototypeSolver {
    type Field = PrototypeField;

    /// The prototype reports no progress: it is a baseline for the benchmark, not for a game.
    fn solve_with_progress(
        &self,
        cage: &Cage,
        grid: &Grid,
        _progress: &Progress,
    ) -> Result<(PrototypeField, SolveReport), SolveError> {
        check_tolerance(self.threshold)?;
        grid.check_covers(cage)?;
        let started = Instant::now();
        let n = cage.len();
        let (rows, cols) = (grid.cells_y as usize, grid.cells_x as usize);
        let mut labels: Vec<Option<Label>> = vec![None; rows * cols];
        let mut values = vec![0.0; rows * cols * n];
        let cell = |p: DVec2| cell_of_point(grid, p).map(|(r, c)| r * cols + c);

        // Steps 1-3: vertices, then 50 samples per edge; the first writer of a cell wins.
        for (i, v) in cage.vertices().iter().enumerate() {
            if let Some(k) = cell(*v).filter(|&k| labels[k].is_none()) {
                labels[k] = Some(Label::Boundary);
                values[k * n + i] = 1.0;
            }
        }
        for (a, ca, cb) in cage.edges() {
            let b = (a + 1) % n;
            for j in 0..SAMPLES_PER_EDGE {
                let alpha = j as f64 / SAMPLES_PER_EDGE as f64;
                let p = alpha * ca + (1.0 - alpha) * cb;
                if let Some(k) = cell(p).filter(|&k| labels[k].is_none()) {
                    labels[k] = Some(Label::Boundary);
                    values[k * n + a] = alpha;
                    values[k * n + b] = 1.0 - alpha;
                }
            }
        }

        // Step 4: flood fill from the four corners, with an explicit stack.
        let mut stack: Vec<usize> = vec![0, cols - 1, (rows - 1) * cols, rows * cols - 1];
        while let Some(k) = stack.pop() {
            if labels[k].is_some() {
                continue;
            }
            labels[k] = Some(Label::Exterior);
            let (r, c) = (k / cols, k % cols);
            if r > 0 {
                stack.push(k - cols);
            }
            if r + 1 < rows {
                stack.push(k + cols);
            }
            if c > 0 {
                stack.push(k - 1);
            }
            if c + 1 < cols {
                stack.push(k + 1);
            }
        }
        // Untyped cells become interior; one on the grid's border (possible only when boundary
        // cells wall it off from the corners) has no four neighbours, so it is exterior instead of
        // an out-of-bounds read.
        let on_border = |k: usize| {
            let (r, c) = (k / cols, k % cols);
            r == 0 || r == rows - 1 || c == 0 || c == cols - 1
        };
        let labels: Vec<Label> = (0..rows * cols)
            .map(|k| match labels[k] {
                Some(label) => label,
                None if on_border(k) => Label::Exterior,
                None => Label::Interior,
            })
            .collect();
        let interior: Vec<usize> = (0..rows * cols)
            .filter(|&k| labels[k] == Label::Interior)
            .collect();

        // Steps 5-6: in-place rounds in row-major order.
        let mut rounds = 0;
        loop {
            let mut round_change: f64 = 0.0;
            for &k in &interior {
                let neighbours = [k - cols, k + cols, k - 1, k + 1];
                let mut change = 0.0;
                for i in 0..n {
                    let sum: f64 = neighbours.iter().map(|&q| values[q * n + i]).sum();
                    let new = 0.25 * sum;
                    change += (new - values[k * n + i]).abs();
                    values[k * n + i] = new;
                }
                round_change = round_change.max(change / n as f64);
            }
            rounds += 1;
            if round_change < self.threshold {
                break;
            }
            if rounds >= self.max_rounds {
                return Err(SolveError::NotConverged {
                    residual: round_change,
                    tolerance: self.threshold,
                    rounds,
                });
            }
        }
        let seconds = started.elapsed().as_secs_f64();
        let residual = residual(&values, &interior, cols, n);
        let field = PrototypeField {
            cage: cage.clone(),
            grid: *grid,
            labels,
            values,
        };
        let report = SolveReport {
            solver: SolverKind::Prototype,
            cells: (grid.cells_x, grid.cells_y),
            interior: interior.len(),
            rounds,
            residual,
            seconds,
            factor_bytes: 0,
        };
        Ok((field, report))
    }
}

/// Relative residual of the prototype's own discrete system (interior value = mean of neighbours).
fn residual(values: &[f64], interior: &[usize], cols: usize, n: usize) -> f64 {
    let (mut r2, mut b2) = (0.0, 0.0);
    let is_interior = {
        let mut mask = vec![false; values.len() / n];
        for &k in interior {
            mask[k] = true;
        }
        mask
    };
    for &k in interior {
        for i in 0..n {
            let mut r = -4.0 * values[k * n + i];
            let mut b = 0.0;
            for q in [k - cols, k + cols, k - 1, k + 1] {
                r += values[q * n + i];
                if !is_interior[q] {
                    b += values[q * n + i];
                }
            }
            r2 += r * r;
            b2 += b * b;
        }
    }
    if b2 > 0.0 {
        (r2 / b2).sqrt()
    } else {
        r2.sqrt()
    }
}
