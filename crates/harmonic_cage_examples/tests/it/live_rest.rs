//! The editor's live rest-cage editing, headless: while a rest vertex is dragged the character
//! re-binds at the live resolution, each edit waiting for the last re-bind (not one per frame),
//! the pose keeps its offsets from the rest, the mesh is the core's deformation of the new
//! binding, and on release the rest cage is bound at the full resolution.

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage::{
    BindSettings, Cage, HarmonicSolver, Outside, Resolution, bind,
};
use bevy_harmonic_cage::prelude::*;
use harmonic_cage_examples::editor::{Editor, LIVE_CELLS, RestEdit, apply_rest_edit};
use harmonic_cage_examples::{CHARACTER, Player};

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets").into(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        HarmonicCagePlugins,
    ))
    .init_resource::<Editor>()
    .init_resource::<RestEdit>()
    .init_resource::<Readies>()
    .add_systems(Update, apply_rest_edit)
    .add_systems(Last, count_readies);
    app
}

/// `RigReady` messages so far: one per binding that lands.
#[derive(Resource, Default)]
struct Readies(usize);

fn count_readies(mut reader: MessageReader<RigReady>, mut readies: ResMut<Readies>) {
    readies.0 += reader.read().count();
}

/// Whether every hand-over so far has landed as a binding (one `RigReady` each, after the
/// first binding's).
fn caught_up(app: &App) -> bool {
    app.world().resource::<Readies>().0 == 1 + app.world().resource::<RestEdit>().handed
}

fn run_until(app: &mut App, mut done: impl FnMut(&mut App) -> bool) -> bool {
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

fn status(app: &App, rig: Entity) -> RigStatus {
    app.world().get::<RigStatus>(rig).unwrap().clone()
}

fn mesh_positions(app: &App, rig: Entity) -> Vec<Vec2> {
    let handle = &app.world().get::<Mesh2d>(rig).unwrap().0;
    let mesh = app.world().resource::<Assets<Mesh>>().get(handle).unwrap();
    match mesh.attribute(Mesh::ATTRIBUTE_POSITION).unwrap() {
        bevy::mesh::VertexAttributeValues::Float32x3(v) => {
            v.iter().map(|p| Vec2::new(p[0], p[1])).collect()
        }
        other => panic!("{other:?}"),
    }
}

/// The rest cage the rig is bound to, read from its asset.
fn bound_rest(app: &App, rig: Entity) -> Vec<Vec2> {
    let handle = &app.world().get::<CageRig>(rig).unwrap().asset;
    app.world()
        .resource::<Assets<CageAsset>>()
        .get(handle)
        .unwrap()
        .rest_pose()
}

#[test]
fn dragging_a_rest_vertex_rebinds_live_and_keeps_the_pose_relative_to_the_rest() {
    let mut app = app();
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load(CHARACTER);
    let rig = app
        .world_mut()
        .spawn((Player, CageRig::new(handle.clone())))
        .id();
    assert!(
        run_until(&mut app, |app| status(app, rig) == RigStatus::Ready),
        "{:?}",
        status(&app, rig)
    );
    let rest = bound_rest(&app, rig);
    let (mesh_rest, triangles) = {
        let asset = app
            .world()
            .resource::<Assets<CageAsset>>()
            .get(&handle)
            .unwrap();
        (asset.rest_mesh(), asset.triangles.len())
    };
    assert!(triangles > 1000);
    // A pose: the right arm raised (vertices 17 and 18), so there are offsets to keep.
    let mut pose = rest.clone();
    for v in [17, 18] {
        pose[v] += Vec2::new(0.0, 12.0);
    }
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();

    // Drag the head's top vertex up, 4 units a step, the way the editor's drag does: the rest
    // vertex and the posed one move together.
    let head = 0;
    let mut updates = 0;
    for step in 1..=5 {
        let delta = Vec2::new(0.0, 4.0);
        {
            let start = rest.clone();
            let mut edit = app.world_mut().resource_mut::<RestEdit>();
            edit.dragging = true;
            edit.moved(|| start, head, delta);
        }
        pose[head] += delta;
        app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
        // Bound to this step's rest cage, at the live resolution.
        let mut wanted = rest.clone();
        wanted[head].y += 4.0 * step as f32;
        assert!(
            run_until(&mut app, |app| {
                updates += 1;
                let binding = app.world().get::<RigBinding>(rig).unwrap();
                bound_rest(app, rig) == wanted
                    && caught_up(app)
                    && status(app, rig) == RigStatus::Ready
                    && binding.cells.0.max(binding.cells.1) == LIVE_CELLS
                    && binding.binding.is_some()
            }),
            "step {step}: {:?}",
            status(&app, rig)
        );
        // The pose kept its offsets from the (new) rest: the arm is still raised by 12.
        let now = app.world().get::<CagePose>(rig).unwrap().0.clone();
        for v in [17, 18] {
            assert!((now[v] - wanted[v] - Vec2::new(0.0, 12.0)).length() < 1e-4);
        }
        assert_eq!(now[head], wanted[head]);
    }
    let handed = app.world().resource::<RestEdit>().handed;
    assert_eq!(
        handed, 5,
        "one hand-over per step, not one per frame ({updates} frames)"
    );

    // A drag that moves every frame, at 60 frames a second: edits wait for the last re-bind
    // rather than cancel it, so fewer hand-overs than frames, several of them landing while the
    // mouse moves, and the last edit bound at the end.
    let frames = 60;
    let readies_before = app.world().resource::<Readies>().0;
    for _ in 0..frames {
        let delta = Vec2::new(0.0, 0.1);
        let start = rest.clone();
        app.world_mut()
            .resource_mut::<RestEdit>()
            .moved(|| start, head, delta);
        pose[head] += delta;
        app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
        app.update();
        // Frames a game's length apart (a second of dragging in all).
        std::thread::sleep(std::time::Duration::from_millis(16));
    }
    let landed_while_moving = app.world().resource::<Readies>().0 - readies_before;
    let moving_handed = app.world().resource::<RestEdit>().handed - handed;
    eprintln!(
        "{moving_handed} hand-overs, {landed_while_moving} bindings landed in {frames} frames"
    );
    assert!(
        moving_handed < frames && landed_while_moving >= 2,
        "{moving_handed} hand-overs and {landed_while_moving} bindings in {frames} frames"
    );
    let mut wanted = rest.clone();
    wanted[head].y += 20.0 + 0.1 * frames as f32;
    assert!(run_until(&mut app, |app| {
        caught_up(app)
            && !app.world().resource::<RestEdit>().pending
            && status(app, rig) == RigStatus::Ready
    }));
    assert!((bound_rest(&app, rig)[head] - wanted[head]).length() < 1e-3);

    // The mesh is the core's deformation of the binding of the edited rest cage.
    let check = |app: &mut App, cells: u32| {
        let wanted = bound_rest(app, rig);
        let cage = Cage::from_vec2(&wanted).unwrap();
        let settings = BindSettings {
            resolution: Resolution::CellsOnLongerSide(cells),
            solver: HarmonicSolver::Graded,
            outside: Outside::Error,
            ..BindSettings::default()
        };
        let binding = bind(&cage, &mesh_rest, &settings).unwrap();
        app.update();
        let pose = app.world().get::<CagePose>(rig).unwrap().0.clone();
        let expected = binding.deform(&pose).unwrap();
        let got = mesh_positions(app, rig);
        let worst = got
            .iter()
            .zip(&expected)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-3,
            "{cells} cells: mesh {worst} from the core's deformation"
        );
    };
    check(&mut app, LIVE_CELLS);

    // Release: bound once more at the full resolution (the editor's 128 cells).
    app.world_mut().resource_mut::<RestEdit>().dragging = false;
    assert!(run_until(&mut app, |app| {
        let binding = app.world().get::<RigBinding>(rig).unwrap();
        caught_up(app)
            && status(app, rig) == RigStatus::Ready
            && binding.cells.0.max(binding.cells.1) == 128
    }));
    check(&mut app, 128);
}
