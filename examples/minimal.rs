//! The plugin in a game, in about 30 lines: a flag from `assets/flag.cage.ron`, bound to its cage
//! with harmonic coordinates, waving through the file's "wave" clip.
//!
//! Run: `cargo run --example minimal`. Nothing to drive: watch it wave.

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use harmonic_cage_examples::{CaptureAndExitPlugin, asset_root};

fn main() {
    App::new()
        .add_plugins(DefaultPlugins.set(AssetPlugin {
            file_path: asset_root(),
            ..default()
        }))
        .add_plugins((HarmonicCagePlugins, CaptureAndExitPlugin))
        .add_systems(Startup, setup)
        .run();
}

fn setup(
    mut commands: Commands,
    server: Res<AssetServer>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    commands.spawn(Camera2d);
    commands.spawn((
        CageRig::new(server.load("flag.cage.ron")),
        ClipPlayer::new("wave"),
        MeshMaterial2d(materials.add(Color::srgb(0.85, 0.2, 0.25))),
        Transform::from_xyz(-200.0, -125.0, 0.0).with_scale(Vec3::splat(100.0)),
    ));
}
