//! Springs (in [`CageSystems::Constrain`](crate::CageSystems::Constrain), last): the
//! file's springs make their groups' vertices trail the pose as the rig moves, in the world, so a
//! rig that walks, turns or is carried swings its hair or scarf behind it.
//!
//! Each sprung vertex has a position and a velocity in world space and is pulled toward where the
//! pose so far (animation, handles, IK) puts it: `a = stiffness (target - x) - damping v`. The
//! motion advances in fixed steps of [`STEP`] seconds whatever the frame rate (the frame's target
//! interpolated over the frame), each step implicit (backward Euler), which is stable for any
//! stiffness and step: the same frames give the same poses, and 30 Hz and 240 Hz frames give the
//! same motion up to how the target is sampled. A frame longer than [`MOST_STEPS`] steps (a hitch,
//! a paused game resumed) advances that much and drops the rest, rather than running the
//! simulation's backlog in one frame. A new binding or version of the file, or a rig's
//! [`SpringsOff`] taken away, starts the springs at rest on the pose.

use bevy::math::Affine3A;
use bevy::prelude::*;

use super::Constraining;
use super::components::SpringsOff;
use crate::asset::CageAsset;
use crate::prepare::Prepared;
use crate::rig::CageRig;

/// The springs' time step, in seconds.
pub const STEP: f32 = 1.0 / 240.0;
/// The most steps one frame advances (a quarter of a second).
pub const MOST_STEPS: u32 = 60;

/// The motion of a rig's springs: per sprung cage vertex, its stiffness and damping, and its
/// position, velocity and last target in world space.
#[derive(Component, Debug, Default)]
pub(crate) struct SpringMotion {
    /// The asset and version the springs were started for.
    started_for: Option<(AssetId<CageAsset>, u64)>,
    /// Each sprung cage vertex, with its spring's stiffness and damping.
    vertices: Vec<(usize, f32, f32)>,
    /// Where each is, in the world.
    position: Vec<Vec2>,
    /// How fast each moves.
    velocity: Vec<Vec2>,
    /// Where the pose put each last frame.
    target: Vec<Vec2>,
    /// Time not yet stepped (less than a step).
    carry: f32,
}

/// Most ancestors a rig's placement is composed through (a deeper hierarchy is a cycle or a
/// mistake; the springs then see the placement up to there).
const MOST_ANCESTORS: usize = 64;

/// The rig's placement in the world as of this frame: its own `Transform` composed with every
/// ancestor's, as they are now (Bevy propagates `GlobalTransform` only after the plugin's stages,
/// so the propagated one is last frame's: a rig carried by a moving parent would swing a frame
/// late).
fn placement(
    transform: &Transform,
    child_of: Option<&ChildOf>,
    ancestors: &Query<(&Transform, Option<&ChildOf>)>,
) -> Affine3A {
    let mut world = transform.compute_affine();
    let mut up = child_of.map(ChildOf::parent);
    for _ in 0..MOST_ANCESTORS {
        let Some((transform, child_of)) = up.and_then(|parent| ancestors.get(parent).ok()) else {
            break;
        };
        world = transform.compute_affine() * world;
        up = child_of.map(ChildOf::parent);
    }
    world
}

fn to_world(placement: &Affine3A, p: Vec2) -> Vec2 {
    placement.transform_point3(p.extend(0.0)).truncate()
}

/// Sets the springs up on `pose` for the file's version: every sprung vertex at rest where the
/// pose puts it.
fn start(motion: &mut SpringMotion, asset: &CageAsset, pose: &[Vec2], placement: &Affine3A) {
    let mut sprung = std::collections::BTreeMap::new();
    for (group, spring) in &asset.rigging.springs {
        for &v in asset.rigging.groups.get(group).into_iter().flatten() {
            sprung.insert(v, (spring.stiffness, spring.damping));
        }
    }
    motion.vertices = sprung.into_iter().map(|(v, (k, c))| (v, k, c)).collect();
    motion.position = motion
        .vertices
        .iter()
        .map(|&(v, _, _)| to_world(placement, pose[v]))
        .collect();
    motion.velocity = vec![Vec2::ZERO; motion.vertices.len()];
    motion.target = motion.position.clone();
    motion.carry = 0.0;
}

pub(super) fn apply_springs(
    time: Res<Time>,
    mut rigs: Query<(
        &CageRig,
        &Transform,
        Option<&ChildOf>,
        &Prepared,
        &mut Constraining,
        &mut SpringMotion,
        Has<SpringsOff>,
    )>,
    ancestors: Query<(&Transform, Option<&ChildOf>)>,
    assets: Res<Assets<CageAsset>>,
) {
    let dt = time.delta_secs();
    for (rig, transform, child_of, prepared, mut buffer, mut motion, springs_off) in &mut rigs {
        if springs_off {
            // Held still: they start afresh on the pose when let go.
            if motion.started_for.is_some() {
                motion.started_for = None;
            }
            continue;
        }
        if !buffer.active {
            continue;
        }
        let Some(asset) = assets
            .get(&rig.asset)
            .filter(|a| !a.rigging.springs.is_empty())
        else {
            continue;
        };
        let placement = placement(transform, child_of, &ancestors);
        let inverse = placement.inverse();
        if !placement.is_finite() || !inverse.is_finite() {
            continue; // a rig scaled to nothing has no world to swing in
        }
        let (working, motion) = (&mut buffer.working, &mut *motion);
        if motion.started_for != prepared.version {
            start(motion, asset, working, &placement);
            motion.started_for = prepared.version;
        }
        // The frame's steps, and where each falls in the frame (for the target's interpolation).
        let ahead = motion.carry + dt.max(0.0);
        let steps = ((ahead / STEP) as u32).min(MOST_STEPS);
        let first = STEP - motion.carry;
        motion.carry = if steps == MOST_STEPS {
            0.0
        } else {
            ahead - steps as f32 * STEP
        };
        for (i, &(v, k, c)) in motion.vertices.iter().enumerate() {
            let (from, to) = (motion.target[i], to_world(&placement, working[v]));
            let (mut x, mut u) = (motion.position[i], motion.velocity[i]);
            for s in 0..steps {
                let at = if dt > 0.0 {
                    ((first + s as f32 * STEP) / dt).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let y = from.lerp(to, at);
                u = (u + STEP * k * (y - x)) / (1.0 + STEP * c + STEP * STEP * k);
                x += STEP * u;
            }
            motion.position[i] = x;
            motion.velocity[i] = u;
            motion.target[i] = to;
            working[v] = to_world(&inverse, x);
        }
    }
}
