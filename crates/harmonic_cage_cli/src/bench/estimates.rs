//! The estimates against what the solves take: every solver on convex, star, comb and human
//! cages of 4 to 2000 vertices, from 16 cells to the memory budget's edge, the estimate
//! [`BindSettings::estimate`] makes beside the peak the tool's allocator counts and the seconds
//! the solve took.

use std::error::Error;
use std::f64::consts::TAU;
use std::io::{Write, stdout};

use glam::DVec2;
use harmonic_cage::{
    BindSettings, Cage, HarmonicSolver, Method, Outside, Progress, Resolution, bind_with_progress,
    human_bytes,
};
use serde::Serialize;

use super::{Format, SEED_CASES, SeedCase, sample_points, seconds_text};
use crate::alloc::measure_peak;

/// One solve: what was estimated, what it took.
#[derive(Serialize)]
struct Row {
    cage: String,
    vertices: usize,
    asked: &'static str,
    solver: &'static str,
    cells: u32,
    nodes: usize,
    interior: usize,
    estimated_bytes: u128,
    peak_bytes: usize,
    memory_ratio: f64,
    estimated_seconds: f64,
    seconds: f64,
    time_ratio: f64,
}

/// The cages of the sweep, by name.
pub fn cages() -> Result<Vec<(String, Cage)>, Box<dyn Error>> {
    let human: SeedCase = serde_json::from_str(SEED_CASES[0].1)?;
    let mut cages = vec![(
        "human".to_string(),
        Cage::new(human.cage.iter().map(|p| DVec2::from(*p)))?,
    )];
    for n in [4, 40, 400, 2000] {
        cages.push((format!("convex {n}"), Cage::new(regular(n, |_| 1.0))?));
    }
    for n in [10, 80, 400] {
        let radius = |i: usize| if i.is_multiple_of(2) { 1.0 } else { 0.45 };
        cages.push((format!("star {n}"), Cage::new(regular(n, radius))?));
    }
    for teeth in [4, 50] {
        let cage = Cage::new(comb(teeth))?;
        cages.push((format!("comb {}", cage.len()), cage));
    }
    Ok(cages)
}

/// `n` points around the origin at the radius `radius(i)`.
fn regular(n: usize, radius: impl Fn(usize) -> f64) -> Vec<DVec2> {
    (0..n)
        .map(|i| DVec2::from_angle(TAU * i as f64 / n as f64) * radius(i))
        .collect()
}

/// A comb of `teeth` teeth a unit long on a spine, counter-clockwise.
fn comb(teeth: usize) -> Vec<DVec2> {
    let width = 1.0 / teeth as f64;
    let mut points = vec![DVec2::new(0.0, -0.3), DVec2::new(1.0, -0.3)];
    for t in (0..teeth).rev() {
        let x = t as f64 * width;
        points.push(DVec2::new(x + width, 1.0));
        points.push(DVec2::new(x + 0.4 * width, 1.0));
        if t > 0 {
            points.push(DVec2::new(x + 0.4 * width, 0.0));
            points.push(DVec2::new(x, 0.0));
        }
    }
    points
}

/// The largest cells on the longer side whose estimate fits the settings' budget, by bisection.
fn edge_of_budget(cage: &Cage, settings: &BindSettings) -> Option<u32> {
    let fits = |cells: u32| {
        let settings = BindSettings {
            resolution: Resolution::CellsOnLongerSide(cells),
            ..*settings
        };
        settings
            .estimate(cage)
            .ok()
            .flatten()
            .is_some_and(|e| !e.over_budget)
    };
    let (mut lo, mut hi) = (16u32, 16u32);
    if !fits(lo) {
        return None;
    }
    while fits(hi) && hi < 1 << 14 {
        lo = hi;
        hi *= 2;
    }
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if fits(mid) { lo = mid } else { hi = mid }
    }
    Some(lo)
}

/// The table: every cage, every solver, cells from 16 up to the budget's edge.
pub fn estimates_table(format: Format, quick: bool, budget: u64) -> Result<(), Box<dyn Error>> {
    let mib = budget >> 20;
    format.heading(
        "Estimates against measured solves",
        &format!(
            "What the loaders, `validate`, `bake`, `render` and `weights` refuse by is the estimate \
             `BindSettings::estimate` makes before a solve, with the solver's own cost functions \
             (`crates/harmonic_cage/src/solve/cost.rs`); here it stands beside the peak the \
             tool's allocator counts during the bind (from the level before it) and the bind's \
             seconds (the fastest of several runs for short ones), one thread, every solver from \
             16 cells to the budget's edge ({}). *ratio*: estimate over measured. This table \
             alone: `cargo run --release --locked -p harmonic_cage_cli -- bench --estimates-only \
             --markdown --memory-budget {mib}`; a test sweeps it again and fails past 1.5 \
             (`crates/harmonic_cage_cli/tests/it/estimates.rs`).",
            human_bytes(u128::from(budget))
        ),
    )?;
    if !format.json() {
        writeln!(
            stdout(),
            "| cage | asked | solver | cells | nodes | estimate | peak | ratio | estimated time | time | ratio |"
        )?;
        writeln!(stdout(), "|---|---|---|---|---|---|---|---|---|---|---|")?;
    }
    let solvers = [
        HarmonicSolver::Cholesky,
        HarmonicSolver::Multigrid,
        HarmonicSolver::Graded,
        HarmonicSolver::Auto,
    ];
    // The first solve sets up what lives as long as the process (faer's and rayon's globals):
    // not a cost of any one solve.
    let warm = cages()?.remove(0).1;
    let rest = sample_points(&warm, 4);
    for solver in solvers {
        let settings = BindSettings {
            solver,
            resolution: Resolution::CellsOnLongerSide(16),
            ..BindSettings::default()
        };
        bind_with_progress(&warm, &rest, &settings, &Progress::new())?;
    }
    for (name, cage) in cages()? {
        if quick && cage.len() > 400 {
            continue;
        }
        for asked in solvers {
            let base = BindSettings {
                method: Method::Harmonic,
                solver: asked,
                memory_budget: budget,
                tolerance: 1e-8,
                outside: Outside::Error,
                ..BindSettings::default()
            };
            let Some(edge) = edge_of_budget(&cage, &base) else {
                continue;
            };
            let mut sizes: Vec<u32> = [16, 64, 256, 1024]
                .into_iter()
                .filter(|&c| c < edge * 3 / 4)
                .collect();
            sizes.push(edge);
            for cells in sizes {
                let settings = BindSettings {
                    resolution: Resolution::CellsOnLongerSide(cells),
                    ..base
                };
                let Some(estimate) = settings.estimate(&cage)? else {
                    continue;
                };
                let rest = sample_points(&cage, 16);
                let bind = || {
                    let started = std::time::Instant::now();
                    let bound = bind_with_progress(&cage, &rest, &settings, &Progress::new());
                    (bound, started.elapsed().as_secs_f64())
                };
                let ((bound, mut seconds), peak) = measure_peak(bind);
                let (_, report) = bound?;
                let interior = report.solve.map_or(0, |s| s.interior);
                // Short binds again, the fastest kept: one run of a millisecond is mostly noise.
                let mut spent = seconds;
                while spent < 0.3 && seconds < 0.05 {
                    let (_, again) = bind();
                    seconds = seconds.min(again);
                    spent += again;
                }
                let row = Row {
                    cage: name.clone(),
                    vertices: cage.len(),
                    asked: asked.name(),
                    solver: estimate.solver.name(),
                    cells,
                    nodes: estimate.size.nodes,
                    interior,
                    estimated_bytes: estimate.bytes,
                    peak_bytes: peak,
                    memory_ratio: estimate.bytes as f64 / peak.max(1) as f64,
                    estimated_seconds: estimate.seconds,
                    seconds,
                    time_ratio: estimate.seconds / seconds.max(1e-9),
                };
                print_row(format, &row)?;
            }
        }
    }
    Ok(())
}

fn print_row(format: Format, row: &Row) -> Result<(), Box<dyn Error>> {
    if format.json() {
        writeln!(stdout(), "{}", serde_json::to_string(row)?)?;
    } else {
        writeln!(
            stdout(),
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} | {} | {} | {:.2} |",
            row.cage,
            row.asked,
            row.solver,
            row.cells,
            row.nodes,
            human_bytes(row.estimated_bytes),
            human_bytes(row.peak_bytes as u128),
            row.memory_ratio,
            seconds_text(row.estimated_seconds),
            seconds_text(row.seconds),
            row.time_ratio,
        )?;
    }
    Ok(())
}
