//! Helpers the examples share: where the assets are, and a headless-friendly "render N frames,
//! save a screenshot, exit" mode driven by environment variables.
//!
//! - `HARMONIC_CAGE_FRAMES=N`: exit after N frames.
//! - `HARMONIC_CAGE_SCREENSHOT=path.png`: save a screenshot of the primary window first.

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};

/// The workspace's `assets/` folder, wherever the example is run from.
pub fn asset_root() -> String {
    std::env::var("BEVY_ASSET_ROOT")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets").to_string())
}

/// Adds the screenshot-and-exit mode when `HARMONIC_CAGE_FRAMES` is set.
pub struct CaptureAndExitPlugin;

#[derive(Resource)]
struct Capture {
    frames: u32,
    path: Option<String>,
    seen: u32,
}

impl Plugin for CaptureAndExitPlugin {
    fn build(&self, app: &mut App) {
        let Some(frames) = std::env::var("HARMONIC_CAGE_FRAMES")
            .ok()
            .and_then(|v| v.parse().ok())
        else {
            return;
        };
        app.insert_resource(Capture {
            frames,
            path: std::env::var("HARMONIC_CAGE_SCREENSHOT").ok(),
            seen: 0,
        })
        .add_systems(Last, capture_and_exit);
    }
}

fn capture_and_exit(
    mut commands: Commands,
    mut capture: ResMut<Capture>,
    mut exit: MessageWriter<AppExit>,
) {
    capture.seen += 1;
    if capture.seen == capture.frames {
        if let Some(path) = capture.path.clone() {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path));
        } else {
            exit.write(AppExit::Success);
        }
    }
    // Give the screenshot a few frames to reach the disk.
    if capture.seen >= capture.frames + 10 {
        exit.write(AppExit::Success);
    }
}
