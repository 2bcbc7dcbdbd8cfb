//! Loading a cage file, solving in the background, posing, and the mesh following exactly.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::ProblemStage;
use bevy_harmonic_cage::harmonic_cage::{self, Method, Problem, SolverKind};
use bevy_harmonic_cage::prelude::*;
use common::*;

#[test]
fn posed_mesh_equals_the_cores_deformation() {
    let (_dir, mut app, handle, rig) = ready_rig("posed", &u_file(64, 8.0), |_| {});

    // Pose the cage: the left leg's top moves right.
    let mut pose = app.world().get::<CagePose>(rig).unwrap().0.clone();
    pose[6].x += 0.3;
    pose[7].x += 0.3;
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
    app.update();

    let asset = asset(&app, &handle);
    let binding = harmonic_cage::bind(
        &asset.cage,
        &asset
            .positions
            .iter()
            .map(|p| p.as_dvec2())
            .collect::<Vec<_>>(),
        &asset.settings,
    )
    .unwrap();
    let expected = binding.deform(&pose).unwrap();
    assert_eq!(mesh_positions(&mut app, rig), expected);
    // And the mesh really moved.
    assert!(expected[4].x > asset.positions[4].x + 0.1);
}

#[test]
fn a_posed_mesh_is_announced_the_frame_it_changes() {
    // The renderer and the 2D bounds learn of changed meshes from Bevy's `AssetEvent<Mesh>`
    // messages, which Bevy sends in `PostUpdate`: the deform stage must run before that, or a
    // pose would be drawn (and culled) a frame late.
    let (_dir, mut app, _, rig) = ready_rig("announced", &u_file(32, 8.0), |_| {});
    app.update();
    let mesh = app.world().get::<Mesh2d>(rig).unwrap().0.id();
    // (A cursor, not the current buffer: headless frames are far shorter than a fixed time
    // step, and Bevy swaps message buffers on fixed steps.)
    let mut cursor = app
        .world()
        .resource::<Messages<AssetEvent<Mesh>>>()
        .get_cursor_current();
    let mut modified = |app: &App| {
        let messages = app.world().resource::<Messages<AssetEvent<Mesh>>>();
        let new: Vec<_> = cursor.read(messages).collect();
        new.contains(&&AssetEvent::Modified { id: mesh })
    };
    app.update();
    assert!(!modified(&app), "an unchanged pose writes nothing");
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0[6].x += 0.3;
    app.update();
    assert!(
        modified(&app),
        "the frame's pose is announced the same frame"
    );
}

#[test]
fn two_rigs_sharing_an_asset_own_their_meshes() {
    let dir = asset_dir("shared");
    std::fs::write(dir.join("u.cage.ron"), u_file(32, 8.0)).unwrap();
    let mut app = app(&dir);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let a = app.world_mut().spawn(CageRig::new(handle.clone())).id();
    let b = app.world_mut().spawn(CageRig::new(handle)).id();
    assert!(run_until(&mut app, |app| status(app, a)
        == RigStatus::Ready
        && status(app, b) == RigStatus::Ready));
    let mesh_a = app.world().get::<bevy::mesh::Mesh2d>(a).unwrap().0.clone();
    let mesh_b = app.world().get::<bevy::mesh::Mesh2d>(b).unwrap().0.clone();
    assert_ne!(mesh_a, mesh_b);
    let before_b = mesh_positions(&mut app, b);
    app.world_mut().get_mut::<CagePose>(a).unwrap().0[7].x -= 0.5;
    app.update();
    assert_eq!(mesh_positions(&mut app, b), before_b, "posing a moved b");
    assert_ne!(mesh_positions(&mut app, a), before_b);
}

#[test]
fn clip_playback_poses_the_cage_as_a_function_of_time() {
    let dir = asset_dir("clip");
    std::fs::write(dir.join("u.cage.ron"), u_file(32, 8.0)).unwrap();
    let mut app = app(&dir);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let mut player = ClipPlayer::new("sway");
    player.playing = false;
    player.time = 0.5;
    let rig = app
        .world_mut()
        .spawn((CageRig::new(handle.clone()), player))
        .id();
    assert!(run_until(&mut app, |app| status(app, rig) == RigStatus::Ready));
    app.update();
    let pose = app.world().get::<CagePose>(rig).unwrap().0.clone();
    assert!((pose[7].x - (-0.25)).abs() < 1e-6, "{pose:?}");
    // Looping: time 1.5 is time 0.5.
    app.world_mut().get_mut::<ClipPlayer>(rig).unwrap().time = 1.5;
    app.update();
    assert_eq!(app.world().get::<CagePose>(rig).unwrap().0, pose);
}

#[test]
fn two_hundred_rigs_in_one_app() {
    let dir = asset_dir("many");
    std::fs::write(dir.join("u.cage.ron"), u_file(32, 8.0)).unwrap();
    let mut app = app(&dir);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let rigs: Vec<Entity> = (0..200)
        .map(|_| {
            app.world_mut()
                .spawn((CageRig::new(handle.clone()), ClipPlayer::new("sway")))
                .id()
        })
        .collect();
    assert!(run_until(&mut app, |app| rigs
        .iter()
        .all(|r| status(app, *r) == RigStatus::Ready)));
    for _ in 0..5 {
        app.update();
    }
    let first = mesh_positions(&mut app, rigs[0]);
    assert_eq!(first.len(), 6);
}

#[test]
fn reloading_a_cage_with_more_vertices_keeps_the_mesh_quiet_until_the_new_solve() {
    let (dir, mut app, _, rig) = ready_rig("more-vertices", &u_file(32, 8.0), |app| {
        collect::<RigFailed>(app);
        collect::<CageProblem>(app);
    });
    let before = mesh_positions(&mut app, rig);
    // The same U with a ninth vertex halfway along the bottom.
    let nine = r#"(
    cage: [(0.0, 0.0), (1.2, -0.1), (2.4, 0.0), (2.4, 8.0), (1.4, 8.0), (1.4, 1.0), (1.0, 1.0), (1.0, 8.0), (0.0, 8.0)],
    mesh: (
        positions: [(0.2, 0.2), (0.8, 0.2), (0.2, 4.0), (0.8, 4.0), (0.2, 7.5), (0.8, 7.5)],
        triangles: [(0, 1, 3), (0, 3, 2), (2, 3, 5), (2, 5, 4)],
    ),
    solver: (method: Harmonic, cells: 128, tolerance: 1e-10),
)"#;
    std::fs::write(dir.join("u.cage.ron"), nine).unwrap();
    app.world().resource::<AssetServer>().reload("u.cage.ron");
    let bound_vertices = |app: &App| {
        app.world()
            .get::<RigBinding>(rig)
            .and_then(|b| b.binding.as_ref().map(|b| b.cage_vertices()))
    };
    let mut mismatched_frames = 0;
    assert!(run_until(&mut app, |app| {
        let pose = app.world().get::<CagePose>(rig).unwrap().0.len();
        if pose == 9 && bound_vertices(app) == Some(8) {
            // The new cage's pose, the old cage's binding: the mesh keeps its last good shape.
            mismatched_frames += 1;
            assert_eq!(mesh_positions(app, rig), before);
        }
        pose == 9 && bound_vertices(app) == Some(9) && status(app, rig) == RigStatus::Ready
    }));
    assert!(
        mismatched_frames > 0,
        "the frames between reload and re-solve were seen"
    );
    let (failed, problems) = (seen::<RigFailed>(&app), seen::<CageProblem>(&app));
    assert!(failed.is_empty(), "no RigFailed: {failed:?}");
    assert!(problems.is_empty(), "no problems: {problems:?}");
    // The binding reports which solver ran (the default: the graded mesh).
    let report = app.world().get::<RigBinding>(rig).unwrap();
    assert_eq!(
        (report.solver, report.method),
        (Some(SolverKind::Graded), Method::Harmonic)
    );
    assert_eq!(report.solver.unwrap().to_string(), "graded");
    // The new binding poses the new rest cage: the mesh is back at its rest positions.
    for (p, q) in mesh_positions(&mut app, rig).iter().zip(&before) {
        assert!(p.distance(*q) < 1e-5, "{p} vs {q}");
    }
}

#[test]
fn a_pose_of_the_wrong_length_is_reported_and_replaced() {
    let (_dir, mut app, _, rig) = ready_rig("wrong-pose", &u_file(32, 8.0), |app| {
        collect::<RigFailed>(app);
    });
    assert!(
        seen::<RigFailed>(&app).is_empty(),
        "a new rig's empty pose is expected"
    );
    let before = mesh_positions(&mut app, rig);
    // Game code writes a pose one vertex short.
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0.pop();
    app.update();
    let seen = seen::<RigFailed>(&app);
    assert_eq!(seen.len(), 1, "{seen:?}");
    assert_eq!(seen[0].entity, rig);
    assert_eq!(
        *seen[0].error,
        CageRigError::PoseLength { pose: 7, cage: 8 },
        "{}",
        seen[0].error
    );
    assert!(
        seen[0]
            .error
            .to_string()
            .contains("pose has 7 vertices but the cage has 8"),
        "{}",
        seen[0].error
    );
    // The rest pose took its place, and the rig goes on.
    assert_eq!(app.world().get::<CagePose>(rig).unwrap().0.len(), 8);
    assert_eq!(status(&app, rig), RigStatus::Ready);
    app.update();
    assert_eq!(mesh_positions(&mut app, rig), before);
}

#[test]
fn a_folding_pose_is_reported_and_validation_can_wait() {
    let (_dir, mut app, _, rig) = ready_rig("folding", &u_file(32, 8.0), |app| {
        collect::<CageProblem>(app);
    });
    app.update();
    let pose_problems = |app: &mut App| -> Vec<Problem> {
        take_seen::<CageProblem>(app)
            .into_iter()
            .filter(|p| p.entity == rig && p.stage == ProblemStage::Pose)
            .map(|p| p.kind)
            .collect()
    };
    assert_eq!(pose_problems(&mut app), vec![], "the rest pose is clean");

    // Mirror the left leg's top: the strip's upper triangles fold over.
    let rest = app.world().get::<CagePose>(rig).unwrap().0.clone();
    let mut folded = rest.clone();
    folded[6] = Vec2::new(-1.0, 8.0);
    folded[7] = Vec2::new(2.0, 8.0);
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = folded.clone();
    app.update();
    let found = pose_problems(&mut app);
    assert!(
        found
            .iter()
            .any(|k| matches!(k, Problem::FlippedTriangle { .. })),
        "{found:?}"
    );

    // With validation off the same pose, written again, is not checked ...
    app.world_mut()
        .resource_mut::<CageSettings>()
        .validate_poses = false;
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = rest.clone();
    app.update();
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = folded;
    app.update();
    assert_eq!(pose_problems(&mut app), vec![]);
    // ... until validation is turned on: the positions written meanwhile are checked then.
    app.world_mut()
        .resource_mut::<CageSettings>()
        .validate_poses = true;
    app.update();
    assert_eq!(pose_problems(&mut app), found);
}

#[test]
fn a_pose_walked_slowly_out_of_shape_gets_a_full_checks_messages_every_frame() {
    // The plugin skips the check of poses its last clean check vouches for; frame by frame, the
    // messages must still be those of a full check of that frame's positions. The left leg (the
    // mesh's) leans right over a short right leg: the cage stays simple, and the mesh's long
    // edges come to cut the corner between the legs.
    let (_dir, mut app, handle, rig) = ready_rig("walked", &u_file(32, 1.5), |app| {
        collect::<CageProblem>(app);
    });
    app.update();
    let asset = asset(&app, &handle);
    let check = harmonic_cage::PoseCheck::new(&asset.rest_mesh(), &asset.triangles);
    let rest = app.world().get::<CagePose>(rig).unwrap().0.clone();
    let mut leaning = rest.clone();
    leaning[6] = Vec2::new(4.0, 8.0);
    leaning[7] = Vec2::new(3.0, 8.0);
    take_seen::<CageProblem>(&mut app);
    let (mut clean, mut troubled) = (0, 0);
    for frame in 0..=300 {
        let t = frame as f32 / 300.0;
        let pose: Vec<Vec2> = rest
            .iter()
            .zip(&leaning)
            .map(|(a, b)| a.lerp(*b, t))
            .collect();
        app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
        app.update();
        let found: Vec<Problem> = take_seen::<CageProblem>(&mut app)
            .into_iter()
            .filter(|p| p.entity == rig && p.stage == ProblemStage::Pose)
            .map(|p| p.kind)
            .collect();
        let expected: Vec<Problem> = check.check(&pose, &mesh_positions(&mut app, rig));
        assert_eq!(found, expected, "frame {frame}");
        let cage_problem = expected.iter().any(|k| {
            matches!(
                k,
                Problem::CageSelfIntersection { .. } | Problem::CageDegenerate { .. }
            )
        });
        assert!(!cage_problem, "the leaning cage stays simple: {expected:?}");
        if expected.is_empty() {
            clean += 1;
        } else {
            troubled += 1;
        }
    }
    assert!(
        clean > 10 && troubled > 10,
        "{clean} clean, {troubled} troubled frames"
    );
}
