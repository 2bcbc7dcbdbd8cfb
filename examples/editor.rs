//! The rigging editor on any cage file, with no game around it:
//!
//! ```sh
//! cargo run --locked --example editor -- path/to/hero.cage.ron
//! ```
//!
//! A picture (`hero.png`, a `.psd`, or a folder of layers) goes through `harmonic-cage new`
//! first, which writes `hero.cage.ron` beside it (an existing one is opened as it is).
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
    let given = std::env::args()
        .nth(1)
        .or_else(|| std::env::var("HARMONIC_CAGE_OPEN").ok())
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::Path::new(&asset_root()).join(CHARACTER));
    if !given.exists() {
        eprintln!("editor: `{}`: no such file", given.display());
        std::process::exit(2);
    }
    let path = match traced(&given) {
        Ok(path) => path,
        Err(e) => {
            eprintln!("editor: {e}");
            std::process::exit(2);
        }
    };
    let (Some(folder), Some(name)) = (path.parent(), path.file_name()) else {
        eprintln!("editor: `{}` names no file", path.display());
        std::process::exit(2);
    };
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

/// A cage file for `path`: the path itself for a `.cage.ron`; for a picture (or a PSD, or a folder
/// of layers) the `hero.cage.ron` beside it, written by `harmonic-cage new` unless it exists (the
/// tool is the one built beside this example, as `cargo test --workspace` and `cargo build
/// --workspace` build it).
fn traced(path: &std::path::Path) -> Result<std::path::PathBuf, String> {
    let name = path.to_string_lossy();
    if name.ends_with(".cage.ron") {
        return Ok(path.to_path_buf());
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .ok_or_else(|| format!("`{name}` names no file"))?;
    let rig = path.with_file_name(format!("{stem}.cage.ron"));
    if rig.is_file() {
        println!(
            "editor: opening `{}` (already traced from `{name}`)",
            rig.display()
        );
        return Ok(rig);
    }
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let tool = exe
        .parent()
        .and_then(|examples| examples.parent())
        .map(|dir| dir.join(format!("harmonic-cage{}", std::env::consts::EXE_SUFFIX)))
        .filter(|tool| tool.is_file())
        .ok_or_else(|| {
            format!(
                "`{name}` is a picture: trace it first with `cargo run --locked -p \
                 harmonic_cage_cli -- new {name} --out {}` (no `harmonic-cage` was built beside \
                 this example)",
                rig.display()
            )
        })?;
    let status = std::process::Command::new(tool)
        .arg("new")
        .arg(path)
        .arg("--out")
        .arg(&rig)
        .status()
        .map_err(|e| format!("harmonic-cage new: {e}"))?;
    if !status.success() {
        return Err(format!(
            "harmonic-cage new {name} failed (its words are above)"
        ));
    }
    Ok(rig)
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
