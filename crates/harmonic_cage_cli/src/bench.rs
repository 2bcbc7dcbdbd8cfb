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

/// The prototype's three benchmark cases, embedded so the bench runs from any directory.
const SEED_CASES: [(&str, &str); 3] = [
    (
        "seed_human_s6",
        include_str!("../../../assets/seed-cases/seed_human_s6.json"),
    ),
    (
        "seed_square_s10",
        include_str!("../../../assets/seed-cases/seed_square_s10.json"),
    ),
    (
        "seed_square_s12",
        include_str!("../../../assets/seed-cases/seed_square_s12.json"),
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
            solver: report.solver,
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

struct Printer {
    json: bool,
}

impl Printer {
    fn header(&self, title: &str) -> Result<(), Box<dyn Error>> {
        if !self.json {
            writeln!(stdout(), "\n## {title}\n")?;
            writeln!(
                stdout(),
                "| case | solver | threads | cells | tolerance | interior | rounds | seconds | residual | max error | peak memory |"
            )?;
            writeln!(stdout(), "|---|---|---|---|---|---|---|---|---|---|---|")?;
        }
        Ok(())
    }

    fn row(&self, row: &Row) -> Result<(), Box<dyn Error>> {
        if self.json {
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

pub fn run(json: bool, quick: bool) -> Result<(), Box<dyn Error>> {
    let out = Printer { json };
    out.header("The prototype's table, rerun, beside the real solver on the same grids")?;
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

    out.header("Scaling on the 19-vertex human cage (max error: looked-up weights against the finest grid)")?;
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
    let mut solved = Vec::new();
    for &cells in sizes {
        let (field, report, peak) = timed(
            &CholeskySolver::with_tolerance(tolerance),
            &cage,
            &grid_of(cells)?,
        )?;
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
                ..MultigridSolver::with_tolerance(tolerance)
            };
            let (field, report, peak) = timed(&solver, &cage, &grid_of(cells)?)?;
            let error = lookup_error(&field, finest, &points)?;
            out.row(&Row::new("human", tolerance, &report, error, peak).threads(threads))?;
        }
    }
    deform_table(json)?;
    truncation_table(json)?;
    containment_table(json)?;
    Ok(())
}

/// What keeping only the k largest weights costs, on the prototype's human model bound with
/// harmonic coordinates (128 cells), posed by raising both arms.
fn truncation_table(json: bool) -> Result<(), Box<dyn Error>> {
    use glam::Vec2;
    use harmonic_cage::{BindSettings, Resolution, bind};
    #[derive(Deserialize)]
    struct Model {
        cage: Vec<[f64; 2]>,
        model: Vec<[f64; 2]>,
    }
    let case: Model = serde_json::from_str(SEED_CASES[0].1)?;
    let cage = Cage::new(case.cage.iter().map(|p| DVec2::from(*p)))?;
    let rest: Vec<DVec2> = case.model.iter().map(|p| DVec2::from(*p)).collect();
    let settings = BindSettings {
        resolution: Resolution::CellsOnLongerSide(128),
        ..BindSettings::default()
    };
    let binding = bind(&cage, &rest, &settings)?;
    let mut pose: Vec<Vec2> = cage.vertices().iter().map(|v| v.as_vec2()).collect();
    for hand in [2, 3, 15, 16] {
        pose[hand].y += 3.0;
    }
    if !json {
        writeln!(
            stdout(),
            "\n## Truncating to the k largest weights (human model, 32 vertices, arms raised 3 units)\n"
        )?;
        writeln!(
            stdout(),
            "| k | largest displacement | as a fraction of the cage diagonal |"
        )?;
        writeln!(stdout(), "|---|---|---|")?;
    }
    for k in [2, 4, 6, 8] {
        let (_, error) = binding.truncated(k, &pose)?;
        let fraction = error as f64 / cage.diagonal();
        if json {
            writeln!(
                stdout(),
                "{}",
                serde_json::json!({"case": "truncation", "k": k, "max_displacement": error, "fraction_of_diagonal": fraction})
            )?;
        } else {
            writeln!(stdout(), "| {k} | {error:.4} | {fraction:.1e} |")?;
        }
    }
    Ok(())
}

/// The per-frame containment check on a 10 000-triangle mesh inside a 19-vertex cage.
fn containment_table(json: bool) -> Result<(), Box<dyn Error>> {
    use glam::Vec2;
    use harmonic_cage::PoseCheck;
    use std::time::Instant;
    // A circle-like 19-gon of radius 1, and a 71 x 71-quad grid mesh inside it.
    let cage: Vec<Vec2> = (0..19)
        .map(|i| Vec2::from_angle(i as f32 * std::f32::consts::TAU / 19.0))
        .collect();
    let side = 71usize;
    let mut rest = Vec::new();
    for j in 0..=side {
        for i in 0..=side {
            rest.push(DVec2::new(i as f64, j as f64) / side as f64 * 1.2 - DVec2::splat(0.6));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..side as u32 {
        for i in 0..side as u32 {
            let k = j * (side as u32 + 1) + i;
            let up = k + side as u32 + 1;
            triangles.push([k, k + 1, up + 1]);
            triangles.push([k, up + 1, up]);
        }
    }
    let check = PoseCheck::new(&rest, &triangles);
    let posed: Vec<Vec2> = rest.iter().map(|p| p.as_vec2()).collect();
    let mut problems = 0;
    let seconds = (0..30)
        .map(|_| {
            let t = Instant::now();
            problems = check.check(&cage, &posed).len();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    let moving = moving_checks(&cage, &rest, &triangles)?;
    if json {
        writeln!(
            stdout(),
            "{}",
            serde_json::json!({"case": "containment_10k", "triangles": triangles.len(), "seconds": seconds, "problems": problems})
        )?;
        writeln!(
            stdout(),
            "{}",
            serde_json::json!({"case": "containment_10k_moving", "frames": moving.frames, "skipped": moving.skipped, "seconds_per_frame": moving.seconds, "problems": moving.problems})
        )?;
    } else {
        writeln!(stdout(), "\n## Per-frame containment check\n")?;
        writeln!(
            stdout(),
            "| mesh | cage | poses | problems found | time per frame |"
        )?;
        writeln!(stdout(), "|---|---|---|---|---|")?;
        let mesh = format!("{} triangles, {} vertices", triangles.len(), rest.len());
        writeln!(
            stdout(),
            "| {mesh} | 19 vertices | one, `check` | {problems} | {} |",
            seconds_text(seconds)
        )?;
        writeln!(
            stdout(),
            "| {mesh} | 19 vertices | a clip at 60 Hz, `check_moving` ({} of {} skipped) | {} | {} |",
            moving.skipped,
            moving.frames,
            moving.problems,
            seconds_text(moving.seconds)
        )?;
    }
    Ok(())
}

/// What [`containment_table`]'s moving row measured.
struct Moving {
    frames: usize,
    skipped: u64,
    problems: usize,
    seconds: f64,
}

/// The mesh bound to the cage (64 cells) and deformed by four seconds of a pulsing clip at
/// 60 Hz (the cage grows by a tenth and turns by 0.2 rad over a second, and back): the time per
/// frame of [`PoseCheck::check_moving`], best of ten passes, and how many poses it skipped.
fn moving_checks(
    cage: &[glam::Vec2],
    rest: &[DVec2],
    triangles: &[[u32; 3]],
) -> Result<Moving, Box<dyn Error>> {
    use glam::Vec2;
    use harmonic_cage::{BindSettings, Cage, Clearance, PoseCheck, Resolution, bind};
    use std::time::Instant;
    let settings = BindSettings {
        resolution: Resolution::CellsOnLongerSide(64),
        ..BindSettings::default()
    };
    let binding = bind(&Cage::from_vec2(cage)?, rest, &settings)?;
    let check = PoseCheck::for_binding(rest, triangles, &binding)?;
    let frames: Vec<(Vec<Vec2>, Vec<Vec2>)> = (0..240)
        .map(|f| {
            let t = (f as f32 / 60.0) % 2.0;
            let u = if t < 1.0 { t } else { 2.0 - t };
            let (scale, turn) = (1.0 + 0.1 * u, Vec2::from_angle(0.2 * u));
            let pose: Vec<Vec2> = cage.iter().map(|p| turn.rotate(*p) * scale).collect();
            let posed = binding.deform(&pose).expect("pose of the cage's length");
            (pose, posed)
        })
        .collect();
    let mut best = Moving {
        frames: frames.len(),
        skipped: 0,
        problems: 0,
        seconds: f64::INFINITY,
    };
    for _ in 0..10 {
        let mut clearance = Clearance::default();
        let mut problems = 0;
        let t = Instant::now();
        for (pose, posed) in &frames {
            problems += check.check_moving(&mut clearance, pose, posed).len();
        }
        let seconds = t.elapsed().as_secs_f64() / frames.len() as f64;
        if seconds < best.seconds {
            best = Moving {
                seconds,
                problems,
                skipped: clearance.skipped_checks(),
                ..best
            };
        }
    }
    Ok(best)
}

/// Deforming 100k vertices with a 19-vertex cage, against a plain copy of the weight table (the
/// memory-bandwidth bound: deforming must read every weight once).
fn deform_table(json: bool) -> Result<(), Box<dyn Error>> {
    use glam::Vec2;
    use harmonic_cage::Binding;
    use std::time::Instant;
    let (vertices, cage_vertices) = (100_000, 19);
    let mut state = 0x853c49e6748fea9bu64;
    let mut weights = Vec::with_capacity(vertices * cage_vertices);
    for _ in 0..vertices {
        let row: Vec<f32> = (0..cage_vertices)
            .map(|_| {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                (state >> 40) as f32 + 1.0
            })
            .collect();
        let total: f32 = row.iter().sum();
        weights.extend(row.iter().map(|w| w / total));
    }
    let binding = Binding::from_weights(cage_vertices, weights).ok_or("bad weight table")?;
    let pose: Vec<Vec2> = (0..cage_vertices)
        .map(|i| Vec2::from_angle(i as f32))
        .collect();
    let mut out = vec![Vec2::ZERO; vertices];
    let table = binding.weights();
    let mut copy = vec![0.0f32; table.len()];
    let best = |f: &mut dyn FnMut()| {
        (0..30)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let copy_s = best(&mut || copy.copy_from_slice(std::hint::black_box(&table)));
    let single = best(&mut || binding.deform_into(&pose, &mut out).unwrap());
    let parallel = best(&mut || binding.deform_into_parallel(&pose, &mut out).unwrap());
    let bytes = table.len() * 4;
    if json {
        for (name, s) in [
            ("copy", copy_s),
            ("deform", single),
            ("deform_parallel", parallel),
        ] {
            writeln!(
                stdout(),
                "{}",
                serde_json::json!({"case": "deform_100k", "solver": name, "seconds": s, "ratio_to_copy": copy_s / s, "bytes": bytes})
            )?;
        }
    } else {
        writeln!(
            stdout(),
            "\n## Deforming 100 000 vertices with a 19-vertex cage ({} of weights)\n",
            human_bytes(bytes as u128)
        )?;
        writeln!(
            stdout(),
            "| what | time | GB/s of weights | ratio to a plain copy |"
        )?;
        writeln!(stdout(), "|---|---|---|---|")?;
        for (name, s) in [
            ("plain copy of the weights", copy_s),
            ("deform, 1 thread", single),
            ("deform, all threads", parallel),
        ] {
            writeln!(
                stdout(),
                "| {name} | {} | {:.1} | {:.2} |",
                seconds_text(s),
                bytes as f64 / s / 1e9,
                copy_s / s
            )?;
        }
    }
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
