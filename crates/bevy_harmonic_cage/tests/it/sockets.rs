//! Sockets: a `CageSocket` child of a rig is placed where the core's deformation puts its point,
//! turned with the deformation's local frame, the frame the pose is set; what hangs under it is
//! drawn there that frame (no lag).

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage::{self, Binding};
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{RigWarning, Socket};
use common::*;

/// The example character, solved, with a socket child for each of its sockets. Its ponytail's
/// springs are held still ([`SpringsOff`]): these tests set poses and compare the sockets with
/// the core's deformation of exactly those poses.
fn character() -> (App, Handle<CageAsset>, Entity, Vec<(String, Entity)>) {
    let (mut app, handle, rig) = ready_character(SpringsOff, |_| {});
    let names: Vec<String> = asset(&app, &handle)
        .rigging
        .sockets
        .keys()
        .cloned()
        .collect();
    assert!(names.len() >= 3, "the character has its sockets");
    let sockets = names
        .into_iter()
        .map(|name| {
            let socket = app
                .world_mut()
                .spawn((CageSocket::new(name.clone()).with_scale(), ChildOf(rig)))
                .id();
            (name, socket)
        })
        .collect();
    app.update();
    (app, handle, rig, sockets)
}

/// The core's own binding of a socket's three frame points (bound alone, not with the mesh).
fn socket_binding(asset: &CageAsset, socket: &Socket) -> Binding {
    let points: Vec<_> = socket.frame_points().iter().map(|p| p.as_dvec2()).collect();
    harmonic_cage::bind(&asset.cage, &points, &asset.settings).unwrap()
}

fn set_pose(app: &mut App, rig: Entity, pose: &[Vec2]) {
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.to_vec();
}

/// Angle between two angles, in `[0, pi]`.
fn angle_between(a: f32, b: f32) -> f32 {
    (a - b + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

#[test]
fn a_socket_is_where_the_core_deforms_its_point_at_every_key_of_every_clip() {
    let (mut app, handle, rig, sockets) = character();
    let asset = asset(&app, &handle);
    let mut checked = 0;
    for (clip_name, clip) in &asset.clips {
        for (key, (time, pose)) in clip.keys.iter().enumerate() {
            set_pose(&mut app, rig, pose);
            app.update();
            for (name, entity) in &sockets {
                let socket = asset.rigging.sockets[name];
                let deformed = socket_binding(&asset, &socket).deform(pose).unwrap();
                let frame = socket.frame([deformed[0], deformed[1], deformed[2]]);
                let placed = *app.world().get::<Transform>(*entity).unwrap();
                let at = format!("clip `{clip_name}` key {key} (t = {time}), socket `{name}`");
                assert!(
                    placed.translation.truncate().distance(frame.position) <= 1e-4,
                    "{at}: {} against {}",
                    placed.translation,
                    frame.position
                );
                let turned = (placed.rotation * Vec3::X).truncate();
                let angle = turned.y.atan2(turned.x);
                assert!(
                    angle_between(angle, frame.rotation).abs() < 1e-4,
                    "{at}: rotation {angle} against the frame's {}",
                    frame.rotation
                );
                assert!(
                    placed.scale.truncate().distance(frame.scale) < 1e-3,
                    "{at}: scale {} against {}",
                    placed.scale,
                    frame.scale
                );
                checked += 1;
            }
        }
    }
    assert!(
        checked >= 3 * 10,
        "every key of every clip: {checked} checks"
    );
}

#[test]
fn a_socket_turns_moves_and_scales_with_a_rigid_motion_of_the_cage() {
    // A rotation, a scale and a shift of the whole cage are reproduced exactly by the weights
    // (linear precision): each socket turns by the same angle from its rest direction, moves
    // with the same map and scales by the same factor. Swept over angles and scales.
    let (mut app, handle, rig, sockets) = character();
    let asset = asset(&app, &handle);
    let rest = asset.rest_pose();
    for step in 0..12 {
        let angle = -2.9 + 0.5 * step as f32;
        let scale = 0.6 + 0.15 * (step % 5) as f32;
        let shift = Vec2::new(13.0 * step as f32 - 60.0, 7.5 - 3.0 * step as f32);
        let turn = Vec2::from_angle(angle);
        let map = |p: Vec2| shift + turn.rotate(p) * scale;
        set_pose(
            &mut app,
            rig,
            &rest.iter().map(|p| map(*p)).collect::<Vec<_>>(),
        );
        app.update();
        for (name, entity) in &sockets {
            let socket = asset.rigging.sockets[name];
            let placed = *app.world().get::<Transform>(*entity).unwrap();
            let tolerance = 1e-3 * asset.cage.diagonal() as f32;
            assert!(
                placed.translation.truncate().distance(map(socket.at)) < tolerance,
                "step {step}, `{name}`: {} against {}",
                placed.translation,
                map(socket.at)
            );
            let turned = (placed.rotation * Vec3::X).truncate();
            let expected = socket.direction.y.atan2(socket.direction.x) + angle;
            assert!(
                angle_between(turned.y.atan2(turned.x), expected).abs() < 2e-3,
                "step {step}, `{name}`: turned {turned} against {expected}"
            );
            assert!(
                (placed.scale.truncate() - Vec2::splat(scale))
                    .abs()
                    .max_element()
                    < 2e-3,
                "step {step}, `{name}`: scale {} against {scale}",
                placed.scale
            );
        }
    }
}

#[test]
fn what_hangs_on_a_socket_is_placed_there_the_frame_the_pose_is_set() {
    let (mut app, handle, rig, sockets) = character();
    let asset = asset(&app, &handle);
    // The rig placed, turned and scaled in the world; a sprite under the socket, offset along it.
    *app.world_mut().get_mut::<Transform>(rig).unwrap() = Transform::from_xyz(-120.0, 40.0, 1.0)
        .with_rotation(Quat::from_rotation_z(0.3))
        .with_scale(Vec3::new(-0.5, 0.5, 1.0));
    let (name, socket) = sockets
        .iter()
        .find(|(name, _)| name == "grip_r")
        .cloned()
        .expect("the character has a grip_r socket");
    let offset = Transform::from_xyz(30.0, 0.0, 0.1);
    let sprite = app.world_mut().spawn((offset, ChildOf(socket))).id();
    app.update();
    let clip = &asset.clips["walk"];
    for (key, (_, pose)) in clip.keys.iter().enumerate() {
        set_pose(&mut app, rig, pose);
        app.update();
        // This frame's pose, deformed by the core, through the rig's transform: no frame late.
        let socket_def = asset.rigging.sockets[&name];
        let d = socket_binding(&asset, &socket_def).deform(pose).unwrap();
        let frame = socket_def.frame([d[0], d[1], d[2]]);
        let local = Transform::from_translation(frame.position.extend(0.0))
            .with_rotation(Quat::from_rotation_z(frame.rotation))
            .with_scale(frame.scale.extend(1.0));
        let rig_global = *app.world().get::<GlobalTransform>(rig).unwrap();
        let expected = rig_global * GlobalTransform::from(local) * GlobalTransform::from(offset);
        let got = *app.world().get::<GlobalTransform>(sprite).unwrap();
        assert!(
            got.translation().distance(expected.translation()) < 1e-2,
            "key {key}: the sprite is at {} where the socket puts it at {}",
            got.translation(),
            expected.translation()
        );
    }
}

#[test]
fn baked_weights_carry_the_sockets() {
    // The character baked beside a copy of it: the rig binds from the baked file (no solve), and
    // its sockets are where a solve puts them.
    let dir = character_copy("baked-sockets");
    bake_beside(&dir, "character.cage.ron");
    let mut app = app(&dir);
    let (handle, rig) = spawn_character(&mut app, ());
    let grip = app
        .world_mut()
        .spawn((CageSocket::new("grip_r"), ChildOf(rig)))
        .id();
    assert!(run_until(&mut app, |app| status(app, rig) == RigStatus::Ready));
    assert!(
        app.world().get::<RigBinding>(rig).unwrap().baked,
        "bound from the baked file"
    );
    let asset = asset(&app, &handle);
    let pose = &asset.clips["jump"].keys[1].1;
    set_pose(&mut app, rig, pose);
    app.update();
    let socket = asset.rigging.sockets["grip_r"];
    let d = socket_binding(&asset, &socket).deform(pose).unwrap();
    let placed = app
        .world()
        .get::<Transform>(grip)
        .unwrap()
        .translation
        .truncate();
    assert!(placed.distance(d[0]) < 1e-4, "{placed} against {}", d[0]);
}

#[test]
fn a_socket_the_file_does_not_name_is_reported_once() {
    let (mut app, _, rig, _) = character();
    collect::<RigWarning>(&mut app);
    app.world_mut()
        .spawn((CageSocket::new("tail"), ChildOf(rig)));
    for _ in 0..5 {
        app.update();
    }
    let warnings = warnings_about(&app, "socket `tail`");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].message.contains("grip_r"),
        "names the file's sockets"
    );
    assert_eq!(warnings[0].entity, rig);
}
