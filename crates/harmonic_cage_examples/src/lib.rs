//! What the examples share: the game and the rigging editor of `examples/character.rs`, where the
//! assets are, and a headless-friendly "render N frames, save a screenshot, exit" mode driven by
//! environment variables:
//!
//! - `HARMONIC_CAGE_FRAMES=N`: exit after N frames. Time then advances 1/60 s per frame, so the
//!   animation (and a screenshot) is the same on every machine, however slow its renderer.
//! - `HARMONIC_CAGE_SCREENSHOT=path.png`: save a screenshot of the primary window first.
//! - `HARMONIC_CAGE_WALK=1`: the player walks right as if the key were held (a second clip for
//!   the screenshots).
//!
//! At exit the mode prints the mean wall-clock frame time of the frames after the first 30, and
//! at the screenshot's frame where the sword and the feet are on screen (`sword at (x, y) along
//! (dx, dy)`, `foot_l at (x, y) ground y raised r`, in window pixels from the top left), for the
//! screenshot check.
//! - `HARMONIC_CAGE_LAYERED=1`: the player is the layered character ([`LAYERED_CHARACTER`]).
//! - `HARMONIC_CAGE_SKIN=NAME`: the player wears that skin (`cap`: the layered character's cap
//!   instead of its hair).
//! - `HARMONIC_CAGE_AIM=x,y`: the player's left arm aims at that world point, as at the mouse;
//!   `HARMONIC_CAGE_POINTER=x,y`: as at the mouse at that place in the window (pixels from the
//!   top left).
//!
//! The game and the editor do not import each other: what both need lives here, in the crate
//! root. [`Mode`] says which of them owns the player (the game reads it to stop steering, the
//! editor to draw and edit), [`Player`] marks the character both act on, and [`CHARACTER`] names
//! its file (the game spawns it, the editor writes keyframes back into it).

pub mod editor;
pub mod game;

use std::time::Duration;

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, save_to_disk};
use bevy::time::TimeUpdateStrategy;

/// The workspace's `assets/` folder, wherever the example is run from.
pub fn asset_root() -> String {
    std::env::var("BEVY_ASSET_ROOT")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets").to_string())
}

/// The character's file; the player, the crowd and the editor's comparison rig use it.
pub const CHARACTER: &str = "character.cage.ron";

/// The layered character's file: the same figure as six parts (torso, head, the right arm behind
/// and the left in front, the legs), the arms and head hanging from the torso's sockets (written
/// by `make-character` too).
pub const LAYERED_CHARACTER: &str = "character_layered.cage.ron";

/// Whether the player is the layered character (`HARMONIC_CAGE_LAYERED=1`): its arm then aims
/// by turning its own part about the shoulder, through a full circle, across the chest too.
pub fn layered() -> bool {
    std::env::var_os("HARMONIC_CAGE_LAYERED").is_some_and(|v| v == "1")
}

/// The skin the player wears (`HARMONIC_CAGE_SKIN`), if any.
pub fn skin() -> Option<String> {
    std::env::var("HARMONIC_CAGE_SKIN")
        .ok()
        .filter(|s| !s.is_empty())
}

/// The player's file: [`LAYERED_CHARACTER`] when [`layered`], else [`CHARACTER`].
pub fn player_file() -> &'static str {
    if layered() {
        LAYERED_CHARACTER
    } else {
        CHARACTER
    }
}

/// The character the keys drive and the editor poses. The game spawns it; its walking state is
/// the game's own.
#[derive(Component, Debug, Default)]
pub struct Player;

/// Who owns the player: the game's keys (`Play`) or the rigging editor (`Edit`; Tab toggles, in
/// the editor). A state rather than a field of either plugin's resource, so that neither needs
/// the other: [`game::GamePlugin`] alone plays, and the editor's systems run only in `Edit`.
#[derive(States, Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub enum Mode {
    /// The game: the keys walk and jump, the clips play.
    #[default]
    Play,
    /// The rigging editor: the clips pause and the editor sets the pose.
    Edit,
}

/// Adds the [`Mode`] state (starting in `Play`) unless a plugin added it already, so the game and
/// the editor plugins can be added in either order, or alone.
fn add_mode(app: &mut App) {
    if !app.world().contains_resource::<State<Mode>>() {
        app.init_state::<Mode>();
    }
}

/// Adds the screenshot-and-exit mode when `HARMONIC_CAGE_FRAMES` is set.
pub struct CaptureAndExitPlugin;

#[derive(Resource)]
struct Capture {
    frames: u32,
    path: Option<String>,
    seen: u32,
    /// Wall-clock seconds of each frame after the warm-up.
    frame_times: Vec<f64>,
    /// When the previous frame ended (wall clock: `Time` is stepped by hand in this mode).
    last: Option<std::time::Instant>,
    /// The player's posed-frame problems so far (`CageProblem` at the pose stage).
    problems: usize,
}

/// Frames not counted in the frame-time figure (asset loading, the first solves, shader setup).
const WARM_UP: u32 = 30;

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
            frame_times: Vec::new(),
            last: None,
            problems: 0,
        })
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / 60.0,
        )))
        .add_systems(Last, capture_and_exit);
    }
}

fn capture_and_exit(
    mut commands: Commands,
    mut capture: ResMut<Capture>,
    mut exit: MessageWriter<AppExit>,
    named: Query<(&Name, &GlobalTransform)>,
    windows: Query<&Window>,
    mut problems: MessageReader<bevy_harmonic_cage::CageProblem>,
    players: Query<(), With<Player>>,
    parts: Query<&bevy_harmonic_cage::CagePart>,
) {
    capture.seen += 1;
    // The player's, or one of its parts' (a layered player's problems are its parts').
    let of_player = |e: Entity| {
        players.contains(e) || parts.get(e).is_ok_and(|p| players.contains(p.character))
    };
    capture.problems += problems
        .read()
        .filter(|p| p.stage != bevy_harmonic_cage::ProblemStage::Bind && of_player(p.entity))
        .count();
    let now = std::time::Instant::now();
    if let Some(last) = capture.last.replace(now)
        && capture.seen > WARM_UP
        && capture.seen <= capture.frames
    {
        capture.frame_times.push((now - last).as_secs_f64());
    }
    if capture.seen == capture.frames {
        // Where the screenshot shows the sword and the feet's IK targets (with the ground's height
        // there): the camera is at the origin, one pixel a unit.
        let size = windows.iter().next().map_or(Vec2::ZERO, |w| w.size());
        let screen = |p: Vec2| Vec2::new(p.x + size.x / 2.0, size.y / 2.0 - p.y);
        for (name, at) in &named {
            let (p, along) = (at.translation().truncate(), at.right().truncate());
            let s = screen(p);
            match name.as_str() {
                "sword" => println!(
                    "sword at ({:.1}, {:.1}) along ({:.4}, {:.4})",
                    s.x, s.y, along.x, -along.y
                ),
                "foot_l" | "foot_r" => println!(
                    "{name} at ({:.1}, {:.1}) ground {:.1} raised {:.1}",
                    s.x,
                    s.y,
                    screen(Vec2::new(p.x, game::ground_at(p.x))).y,
                    game::ground_at(p.x) - game::GROUND
                ),
                _ => {}
            }
        }
        // The game backs the arm off a folded pose; a check that none was drawn.
        println!("player pose problems: {}", capture.problems);
        if let Some(path) = capture.path.clone() {
            commands
                .spawn(Screenshot::primary_window())
                .observe(save_to_disk(path));
        } else {
            report(&capture.frame_times);
            exit.write(AppExit::Success);
        }
    }
    // Give the screenshot a few frames to reach the disk.
    if capture.path.is_some() && capture.seen == capture.frames + 10 {
        report(&capture.frame_times);
        exit.write(AppExit::Success);
    }
}

fn report(frame_times: &[f64]) {
    if frame_times.is_empty() {
        return;
    }
    let mean = frame_times.iter().sum::<f64>() / frame_times.len() as f64;
    let mut sorted = frame_times.to_vec();
    sorted.sort_by(f64::total_cmp);
    let p95 = sorted[(sorted.len() * 95 / 100).min(sorted.len() - 1)];
    println!(
        "frame time over {} frames: mean {:.2} ms, 95th percentile {:.2} ms",
        frame_times.len(),
        mean * 1e3,
        p95 * 1e3
    );
}
