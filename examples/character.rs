//! The example game: a character drawn by `make-character` walks and jumps through a small level,
//! its body deformed by its 26-vertex cage with harmonic coordinates; a flag waves beside it (a
//! second kind of rig). Tab opens the rigging editor: drag cage vertices, see the selected vertex's
//! weight as a heat map, the grid labels, the wireframe and containment problems, re-solve with
//! other settings in the background, compare with mean value coordinates side by side, and save
//! the pose as a keyframe into `assets/character.cage.ron`.
//!
//! Run: `cargo run --release --example character`.
//! Keys: Left/Right or A/D walk, Space jumps, the mouse aims the left arm (IK; the feet plant
//! themselves on the hill by IK too, and the ponytail swings on a spring), Tab toggles the editor
//! ([ ] select a vertex, arrows nudge it, R resets the pose; drag vertices with the mouse).
//!
//! Environment: `HARMONIC_CAGE_LAYERED=1` plays the layered character (six parts; its left arm
//! turns whole about the shoulder, across the chest too; no editor), `HARMONIC_CAGE_SKIN=cap`
//! puts its cap on;
//! `HARMONIC_CAGE_CHARACTERS=16` puts 16 characters on screen;
//! `HARMONIC_CAGE_EDITOR=demo` opens the editor on a prepared pose; `HARMONIC_CAGE_WALK=1` walks
//! right; `HARMONIC_CAGE_AIM=x,y` aims the arm at a world point; `HARMONIC_CAGE_FRAMES` and
//! `HARMONIC_CAGE_SCREENSHOT` render N frames, save a screenshot and exit (see the
//! `harmonic_cage_examples` crate).

use bevy::prelude::*;
use bevy_egui::EguiPlugin;
use bevy_harmonic_cage::CageDebugPlugin;
use bevy_harmonic_cage::prelude::*;
use harmonic_cage_examples::editor::EditorPlugin;
use harmonic_cage_examples::game::GamePlugin;
use harmonic_cage_examples::{CaptureAndExitPlugin, asset_root, layered};

fn main() {
    let characters = std::env::var("HARMONIC_CAGE_CHARACTERS")
        .ok()
        .and_then(|n| n.parse().ok())
        .unwrap_or(1);
    let demo = std::env::var("HARMONIC_CAGE_EDITOR").is_ok_and(|v| v == "demo");
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(AssetPlugin {
                file_path: asset_root(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "bevy_harmonic_cage: character".into(),
                    resolution: (1280, 720).into(),
                    ..default()
                }),
                ..default()
            }),
    )
    .add_plugins((EguiPlugin::default(), HarmonicCagePlugins, CageDebugPlugin))
    .add_plugins((GamePlugin { characters }, CaptureAndExitPlugin));
    // The editor poses a one-part character and saves into its file: not the layered one.
    if !layered() {
        app.add_plugins(EditorPlugin { demo });
    }
    app.run();
}
