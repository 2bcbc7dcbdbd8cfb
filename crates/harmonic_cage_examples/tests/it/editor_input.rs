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

/// Every group's points (rest, then every key of every clip), by name.
fn group_points(file: &CageFile) -> BTreeMap<String, Vec<Vec<(f32, f32)>>> {
    file.groups
        .iter()
        .map(|(name, vertices)| {
            let poses = std::iter::once(&file.cage).chain(
                file.clips
                    .values()
                    .flat_map(|c| c.keys.iter().map(|k| &k.pose)),
            );
            let points = poses
                .map(|pose| vertices.iter().map(|&v| pose[v as usize]).collect())
                .collect();
            (name.clone(), points)
        })
        .collect()
}

fn on_disk(path: &std::path::Path) -> CageFile {
    parse("saved", &std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn insert_delete_undo_and_save_through_the_keyboard() {
    let dir = tempfile::Builder::new()
        .prefix("harmonic-cage-editor-input-")
        .tempdir()
        .unwrap();
    for file in [CHARACTER, "character.png"] {
        std::fs::copy(format!("{ASSETS}/{file}"), dir.path().join(file)).unwrap();
    }
    let path = dir.path().join(CHARACTER);
    let original = on_disk(&path);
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
