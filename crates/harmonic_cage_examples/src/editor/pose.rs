//! Posing the player by hand: the mouse drags the vertex nearest the cursor (with E, the rest
//! cage's vertex too: see `rest`; with Shift, it joins the selection `groups` acts on), `[` `]`
//! select a vertex, the arrows nudge it (in screen
//! directions), R resets the pose; also the screenshot's
//! prepared pose and the mean value twin copying whatever pose the player has. Kept apart from
//! the overlays and the panel, which only read the pose these systems write.

use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;
use bevy_harmonic_cage::prelude::*;

use super::rest::RestEdit;
use super::{DemoPose, Editor, Twin};
use crate::Player;

/// The screenshot's prepared pose: the left leg (the file's group `leg_l`) kicked out to the
/// side.
pub(super) fn demo_pose(
    mut demo: ResMut<DemoPose>,
    mut players: Query<(&CageRig, &mut CagePose, &RigStatus), With<Player>>,
    assets: Res<Assets<CageAsset>>,
) {
    if !demo.0 {
        return;
    }
    let Ok((rig, mut pose, status)) = players.single_mut() else {
        return;
    };
    let Some(leg) = assets
        .get(&rig.asset)
        .and_then(|a| a.rigging.groups.get("leg_l"))
    else {
        return;
    };
    if !status.is_bound() || leg.iter().any(|&v| v >= pose.0.len()) {
        return;
    }
    let hip = Vec2::new(-14.0, -14.0);
    for &v in leg {
        pose.0[v] = hip + Vec2::from_angle(-0.55).rotate(pose.0[v] - hip);
    }
    demo.0 = false;
}

/// Mouse drag and keyboard nudges of the selected vertex; R resets the pose. Runs while the
/// editor is open.
pub(super) fn edit_pose(
    mut editor: ResMut<Editor>,
    keys: Res<ButtonInput<KeyCode>>,
    mouse: Res<ButtonInput<MouseButton>>,
    egui_input: Res<EguiWantsInput>,
    windows: Query<&Window>,
    cameras: Query<(&Camera, &GlobalTransform)>,
    mut players: Query<(&CageRig, &mut CagePose, &GlobalTransform), With<Player>>,
    assets: Res<Assets<CageAsset>>,
    mut rest: ResMut<RestEdit>,
) {
    let Ok((rig, mut pose, transform)) = players.single_mut() else {
        return;
    };
    let n = pose.0.len();
    if n == 0 {
        return;
    }
    let to_world = |p: Vec2| transform.transform_point(p.extend(0.0)).truncate();
    let to_local = |p: Vec2| {
        transform
            .affine()
            .inverse()
            .transform_point3(p.extend(0.0))
            .truncate()
    };
    if !egui_input.wants_any_keyboard_input() {
        if keys.just_pressed(KeyCode::BracketRight) {
            editor.selected = (editor.selected + 1) % n;
        }
        if keys.just_pressed(KeyCode::KeyE) {
            editor.edit_rest = !editor.edit_rest;
        }
        if keys.just_pressed(KeyCode::BracketLeft) {
            editor.selected = (editor.selected + n - 1) % n;
        }
        let step = if keys.pressed(KeyCode::ShiftLeft) {
            5.0
        } else {
            1.0
        };
        let mut nudge = Vec2::ZERO;
        for (key, d) in [
            (KeyCode::ArrowLeft, Vec2::NEG_X),
            (KeyCode::ArrowRight, Vec2::X),
            (KeyCode::ArrowUp, Vec2::Y),
            (KeyCode::ArrowDown, Vec2::NEG_Y),
        ] {
            if keys.just_pressed(key) {
                nudge += d * step;
            }
        }
        let selected = editor.selected.min(n - 1);
        if nudge != Vec2::ZERO {
            // Nudges are in screen directions, whichever way the character faces.
            let target = to_world(pose.0[selected]) + nudge;
            pose.0[selected] = to_local(target);
        }
        if keys.just_pressed(KeyCode::KeyR)
            && let Some(asset) = assets.get(&rig.asset)
        {
            pose.0 = asset.rest_pose();
        }
    }
    let (Ok(window), Ok((camera, camera_transform))) = (windows.single(), cameras.single()) else {
        return;
    };
    let Some(cursor) = window
        .cursor_position()
        .and_then(|c| camera.viewport_to_world_2d(camera_transform, c).ok())
    else {
        return;
    };
    if mouse.just_pressed(MouseButton::Left) && !egui_input.wants_any_pointer_input() {
        let nearest = (0..n)
            .map(|v| (v, to_world(pose.0[v]).distance(cursor)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((v, d)) = nearest
            && d < 14.0
        {
            // Shift-click adds the vertex to the selection (a group to make, to turn).
            if keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]) {
                let previous = editor.selected;
                editor.selection.insert(previous);
                editor.selection.insert(v);
            }
            editor.selected = v;
            editor.dragging = true;
        }
    }
    if !mouse.pressed(MouseButton::Left) {
        editor.dragging = false;
    }
    rest.dragging = editor.dragging && editor.edit_rest;
    if editor.dragging {
        let v = editor.selected.min(n - 1);
        let to = to_local(cursor);
        if editor.edit_rest && to != pose.0[v] {
            // The rest vertex moves as the posed one does: the pose keeps its offsets from the
            // rest.
            let delta = to - pose.0[v];
            let asset_rest = || {
                assets
                    .get(&rig.asset)
                    .map(|a| a.rest_pose())
                    .unwrap_or_default()
            };
            rest.moved(asset_rest, v, delta);
        }
        pose.0[v] = to;
    }
}

/// The twin stands beside the player and takes its pose.
pub(super) fn follow_player(
    players: Query<(&CagePose, &Transform), (With<Player>, Without<Twin>)>,
    mut twins: Query<(&mut CagePose, &mut Transform), With<Twin>>,
) {
    let Ok((pose, transform)) = players.single() else {
        return;
    };
    for (mut twin_pose, mut twin_transform) in &mut twins {
        if twin_pose.0 != pose.0 {
            twin_pose.0.clone_from(&pose.0);
        }
        let at = transform.translation + Vec3::new(270.0, 0.0, 0.0);
        if twin_transform.translation != at || twin_transform.scale != transform.scale {
            twin_transform.translation = at;
            twin_transform.scale = transform.scale;
        }
    }
}
