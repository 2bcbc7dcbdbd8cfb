//! Handles: a `CageHandle` child places its group rigidly and blends it with the animated pose by
//! its weight, after animation and before deformation, the same frame; the pose check sees the
//! result.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{ProblemStage, RigWarning};
use common::*;

/// The example character, solved, with a handle on its right hand's group.
fn character_with_handle(player: Option<ClipPlayer>) -> (App, CageAsset, Entity, Entity) {
    let (mut app, handle, rig) = match player {
        Some(player) => ready_character(player, |_| {}),
        None => ready_character((), |_| {}),
    };
    let hand = app
        .world_mut()
        .spawn((CageHandle::group("hand_r"), ChildOf(rig)))
        .id();
    app.update();
    let asset = asset(&app, &handle);
    (app, asset, rig, hand)
}

#[test]
fn a_new_handle_starts_at_its_groups_rest_and_holds_it() {
    let (mut app, asset, rig, hand) = character_with_handle(None);
    let group = &asset.rigging.groups["hand_r"];
    let placed = *app.world().get::<Transform>(hand).unwrap();
    assert!(
        placed
            .translation
            .truncate()
            .distance(centroid(&asset.rest_pose(), group))
            < 1e-4
    );
    for _ in 0..5 {
        app.update();
    }
    let rest = asset.rest_pose();
    assert!(
        pose(&app, rig)
            .iter()
            .zip(&rest)
            .all(|(a, b)| a.distance(*b) < 1e-4),
        "a handle at its rest holds the rest pose"
    );
}

#[test]
fn a_handle_moves_its_group_exactly_and_blends_with_the_animated_pose_by_its_weight() {
    // The clip plays (paused at a time, so the animated pose is known); the handle is moved and
    // turned, at weights from 0 to 1.
    let mut walk = ClipPlayer::new("walk");
    walk.time = 0.35;
    walk.playing = false;
    let (mut app, asset, rig, hand) = character_with_handle(Some(walk));
    let mut animated = Vec::new();
    asset.clips["walk"].sample(0.35, &mut animated);
    let group = asset.rigging.groups["hand_r"].clone();
    let rest = asset.rest_pose();
    let c = centroid(&rest, &group);
    let binding = harmonic_cage::bind(&asset.cage, &asset.rest_mesh(), &asset.settings).unwrap();
    for (step, weight) in [0.0, 0.2, 0.5, 0.75, 1.0].into_iter().enumerate() {
        let at = c + Vec2::new(-6.0 + 3.0 * step as f32, 4.0 - 2.5 * step as f32);
        let angle = -0.4 + 0.2 * step as f32;
        {
            let mut entity = app.world_mut().entity_mut(hand);
            *entity.get_mut::<Transform>().unwrap() = Transform::from_translation(at.extend(0.0))
                .with_rotation(Quat::from_rotation_z(angle));
            entity.get_mut::<CageHandle>().unwrap().weight = weight;
        }
        // Several frames: the result is the same each frame (blended from the animated pose,
        // never from its own last result).
        for frame in 0..3 {
            app.update();
            let got = pose(&app, rig);
            for (v, p) in got.iter().enumerate() {
                let expected = if group.contains(&v) {
                    let target = at + Vec2::from_angle(angle).rotate(rest[v] - c);
                    animated[v].lerp(target, weight)
                } else {
                    animated[v]
                };
                assert!(
                    p.distance(expected) < 1e-4,
                    "weight {weight}, frame {frame}, vertex {v}: {p} against {expected}"
                );
            }
            // Deformed the same frame.
            let mesh = mesh_positions(&mut app, rig);
            let expected = binding.deform(&got).unwrap();
            assert!(
                mesh.iter()
                    .zip(&expected)
                    .all(|(a, b)| a.distance(*b) < 1e-3),
                "weight {weight}, frame {frame}: the mesh is this frame's pose's"
            );
        }
    }
}

#[test]
fn a_handle_that_folds_the_cage_is_reported_by_the_pose_check() {
    let (mut app, asset, rig, hand) = character_with_handle(None);
    collect::<CageProblem>(&mut app);
    // The right hand dragged across the body to the far left: the cage crosses itself.
    let group = &asset.rigging.groups["hand_r"];
    let across = centroid(&asset.rest_pose(), group) - Vec2::new(180.0, 0.0);
    app.world_mut()
        .get_mut::<Transform>(hand)
        .unwrap()
        .translation = across.extend(0.0);
    app.update();
    let problems: Vec<_> = seen::<CageProblem>(&app)
        .iter()
        .filter(|p| p.entity == rig && p.stage == ProblemStage::Pose)
        .collect();
    assert!(!problems.is_empty(), "the folded pose is reported");
}

#[test]
fn a_handle_on_a_group_the_file_does_not_have_is_reported_once_and_moves_nothing() {
    let (mut app, asset, rig, _) = character_with_handle(None);
    collect::<RigWarning>(&mut app);
    app.world_mut().spawn((
        CageHandle::group("tail"),
        Transform::from_xyz(500.0, 0.0, 0.0),
        ChildOf(rig),
    ));
    for _ in 0..4 {
        app.update();
    }
    let warned = warnings_about(&app, "handle `tail`");
    assert_eq!(warned.len(), 1, "{warned:?}");
    let rest = asset.rest_pose();
    assert!(
        pose(&app, rig)
            .iter()
            .zip(&rest)
            .all(|(a, b)| a.distance(*b) < 1e-4)
    );
}
