//! Headless benchmark: 100 animated rigs of about 2 000 vertices each, the time per frame the
//! plugin adds, printed as a table.
//!
//! ```sh
//! cargo bench -p bevy_harmonic_cage --bench rigs
//! ```

use std::collections::BTreeMap;
use std::time::Instant;

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageFile, ClipSpec, KeySpec, MeshSpec, SolverSpec};

const RIGS: usize = 100;
const SIDE: usize = 44; // 45 x 45 = 2025 vertices

fn cage_file() -> CageFile {
    let ring = |scale: f32, turn: f32| -> Vec<(f32, f32)> {
        (0..19)
            .map(|i| {
                let a = i as f32 * std::f32::consts::TAU / 19.0 + turn;
                (scale * a.cos(), scale * a.sin())
            })
            .collect()
    };
    let mut positions = Vec::new();
    for j in 0..=SIDE {
        for i in 0..=SIDE {
            positions.push((
                i as f32 / SIDE as f32 * 1.2 - 0.6,
                j as f32 / SIDE as f32 * 1.2 - 0.6,
            ));
        }
    }
    let mut triangles = Vec::new();
    let row = SIDE as u32 + 1;
    for j in 0..SIDE as u32 {
        for i in 0..SIDE as u32 {
            let k = j * row + i;
            triangles.push((k, k + 1, k + row + 1));
            triangles.push((k, k + row + 1, k + row));
        }
    }
    let keys = vec![
        KeySpec {
            time: 0.0,
            pose: ring(1.0, 0.0),
        },
        KeySpec {
            time: 1.0,
            pose: ring(1.1, 0.2),
        },
        KeySpec {
            time: 2.0,
            pose: ring(1.0, 0.0),
        },
    ];
    CageFile {
        cage: ring(1.0, 0.0),
        mesh: Some(MeshSpec {
            positions,
            triangles,
            uvs: None,
        }),
        sprite: None,
        texture: None,
        solver: SolverSpec {
            cells: 64,
            ..SolverSpec::default()
        },
        outside: Default::default(),
        clips: BTreeMap::from([(
            "pulse".to_string(),
            ClipSpec {
                looping: true,
                keys,
            },
        )]),
    }
}

fn app(rigs: usize) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin::default(),
        bevy::mesh::MeshPlugin,
        HarmonicCagePlugins,
    ));
    let rig =
        bevy_harmonic_cage::Rig::from_file("bench", cage_file(), None).expect("valid bench cage");
    let asset = bevy_harmonic_cage::CageAsset::from_rig(rig);
    let handle = app
        .world_mut()
        .resource_mut::<Assets<CageAsset>>()
        .add(asset);
    for k in 0..rigs {
        let mut player = ClipPlayer::new("pulse");
        player.time = k as f32 * 0.01; // every rig at its own phase
        app.world_mut()
            .spawn((CageRig::new(handle.clone()), player));
    }
    app
}

fn frame_times(app: &mut App, frames: usize) -> (f64, f64) {
    let mut times: Vec<f64> = (0..frames)
        .map(|_| {
            let t = Instant::now();
            app.update();
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[times.len() * 95 / 100])
}

fn main() {
    let mut base = app(0);
    let mut rigs = app(RIGS);
    let ready = |app: &mut App| {
        let mut q = app.world_mut().query::<&RigStatus>();
        q.iter(app.world()).all(|s| *s == RigStatus::Ready)
    };
    let started = Instant::now();
    while !ready(&mut rigs) {
        rigs.update();
    }
    let solve_all = started.elapsed().as_secs_f64();
    for app in [&mut base, &mut rigs] {
        for _ in 0..20 {
            app.update();
        }
    }
    let (base_median, base_p95) = frame_times(&mut base, 300);
    let (median, p95) = frame_times(&mut rigs, 300);
    rigs.world_mut()
        .resource_mut::<CageSettings>()
        .validate_poses = false;
    let (median_nv, p95_nv) = frame_times(&mut rigs, 300);
    println!(
        "## {RIGS} animated rigs of {} vertices each, headless (MinimalPlugins)\n",
        (SIDE + 1) * (SIDE + 1)
    );
    println!("| what | median frame | 95th percentile |");
    println!("|---|---|---|");
    let row = |what: &str, median: f64, p95: f64| {
        println!("| {what} | {:.3} ms | {:.3} ms |", median * 1e3, p95 * 1e3)
    };
    row("empty app", base_median, base_p95);
    row("rigs, poses validated every frame", median, p95);
    row("rigs, pose validation off", median_nv, p95_nv);
    println!(
        "| the plugin's share (validated / not) | {:.3} / {:.3} ms | |",
        (median - base_median) * 1e3,
        (median_nv - base_median) * 1e3
    );
    println!(
        "\nBinding all {RIGS} rigs (background solves, 64 cells): {solve_all:.2} s of frames."
    );
}
