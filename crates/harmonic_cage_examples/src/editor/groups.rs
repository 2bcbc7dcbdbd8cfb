//! Groups and keys from the keyboard: A adds the selected vertex to the selection (or takes it
//! out), Escape clears it; Ctrl+G makes a group of the selection (named `group_1`, `group_2`,
//! ...: rename it in the panel); `,` and `.` turn the selection about its middle by 5 degrees
//! (counter-clockwise, clockwise) in the pose; `-` and `=` move the key time by a quarter second;
//! K saves the pose as the clip's key at that time (and the file). The keys are Bevy input like
//! any other, so a headless test drives them as a player would.

use bevy::prelude::*;
use bevy_egui::input::EguiWantsInput;
use bevy_harmonic_cage::prelude::*;

use super::keyframes::save_keyframe;
use super::{Edit, Editor, Twin};
use crate::Player;

/// How far `,` and `.` turn the selection, radians.
pub const TURN_STEP: f32 = 5.0 * std::f32::consts::PI / 180.0;

/// How far `-` and `=` move the key time, seconds.
pub const KEY_TIME_STEP: f32 = 0.25;

#[allow(clippy::too_many_arguments)]
pub(super) fn edit_groups(
    mut editor: ResMut<Editor>,
    keys: Res<ButtonInput<KeyCode>>,
    egui_input: Res<EguiWantsInput>,
    server: Res<AssetServer>,
    mut players: Query<(&CageRig, &mut CagePose), With<Player>>,
    twins: Query<&CageRig, With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
) {
    if egui_input.wants_any_keyboard_input() {
        return;
    }
    let Ok((rig, mut pose)) = players.single_mut() else {
        return;
    };
    let n = pose.0.len();
    let editor = &mut *editor;
    editor.selection.retain(|&v| v < n);
    if keys.just_pressed(KeyCode::KeyA) && !editor.selection.remove(&editor.selected) {
        editor.selection.insert(editor.selected);
    }
    if keys.just_pressed(KeyCode::Escape) {
        editor.selection.clear();
    }
    let mut chosen: Vec<usize> = editor.selection.iter().copied().collect();
    if editor.selected < n && !chosen.contains(&editor.selected) {
        chosen.push(editor.selected);
        chosen.sort_unstable();
    }
    let control = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let turn = match (
        keys.just_pressed(KeyCode::Comma),
        keys.just_pressed(KeyCode::Period),
    ) {
        (true, false) => TURN_STEP,
        (false, true) => -TURN_STEP,
        _ => 0.0,
    };
    if turn != 0.0 && !chosen.is_empty() {
        let pivot = chosen.iter().map(|&v| pose.0[v]).sum::<Vec2>() / chosen.len() as f32;
        let rotation = Vec2::from_angle(turn);
        for &v in &chosen {
            pose.0[v] = pivot + rotation.rotate(pose.0[v] - pivot);
        }
    }
    if keys.just_pressed(KeyCode::Minus) {
        editor.key_time = (editor.key_time - KEY_TIME_STEP).max(0.0);
    }
    if keys.just_pressed(KeyCode::Equal) {
        editor.key_time += KEY_TIME_STEP;
    }
    let group = control && keys.just_pressed(KeyCode::KeyG);
    let key = !control && keys.just_pressed(KeyCode::KeyK);
    if !(group || key) {
        return;
    }
    if group {
        let Some(taken) = editor.document_for(&server, rig).map(|d| &d.file().groups) else {
            return;
        };
        let name = (1..)
            .map(|k| format!("group_{k}"))
            .find(|name| !taken.contains_key(name))
            .unwrap_or_default();
        let edit = Edit::SetGroup {
            name: name.clone(),
            vertices: chosen.clone(),
        };
        let twins = twins.iter().map(|t| t.asset.clone());
        if let Some(done) = editor.edit_and_publish(&edit, &server, rig, twins, &mut assets) {
            editor.message = match done {
                Ok(()) => format!("made group `{name}` of vertices {chosen:?}"),
                Err(e) => e,
            };
        }
    } else {
        let (clip, time) = (editor.clip.clone(), editor.key_time);
        let Some(document) = editor.document_for(&server, rig) else {
            return;
        };
        editor.message = match save_keyframe(document, &pose.0, &clip, time) {
            Ok(path) => format!("saved `{clip}` at {time:.2} s to {path}"),
            Err(e) => format!("not saved: {e}"),
        };
    }
}
