//! The rigging editor on any cage file, with no game around it:
//!
//! ```sh
//! cargo run --locked --example editor -- path/to/hero.cage.ron
//! ```
//!
//! The file's folder is the asset folder (its images and baked weights are read from beside it),
//! the character is scaled to fit the window, and the editor is open from the first frame: drag
//! cage vertices, Insert and Delete add and remove them (every group and key follows), E edits
//! the rest cage, Ctrl+Z / Ctrl+Y undo and redo, Ctrl+S saves back to the file. Without a path it
//! opens the example character. `HARMONIC_CAGE_OPEN=PATH` names the file too (for the screenshot
//! script); `HARMONIC_CAGE_FRAMES` and `HARMONIC_CAGE_SCREENSHOT` work as in every example.

use bevy::prelude::*;
use bevy_egui::EguiPlugin;
use bevy_harmonic_cage::CageDebugPlugin;
use bevy_harmonic_cage::prelude::*;
use harmonic_cage_examples::editor::{Editor, EditorPlugin};
use harmonic_cage_examples::{CHARACTER, CaptureAndExitPlugin, Mode, Player, asset_root};

/// The file the editor opens: its folder and its name in it.
#[derive(Resource)]
struct Opened {
    name: String,
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .or_else(|| std::env::var("HARMONIC_CAGE_OPEN").ok())
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(&asset_root()).join(CHARACTER));
    let (Some(folder), Some(name)) = (path.parent(), path.file_name()) else {
        eprintln!("editor: `{}` names no file", path.display());
        std::process::exit(2);
    };
    if !path.is_file() {
        eprintln!("editor: `{}`: no such file", path.display());
        std::process::exit(2);
    }
    let folder = std::fs::canonicalize(if folder.as_os_str().is_empty() {
        std::path::Path::new(".")
    } else {
        folder
    })
    .expect("an existing file's folder");
    let name = name.to_string_lossy().into_owned();
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(AssetPlugin {
                file_path: folder.to_string_lossy().into_owned(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: format!("harmonic_cage editor: {name}"),
                    resolution: (1280, 720).into(),
                    ..default()
                }),
                ..default()
            }),
    )
    .add_plugins((EguiPlugin::default(), HarmonicCagePlugins, CageDebugPlugin))
    .insert_state(Mode::Edit)
    .add_plugins((EditorPlugin { demo: false }, CaptureAndExitPlugin))
    .insert_resource(Opened { name })
    .add_systems(Startup, spawn)
    .add_systems(Update, fit);
    app.world_mut().resource_mut::<Editor>().asset_root = folder.to_string_lossy().into_owned();
    app.run();
}

fn spawn(mut commands: Commands, server: Res<AssetServer>, opened: Res<Opened>) {
    commands.spawn(Camera2d);
    commands.spawn((
        Name::new("rig"),
        Player,
        RigTexture::default(),
        CageRig::new(server.load(&opened.name)),
        Transform::from_xyz(-300.0, 0.0, 1.0),
    ));
}

/// Once the file has loaded: the character scaled so its rest cage fills a 250 x 450 pixel box
/// left of the window's middle (the mean value twin stands beside it), centred there.
fn fit(
    assets: Res<Assets<CageAsset>>,
    mut players: Query<(&CageRig, &mut Transform), With<Player>>,
    mut done: Local<bool>,
) {
    if *done {
        return;
    }
    let Ok((rig, mut transform)) = players.single_mut() else {
        return;
    };
    let Some(asset) = assets.get(&rig.asset) else {
        return;
    };
    let rest = asset.rest_pose();
    let (min, max) = rest.iter().fold((Vec2::MAX, Vec2::MIN), |(lo, hi), p| {
        (lo.min(*p), hi.max(*p))
    });
    let size = (max - min).max(Vec2::splat(1e-6));
    let scale = (250.0 / size.x).min(450.0 / size.y);
    let centre = (min + max) / 2.0;
    transform.scale = Vec3::new(scale, scale, 1.0);
    transform.translation = Vec3::new(-300.0 - centre.x * scale, -centre.y * scale, 1.0);
    *done = true;
}
