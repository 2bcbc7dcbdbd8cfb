//! The constraint stage ([`CageSystems::Constrain`](crate::CageSystems::Constrain)): turns each
//! rig's [`CagePose`] (what animation and game code wrote) into its [`ConstrainedPose`] (what the
//! mesh is deformed with). The [`CageHandle`] and [`CageIk`] children of a rig and its file's
//! springs move it; a rig with none of them (or only springs held by [`SpringsOff`]) gets its
//! `CagePose` as it is, the same frame. In order: `begin` takes the animated pose into this
//! stage's buffer ([`Constraining`]), [`handles`], [`ik`] and [`springs`] move the buffer, and
//! `end` writes it as the constrained pose.
//!
//! The result is a function of the animated pose and the constraints: the stage never writes the
//! `CagePose`, so a frame in which nothing wrote it anew (a still rig, a paused clip) starts again
//! from the same animated pose rather than from the constraints' own last result, and a
//! constraint taken away leaves nothing behind.

mod components;
mod handles;
mod ik;
mod springs;

pub use components::{CageHandle, CageIk, JointLimits, SpringsOff};
pub use springs::{MOST_STEPS as SPRING_MOST_STEPS, STEP as SPRING_STEP};

use bevy::ecs::component::Mutable;
use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::parts;
use crate::pose::{CagePose, ConstrainedPose};
use crate::rig::CageRig;
use crate::schedule::{self, CageSystems};

/// The constraint stage, in [`CageSystems::Constrain`]: handles, IK chains and springs, and the
/// [`ConstrainedPose`] of every rig.
pub struct CageConstrainPlugin;

impl Plugin for CageConstrainPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_required_components::<CageRig, Constraining>()
            .register_required_components::<CageRig, springs::SpringMotion>()
            .register_type::<CageHandle>()
            .register_type::<CageIk>()
            .register_type::<JointLimits>()
            .register_type::<SpringsOff>()
            .add_systems(
                PostUpdate,
                (
                    parts::route_to_parts::<CageHandle>,
                    parts::route_to_parts::<CageIk>,
                )
                    .in_set(CageSystems::Prepare)
                    .after(parts::spawn_parts),
            )
            .add_systems(
                PostUpdate,
                (
                    place_new::<CageHandle>,
                    place_new::<CageIk>,
                    begin,
                    handles::apply_handles,
                    ik::apply_ik,
                    springs::apply_springs,
                    end,
                )
                    .chain()
                    .in_set(CageSystems::Constrain),
            );
    }
}

/// The stage's buffer on a rig: this frame's pose as the constraints move it.
#[derive(Component, Debug, Default)]
pub(crate) struct Constraining {
    /// Whether the constraints work on this rig this frame.
    active: bool,
    /// The pose so far.
    working: Vec<Vec2>,
}

/// A constraint child that starts where its rig's rest pose puts it: one spawned at the identity
/// is moved to [`rest_point`](Self::rest_point) once its rig's file is loaded, so that a new
/// handle or chain holds the pose instead of pulling its group to the rig's origin. One the game
/// placed itself keeps its place.
pub(crate) trait StartsAtRest: Component<Mutability = Mutable> {
    /// Whether [`place_new`] has seen it with its rig's file loaded.
    fn placed(&self) -> bool;
    fn mark_placed(&mut self);
    /// Where it starts in the rig's space, if the file has what it names.
    fn rest_point(&self, asset: &CageAsset) -> Option<Vec2>;
}

/// Places the new children of type `C` (see [`StartsAtRest`]).
fn place_new<C: StartsAtRest>(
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
type ConstrainedRigs<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static CageRig,
        &'static Children,
        &'static mut Constraining,
    ),
>;

/// Runs `apply` on each rig that [`begin`] took into the stage this frame: the rig, its file,
/// its children and the working buffer the constraints move.
fn for_each_constrained(
    rigs: &mut ConstrainedRigs,
    assets: &Assets<CageAsset>,
    mut apply: impl FnMut(Entity, &CageAsset, &Children, &mut [Vec2]),
) {
    for (rig, cage_rig, children, mut buffer) in rigs {
        if !buffer.active {
            continue;
        }
        if let Some(asset) = assets.get(&cage_rig.asset) {
            apply(rig, asset, children, &mut buffer.working);
        }
    }
}

/// The centroid of `group` in `points` (indices checked by the loader).
fn centroid(points: &[Vec2], group: &[usize]) -> Vec2 {
    group.iter().map(|&v| points[v]).sum::<Vec2>() / group.len().max(1) as f32
}

/// The centroid of `group` in the rest cage, read from the cage in place: the constraint systems
/// ask for it every frame, and a whole rest pose (`rest_pose()`) is a new `Vec`.
fn rest_centroid(asset: &CageAsset, group: &[usize]) -> Vec2 {
    let rest = asset.cage.vertices();
    group.iter().map(|&v| rest[v].as_vec2()).sum::<Vec2>() / group.len().max(1) as f32
}

/// A constraint's weight as a blend factor: clamped to `0..=1`, and a weight that is not a
/// number moves nothing (game code can write any `f32` there).
fn blend_factor(weight: f32) -> f32 {
    if weight.is_finite() {
        weight.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Takes this frame's animated pose into the buffer of every rig with a constraint child or a
/// spring (not held by [`SpringsOff`]); every other rig's constrained pose is its animated pose.
fn begin(
    mut rigs: Query<(
        &CageRig,
        Option<&Children>,
        &CagePose,
        &mut ConstrainedPose,
        &mut Constraining,
        Has<SpringsOff>,
    )>,
    constraints: Query<(), Or<(With<CageHandle>, With<CageIk>)>>,
    assets: Res<Assets<CageAsset>>,
) {
    for (rig, children, pose, mut out, mut buffer, springs_off) in &mut rigs {
        let constrained = assets.get(&rig.asset).is_some_and(|asset| {
            // The prepare stage reports and replaces a pose of the wrong length.
            asset.cage.len() == pose.0.len()
                && ((!asset.rigging.springs.is_empty() && !springs_off)
                    || children
                        .into_iter()
                        .flatten()
                        .any(|child| constraints.contains(*child)))
        });
        // Read first: a rig whose state does not change is not marked changed.
        if buffer.active != constrained {
            buffer.active = constrained;
        }
        if constrained {
            let buffer = &mut *buffer;
            buffer.working.clone_from(&pose.0);
        } else if out.0 != pose.0 {
            out.0.clone_from(&pose.0);
        }
    }
}

/// Writes the buffer as the constrained pose (only if it changed).
fn end(mut rigs: Query<(&Constraining, &mut ConstrainedPose)>) {
    for (buffer, mut out) in &mut rigs {
        if buffer.active && out.0 != buffer.working {
            out.0.clone_from(&buffer.working);
        }
    }
}
