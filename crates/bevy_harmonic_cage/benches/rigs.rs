//! Headless benchmark: 100 rigs of about 2 000 vertices each, each driven by its file's animation
//! graph (Bevy's `AnimationPlayer` playing the file's clip) with a sword-like child on a socket,
//! and then the same with a two-bone IK chain and a spring group on each rig too, and 100
//! layered characters of 6 parts each (a torso, a head carried through its field, arms and legs
//! on its sockets, every part playing the character's clip under a `ClipPlayer`): the time per
//! frame the plugin adds (Bevy's animation of the poses and the socket transforms' propagation
//! included), printed as a table.
//!
//! ```sh
//! cargo bench --locked --workspace --bench rigs --profile dev
//! ```
//!
//! Clips advance 1/60 s per update (a 60 Hz game's frame), so each frame's pose differs from the
//! last by what it would in a game, not by this machine's frame time.
//!
//! Two configurations: Bevy's default task pools, and a compute pool with one thread per core
//! (the deform and validate stages iterate rigs in parallel on the compute pool).
//!
//! With `STAGES=1` in the environment, each configuration also prints (on stderr) the time of
//! each of the plugin's stages per frame; the timing systems add hand-offs of their own, so the
//! table's frame times from such a run are not comparable with a plain run's.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::harmonic_cage_rig::SocketSpec;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageFile, ClipSpec, KeySpec, MeshSpec, SolverSpec};

const RIGS: usize = 100;
const SIDE: usize = 44; // 45 x 45 = 2025 vertices
const FRAMES: usize = 400;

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
        version: bevy_harmonic_cage::harmonic_cage_rig::FORMAT_VERSION,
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
                order: Vec::new(),
                attachment: Vec::new(),
            },
        )]),
        // An IK chain's three joints (three neighbouring vertices of the ring) and a sprung pair
        // across from them.
        groups: BTreeMap::from([
            ("root".to_string(), vec![3]),
            ("middle".to_string(), vec![4]),
            ("end".to_string(), vec![5]),
            ("tail".to_string(), vec![13, 14]),
        ]),
        sockets: BTreeMap::from([(
            "tip".to_string(),
            SocketSpec {
                at: (0.5, 0.1),
                direction: Some((1.0, 0.5)),
            },
        )]),
        springs: BTreeMap::from([(
            "tail".to_string(),
            bevy_harmonic_cage::SpringSpec {
                stiffness: 150.0,
                damping: 6.0,
            },
        )]),
        attachments: BTreeMap::new(),
        parts: Vec::new(),
    }
}

/// What each rig of a configuration is.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// A one-part rig with a socket.
    Plain,
    /// The same with an IK chain and a spring group.
    Constrained,
    /// A layered character of six parts.
    Characters,
}

/// Vertices along a part's mesh grid side (13 x 13 = 169 vertices a part).
const PART_SIDE: usize = 12;

/// `n` points on the ellipse of radii `r` about `c`, turned by `turn`.
fn ring(n: usize, c: Vec2, r: Vec2, turn: f32) -> Vec<Vec2> {
    (0..n)
        .map(|i| {
            let a = i as f32 * std::f32::consts::TAU / n as f32 + turn;
            c + r * Vec2::from_angle(a)
        })
        .collect()
}

fn ron_points(points: &[Vec2]) -> String {
    let inner: Vec<String> = points
        .iter()
        .map(|p| format!("({}, {})", p.x, p.y))
        .collect();
    format!("[{}]", inner.join(", "))
}

/// A grid mesh filling the box `c +- half`, as RON.
fn grid_mesh(c: Vec2, half: Vec2) -> String {
    let mut positions = Vec::new();
    for j in 0..=PART_SIDE {
        for i in 0..=PART_SIDE {
            let f = Vec2::new(i as f32, j as f32) / PART_SIDE as f32 * 2.0 - Vec2::ONE;
            positions.push(c + half * f);
        }
    }
    let row = PART_SIDE + 1;
    let mut triangles = Vec::new();
    for j in 0..PART_SIDE {
        for i in 0..PART_SIDE {
            let k = j * row + i;
            triangles.push(format!("({}, {}, {})", k, k + 1, k + row + 1));
            triangles.push(format!("({}, {}, {})", k, k + row + 1, k + row));
        }
    }
    format!(
        "(positions: {}, triangles: [{}])",
        ron_points(&positions),
        triangles.join(", ")
    )
}

/// A character of six parts, each with a ring cage, a grid mesh and a looping "pulse" clip: the
/// torso (the root, with four sockets), the head carried through the torso's field, two arms
/// and two legs on the torso's sockets.
fn character_file() -> String {
    let part = |name: &str, attach: &str, c: Vec2, r: Vec2, extra: &str| {
        let n = if name == "torso" { 16 } else { 10 };
        let rest = ring(n, c, r, 0.0);
        let pulsed = ring(n, c, r * 1.08, 0.05);
        format!(
            r#"(name: "{name}", {attach} cage: {rest}, mesh: {mesh}, solver: (cells: 48),
               clips: {{ "pulse": (looping: true, keys: [(time: 0.0, pose: {rest}),
                   (time: 1.0, pose: {pulsed}), (time: 2.0, pose: {rest})]) }}, {extra}),"#,
            rest = ron_points(&rest),
            pulsed = ron_points(&pulsed),
            mesh = grid_mesh(c, r * 0.6),
        )
    };
    let sockets = r#"sockets: {
        "shoulder_l": (at: (-0.7, 0.8), direction: (-1.0, 0.0)),
        "shoulder_r": (at: (0.7, 0.8), direction: (1.0, 0.0)),
        "hip_l": (at: (-0.45, -1.0), direction: (0.0, -1.0)),
        "hip_r": (at: (0.45, -1.0), direction: (0.0, -1.0)),
    }"#;
    let on = |socket: &str| format!(r#"parent: "torso", attach: Socket("{socket}"),"#);
    let parts = [
        part(
            "leg_l",
            &on("hip_l"),
            Vec2::new(-0.45, -2.0),
            Vec2::new(0.25, 0.8),
            "",
        ),
        part(
            "leg_r",
            &on("hip_r"),
            Vec2::new(0.45, -2.0),
            Vec2::new(0.25, 0.8),
            "",
        ),
        part("torso", "", Vec2::ZERO, Vec2::new(1.0, 1.4), sockets),
        part(
            "head",
            r#"parent: "torso","#,
            Vec2::new(0.0, 0.7),
            Vec2::new(0.35, 0.3),
            "",
        ),
        part(
            "arm_l",
            &on("shoulder_l"),
            Vec2::new(-1.5, 0.8),
            Vec2::new(0.7, 0.25),
            "",
        ),
        part(
            "arm_r",
            &on("shoulder_r"),
            Vec2::new(1.5, 0.8),
            Vec2::new(0.7, 0.25),
            "",
        ),
    ];
    format!("(parts: [{}])", parts.join("\n"))
}

/// `compute_threads`: `None` for Bevy's default task pools (on a 2-core machine that is one
/// compute thread, so parallel queries run serially), `Some(n)` to give the compute pool `n`.
/// `Constrained`: each rig also has an IK chain (and its file's spring moves it); `Plain`: the
/// rigs' file has no springs; `Characters`: each "rig" is a character of [`character_file`],
/// loaded from `folder`.
fn app(rigs: usize, compute_threads: Option<usize>, kind: Kind, folder: &std::path::Path) -> App {
    let constrained = kind == Kind::Constrained;
    let mut app = App::new();
    let mut options = TaskPoolOptions::default();
    if let Some(n) = compute_threads {
        options.compute.min_threads = n;
    }
    app.add_plugins((
        MinimalPlugins.set(TaskPoolPlugin {
            task_pool_options: options,
        }),
        AssetPlugin {
            file_path: folder.to_string_lossy().into_owned(),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins,
    ));
    // Clips advance a 60 Hz frame per update, as in a game, whatever this machine's frame time.
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
        1.0 / 60.0,
    )));
    if std::env::var_os("STAGES").is_some() {
        add_stage_timers(&mut app);
    }
    if kind == Kind::Characters {
        let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
        for k in 0..rigs {
            let mut player = ClipPlayer::new("pulse");
            player.time = k as f32 * 0.01;
            app.world_mut()
                .spawn((CageRig::new(handle.clone()), player));
        }
        return app;
    }
    let mut file = cage_file();
    if !constrained {
        file.springs.clear();
    }
    let rig = bevy_harmonic_cage::Rig::from_file("bench", file, None, &Default::default())
        .expect("valid bench cage");
    let mut asset = bevy_harmonic_cage::CageAsset::from_rig(rig);
    let world = app.world_mut();
    world.resource_scope(|world, mut clips: Mut<Assets<AnimationClip>>| {
        let mut graphs = world.resource_mut::<Assets<AnimationGraph>>();
        asset.add_animation(&mut clips, &mut graphs);
    });
    let (graph, pulse) = (
        asset.animation_graph.clone().expect("added"),
        asset.clip_nodes["pulse"],
    );
    let handle = world.resource_mut::<Assets<CageAsset>>().add(asset);
    for k in 0..rigs {
        let mut player = AnimationPlayer::default();
        // Every rig at its own phase.
        player.play(pulse).repeat().seek_to(k as f32 * 0.01);
        let rig = app
            .world_mut()
            .spawn((
                CageRig::new(handle.clone()),
                player,
                AnimationGraphHandle(graph.clone()),
            ))
            .id();
        // A socket with something under it, as a held object.
        app.world_mut()
            .spawn((CageSocket::new("tip"), ChildOf(rig)))
            .with_child(Transform::from_xyz(0.3, 0.0, 0.0));
        if constrained {
            // The chain's end pulled a little inward, so it bends every frame.
            let end = Vec2::from_angle(5.0 * std::f32::consts::TAU / 19.0) * 0.93;
            app.world_mut().spawn((
                CageIk::two_bone("root", "middle", "end"),
                Transform::from_translation(end.extend(0.0)),
                ChildOf(rig),
            ));
        }
    }
    app
}

/// With `STAGES` set: when each of the plugin's stages starts and ends this frame, and the sums
/// over the frames so far (animate, label, solve, deform, validate; Bevy's animation, the empty
/// `Pose` set and `Constrain` count with animate, `Sockets` with deform).
#[derive(Resource, Default)]
struct Stages {
    at: [Option<Instant>; 6],
    sum: [f64; 5],
    frames: usize,
}

/// Marker systems between the plugin's system sets, timing each stage. They add hand-offs of
/// their own, so a run with them measures the stages, not the table's frame times.
fn add_stage_timers(app: &mut App) {
    use bevy_harmonic_cage::CageSystems as S;
    fn mark<const K: usize>(mut stages: ResMut<Stages>) {
        stages.at[K] = Some(Instant::now());
        if K == 5 {
            let at = stages.at;
            for k in 0..5 {
                if let (Some(a), Some(b)) = (at[k], at[k + 1]) {
                    stages.sum[k] += (b - a).as_secs_f64();
                }
            }
            stages.frames += 1;
        }
    }
    app.init_resource::<Stages>().add_systems(
        PostUpdate,
        (
            mark::<0>.before(S::Animate),
            mark::<1>.after(S::Pose).before(S::Prepare),
            mark::<2>.after(S::Prepare).before(S::Solve),
            mark::<3>.after(S::Solve).before(S::Deform),
            mark::<4>.after(S::Sockets).before(S::Validate),
            mark::<5>.after(S::Validate),
        ),
    );
}

/// Median and 95th percentile of a list of seconds.
fn stats(mut times: Vec<f64>) -> (f64, f64) {
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[times.len() * 95 / 100])
}

fn timed(app: &mut App) -> f64 {
    let t = Instant::now();
    app.update();
    t.elapsed().as_secs_f64()
}

struct Row {
    threads: usize,
    base: (f64, f64),
    validated: (f64, f64),
    unvalidated: (f64, f64),
    solve_all: f64,
}

fn measure(compute_threads: Option<usize>, kind: Kind, folder: &std::path::Path) -> Row {
    let mut base = app(0, compute_threads, kind, folder);
    // Two apps of rigs, one validating every pose and one not (its validate stage off), so that
    // each validated frame's pose is one 60 Hz frame on from the last validated one.
    let mut rigs = app(RIGS, compute_threads, kind, folder);
    let mut unchecked = app(RIGS, compute_threads, kind, folder);
    unchecked
        .world_mut()
        .resource_mut::<CageSettings>()
        .validate_poses = false;
    let ready = |app: &mut App| {
        let mut q = app.world_mut().query::<&RigStatus>();
        q.iter(app.world()).all(|s| *s == RigStatus::Ready)
    };
    let started = Instant::now();
    while !ready(&mut rigs) {
        rigs.update();
    }
    let solve_all = started.elapsed().as_secs_f64();
    while !ready(&mut unchecked) {
        unchecked.update();
    }
    for app in [&mut base, &mut rigs, &mut unchecked] {
        for _ in 0..20 {
            app.update();
        }
    }
    // The three kinds of frame interleaved, so that a machine's slow spell hits them alike.
    let (mut base_times, mut validated, mut unvalidated) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..FRAMES {
        base_times.push(timed(&mut base));
        validated.push(timed(&mut rigs));
        unvalidated.push(timed(&mut unchecked));
    }
    if let Some(stages) = rigs.world().get_resource::<Stages>() {
        let ms = stages.sum.map(|s| s / stages.frames as f64 * 1e3);
        eprintln!(
            "stages, ms per frame (validated app): animate {:.3}, prepare and constrain {:.3}, solve {:.3}, deform and sockets {:.3}, validate {:.3}",
            ms[0], ms[1], ms[2], ms[3], ms[4]
        );
    }
    let (base_times, validated, unvalidated) =
        (stats(base_times), stats(validated), stats(unvalidated));
    Row {
        threads: bevy::tasks::ComputeTaskPool::get().thread_num(),
        base: base_times,
        validated,
        unvalidated,
        solve_all,
    }
}

fn main() {
    // Task pools are global: each configuration runs in its own process (this binary re-runs
    // itself with an argument).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(arg) = std::env::args()
        .nth(1)
        .filter(|a| a.starts_with("--threads="))
    {
        let n: usize = arg["--threads=".len()..].parse().expect("--threads=N");
        let kind = if std::env::args().any(|a| a == "--constrained") {
            Kind::Constrained
        } else if std::env::args().any(|a| a == "--characters") {
            Kind::Characters
        } else {
            Kind::Plain
        };
        // The characters' file, in a folder of this process's own.
        let folder =
            std::env::temp_dir().join(format!("harmonic_cage_bench_{}", std::process::id()));
        std::fs::create_dir_all(&folder).expect("a bench folder");
        std::fs::write(folder.join("hero.cage.ron"), character_file()).expect("the bench file");
        let row = measure((n > 0).then_some(n), kind, &folder);
        std::fs::remove_dir_all(&folder).ok();
        let ms = |(median, p95): (f64, f64)| format!("{:.3} | {:.3}", median * 1e3, p95 * 1e3);
        println!(
            "| {} | {} | {} | {} | {} | {:.3} / {:.3} ms | {:.2} s |",
            match kind {
                Kind::Constrained => "graph, socket, IK chain, spring",
                Kind::Plain => "graph, socket",
                Kind::Characters => "6 parts (4 on sockets, 1 in the field), ClipPlayer",
            },
            row.threads,
            ms(row.base),
            ms(row.validated),
            ms(row.unvalidated),
            (row.validated.0 - row.base.0) * 1e3,
            (row.unvalidated.0 - row.base.0) * 1e3,
            row.solve_all
        );
        return;
    }
    println!(
        "## {RIGS} rigs of {} vertices each, each driven by an animation graph with one socket \
         (and then one IK chain and one spring group too), and {RIGS} characters of 6 parts of \
         {} vertices, headless (MinimalPlugins), {cores} cores\n",
        (SIDE + 1) * (SIDE + 1),
        (PART_SIDE + 1) * (PART_SIDE + 1)
    );
    println!(
        "Frame times in ms, median | 95th percentile. *compute threads*: Bevy's compute pool \
         (the default leaves one on a 2-core machine; the other rows give it more)."
    );
    println!("*bind*: frames until all {RIGS} background solves (64 cells) are done.\n");
    println!(
        "| each rig | compute threads | empty app | | poses validated | | validation off | | plugin's share (validated / off) | bind |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let me = std::env::current_exe().expect("own path");
    let mut configs = vec![0];
    if cores >= 2 {
        configs.push(cores);
    }
    for kind in ["", "--constrained", "--characters"] {
        for &n in &configs {
            let mut run = std::process::Command::new(&me);
            run.arg(format!("--threads={n}"));
            if !kind.is_empty() {
                run.arg(kind);
            }
            let status = run.status().expect("re-run the bench");
            assert!(status.success(), "bench configuration {n} failed");
        }
    }
}
