//! Loading a cage file, solving in the background, posing, and the mesh following exactly.

mod common;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage;
use bevy_harmonic_cage::prelude::*;
use common::*;

#[test]
fn posed_mesh_equals_the_cores_deformation() {
    let dir = asset_dir("posed");
    std::fs::write(dir.join("u.cage.ron"), u_file(64, 8.0)).unwrap();
    let mut app = app(&dir);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let rig = app.world_mut().spawn(CageRig::new(handle.clone())).id();
    assert!(
        run_until(&mut app, |app| status(app, rig) == RigStatus::Ready),
        "{:?}",
        status(&app, rig)
    );

    // Pose the cage: the left leg's top moves right.
    let mut pose = app.world().get::<CagePose>(rig).unwrap().0.clone();
    pose[6].x += 0.3;
    pose[7].x += 0.3;
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
    app.update();

    let asset = app
        .world()
        .resource::<Assets<CageAsset>>()
        .get(&handle)
        .unwrap()
        .clone();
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
