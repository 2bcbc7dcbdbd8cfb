//! The rig entity: [`CageRig`], which makes one, and the public components the plugin keeps on
//! it, [`RigStatus`] and [`RigBinding`] (its poses are [`crate::pose`]'s). Each stage keeps its
//! own working state in a component of its own module, required by its plugin.

use std::sync::Arc;

use bevy::animation::{AnimatedBy, AnimationTargetId};
use bevy::ecs::lifecycle::HookContext;
use bevy::ecs::world::DeferredWorld;
use bevy::prelude::*;
use harmonic_cage::{Binding, Method, SolverKind};

use crate::asset::CageAsset;
use crate::attachment::{CageSkin, KeyedAttachment};
use crate::error::CageRigError;
use crate::messages;
use crate::pose::{CagePose, ConstrainedPose, DrawOrder, PosedCage, cage_pose_target};
use crate::schedule::{self, CageSystems};

/// What every rig needs whichever stages run: the [`CageSystems`] order and [`CageSettings`](
/// crate::CageSettings), the rig's public components and the plugin's messages, and the system
/// that triggers the frame's lifecycle messages as entity events on their rigs (in
/// [`CageSystems::Validate`], after every stage that writes them).
pub struct CageRigPlugin;

impl Plugin for CageRigPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        register(app);
        messages::register(app);
        app.add_systems(
            PostUpdate,
            messages::trigger_rig_events.in_set(CageSystems::Validate),
        );
    }
}

/// Makes an entity a rig: a mesh deformed by the cage of a `.cage.ron` asset. The plugin gives the
/// entity its own mesh (a `Mesh2d` no other rig shares), a [`CagePose`] (the animated pose), a
/// [`ConstrainedPose`] (what the mesh follows) and a [`RigStatus`].
///
/// A rig is also the target of its file's clips ([`cage_pose_target`]), animated by an
/// `AnimationPlayer` on the rig itself (`AnimatedBy` naming the rig, unless the game set another
/// player): put an `AnimationPlayer` and the file's `AnimationGraphHandle` on it and play. A rig
/// spawned with an `AnimationTargetId` of its own
/// ([`cage_pose_target_named`](crate::cage_pose_target_named)) is animated by the curves for
/// that target instead.
#[derive(Component, Reflect, Debug, Clone)]
#[reflect(Component)]
#[require(
    RigStatus,
    CagePose,
    ConstrainedPose,
    PosedCage,
    KeyedAttachment,
    AnimationTargetId = cage_pose_target()
)]
#[component(on_add = animated_by_itself)]
pub struct CageRig {
    /// The cage file.
    pub asset: Handle<CageAsset>,
}

impl CageRig {
    /// A rig for a loaded or loading cage asset.
    pub fn new(asset: Handle<CageAsset>) -> Self {
        Self { asset }
    }
}

/// A new rig's clips are played by the rig's own `AnimationPlayer`, unless the game named another.
fn animated_by_itself(mut world: DeferredWorld, context: HookContext) {
    world
        .commands()
        .entity(context.entity)
        .insert_if_new(AnimatedBy(context.entity));
}

/// Where a rig's binding stands. Readable by game code and inspectors.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub enum RigStatus {
    /// Waiting for the cage asset.
    #[default]
    Pending,
    /// A solve runs in the background. `progress` goes from 0 to 1 over the solve's stages; the
    /// mesh keeps its last good shape meanwhile.
    Solving {
        /// Fraction done.
        progress: f32,
    },
    /// Bound: the mesh follows the pose.
    Ready,
    /// Bound to the last good version of the cage file, whose newest version failed to load (a
    /// hot reload of a broken file): the mesh still follows the pose, and the next good version
    /// binds as usual. The [`RigFailed`](crate::RigFailed) message sent then holds the same
    /// error, naming the file, line and column.
    Stale {
        /// Why the newest version was refused. Reflected as an opaque value.
        error: Arc<CageRigError>,
    },
    /// The binding failed (or the cage file did not load); the [`RigFailed`](crate::RigFailed)
    /// message sent then holds the same error.
    Failed {
        /// Why: one value shared with the message (and with the other rigs of a cage file whose
        /// solve failed). Reflected as an opaque value.
        error: Arc<CageRigError>,
    },
}

impl RigStatus {
    /// Whether the mesh follows the pose: [`RigStatus::Ready`], or [`RigStatus::Stale`] (bound to
    /// the file's last good version).
    pub fn is_bound(&self) -> bool {
        matches!(self, Self::Ready | Self::Stale { .. })
    }
}

/// The rig's binding in use and what made it: inserted (and replaced) by the solve stage whenever a
/// binding becomes ready. Editors read the weights from it and show the figures.
#[derive(Component, Reflect, Debug, Clone, Default)]
#[reflect(Component)]
pub struct RigBinding {
    /// The weights: one row per mesh vertex, one column per cage vertex.
    #[reflect(ignore)]
    pub binding: Option<Arc<Binding>>,
    /// The coordinates of the weights (the cage file's `solver.method`).
    pub method: Method,
    /// Whether the weights came from a baked file next to the cage file (no solve).
    pub baked: bool,
    /// The grid solver that ran (`Display` prints `cholesky` or `multigrid`); `None` without a
    /// grid solve (mean value or Green coordinates, or baked weights).
    pub solver: Option<SolverKind>,
    /// Why `HarmonicSolver::Auto` ran the direct solver instead of the multigrid one it had picked:
    /// the multigrid solve's error (`solver` then names the direct solver). `None` when the
    /// first choice solved.
    #[reflect(ignore)]
    pub fallback: Option<harmonic_cage::SolveError>,
    /// Grid cells along x and y of the solve (harmonic only; zero otherwise).
    pub cells: (u32, u32),
    /// Interior nodes (unknowns) of the solve.
    pub interior: usize,
    /// Relative residual the solve reached.
    pub residual: f64,
    /// Seconds of the grid solve.
    pub solve_seconds: f64,
    /// Seconds of the whole bind (solve and look-up of every mesh vertex).
    pub bind_seconds: f64,
}

/// Registers the rig components for reflection. Their fields' types (the core's `Method` and
/// `SolverKind` among them, through its `bevy_reflect` feature) are registered with them.
fn register(app: &mut App) {
    app.register_type::<CageRig>()
        .register_type::<CagePose>()
        .register_type::<ConstrainedPose>()
        .register_type::<PosedCage>()
        .register_type::<DrawOrder>()
        .register_type::<KeyedAttachment>()
        .register_type::<CageSkin>()
        .register_type::<RigStatus>()
        .register_type::<RigBinding>();
}
