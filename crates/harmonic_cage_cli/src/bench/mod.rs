//! `harmonic-cage bench`: reruns the prototype's table beside the real solvers, then scales the
//! real solvers (Cholesky; multigrid on one and on two threads) from 64 x 64 to 2048 x 2048 on
//! the human cage.

use std::error::Error;
use std::io::{Write, stdout};

use glam::DVec2;
use harmonic_cage::{
    Cage, CholeskySolver, Coordinates, Grid, HarmonicCoordinates, Label, MultigridSolver, Outside,
    PrototypeField, PrototypeSolver, SolveReport, Solver, human_bytes,
};
use serde::{Deserialize, Serialize};

use crate::alloc::measure_peak;

mod convergence;
mod estimates;
mod frame;
mod trace;

use convergence::{convergence_table, rebind_table};
pub use estimates::estimates_table;
use frame::{containment_table, deform_table, truncation_table, validation_table};
pub use trace::trace_table;

/// The most the quick bench's estimates table sweeps to.
const QUICK_BUDGET: u64 = 32 << 20;

/// The prototype's three benchmark cases, embedded so the bench runs from any directory.
const SEED_CASES: [(&str, &str); 3] = [
    (
        "seed_human_s6",
        include_str!("../../../../assets/seed-cases/seed_human_s6.json"),
    ),
    (
        "seed_square_s10",
        include_str!("../../../../assets/seed-cases/seed_square_s10.json"),
    ),
    (
        "seed_square_s12",
        include_str!("../../../../assets/seed-cases/seed_square_s12.json"),
    ),
];

#[derive(Deserialize)]
struct SeedCase {
    cage: Vec<[f64; 2]>,
    grid: SeedGrid,
}

#[derive(Deserialize)]
struct SeedGrid {
    cells_per_side: u32,
    spacing: f64,
    top_left: [f64; 2],
}

/// One line of output.
#[derive(Serialize)]
struct Row {
    case: String,
    solver: &'static str,
    threads: usize,
    cells_per_side: u32,
    tolerance: f64,
    interior: usize,
    rounds: usize,
    seconds: f64,
    residual: f64,
    max_error: f64,
    peak_bytes: usize,
}

impl Row {
    fn new(
        case: &str,
        tolerance: f64,
        report: &SolveReport,
        max_error: f64,
        peak_bytes: usize,
    ) -> Self {
        Self {
            case: case.to_string(),
            solver: report.solver.name(),
            threads: 1,
            cells_per_side: report.cells.0.max(report.cells.1),
            tolerance,
            interior: report.interior,
            rounds: report.rounds,
            seconds: report.seconds,
            residual: report.residual,
            max_error,
            peak_bytes,
        }
    }

    fn threads(self, threads: usize) -> Self {
        Self { threads, ..self }
    }
}

/// How the tables are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Markdown tables, nothing else.
    Tables,
    /// One JSON object per row.
    Json,
    /// A whole document: a preamble naming the machine and the command, a caption under each
    /// heading (`docs/benchmarks.md` is this output).
    Markdown,
}

impl Format {
    fn json(self) -> bool {
        self == Format::Json
    }

    /// A table's heading, and in a document its caption.
    fn heading(self, title: &str, caption: &str) -> Result<(), Box<dyn Error>> {
        match self {
            Format::Json => {}
            Format::Tables => writeln!(stdout(), "\n## {title}\n")?,
            Format::Markdown => writeln!(stdout(), "\n## {title}\n\n{caption}\n")?,
        }
        Ok(())
    }
}

/// The document's opening: what wrote it, on what machine.
fn preamble(quick: bool) -> Result<(), Box<dyn Error>> {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "an unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let command = if quick {
        "bench --quick --markdown"
    } else {
        "bench --markdown"
    };
    writeln!(
        stdout(),
        "# Benchmarks\n\n\
         Written by `cargo run --release --locked -p harmonic_cage_cli -- {command} > docs/benchmarks.md` \
         on {cores} cores of {cpu} ({os}, {arch}). Seconds are wall-clock, the fastest of several \
         runs for short solves; peak memory is counted by the tool's allocator from the level \
         before each solve. One thread unless a table says otherwise.",
        os = std::env::consts::OS,
        arch = std::env::consts::ARCH,
    )?;
    Ok(())
}

struct Printer {
    format: Format,
}

impl Printer {
    fn header(&self, title: &str, caption: &str) -> Result<(), Box<dyn Error>> {
        if !self.format.json() {
            self.format.heading(title, caption)?;
            writeln!(
                stdout(),
                "| case | solver | threads | cells | tolerance | interior | rounds | seconds | residual | max error | peak memory |"
            )?;
            writeln!(stdout(), "|---|---|---|---|---|---|---|---|---|---|---|")?;
        }
        Ok(())
    }

    fn row(&self, row: &Row) -> Result<(), Box<dyn Error>> {
        if self.format.json() {
            writeln!(stdout(), "{}", serde_json::to_string(row)?)?;
        } else {
            writeln!(
                stdout(),
                "| {} | {} | {} | {} | {:.0e} | {} | {} | {} | {:.1e} | {:.1e} | {} |",
                row.case,
                row.solver,
                row.threads,
                row.cells_per_side,
                row.tolerance,
                row.interior,
                row.rounds,
                seconds_text(row.seconds),
                row.residual,
                row.max_error,
                human_bytes(row.peak_bytes as u128)
            )?;
        }
        Ok(())
    }
}

fn seconds_text(s: f64) -> String {
    if s < 1e-3 {
        format!("{:.0} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

/// A timed solve of the real solvers: the field, the fastest report, the peak bytes.
type SolveResult = Result<(HarmonicCoordinates, SolveReport, usize), Box<dyn Error>>;

/// Runs a solve several times (for short ones) and keeps the fastest report, with the peak memory
/// of one run.
fn timed<S: Solver>(
    solver: &S,
    cage: &Cage,
    grid: &Grid,
) -> Result<(S::Field, SolveReport, usize), Box<dyn Error>> {
    let (result, peak) = measure_peak(|| solver.solve(cage, grid));
    let (field, mut report) = result?;
    let mut best = report.seconds;
    let mut spent = report.seconds;
    let mut repeats = 0;
    while spent < 0.5 && repeats < 50 {
        let (_, again) = solver.solve(cage, grid)?;
        best = best.min(again.seconds);
        spent += again.seconds;
        repeats += 1;
    }
    report.seconds = best;
    Ok((field, report, peak))
}

/// Largest difference between two prototype fields over interior cells.
fn prototype_error(a: &PrototypeField, b: &PrototypeField, rows: usize, cols: usize) -> f64 {
    let mut worst: f64 = 0.0;
    for r in 0..rows {
        for c in 0..cols {
            if a.label(r, c) == Label::Interior {
                for (x, y) in a.cell_values(r, c).iter().zip(b.cell_values(r, c)) {
                    worst = worst.max((x - y).abs());
                }
            }
        }
    }
    worst
}

/// Largest difference between two solutions on the same grid, over valued nodes.
fn node_error(a: &HarmonicCoordinates, b: &HarmonicCoordinates) -> f64 {
    let grid = a.grid();
    let mut worst: f64 = 0.0;
    for j in 0..grid.nodes_y() {
        for i in 0..grid.nodes_x() {
            if let (Some(x), Some(y)) = (a.node_weights(i, j), b.node_weights(i, j)) {
                for (x, y) in x.iter().zip(y) {
                    worst = worst.max((x - y).abs());
                }
            }
        }
    }
    worst
}

/// Largest difference of the looked-up weights at `points`.
fn lookup_error(
    a: &HarmonicCoordinates,
    b: &HarmonicCoordinates,
    points: &[DVec2],
) -> Result<f64, Box<dyn Error>> {
    let mut worst: f64 = 0.0;
    for p in points {
        let (x, y) = (
            a.coordinates(*p, Outside::Error)?,
            b.coordinates(*p, Outside::Error)?,
        );
        for (x, y) in x.iter().zip(&y) {
            worst = worst.max((x - y).abs());
        }
    }
    Ok(worst)
}

pub fn run(format: Format, quick: bool, budget: u64) -> Result<(), Box<dyn Error>> {
    if format == Format::Markdown {
        preamble(quick)?;
    }
    let out = Printer { format };
    out.header(
        "The prototype's table, rerun, beside the real solvers on the same grids",
        "The student prototype's three cases (`assets/seed-cases/`) on its own grids: its \
         Gauss-Seidel (interior cells and rounds as it published them), then the two real solvers \
         (interior nodes). *max error*: the largest difference from a converged solve of the same \
         discrete system on the same grid.",
    )?;
    for (name, text) in SEED_CASES {
        let case: SeedCase = serde_json::from_str(text)?;
        let cage = Cage::new(case.cage.iter().map(|p| DVec2::from(*p)))?;
        let n = case.grid.cells_per_side;
        let grid = Grid::from_top_left(DVec2::from(case.grid.top_left), case.grid.spacing, n, n)?;
        let (converged, _) = PrototypeSolver::new(1e-15).solve(&cage, &grid)?;
        for t in [1e-5, 1e-10] {
            let (field, report, peak) = timed(&PrototypeSolver::new(t), &cage, &grid)?;
            let error = prototype_error(&field, &converged, n as usize, n as usize);
            out.row(&Row::new(name, t, &report, error, peak))?;
        }
        let (reference, _) = CholeskySolver::with_tolerance(1e-15).solve(&cage, &grid)?;
        // Both real solvers, each against the same converged reference.
        let real_solvers: [&dyn Fn(f64) -> SolveResult; 2] = [
            &|t| timed(&CholeskySolver::with_tolerance(t), &cage, &grid),
            &|t| timed(&MultigridSolver::with_tolerance(t), &cage, &grid),
        ];
        for solve in real_solvers {
            for t in [1e-5, 1e-10] {
                let (field, report, peak) = solve(t)?;
                let error = node_error(&field, &reference);
                out.row(&Row::new(name, t, &report, error, peak))?;
            }
        }
    }

    out.header(
        "Scaling on the 19-vertex human cage",
        "*max error*: the largest difference of looked-up weights at 500 points from the finest \
         solve. It is dominated by the cage's reflex corners, where harmonic coordinates are not \
         smooth; on a convex cage the measured order is 2 (`crates/harmonic_cage/tests/it/convergence.rs`).",
    )?;
    let human: SeedCase = serde_json::from_str(SEED_CASES[0].1)?;
    let cage = Cage::new(human.cage.iter().map(|p| DVec2::from(*p)))?;
    let sizes: &[u32] = if quick {
        &[64, 128, 256, 512]
    } else {
        &[64, 128, 256, 512, 1024, 2048]
    };
    let points = sample_points(&cage, 500);
    let tolerance = 1e-8;
    // The prototype's framing, refined: the same square around the cage.
    let grid_of =
        |cells: u32| Grid::from_top_left(DVec2::new(-8.0, 8.0), 16.0 / cells as f64, cells, cells);
    // The scaling rows go past what a game's bind may take (the 1 GiB default budget): the
    // direct solve at 2048 cells is 1.7 GiB. The bench is run on a developer's machine.
    const BENCH_BUDGET: u64 = 8 << 30;
    let mut solved = Vec::new();
    for &cells in sizes {
        let direct = CholeskySolver {
            memory_budget: BENCH_BUDGET,
            ..CholeskySolver::with_tolerance(tolerance)
        };
        let (field, report, peak) = timed(&direct, &cage, &grid_of(cells)?)?;
        solved.push((field, report, peak));
    }
    let finest = &solved.last().ok_or("no sizes")?.0;
    for (field, report, peak) in &solved {
        let error = lookup_error(field, finest, &points)?;
        out.row(&Row::new("human", tolerance, report, error, *peak))?;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for threads in [1, 2].into_iter().filter(|&t| t <= cores.max(1)) {
        for &cells in sizes {
            let solver = MultigridSolver {
                threads,
                memory_budget: BENCH_BUDGET,
                ..MultigridSolver::with_tolerance(tolerance)
            };
            let (field, report, peak) = timed(&solver, &cage, &grid_of(cells)?)?;
            let error = lookup_error(&field, finest, &points)?;
            out.row(&Row::new("human", tolerance, &report, error, peak).threads(threads))?;
        }
    }
    convergence_table(format, quick)?;
    rebind_table(format)?;
    deform_table(format)?;
    truncation_table(format)?;
    containment_table(format)?;
    validation_table(format, quick)?;
    trace_table(format, quick)?;
    // (Quick: the estimates to a small budget's edge, which is where the sweep's time goes.)
    let budget = if quick {
        budget.min(QUICK_BUDGET)
    } else {
        budget
    };
    estimates_table(format, quick, budget)?;
    Ok(())
}

/// Deterministic points inside the cage.
fn sample_points(cage: &Cage, count: usize) -> Vec<DVec2> {
    let (min, max) = cage.bounds();
    let mut state = 0x2545f4914f6cdd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut points = Vec::with_capacity(count);
    while points.len() < count {
        let p = min + (max - min) * DVec2::new(next(), next());
        if cage.contains(p) {
            points.push(p);
        }
    }
    points
}
