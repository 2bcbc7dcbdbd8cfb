//! The editor driven through Bevy's input, headless: key presses are keyboard messages, as a
//! window sends them. Insert puts a vertex on the selected vertex's edge, Delete removes the
//! selected vertex, Ctrl+Z undoes, Ctrl+S saves; the file on disk is checked after each save
//! (every group on the same points, in the rest cage and every key of every clip), and undo
//! gives the file back byte for byte.

use std::collections::BTreeMap;

use bevy::input::ButtonState;
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use bevy::sprite_render::ColorMaterial;
use bevy_harmonic_cage::harmonic_cage_rig::{CageFile, parse};
use bevy_harmonic_cage::prelude::*;
use harmonic_cage_examples::editor::{Editor, EditorPlugin};
use harmonic_cage_examples::{CHARACTER, Mode, Player};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

fn key(app: &mut App, code: KeyCode, state: ButtonState) {
    app.world_mut().write_message(KeyboardInput {
        key_code: code,
        logical_key: Key::Unidentified(bevy::input::keyboard::NativeKey::Unidentified),
        state,
        text: None,
        repeat: false,
        window: Entity::PLACEHOLDER,
    });
}

/// Presses `codes` together (a chord: the modifiers first) for one frame, then lets go.
fn press(app: &mut App, codes: &[KeyCode]) {
    for &code in codes {
        key(app, code, ButtonState::Pressed);
    }
    app.update();
    for &code in codes.iter().rev() {
        key(app, code, ButtonState::Released);
    }
    app.update();
}

/// Every group's points, by name (`document::group_points`).
fn group_points(file: &CageFile) -> BTreeMap<String, Vec<Vec<(f32, f32)>>> {
    crate::document::group_points(file).into_iter().collect()
}

fn on_disk(path: &std::path::Path) -> CageFile {
    parse("saved", &std::fs::read_to_string(path).unwrap()).unwrap()
}

/// A headless app with the editor open on a copy of the example character (the folder, the
/// app, the player): the file loaded, bound and opened as the editor's document.
fn editor_on_character(prefix: &str) -> (tempfile::TempDir, App, Entity) {
    let dir = tempfile::Builder::new().prefix(prefix).tempdir().unwrap();
    for file in [CHARACTER, "character.png"] {
        std::fs::copy(format!("{ASSETS}/{file}"), dir.path().join(file)).unwrap();
    }
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        bevy::state::app::StatesPlugin,
        bevy::input::InputPlugin,
        AssetPlugin {
            file_path: dir.path().to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        bevy::gizmos::GizmoPlugin,
        HarmonicCagePlugins,
    ))
    .init_asset::<ColorMaterial>()
    // No egui here: nothing wants the pointer or the keys but the editor.
    .init_resource::<bevy_egui::input::EguiWantsInput>()
    .insert_state(Mode::Edit)
    .add_plugins(EditorPlugin { demo: false });
    app.world_mut().resource_mut::<Editor>().asset_root = dir.path().to_string_lossy().into();
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load(CHARACTER);
    let player = app
        .world_mut()
        .spawn((Player, CageRig::new(handle), Transform::default()))
        .id();
    let started = std::time::Instant::now();
    while app.world().resource::<Editor>().document.is_none()
        || app.world().get::<RigStatus>(player) != Some(&RigStatus::Ready)
    {
        assert!(
            started.elapsed().as_secs() < 60,
            "the editor never opened the file"
        );
        app.update();
    }
    (dir, app, player)
}

#[test]
fn insert_delete_undo_and_save_through_the_keyboard() {
    let (dir, mut app, player) = editor_on_character("harmonic-cage-editor-input-");
    let path = dir.path().join(CHARACTER);
    let original = on_disk(&path);
    let opened = app
        .world()
        .resource::<Editor>()
        .document
        .as_ref()
        .unwrap()
        .text();
    let n = original.cage.len();
    let selected = app.world().resource::<Editor>().selected;
    let before = group_points(&original);

    // Insert on the selected vertex's edge, save: one vertex more, every group where it was.
    press(&mut app, &[KeyCode::Insert]);
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyS]);
    let saved = on_disk(&path);
    assert_eq!(
        saved.cage.len(),
        n + 1,
        "{}",
        app.world().resource::<Editor>().selected
    );
    assert!(
        saved
            .clips
            .values()
            .all(|c| c.keys.iter().all(|k| k.pose.len() == n + 1))
    );
    for (name, old) in &before {
        for (old, new) in old.iter().zip(&group_points(&saved)[name]) {
            assert!(old.iter().all(|p| new.contains(p)), "group {name}");
        }
    }
    // The new vertex is selected; Delete removes it and the file is the original again.
    assert_eq!(app.world().resource::<Editor>().selected, selected + 1);
    press(&mut app, &[KeyCode::Delete]);
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyS]);
    assert_eq!(on_disk(&path), original);
    // Undo twice (the delete, the insert): the document's text is what was opened, byte for
    // byte, and saved so.
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyZ]);
    let document = |app: &App| {
        app.world()
            .resource::<Editor>()
            .document
            .as_ref()
            .unwrap()
            .text()
    };
    assert_ne!(
        document(&app),
        opened,
        "undoing the delete brings the inserted vertex back"
    );
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyZ]);
    assert_eq!(document(&app), opened);
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyS]);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), opened);
    // And the character the game shows has the file's cage.
    let shown = app.world().get::<CageRig>(player).unwrap().asset.clone();
    let assets = app.world().resource::<Assets<CageAsset>>();
    assert_eq!(assets.get(&shown).unwrap().cage.len(), n);
}

/// Select three vertices (`]` and A), make a group of them (Ctrl+G), key the rest pose at 0 s
/// (K), move the key time to 1 s (`=` four times), turn the group 15 degrees (`,` three times),
/// key it (K, which saves): the file read back has the group, and its clip plays the turn (at
/// 1 s the group's vertices are the rest ones turned about their middle, the others at rest).
#[test]
fn a_group_made_turned_and_keyed_at_two_times_plays_back_from_the_file() {
    let (dir, mut app, _player) = editor_on_character("harmonic-cage-editor-group-");
    let path = dir.path().join(CHARACTER);
    let document = |app: &App| {
        app.world()
            .resource::<Editor>()
            .document
            .as_ref()
            .unwrap()
            .text()
    };
    let opened = document(&app);
    let rest: Vec<(f32, f32)> = on_disk(&path).cage;
    let first = app.world().resource::<Editor>().selected;
    press(&mut app, &[KeyCode::KeyA]);
    press(&mut app, &[KeyCode::BracketRight]);
    press(&mut app, &[KeyCode::KeyA]);
    press(&mut app, &[KeyCode::BracketRight]);
    let chosen = vec![first, first + 1, first + 2];
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyG]);
    press(&mut app, &[KeyCode::KeyR]);
    app.world_mut().resource_mut::<Editor>().clip = "turn".into();
    press(&mut app, &[KeyCode::KeyK]);
    for _ in 0..4 {
        press(&mut app, &[KeyCode::Equal]);
    }
    assert_eq!(app.world().resource::<Editor>().key_time, 1.0);
    for _ in 0..3 {
        press(&mut app, &[KeyCode::Comma]);
    }
    press(&mut app, &[KeyCode::KeyK]);
    let rig = bevy_harmonic_cage::Rig::load(&path, &Default::default()).unwrap();
    assert_eq!(
        rig.rigging.groups.get("group_1"),
        Some(&chosen),
        "the group made"
    );
    let clip = &rig.clips["turn"];
    let times: Vec<f32> = clip.keys.iter().map(|k| k.0).collect();
    assert_eq!(times, [0.0, 1.0]);
    let rest: Vec<Vec2> = rest.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    let pivot = chosen.iter().map(|&v| rest[v]).sum::<Vec2>() / 3.0;
    let turned = Vec2::from_angle(3.0 * harmonic_cage_examples::editor::TURN_STEP);
    let mut at_one = Vec::new();
    clip.sample(1.0, &mut at_one);
    let mut at_zero = Vec::new();
    clip.sample(0.0, &mut at_zero);
    for (v, p) in rest.iter().enumerate() {
        let expected = if chosen.contains(&v) {
            pivot + turned.rotate(*p - pivot)
        } else {
            *p
        };
        // Keys are written to a hundredth of a unit.
        assert!(
            at_one[v].distance(expected) < 0.01,
            "vertex {v} at 1 s: {} vs {expected}",
            at_one[v]
        );
        assert!(at_zero[v].distance(*p) < 0.01, "vertex {v} at 0 s");
    }
    // Undo of each edit (the two keys, the group) gives the opened file back byte for byte.
    for _ in 0..3 {
        assert_ne!(document(&app), opened);
        press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyZ]);
    }
    assert_eq!(document(&app), opened);
}
