//! The player's limbs driven by the game through the plugin's IK: each foot reaches for the
//! ground under it (the animated foot raised by how much higher the ground is there than under
//! the body), and the left arm aims at the mouse. Both are `CageIk` children of the player, moved
//! in `CageSystems::Pose`: after the clip's pose is written, before the chains are solved, the
//! same frame.
//!
//! The arm's aim is limited to its own side of the body ([`ARM_RANGE`]): a pointer across the
//! body or over the head raises the arm as near as the range allows, rather than swinging it
//! through the chest and the face. Should a pose still fold (the containment check's
//! `CageProblem`), the arm backs off toward the animated pose and returns as the poses come clean.
//! The layered character's arm (`HARMONIC_CAGE_LAYERED=1`) is a part of its own: it turns whole
//! about the shoulder, through a full circle, in front of the chest.

use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use bevy_harmonic_cage::ProblemStage;
use bevy_harmonic_cage::prelude::*;

use super::level::ground_at;
use crate::{Mode, Player};

/// A foot's IK chain (`hip -> knee -> foot`), named `foot_l` or `foot_r`.
#[derive(Component)]
pub(super) struct Foot {
    /// The foot's group in the file.
    group: &'static str,
}

/// The left arm's aim (`shoulder_l -> hand_l`), and how far it may go toward its target now (1:
/// all the way; halved by each folded pose, regained over a quarter of a second of clean ones).
#[derive(Component)]
pub(super) struct Aim {
    reach: f32,
}

/// How far the arm may turn from its rest direction (down and out), radians counter-clockwise:
/// out to the side and a little above the horizontal (-1.5: the cage's arm lobe turned further
/// crosses the neck), and only a little toward the body (0.25).
pub const ARM_RANGE: JointLimits = JointLimits::Aim(-1.3, 0.25);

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
        Aim { reach: 1.0 },
        arm_aim().with_weight(0.0),
        ChildOf(player),
    ));
}

/// The left arm's aim chain as the game sets it up: the shoulder turning the hand, within
/// [`ARM_RANGE`].
pub fn arm_aim() -> CageIk {
    CageIk::aim("shoulder_l", "hand_l").with_limits(ARM_RANGE)
}

fn centroid(pose: &[Vec2], group: &[usize]) -> Vec2 {
    group.iter().filter_map(|&v| pose.get(v)).sum::<Vec2>() / group.len().max(1) as f32
}

/// Where the screenshot mode aims the arm, if set: at a world point (`HARMONIC_CAGE_AIM=x,y`),
/// or where the pointer would be in the window (`HARMONIC_CAGE_POINTER=x,y`, window pixels from
/// the top left), as if the mouse were there.
#[derive(Resource, Default)]
pub(super) struct FixedAim {
    world: Option<Vec2>,
    pointer: Option<Vec2>,
}

impl FixedAim {
    pub(super) fn from_env() -> Self {
        let read = |name: &str| {
            std::env::var(name).ok().and_then(|v| {
                let (x, y) = v.split_once(',')?;
                Some(Vec2::new(x.trim().parse().ok()?, y.trim().parse().ok()?))
            })
        };
        Self {
            world: read("HARMONIC_CAGE_AIM"),
            pointer: read("HARMONIC_CAGE_POINTER"),
        }
    }
}

/// Sets the feet's and the arm's targets from this frame's animated pose, the ground and the
/// mouse. In the editor the chains rest (weight 0): the editor owns the pose.
///
/// A chain is the child of the rig whose groups it names: the player, or (a layered player) the
/// part the plugin moved it to; either way its parent's `CagePose` and file hold its groups, and
/// the player's `Transform` places it.
#[allow(clippy::too_many_arguments)]
pub(super) fn drive_limbs(
    mode: Res<State<Mode>>,
    cages: Res<Assets<CageAsset>>,
    fixed: Res<FixedAim>,
    windows: Query<&Window, With<PrimaryWindow>>,
    cameras: Query<(&Camera, &GlobalTransform)>,
    mut rigs: Query<(&CageRig, &mut CagePose), Without<CageIk>>,
    bodies: Query<&Transform, (With<Player>, Without<CageIk>)>,
    parts: Query<&CagePart>,
    mut feet: Query<
        (&Foot, &ChildOf, &mut Transform, &mut CageIk),
        (Without<Player>, Without<Aim>),
    >,
    mut aims: Query<
        (&ChildOf, &Aim, &mut Transform, &mut CageIk),
        (Without<Player>, Without<Foot>),
    >,
) {
    let playing = *mode.get() == Mode::Play;
    // The player a chain's parent belongs to: itself, or the character of the part it is.
    let player_of = |e: Entity| parts.get(e).map_or(e, |p| p.character);
    for (foot, child_of, mut target, mut chain) in &mut feet {
        let Ok(body) = bodies.get(player_of(child_of.parent())) else {
            continue;
        };
        let Ok((rig, pose)) = rigs.get(child_of.parent()) else {
            continue;
        };
        let Some(group) = cages
            .get(&rig.asset)
            .and_then(|c| c.rigging.groups.get(foot.group))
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
    let cursor = fixed.world.or_else(|| {
        let window = windows.single().ok()?;
        let (camera, at) = cameras.single().ok()?;
        let pointer = fixed.pointer.or_else(|| window.cursor_position())?;
        camera.viewport_to_world_2d(at, pointer).ok()
    });
    for (child_of, aim, mut target, mut chain) in &mut aims {
        let Ok(body) = bodies.get(player_of(child_of.parent())) else {
            continue;
        };
        let aimed = cursor
            .filter(|_| playing)
            .map(|world| (world - body.translation.truncate()) / body.scale.truncate());
        if let Some(local) = aimed.filter(|p| p.is_finite()) {
            target.translation = local.extend(0.0);
        }
        chain.weight = if aimed.is_some() { aim.reach } else { 0.0 };
        // A layered player's arm is a part of its own on the shoulder's socket: the game turns
        // that part rigidly instead (the chain bends its cage, which folds past a right angle).
        let arm = child_of.parent();
        if !parts.contains(arm) {
            continue;
        }
        chain.weight = 0.0;
        let Some(local) = aimed.filter(|p| p.is_finite()) else {
            continue;
        };
        let Ok((rig, mut pose)) = rigs.get_mut(arm) else {
            continue;
        };
        let Some(asset) = cages.get(&rig.asset) else {
            continue;
        };
        turn_arm(asset, &mut pose.0, local, aim.reach);
    }
}

/// The layered character's arm turned about its shoulder so that its hand points at `target`
/// (the player's space), `reach` of the way from the clip's pose: the whole part turns, rigidly,
/// so it can swing a full circle, across the chest too, without folding anything.
pub fn turn_arm(asset: &CageAsset, pose: &mut [Vec2], target: Vec2, reach: f32) {
    let (Some(shoulder), Some(hand)) = (
        asset.rigging.groups.get("shoulder_l"),
        asset.rigging.groups.get("hand_l"),
    ) else {
        return;
    };
    // The shoulder joint: the middle of the shoulder group, in the pose the clip gave.
    let pivot = centroid(pose, shoulder);
    let now = centroid(pose, hand) - pivot;
    let wanted = target - pivot;
    if now.length_squared() < 1e-6 || wanted.length_squared() < 1e-6 {
        return;
    }
    let turn = now.angle_to(wanted) * reach.clamp(0.0, 1.0);
    let rotation = Vec2::from_angle(turn);
    for p in pose.iter_mut() {
        *p = pivot + rotation.rotate(*p - pivot);
    }
}

/// A folded pose of the player (the pose check's `CageProblem`) halves how far the arm reaches
/// for its target; clean frames give the reach back.
pub(super) fn back_off_folds(
    time: Res<Time>,
    mut problems: MessageReader<CageProblem>,
    players: Query<(), With<Player>>,
    mut aims: Query<(&ChildOf, &mut Aim)>,
) {
    let folded: Vec<Entity> = problems
        .read()
        .filter(|p| p.stage == ProblemStage::Pose && players.contains(p.entity))
        .map(|p| p.entity)
        .collect();
    for (child_of, mut aim) in &mut aims {
        aim.reach = if folded.contains(&child_of.parent()) {
            aim.reach * 0.5
        } else {
            (aim.reach + 4.0 * time.delta_secs()).min(1.0)
        };
    }
}
