//! The animated pose and the constrained pose apart: `CagePose` is what animation and game code
//! write, `ConstrainedPose` what handles, IK and springs make of it. With no constraint left (the
//! last handle or chain despawned, the springs held by `SpringsOff`) the constrained pose is the
//! animated one, the same frame; springs see a rig carried by a moving parent as they see one
//! moving itself.

use crate::common;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::prelude::*;
use common::*;

fn animated(app: &App, rig: Entity) -> Vec<Vec2> {
    app.world().get::<CagePose>(rig).unwrap().0.clone()
}

/// The example character held still (no springs), with `child` spawned under it and moved to
/// `at` until the constrained pose is off the animated one.
fn constrained_by(child: impl Bundle, at: Vec2) -> (App, Entity, Entity) {
    let (mut app, _, rig) = ready_character(SpringsOff, |_| {});
    let child = app.world_mut().spawn((child, ChildOf(rig))).id();
    app.update();
    app.world_mut()
        .get_mut::<Transform>(child)
        .unwrap()
        .translation = at.extend(0.0);
    app.update();
    assert_ne!(
        pose(&app, rig),
        animated(&app, rig),
        "the constraint moved the pose"
    );
    (app, rig, child)
}

#[test]
fn despawning_the_last_handle_or_chain_gives_the_animated_pose_the_same_frame() {
    let cases: [(&str, Box<dyn Fn(&mut World, Entity) -> Entity>, Vec2); 3] = [
        (
            "handle",
            Box::new(|w, rig| w.spawn((CageHandle::group("hand_r"), ChildOf(rig))).id()),
            Vec2::new(90.0, 40.0),
        ),
        (
            "two-bone chain",
            Box::new(|w, rig| {
                w.spawn((CageIk::two_bone("hip_r", "knee_r", "foot_r"), ChildOf(rig)))
                    .id()
            }),
            Vec2::new(40.0, -60.0),
        ),
        (
            "aim",
            Box::new(|w, rig| {
                w.spawn((CageIk::aim("shoulder_l", "hand_l"), ChildOf(rig)))
                    .id()
            }),
            Vec2::new(-200.0, 150.0),
        ),
    ];
    for (what, spawn, at) in cases {
        let (mut app, rig, first) = constrained_by(CageHandle::group("hand_l"), at);
        // A second constraint of the kind under test, moved off too; then both go, one per
        // frame: the pose follows what is left, and with nothing left it is the animated one.
        let second = spawn(app.world_mut(), rig);
        app.update();
        app.world_mut()
            .get_mut::<Transform>(second)
            .unwrap()
            .translation = at.extend(0.0);
        app.update();
        app.world_mut().entity_mut(first).despawn();
        app.update();
        assert_ne!(pose(&app, rig), animated(&app, rig), "{what}: one is left");
        app.world_mut().entity_mut(second).despawn();
        app.update();
        assert_eq!(pose(&app, rig), animated(&app, rig), "{what}: none is left");
        // And the mesh follows it: still on the next frames.
        let mesh = mesh_positions(&mut app, rig);
        app.update();
        assert_eq!(mesh_positions(&mut app, rig), mesh, "{what}");
    }
}

#[test]
fn a_handle_whose_weight_goes_to_zero_leaves_nothing_behind() {
    for weight in [0.0, f32::NAN] {
        let (mut app, rig, hand) =
            constrained_by(CageHandle::group("hand_r"), Vec2::new(80.0, 0.0));
        app.world_mut().get_mut::<CageHandle>(hand).unwrap().weight = weight;
        app.update();
        assert_eq!(pose(&app, rig), animated(&app, rig), "weight {weight}");
    }
}

/// The character, its springs free, swung left and right for `frames` frames of 1/60 s.
fn swung(frames: usize) -> (App, Entity) {
    let (mut app, _, rig) = ready_character(SpringsOff, |app| {
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            1.0 / 60.0,
        )));
    });
    app.world_mut().entity_mut(rig).remove::<SpringsOff>();
    for frame in 0..frames {
        let x = 40.0 * (frame as f32 * 0.3).sin();
        app.world_mut()
            .get_mut::<Transform>(rig)
            .unwrap()
            .translation
            .x = x;
        app.update();
    }
    (app, rig)
}

#[test]
fn springs_off_on_a_still_rig_gives_the_animated_pose_the_same_frame() {
    // Stopped at every phase of the swing, the rig standing still from then on.
    for frames in [7, 12, 19, 26] {
        let (mut app, rig) = swung(frames);
        app.update();
        assert_ne!(pose(&app, rig), animated(&app, rig), "the ponytail swings");
        app.world_mut().entity_mut(rig).insert(SpringsOff);
        app.update();
        assert_eq!(
            pose(&app, rig),
            animated(&app, rig),
            "after {frames} frames"
        );
        for _ in 0..3 {
            app.update();
            assert_eq!(pose(&app, rig), animated(&app, rig));
        }
    }
}

#[test]
fn a_rig_carried_by_a_moving_parent_swings_as_one_that_moves_itself() {
    let mut app = app(assets());
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / 60.0,
    )));
    let carrier = app
        .world_mut()
        .spawn((Transform::default(), Visibility::default()))
        .id();
    let (_, carried) = spawn_character(&mut app, (SpringsOff, ChildOf(carrier)));
    let (_, walking) = spawn_character(&mut app, SpringsOff);
    wait_ready(&mut app, carried);
    wait_ready(&mut app, walking);
    for rig in [carried, walking] {
        app.world_mut().entity_mut(rig).remove::<SpringsOff>();
    }
    let (mut largest, mut swing) = (0.0f32, 0.0f32);
    // Starts and stops (where a frame late shows most), turns and a scale on the way.
    for frame in 0..240 {
        let t = frame as f32 / 60.0;
        let x = if (0.5..2.5).contains(&t) {
            120.0 * (t - 0.5).min(1.0) - 60.0 * (t - 1.5).max(0.0)
        } else if t >= 2.5 {
            60.0
        } else {
            0.0
        };
        let turn = if t > 3.0 { 0.4 } else { 0.0 };
        let place = Transform::from_xyz(x, 0.3 * x, 0.0)
            .with_rotation(Quat::from_rotation_z(turn))
            .with_scale(Vec3::splat(if t > 3.5 { 1.5 } else { 1.0 }));
        *app.world_mut().get_mut::<Transform>(carrier).unwrap() = place;
        *app.world_mut().get_mut::<Transform>(walking).unwrap() = place;
        app.update();
        let (a, b) = (pose(&app, carried), pose(&app, walking));
        for ((p, q), r) in a.iter().zip(&b).zip(&animated(&app, walking)) {
            largest = largest.max(p.distance(*q));
            swing = swing.max(q.distance(*r));
        }
    }
    // The springs did swing (a frame's lag would show), and both rigs alike.
    assert!(swing > 1.0, "the ponytail swung {swing}");
    assert!(largest < 1e-4, "carried and walking differ by {largest}");
}

#[test]
fn the_animated_pose_is_never_written_by_the_constraints() {
    let (mut app, rig, hand) = constrained_by(CageHandle::group("hand_r"), Vec2::new(80.0, 0.0));
    let before = animated(&app, rig);
    for k in 0..10 {
        app.world_mut()
            .get_mut::<Transform>(hand)
            .unwrap()
            .translation += Vec3::new(3.0 * k as f32, 0.0, 0.0);
        app.update();
        assert_eq!(animated(&app, rig), before);
    }
}
