//! The per-frame tables: deforming a large mesh against the memory-bandwidth bound, what
//! truncating a binding to its k largest weights costs, the per-frame containment check, and
//! cage validation (`Cage::new`, which runs on every posed cage) from the game's cage to
//! 200 000 vertices.

use std::error::Error;
use std::io::{Write, stdout};

use glam::DVec2;
use harmonic_cage::{Cage, human_bytes};
use serde::Deserialize;

use super::{Format, SEED_CASES, seconds_text};

/// What keeping only the k largest weights costs, on the prototype's human model bound with
/// harmonic coordinates (128 cells), posed by raising both arms.
pub(super) fn truncation_table(format: Format) -> Result<(), Box<dyn Error>> {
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
    if !format.json() {
        format.heading(
            "Truncating to the k largest weights (human model, 32 vertices, arms raised 3 units)",
            "What a binding that keeps only each vertex's k largest weights costs: the largest \
             displacement from the full binding's pose.",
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
        if format.json() {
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
pub(super) fn containment_table(format: Format) -> Result<(), Box<dyn Error>> {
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
    if format.json() {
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
        format.heading(
            "Per-frame containment check",
            "One posed frame checked in full (`PoseCheck::check`), and a looping clip stepped at \
             60 Hz through `PoseCheck::check_moving`, which skips the poses a clean full check \
             proves clean.",
        )?;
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
/// frame of [`PoseCheck::check_moving`](harmonic_cage::PoseCheck::check_moving), best of ten passes, and how many poses it skipped.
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
pub(super) fn deform_table(format: Format) -> Result<(), Box<dyn Error>> {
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
    if format.json() {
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
        format.heading(
            &format!(
                "Deforming 100 000 vertices with a 19-vertex cage ({} of weights)",
                human_bytes(bytes as u128)
            ),
            "A deformation must read every weight once, so a plain copy of the weight table is \
             its memory-bandwidth bound; *all threads* is every core of the machine.",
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

/// The example game's character cage, embedded so the bench runs from any directory.
const CHARACTER: &str = include_str!("../../../../assets/character.cage.ron");

/// `Cage::new` on the game's cage, on circles either side of the size where it switches from the
/// all-pairs test to the sweep line, and on 200 000-vertex cages: a circle, a comb (half its
/// edges long, parallel and crossed by one vertical line, so the sweep's ordered set holds
/// 100 000 at once) and the comb with one tooth's tip moved across the next tooth.
pub(super) fn validation_table(format: Format, quick: bool) -> Result<(), Box<dyn Error>> {
    use std::time::Instant;
    let character: Vec<DVec2> = harmonic_cage_rig::parse("character.cage.ron", CHARACTER)?
        .cage
        .iter()
        .map(|&(x, y)| DVec2::new(x.into(), y.into()))
        .collect();
    let large = 200_000;
    let teeth = large / 4;
    let mut crossed = comb(teeth);
    // The tip of a tooth halfway up, moved up across the next tooth.
    let k = teeth / 2;
    crossed[4 * k + 2] = DVec2::new(999.5, 2.0 * k as f64 + 2.5);
    let cases: [(&str, Vec<DVec2>); 6] = [
        ("the game's character", character),
        ("circle", circle(64)),
        ("circle", circle(65)),
        ("circle", circle(large)),
        ("comb", comb(teeth)),
        ("comb, one tip moved across the next tooth", crossed),
    ];
    if !format.json() {
        format.heading(
            "Cage validation",
            "`Cage::new`: finite, no repeated vertex, non-zero area, and simple, exactly. Up to \
             64 vertices the simple test compares every pair of edges; above, a sweep line \
             (Shamos-Hoey) compares each edge with its neighbours in an ordered set, in \
             O(n log n). Best of several runs.",
        )?;
        writeln!(stdout(), "| cage | vertices | test | result | time |")?;
        writeln!(stdout(), "|---|---|---|---|---|")?;
    }
    for (name, points) in &cases {
        let n = points.len();
        let verdict = Cage::new(points.iter().copied()).map(|_| ());
        // Small cages are timed in batches (one call is far below the clock's resolution), large
        // ones one call at a time.
        let batch = (20_000 / n).max(1);
        let runs = match (quick, n > 10_000) {
            (true, true) => 3,
            (false, true) => 10,
            (true, false) => 20,
            (false, false) => 100,
        };
        let seconds = (0..runs)
            .map(|_| {
                let t = Instant::now();
                for _ in 0..batch {
                    let _ = std::hint::black_box(Cage::new(
                        std::hint::black_box(points).iter().copied(),
                    ));
                }
                t.elapsed().as_secs_f64() / batch as f64
            })
            .fold(f64::INFINITY, f64::min);
        // Which test `Cage::new` runs: all pairs up to 64 vertices (`ALL_PAIRS_UP_TO` in
        // `harmonic_cage`'s `cage.rs`).
        let test = if n <= 64 { "all pairs" } else { "sweep" };
        let result = match &verdict {
            Ok(()) => "accepted".to_string(),
            Err(harmonic_cage::CageError::SelfIntersection { first, second, .. }) => {
                format!("refused: edges {first} and {second} meet")
            }
            Err(e) => format!("refused: {e}"),
        };
        if format.json() {
            writeln!(
                stdout(),
                "{}",
                serde_json::json!({"case": "cage_validation", "cage": name, "vertices": n, "test": test, "accepted": verdict.is_ok(), "seconds": seconds})
            )?;
        } else {
            writeln!(
                stdout(),
                "| {name} | {n} | {test} | {result} | {} |",
                if seconds < 1e-5 {
                    // A few microseconds: `seconds_text` would round to a whole one.
                    format!("{:.2} µs", seconds * 1e6)
                } else {
                    seconds_text(seconds)
                }
            )?;
        }
    }
    Ok(())
}

/// `n` vertices on the unit circle.
fn circle(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|k| DVec2::from_angle(std::f64::consts::TAU * k as f64 / n as f64))
        .collect()
}

/// A comb of `teeth` horizontal teeth 1000 long and 1 wide, 1 apart, on a spine from `x = -1` to
/// `0`: `4 teeth` vertices; tooth `k`'s tip is vertex `4 k + 2`.
fn comb(teeth: usize) -> Vec<DVec2> {
    // Tooth k runs (0, 2k) -> (1000, 2k) -> (1000, 2k + 1) -> (0, 2k + 1); the spine's two ends
    // stick out to x = -1.
    let mut points: Vec<DVec2> = (0..teeth)
        .flat_map(|k| {
            let y = 2.0 * k as f64;
            [[0.0, y], [1000.0, y], [1000.0, y + 1.0], [0.0, y + 1.0]]
        })
        .map(DVec2::from)
        .collect();
    points[0].x = -1.0;
    if let Some(last) = points.last_mut() {
        last.x = -1.0;
    }
    points
}
