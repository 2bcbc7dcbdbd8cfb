//! A headless app and cage files for the plugin's tests.
#![allow(dead_code)]

use std::path::Path;

use bevy::prelude::*;
use bevy_harmonic_cage::RigWarning;
use bevy_harmonic_cage::prelude::*;

/// A fresh asset folder for one test, removed when the test ends (it reads as a [`Path`]).
pub struct AssetDir(tempfile::TempDir);

impl std::ops::Deref for AssetDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

/// A fresh asset folder for one test.
pub fn asset_dir(name: &str) -> AssetDir {
    let prefix = format!("bevy_harmonic_cage_{name}_");
    AssetDir(tempfile::Builder::new().prefix(&prefix).tempdir().unwrap())
}

/// A rig of the cage file `file`, written as `u.cage.ron` in a fresh folder, and solved: the
/// folder (keep it for the test's length), the app, the rig's asset and its entity. `setup` runs
/// on the app before the rig is spawned (to register message collectors, say).
pub fn ready_rig(
    name: &str,
    file: &str,
    setup: impl FnOnce(&mut App),
) -> (AssetDir, App, Handle<CageAsset>, Entity) {
    let dir = asset_dir(name);
    std::fs::write(dir.join("u.cage.ron"), file).unwrap();
    let mut app = app(&dir);
    setup(&mut app);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let rig = app.world_mut().spawn(CageRig::new(handle.clone())).id();
    wait_ready(&mut app, rig);
    (dir, app, handle, rig)
}

/// The workspace's assets folder: the example character (`character.cage.ron`) and its picture.
pub fn assets() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets"))
}

/// A fresh asset folder holding a copy of the example character (its file and its picture), for
/// a test that writes beside it.
pub fn character_copy(name: &str) -> AssetDir {
    let dir = asset_dir(name);
    for file in ["character.cage.ron", "character.png"] {
        std::fs::copy(assets().join(file), dir.join(file)).unwrap();
    }
    dir
}

/// The example character from the workspace's assets, its rig spawned with `extra` and solved:
/// the app, the asset and the rig. `setup` runs on the app before the rig is spawned.
pub fn ready_character(
    extra: impl Bundle,
    setup: impl FnOnce(&mut App),
) -> (App, Handle<CageAsset>, Entity) {
    let mut app = app(assets());
    setup(&mut app);
    let (handle, rig) = spawn_character(&mut app, extra);
    wait_ready(&mut app, rig);
    (app, handle, rig)
}

/// Loads `character.cage.ron` from the app's asset folder and spawns a rig of it with `extra`
/// (not solved yet).
pub fn spawn_character(app: &mut App, extra: impl Bundle) -> (Handle<CageAsset>, Entity) {
    let handle: Handle<CageAsset> = app
        .world()
        .resource::<AssetServer>()
        .load("character.cage.ron");
    let rig = app
        .world_mut()
        .spawn((CageRig::new(handle.clone()), extra))
        .id();
    (handle, rig)
}

/// Runs the app until `rig` is ready (solved), failing the test with its status if it never is.
pub fn wait_ready(app: &mut App, rig: Entity) {
    assert!(
        run_until(app, |app| status(app, rig) == RigStatus::Ready),
        "{:?}",
        status(app, rig)
    );
}

/// The rig's pose as its mesh follows it (the constrained pose: the animated one after handles,
/// IK and springs).
pub fn pose(app: &App, rig: Entity) -> Vec<Vec2> {
    app.world().get::<ConstrainedPose>(rig).unwrap().0.clone()
}

/// The centroid of `group` (vertex indices) in `points`.
pub fn centroid(points: &[Vec2], group: &[usize]) -> Vec2 {
    group.iter().map(|&v| points[v]).sum::<Vec2>() / group.len() as f32
}

/// The [`RigWarning`]s seen so far (see [`collect`]) whose message contains `needle`.
pub fn warnings_about<'a>(app: &'a App, needle: &str) -> Vec<&'a RigWarning> {
    seen::<RigWarning>(app)
        .iter()
        .filter(|w| w.message.contains(needle))
        .collect()
}

/// A headless app: MinimalPlugins, assets from `dir` (not watched), meshes, animation, transforms
/// and the plugin.
pub fn app(dir: &Path) -> App {
    app_watching(dir, false)
}

/// [`app`], with the asset server watching for changes (hot reload) or not. Reloads in tests
/// happen when a test asks (`AssetServer::reload`); watching, the file watcher (on in a
/// workspace build, for the examples) would also notice each write.
pub fn app_watching(dir: &Path, watch: bool) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.to_string_lossy().into_owned(),
            watch_for_changes_override: Some(watch),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins,
    ));
    app
}

/// Runs until the rig's status is `Failed`, and returns its error.
pub fn failed(app: &mut App, rig: Entity) -> std::sync::Arc<CageRigError> {
    assert!(run_until(app, |app| matches!(
        status(app, rig),
        RigStatus::Failed { .. }
    )));
    match status(app, rig) {
        RigStatus::Failed { error } => error,
        other => unreachable!("{other:?}"),
    }
}

/// Solves the cage file `name` in `dir` as `harmonic-cage bake` does, and writes its baked
/// weights beside it.
pub fn bake_beside(dir: &Path, name: &str) {
    let rig = bevy_harmonic_cage::Rig::load(&dir.join(name), &Default::default()).unwrap();
    // Every bound point: the mesh's vertices and the sockets' frame points.
    let solved = rig.bind_all().unwrap();
    let baked = bevy_harmonic_cage::harmonic_cage_rig::baked_path(name);
    std::fs::write(
        dir.join(baked),
        bevy_harmonic_cage::harmonic_cage::write_baked(&solved, rig.bake_key()).unwrap(),
    )
    .unwrap();
}

/// Every message of type `M` sent after [`collect`], for a test to read.
#[derive(Resource)]
pub struct Seen<M: Send + Sync + 'static>(pub Vec<M>);

/// Keeps every `M` message the app sends from now on in [`Seen<M>`].
pub fn collect<M: Message + Clone>(app: &mut App) {
    fn gather<M: Message + Clone>(mut reader: MessageReader<M>, mut seen: ResMut<Seen<M>>) {
        seen.0.extend(reader.read().cloned());
    }
    app.insert_resource(Seen::<M>(Vec::new()))
        .add_systems(Last, gather::<M>);
}

/// The `M` messages collected so far.
pub fn seen<M: Message>(app: &App) -> &[M] {
    &app.world().resource::<Seen<M>>().0
}

/// The `M` messages collected since the last call, taken.
pub fn take_seen<M: Message>(app: &mut App) -> Vec<M> {
    std::mem::take(&mut app.world_mut().resource_mut::<Seen<M>>().0)
}

/// Runs frames until `done`, for at most a minute; returns whether `done` became true.
pub fn run_until(app: &mut App, mut done: impl FnMut(&mut App) -> bool) -> bool {
    // Bounded by time, not frames: loads and solves run on Bevy's task pools at the machine's
    // speed, and a busy loop of empty frames would only take their cores.
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(60) {
        app.update();
        if done(app) {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
    false
}

/// A U-shaped cage with a small strip mesh in its left leg, and one clip.
pub fn u_file(cells: u32, right_leg_top: f32) -> String {
    u_file_on(cells, right_leg_top, "Graded")
}

/// [`u_file`] solved by `grid_solver` (`Multigrid`: a long solve at a few hundred cells that
/// stops within a V-cycle of a cancel, for the tests of cancelled solves).
pub fn u_file_on(cells: u32, right_leg_top: f32, grid_solver: &str) -> String {
    format!(
        r#"(
    cage: [(0.0, 0.0), (2.4, 0.0), (2.4, {right_leg_top}), (1.4, {right_leg_top}), (1.4, 1.0), (1.0, 1.0), (1.0, 8.0), (0.0, 8.0)],
    mesh: (
        positions: [(0.2, 0.2), (0.8, 0.2), (0.2, 4.0), (0.8, 4.0), (0.2, 7.5), (0.8, 7.5)],
        triangles: [(0, 1, 3), (0, 3, 2), (2, 3, 5), (2, 5, 4)],
    ),
    solver: (method: Harmonic, cells: {cells}, tolerance: 1e-10, grid_solver: {grid_solver}),
    clips: {{
        "sway": (looping: true, keys: [
            (time: 0.0, pose: [(0.0, 0.0), (2.4, 0.0), (2.4, {right_leg_top}), (1.4, {right_leg_top}), (1.4, 1.0), (1.0, 1.0), (1.0, 8.0), (0.0, 8.0)]),
            (time: 1.0, pose: [(0.0, 0.0), (2.4, 0.0), (2.4, {right_leg_top}), (1.4, {right_leg_top}), (1.4, 1.0), (1.0, 1.0), (0.5, 8.0), (-0.5, 8.0)]),
        ]),
    }},
)"#
    )
}

/// The loaded cage asset of `handle` (a copy).
pub fn asset(app: &App, handle: &Handle<CageAsset>) -> CageAsset {
    app.world()
        .resource::<Assets<CageAsset>>()
        .get(handle)
        .expect("the cage asset is loaded")
        .clone()
}

/// The rig's mesh positions.
pub fn mesh_positions(app: &mut App, entity: Entity) -> Vec<Vec2> {
    let handle = app
        .world()
        .get::<bevy::mesh::Mesh2d>(entity)
        .unwrap()
        .0
        .clone();
    let meshes = app.world().resource::<Assets<Mesh>>();
    let mesh = meshes.get(&handle).unwrap();
    match mesh.attribute(Mesh::ATTRIBUTE_POSITION).unwrap() {
        bevy::mesh::VertexAttributeValues::Float32x3(v) => {
            v.iter().map(|p| Vec2::new(p[0], p[1])).collect()
        }
        _ => panic!("positions are Float32x3"),
    }
}

pub fn status(app: &App, entity: Entity) -> RigStatus {
    app.world().get::<RigStatus>(entity).unwrap().clone()
}
