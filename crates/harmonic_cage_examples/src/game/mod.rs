//! The example game: a level with a hill (`game::level`), the player character (idle, walk and
//! jump through the file's `AnimationGraph`, cross-faded by `AnimationTransitions`; a sword on the
//! `grip_r` socket of its hand; its feet planted on the ground and its left arm aiming at the
//! mouse through IK (`game::limbs`); its ponytail on the file's spring), a flag that waves in the
//! wind (a second kind of rig, on a `ClipPlayer`), an optional crowd of characters for
//! measuring, and the on-screen help.
//!
//! The game knows nothing of the editor: it steers the player only in [`Mode::Play`] and its help
//! text follows the [`Mode`], both of the crate root.

mod level;
mod limbs;

use std::time::Duration;

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use bevy_harmonic_cage::prelude::*;

use crate::Mode;
// Re-exported from the crate root (where the editor reads them too), at their old paths.
pub use crate::{CHARACTER, Player};
pub use level::{GROUND, HILL, ground_at};
pub use limbs::{ARM_RANGE, arm_aim, turn_arm};

/// Level, player, flag, crowd and help.
pub struct GamePlugin {
    /// Characters on screen in all (the player included); more than one adds a crowd.
    pub characters: usize,
}

impl Plugin for GamePlugin {
    fn build(&self, app: &mut App) {
        crate::add_mode(app);
        app.insert_resource(ClearColor(Color::srgb(0.62, 0.80, 0.93)))
            .insert_resource(Crowd(self.characters.saturating_sub(1)))
            .insert_resource(WalkRight(
                std::env::var_os("HARMONIC_CAGE_WALK").is_some_and(|v| v == "1"),
            ))
            .insert_resource(limbs::FixedAim::from_env())
            .add_systems(
                Startup,
                (level::spawn_level, spawn_player, spawn_flag, spawn_crowd),
            )
            .add_systems(Update, control_player.run_if(in_state(Mode::Play)))
            .add_systems(PostUpdate, limbs::drive_limbs.in_set(CageSystems::Pose))
            .add_systems(
                PostUpdate,
                limbs::back_off_folds.after(CageSystems::Validate),
            )
            .add_systems(bevy_egui::EguiPrimaryContextPass, help);
    }
}

/// The character file's feet are this far below its origin.
const FEET: f32 = 148.0;
const LEVEL_HALF_WIDTH: f32 = 560.0;
const WALK_SPEED: f32 = 230.0;
const JUMP_SPEED: f32 = 760.0;
const GRAVITY: f32 = 1900.0;

/// The player's walking state (on the [`Player`]).
#[derive(Component, Debug, Default)]
struct Motion {
    velocity: Vec2,
    airborne: bool,
}

#[derive(Resource)]
struct Crowd(usize);

/// The player walks right as if the key were held (`HARMONIC_CAGE_WALK=1`, for a screenshot).
#[derive(Resource)]
struct WalkRight(bool);

/// The player's rig, animated through its file's graph (`character.cage.ron#Graph`), with the
/// sword on the socket of its right hand.
fn spawn_player(
    mut commands: Commands,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let file = crate::player_file();
    let graph: Handle<AnimationGraph> = server.load(format!("{file}#Graph"));
    let player = commands
        .spawn((
            Name::new("player"),
            Player,
            Motion::default(),
            RigTexture::default(),
            CageRig::new(server.load(file)),
            AnimationPlayer::default(),
            AnimationGraphHandle(graph),
            AnimationTransitions::new(),
            Transform::from_xyz(-300.0, GROUND + FEET, 1.0),
        ))
        .id();
    // A skin by name (`HARMONIC_CAGE_SKIN=cap`: the layered character's cap instead of its hair).
    if let Some(skin) = crate::skin() {
        commands.entity(player).insert(CageSkin(skin));
    }
    let sword = spawn_sword(&mut commands, &mut meshes, &mut materials);
    commands.entity(player).add_child(sword);
    limbs::spawn_limbs(&mut commands, player);
}

/// Length of the sword's blade past the guard, in the character file's units.
pub const BLADE: f32 = 88.0;
/// The sword's blade colour (the screenshot check looks for it).
pub const BLADE_COLOUR: Color = Color::srgb(0.80, 0.84, 0.90);

/// A sword on the `grip_r` socket: the socket's `Transform` is the hand's (its x axis the
/// socket's direction, turned as the hand turns), so the sword is drawn along +x from the grip.
pub fn spawn_sword(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<ColorMaterial>,
) -> Entity {
    let mut part = |size: Vec2, x: f32, z: f32, color: Color| {
        (
            Mesh2d(meshes.add(Rectangle::new(size.x, size.y))),
            MeshMaterial2d(materials.add(color)),
            Transform::from_xyz(x, 0.0, z),
        )
    };
    let (hilt, guard, blade) = (
        part(
            Vec2::new(22.0, 6.0),
            -3.0,
            0.0,
            Color::srgb(0.40, 0.24, 0.12),
        ),
        part(
            Vec2::new(5.0, 24.0),
            9.0,
            0.01,
            Color::srgb(0.75, 0.62, 0.22),
        ),
        part(Vec2::new(BLADE, 8.0), 11.5 + BLADE / 2.0, 0.0, BLADE_COLOUR),
    );
    commands
        .spawn((
            Name::new("sword"),
            CageSocket::new("grip_r"),
            Transform::from_xyz(0.0, 0.0, 0.2),
            Visibility::default(),
        ))
        .with_children(|sword| {
            sword.spawn(hilt);
            sword.spawn(guard);
            sword.spawn(blade);
        })
        .id()
}

fn spawn_flag(
    mut commands: Commands,
    server: Res<AssetServer>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    commands.spawn((
        Name::new("flag"),
        CageRig::new(server.load("flag.cage.ron")),
        ClipPlayer::new("wave"),
        MeshMaterial2d(materials.add(Color::srgb(0.86, 0.18, 0.24))),
        Transform::from_xyz(434.0, GROUND + 210.0, 0.5).with_scale(Vec3::splat(40.0)),
    ));
}

/// Extra characters in two rows behind the player, each at its own phase and speed.
fn spawn_crowd(mut commands: Commands, server: Res<AssetServer>, crowd: Res<Crowd>) {
    let handle = server.load(CHARACTER);
    for k in 0..crowd.0 {
        let (row, column) = (k / 8, k % 8);
        let mut clip = ClipPlayer::new(if k % 3 == 0 { "idle" } else { "walk" });
        clip.time = k as f32 * 0.13;
        clip.speed = 0.8 + 0.05 * (k % 5) as f32;
        commands.spawn((
            RigTexture::default(),
            CageRig::new(handle.clone()),
            clip,
            Transform::from_xyz(
                -560.0 + 160.0 * column as f32,
                40.0 + 150.0 * row as f32,
                -2.0 - row as f32,
            )
            .with_scale(Vec3::splat(0.45)),
        ));
    }
}

/// Left/right (A/D) walk, Space jumps; the clip follows the motion, cross-faded through the
/// file's graph by `AnimationTransitions`. Runs in [`Mode::Play`] only: in [`Mode::Edit`] the
/// editor owns the pose instead.
fn control_player(
    keys: Res<ButtonInput<KeyCode>>,
    walk_right: Res<WalkRight>,
    time: Res<Time>,
    cages: Res<Assets<CageAsset>>,
    mut players: Query<
        (
            &CageRig,
            &mut Motion,
            &mut Transform,
            &mut AnimationPlayer,
            &mut AnimationTransitions,
        ),
        With<Player>,
    >,
) {
    let dt = time.delta_secs();
    for (rig, mut player, mut transform, mut animation, mut transitions) in &mut players {
        let Some(cage) = cages.get(&rig.asset) else {
            continue;
        };
        // Crossfades to `clip` unless it plays already (`restart`: from its start regardless).
        let mut play = |clip: &str, fade: f32, restart: bool| {
            let Some(&node) = cage.clip_nodes.get(clip) else {
                return;
            };
            if restart || transitions.get_main_animation() != Some(node) {
                let fade = Duration::from_secs_f32(fade);
                let active = transitions.play(&mut animation, node, fade).set_weight(1.0);
                if clip != "jump" {
                    active.repeat();
                }
            }
        };
        let left = keys.any_pressed([KeyCode::ArrowLeft, KeyCode::KeyA]);
        let right = keys.any_pressed([KeyCode::ArrowRight, KeyCode::KeyD]) || walk_right.0;
        let direction = right as i32 as f32 - left as i32 as f32;
        player.velocity.x = direction * WALK_SPEED;
        if keys.just_pressed(KeyCode::Space) && !player.airborne {
            player.velocity.y = JUMP_SPEED;
            player.airborne = true;
            play("jump", 0.06, true);
        }
        if player.airborne {
            player.velocity.y -= GRAVITY * dt;
        }
        let mut at = transform.translation + player.velocity.extend(0.0) * dt;
        at.x = at.x.clamp(-LEVEL_HALF_WIDTH, LEVEL_HALF_WIDTH);
        // The body stands on the lower of the ground under its feet (the other foot's IK lifts
        // it onto the ground): walking, it follows the ground; jumping, it lands on it.
        let floor =
            ground_at(at.x - limbs::FOOT_SPREAD).min(ground_at(at.x + limbs::FOOT_SPREAD)) + FEET;
        if !player.airborne || at.y <= floor {
            at.y = floor;
            player.velocity.y = 0.0;
            player.airborne = false;
        }
        transform.translation = at;
        if direction != 0.0 {
            transform.scale.x = direction.signum();
        }
        if !player.airborne {
            play(if direction != 0.0 { "walk" } else { "idle" }, 0.15, false);
        }
    }
}

fn help(mut contexts: EguiContexts, mode: Res<State<Mode>>) -> Result {
    let ctx = contexts.ctx_mut()?;
    egui::Area::new(egui::Id::new("help"))
        .fixed_pos(egui::pos2(12.0, 10.0))
        .show(ctx, |ui| {
            let text = if *mode.get() == Mode::Edit {
                "Editor: drag cage vertices · [ ] select · arrows nudge (Shift: more) · R reset pose · Insert/Delete a vertex · A select more, Ctrl+G group, , . turn, K key · Tab: back to the game"
            } else if crate::layered() {
                "Left/Right or A/D: walk · Space: jump · mouse: swing the arm (a part of its own: all the way round)"
            } else {
                "Left/Right or A/D: walk · Space: jump · mouse: aim the arm · Tab: rigging editor"
            };
            ui.label(egui::RichText::new(text).size(16.0).color(egui::Color32::from_rgb(20, 30, 45)));
        });
    Ok(())
}
