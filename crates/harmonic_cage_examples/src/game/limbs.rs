//! The player's limbs driven by the game through the plugin's IK: each foot reaches for the
//! ground under it (the animated foot raised by how much higher the ground is there than under
//! the body), and the left arm aims at the mouse. Both are `CageIk` children of the player, moved
//! in `CageSystems::Pose`: after the clip's pose is written, before the chains are solved, the
//! same frame.

use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_harmonic_cage::prelude::*;

use super::level::ground_at;
use crate::{Mode, Player};

/// A foot's IK chain (`hip -> knee -> foot`), named `foot_l` or `foot_r`.
#[derive(Component)]
pub(super) struct Foot {
    /// The foot's group in the file.
    group: &'static str,
}

/// The left arm's aim (`shoulder_l -> hand_l`).
#[derive(Component)]
pub(super) struct Aim;

/// The player's feet are this far either side of its centre, at rest.
pub(super) const FOOT_SPREAD: f32 = 24.0;

/// The chains, as children of the player.
pub(super) fn spawn_limbs(commands: &mut Commands, player: Entity) {
    for (name, hip, knee, foot) in [
        ("foot_l", "hip_l", "knee_l", "foot_l"),
        ("foot_r", "hip_r", "knee_r", "foot_r"),
    ] {
        // The knees bend the way they are drawn: outward.
        let chain = CageIk::two_bone(hip, knee, foot);
        commands.spawn((
            Name::new(name),
            Foot { group: foot },
            chain.with_weight(0.0),
            ChildOf(player),
        ));
    }
    commands.spawn((
        Name::new("aim"),
        Aim,
        CageIk::aim("shoulder_l", "hand_l").with_weight(0.0),
        ChildOf(player),
    ));
}

fn centroid(pose: &[Vec2], group: &[usize]) -> Vec2 {
    group.iter().filter_map(|&v| pose.get(v)).sum::<Vec2>() / group.len().max(1) as f32
}

/// Where the screenshot mode aims the arm (`HARMONIC_CAGE_AIM=x,y`, world units), if set.
#[derive(Resource, Default)]
pub(super) struct FixedAim(pub Option<Vec2>);

impl FixedAim {
    pub(super) fn from_env() -> Self {
        let parsed = std::env::var("HARMONIC_CAGE_AIM").ok().and_then(|v| {
            let (x, y) = v.split_once(',')?;
            Some(Vec2::new(x.trim().parse().ok()?, y.trim().parse().ok()?))
        });
        Self(parsed)
    }
}

/// Sets the feet's and the arm's targets from this frame's animated pose, the ground and the
/// mouse. In the editor the chains rest (weight 0): the editor owns the pose.
pub(super) fn drive_limbs(
    mode: Res<State<Mode>>,
    cages: Res<Assets<CageAsset>>,
    fixed: Res<FixedAim>,
    windows: Query<&Window, With<PrimaryWindow>>,
    cameras: Query<(&Camera, &GlobalTransform)>,
    players: Query<(&CageRig, &CagePose, &Transform), With<Player>>,
    mut feet: Query<
        (&Foot, &ChildOf, &mut Transform, &mut CageIk),
        (Without<Player>, Without<Aim>),
    >,
    mut aims: Query<
        (&ChildOf, &mut Transform, &mut CageIk),
        (With<Aim>, Without<Player>, Without<Foot>),
    >,
) {
    let playing = *mode.get() == Mode::Play;
    for (foot, child_of, mut target, mut chain) in &mut feet {
        let Ok((rig, pose, body)) = players.get(child_of.parent()) else {
            continue;
        };
        let Some(group) = cages
            .get(&rig.asset)
            .and_then(|c| c.parts.groups.get(foot.group))
        else {
            continue;
        };
        let animated = centroid(&pose.0, group);
        // How much higher the ground is under this foot than under the body's lower foot (which
        // sets the body's height, so this foot only ever rises).
        let x = body.translation.x + animated.x * body.scale.x;
        let under_body = ground_at(body.translation.x - FOOT_SPREAD)
            .min(ground_at(body.translation.x + FOOT_SPREAD));
        let rise = (ground_at(x) - under_body) / body.scale.y.abs().max(1e-3);
        target.translation = (animated + Vec2::new(0.0, rise)).extend(0.0);
        chain.weight = if playing { 1.0 } else { 0.0 };
    }
    let cursor = fixed.0.or_else(|| {
        let window = windows.single().ok()?;
        let (camera, at) = cameras.single().ok()?;
        camera
            .viewport_to_world_2d(at, window.cursor_position()?)
            .ok()
    });
    for (child_of, mut target, mut chain) in &mut aims {
        let Ok((_, _, body)) = players.get(child_of.parent()) else {
            continue;
        };
        let aimed = cursor
            .filter(|_| playing)
            .map(|world| (world - body.translation.truncate()) / body.scale.truncate());
        if let Some(local) = aimed.filter(|p| p.is_finite()) {
            target.translation = local.extend(0.0);
        }
        chain.weight = if aimed.is_some() { 1.0 } else { 0.0 };
    }
}
