//! The convergence table: the uniform grid and the graded mesh at each resolution setting on
//! the seed human cage and the example character's cage, against a converged reference, at
//! points all over the cage and next to every corner; and the re-bind a live editor makes
//! after a rest vertex moved.

use std::error::Error;
use std::io::{Write, stdout};

use glam::DVec2;
use harmonic_cage::{
    BindSettings, Cage, CholeskySolver, Coordinates, GradedSolver, Grid, HarmonicSolver, Outside,
    Resolution, Solver, bind,
};
use serde::Deserialize;

use super::{Format, SEED_CASES, seconds_text, timed};

/// The example character, embedded so the bench runs from any directory.
const CHARACTER: &str = include_str!("../../../../assets/character.cage.ron");

/// The reference's setting, and the one below it that checks it. At 1024 cells the graded
/// mesh's own error is about a hundredth of the 128-cell one's (it falls about fourfold per
/// halving of the triangles).
const REFERENCE: (u32, u32) = (1024, 768);
const QUICK_REFERENCE: (u32, u32) = (384, 256);

/// The seed human cage and the character's cage, by name.
fn cages() -> Result<Vec<(&'static str, Cage)>, Box<dyn Error>> {
    #[derive(Deserialize)]
    struct Seed {
        cage: Vec<[f64; 2]>,
    }
    let seed: Seed = serde_json::from_str(SEED_CASES[0].1)?;
    let human = Cage::new(seed.cage.iter().map(|p| DVec2::from(*p)))?;
    let file = harmonic_cage_rig::parse("character.cage.ron", CHARACTER)?;
    let character = Cage::new(
        file.cage
            .iter()
            .map(|&(x, y)| DVec2::new(f64::from(x), f64::from(y))),
    )?;
    Ok(vec![("seed human", human), ("character", character)])
}

/// Where the error is measured: 300 points all over the cage, and, next to every vertex, points
/// at 0.5, 1, 2 and 5 % of the diagonal in seven directions between its two edges (those inside
/// and clear of the boundary by 0.1 % of the diagonal): where the weights are least smooth.
pub(super) fn error_points(cage: &Cage) -> Vec<DVec2> {
    let mut points = super::sample_points(cage, 300);
    let v = cage.vertices();
    let n = v.len();
    let d = cage.diagonal();
    for i in 0..n {
        let (here, back, ahead) = (v[i], v[(i + n - 1) % n] - v[i], v[(i + 1) % n] - v[i]);
        for fraction in [0.005, 0.01, 0.02, 0.05] {
            for k in 1..8 {
                let t = k as f64 / 8.0;
                let dir = (back.normalize() * t + ahead.normalize() * (1.0 - t)).normalize();
                for p in [here + dir * fraction * d, here - dir * fraction * d] {
                    if cage.contains(p) && cage.closest_boundary_point(p).distance > 1e-3 * d {
                        points.push(p);
                    }
                }
            }
        }
    }
    points
}

/// Every weight at every point, in one vector.
fn weights_at(field: &dyn Coordinates, points: &[DVec2]) -> Result<Vec<f64>, Box<dyn Error>> {
    let mut all = Vec::with_capacity(points.len() * field.vertex_count());
    for p in points {
        all.extend(field.coordinates(*p, Outside::Error)?);
    }
    Ok(all)
}

/// Largest and root-mean-square difference.
fn errors(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (max, sum) = a.iter().zip(b).fold((0.0f64, 0.0), |(max, sum), (x, y)| {
        (max.max((x - y).abs()), sum + (x - y) * (x - y))
    });
    (max, (sum / a.len().max(1) as f64).sqrt())
}

fn grid_for(cage: &Cage, cells: u32) -> Result<Grid, Box<dyn Error>> {
    Ok(Grid::fit(
        cage,
        Resolution::CellsOnLongerSide(cells),
        u64::MAX,
    )?)
}

/// The bench's budget: the reference meshes are past what a game's bind may take.
const BENCH_BUDGET: u64 = 8 << 30;

pub(super) fn convergence_table(format: Format, quick: bool) -> Result<(), Box<dyn Error>> {
    let (finest, check) = if quick { QUICK_REFERENCE } else { REFERENCE };
    let settings: &[u32] = if quick {
        &[64, 128, 256]
    } else {
        &[64, 96, 128, 160, 192, 256, 300, 350, 400, 450, 512]
    };
    let graded = GradedSolver {
        memory_budget: BENCH_BUDGET,
        ..GradedSolver::with_tolerance(1e-10)
    };
    let direct = CholeskySolver {
        memory_budget: BENCH_BUDGET,
        ..CholeskySolver::with_tolerance(1e-10)
    };
    let mut references = Vec::new();
    for (name, cage) in cages()? {
        let points = error_points(&cage);
        let (reference, report) = graded.solve(&cage, &grid_for(&cage, finest)?)?;
        let reference_weights = weights_at(&reference, &points)?;
        let (coarser, _) = graded.solve(&cage, &grid_for(&cage, check)?)?;
        let (check_error, _) = errors(&weights_at(&coarser, &points)?, &reference_weights);
        references.push((
            name,
            cage,
            points,
            reference_weights,
            report.interior,
            check_error,
        ));
    }
    if !format.json() {
        let mut caption = format!(
            "The uniform grid (the direct solver) and the graded mesh (`harmonic_solver: Graded`) at \
             each resolution setting (`cells`: the grid's cells, the graded mesh's largest \
             triangles), one thread. *max* and *RMS*: the weights' error against a reference, the \
             graded mesh at {finest} cells, at 300 points all over the cage and at points 0.5 to \
             5 % of the diagonal from every vertex (`bench/convergence.rs`). References:"
        );
        for (name, _, points, _, unknowns, check_error) in &references {
            caption.push_str(&format!(
                " {name}, {unknowns} unknowns, {} points, {check_error:.1e} from the {check}-cell \
                 solve;",
                points.len()
            ));
        }
        caption.pop();
        caption.push('.');
        format.heading("Convergence near the corners", &caption)?;
        writeln!(
            stdout(),
            "| cage | cells | grid unknowns | grid time | grid max | grid RMS | graded unknowns | graded time | graded max | graded RMS |"
        )?;
        writeln!(stdout(), "|---|---|---|---|---|---|---|---|---|---|")?;
    }
    for (name, cage, points, reference, _, _) in &references {
        for &cells in settings {
            let grid = grid_for(cage, cells)?;
            let (uniform, uniform_report, _) = timed(&direct, cage, &grid)?;
            let (u_max, u_rms) = errors(&weights_at(&uniform, points)?, reference);
            let (mesh, mesh_report, _) = timed(&graded, cage, &grid)?;
            let (g_max, g_rms) = errors(&weights_at(&mesh, points)?, reference);
            if format.json() {
                writeln!(
                    stdout(),
                    "{}",
                    serde_json::json!({
                        "case": format!("convergence {name}"), "cells": cells,
                        "grid_unknowns": uniform_report.interior,
                        "grid_seconds": uniform_report.seconds,
                        "grid_max_error": u_max, "grid_rms_error": u_rms,
                        "graded_unknowns": mesh_report.interior,
                        "graded_seconds": mesh_report.seconds,
                        "graded_max_error": g_max, "graded_rms_error": g_rms,
                    })
                )?;
            } else {
                writeln!(
                    stdout(),
                    "| {name} | {cells} | {} | {} | {u_max:.1e} | {u_rms:.1e} | {} | {} | {g_max:.1e} | {g_rms:.1e} |",
                    uniform_report.interior,
                    seconds_text(uniform_report.seconds),
                    mesh_report.interior,
                    seconds_text(mesh_report.seconds),
                )?;
            }
        }
    }
    Ok(())
}

/// What a live editor waits for when a rest vertex moves: a whole new bind of the seed human
/// (its 32-vertex model) on the moved cage, the uniform grid at 256 cells beside the graded mesh
/// at 64 and 96 cells (whose errors, in the convergence table, are below the grid's at 256).
pub(super) fn rebind_table(format: Format) -> Result<(), Box<dyn Error>> {
    #[derive(Deserialize)]
    struct Seed {
        cage: Vec<[f64; 2]>,
        model: Vec<[f64; 2]>,
    }
    let seed: Seed = serde_json::from_str(SEED_CASES[0].1)?;
    let rest: Vec<DVec2> = seed.model.iter().map(|p| DVec2::from(*p)).collect();
    if !format.json() {
        format.heading(
            "Re-binding after a rest vertex moved (seed human, 19 vertices, 32-vertex model)",
            "A whole bind (mesh or grid, solve, look-up of the model) on the rest cage with its \
             hand vertex moved, one thread, the fastest of 20 binds (each on a cage moved a \
             little further): what an editor re-binding as a vertex is dragged waits for.",
        )?;
        writeln!(stdout(), "| discretisation | cells | fastest | median |")?;
        writeln!(stdout(), "|---|---|---|---|")?;
    }
    for (solver, cells) in [
        (HarmonicSolver::Cholesky, 256),
        (HarmonicSolver::Multigrid, 256),
        (HarmonicSolver::Graded, 64),
        (HarmonicSolver::Graded, 96),
    ] {
        let settings = BindSettings {
            resolution: Resolution::CellsOnLongerSide(cells),
            solver,
            ..BindSettings::default()
        };
        let mut times = Vec::new();
        for step in 0..20 {
            let mut moved: Vec<DVec2> = seed.cage.iter().map(|p| DVec2::from(*p)).collect();
            // Vertex 2, a hand, dragged outwards in steps of 0.01.
            moved[2].x -= 0.01 * f64::from(step);
            let cage = Cage::new(moved)?;
            let started = std::time::Instant::now();
            bind(&cage, &rest, &settings)?;
            times.push(started.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        let (fastest, median) = (times[0], times[times.len() / 2]);
        if format.json() {
            writeln!(
                stdout(),
                "{}",
                serde_json::json!({"case": "rebind", "solver": format!("{solver:?}"), "cells": cells, "fastest_seconds": fastest, "median_seconds": median})
            )?;
        } else {
            writeln!(
                stdout(),
                "| {solver:?} | {cells} | {} | {} |",
                seconds_text(fastest),
                seconds_text(median)
            )?;
        }
    }
    Ok(())
}
