//! The constraint stage ([`CageSystems::Constrain`](super::CageSystems::Constrain)): the
//! [`CageHandle`] and [`CageIk`] children of a rig and its file's springs move its pose after
//! animation and game code, before it is deformed. In order: [`begin`] takes the pose animation
//! and game code left into a working buffer, `rig::handles`, `rig::ik` and `rig::springs` move
//! the buffer, and [`end`] writes it as the frame's pose.
//!
//! The result is a function of the animated pose and the constraints: a frame in which nothing
//! wrote the pose anew (a still rig, a paused clip) starts again from the same animated pose
//! rather than from the constraints' own last result (which would creep toward a handle at any
//! weight below one). A pose other than the one this stage wrote last is a new animated pose.

use bevy::ecs::component::Mutable;
use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig, RigState};
use crate::parts::{CageHandle, CageIk, SpringsOff};

/// A constraint child that starts where its rig's rest pose puts it: one spawned at the identity
/// is moved to [`rest_point`](Self::rest_point) once its rig's file is loaded, so that a new
/// handle or chain holds the pose instead of pulling its group to the rig's origin. One the game
/// placed itself keeps its place.
pub(super) trait StartsAtRest: Component<Mutability = Mutable> {
    /// Whether [`place_new`] has seen it with its rig's file loaded.
    fn placed(&self) -> bool;
    fn mark_placed(&mut self);
    /// Where it starts in the rig's space, if the file has what it names.
    fn rest_point(&self, asset: &CageAsset) -> Option<Vec2>;
}

/// Places the new children of type `C` (see [`StartsAtRest`]).
pub(super) fn place_new<C: StartsAtRest>(
    mut children: Query<(&mut C, &ChildOf, &mut Transform)>,
    rigs: Query<&CageRig>,
    assets: Res<Assets<CageAsset>>,
) {
    for (mut child, child_of, mut transform) in &mut children {
        if child.placed() {
            continue;
        }
        let Some(asset) = rigs
            .get(child_of.parent())
            .ok()
            .and_then(|rig| assets.get(&rig.asset))
        else {
            continue;
        };
        if *transform == Transform::IDENTITY
            && let Some(at) = child.rest_point(asset)
        {
            transform.translation = at.extend(0.0);
        }
        child.mark_placed();
    }
}

/// The rigs a constraint system works on, with their children and the stage's buffer.
pub(super) type ConstrainedRigs<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static CageRig,
        &'static Children,
        &'static mut RigState,
    ),
>;

/// Runs `apply` on each rig that [`begin`] took into the stage this frame: the rig, its file,
/// its children and the working buffer the constraints move.
pub(super) fn for_each_constrained(
    rigs: &mut ConstrainedRigs,
    assets: &Assets<CageAsset>,
    mut apply: impl FnMut(Entity, &CageAsset, &Children, &mut [Vec2]),
) {
    for (rig, cage_rig, children, mut state) in rigs {
        if !state.constraining {
            continue;
        }
        if let Some(asset) = assets.get(&cage_rig.asset) {
            apply(rig, asset, children, &mut state.working);
        }
    }
}

/// The centroid of `group` in `points` (indices checked by the loader).
pub(super) fn centroid(points: &[Vec2], group: &[usize]) -> Vec2 {
    group.iter().map(|&v| points[v]).sum::<Vec2>() / group.len().max(1) as f32
}

/// The centroid of `group` in the rest cage, read from the cage in place: the constraint systems
/// ask for it every frame, and a whole rest pose (`rest_pose()`) is a new `Vec`.
pub(super) fn rest_centroid(asset: &CageAsset, group: &[usize]) -> Vec2 {
    let rest = asset.cage.vertices();
    group.iter().map(|&v| rest[v].as_vec2()).sum::<Vec2>() / group.len().max(1) as f32
}

/// A constraint's weight as a blend factor: clamped to `0..=1`, and a weight that is not a
/// number moves nothing (game code can write any `f32` there).
pub(super) fn blend_factor(weight: f32) -> f32 {
    if weight.is_finite() {
        weight.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Takes this frame's animated pose into the working buffer of every rig with a constraint child
/// or a spring (not held by [`SpringsOff`]).
pub(super) fn begin(
    mut rigs: Query<(
        &CageRig,
        Option<&Children>,
        &CagePose,
        &mut RigState,
        Has<SpringsOff>,
    )>,
    constraints: Query<(), Or<(With<CageHandle>, With<CageIk>)>>,
    assets: Res<Assets<CageAsset>>,
) {
    for (rig, children, pose, mut state, springs_off) in &mut rigs {
        let state = &mut *state;
        let Some(asset) = assets.get(&rig.asset) else {
            state.constraining = false;
            continue;
        };
        let constrained = (!asset.parts.springs.is_empty() && !springs_off)
            || children
                .into_iter()
                .flatten()
                .any(|child| constraints.contains(*child));
        // The label stage reports and replaces a pose of the wrong length.
        state.constraining = constrained && asset.cage.len() == pose.0.len();
        if !state.constraining {
            continue;
        }
        if pose.0 != state.constrained {
            state.animated.clone_from(&pose.0);
        }
        state.working.clone_from(&state.animated);
    }
}

/// Writes the working buffer as the pose (only if it changed) and remembers it.
pub(super) fn end(mut rigs: Query<(&mut CagePose, &mut RigState)>) {
    for (mut pose, mut state) in &mut rigs {
        if !state.constraining {
            continue;
        }
        let state = &mut *state;
        state.constraining = false;
        state.constrained.clone_from(&state.working);
        if pose.0 != state.working {
            pose.0.clone_from(&state.working);
        }
    }
}
