//! The spring stage (in [`CageSystems::Constrain`](super::CageSystems::Constrain), last): the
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

use crate::asset::CageAsset;
use crate::components::{CageRig, RigState, SpringMotion};
use crate::parts::SpringsOff;

/// The springs' time step, in seconds.
pub const STEP: f32 = 1.0 / 240.0;
/// The most steps one frame advances (a quarter of a second).
pub const MOST_STEPS: u32 = 60;

/// The rig's placement in the world now: its parent's last propagated placement and its own
/// `Transform` as it is this frame (a rig moved in `Update` is followed the same frame).
fn placement(transform: &Transform, parent: Option<&GlobalTransform>) -> Affine3A {
    let own = transform.compute_affine();
    parent.map_or(own, |p| p.affine() * own)
}

fn to_world(placement: &Affine3A, p: Vec2) -> Vec2 {
    placement.transform_point3(p.extend(0.0)).truncate()
}

/// Sets the springs up on `pose` for the file's version: every sprung vertex at rest where the
/// pose puts it.
fn start(motion: &mut SpringMotion, asset: &CageAsset, pose: &[Vec2], placement: &Affine3A) {
    let mut sprung = std::collections::BTreeMap::new();
    for (group, spring) in &asset.parts.springs {
        for &v in asset.parts.groups.get(group).into_iter().flatten() {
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
        &mut RigState,
        Has<SpringsOff>,
    )>,
    parents: Query<&GlobalTransform>,
    assets: Res<Assets<CageAsset>>,
) {
    let dt = time.delta_secs();
    for (rig, transform, child_of, mut state, springs_off) in &mut rigs {
        if springs_off {
            // Held still: they start afresh on the pose when let go.
            state.springs.started_for = None;
            continue;
        }
        if !state.constraining {
            continue;
        }
        let Some(asset) = assets
            .get(&rig.asset)
            .filter(|a| !a.parts.springs.is_empty())
        else {
            continue;
        };
        let parent = child_of.and_then(|c| parents.get(c.parent()).ok());
        let placement = placement(transform, parent);
        let inverse = placement.inverse();
        if !placement.is_finite() || !inverse.is_finite() {
            continue; // a rig scaled to nothing has no world to swing in
        }
        let state = &mut *state;
        let motion = &mut state.springs;
        if motion.started_for != state.prepared {
            start(motion, asset, &state.working, &placement);
            motion.started_for = state.prepared;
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
            let (from, to) = (motion.target[i], to_world(&placement, state.working[v]));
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
            state.working[v] = to_world(&inverse, x);
        }
    }
}
