//! The components a user puts on a rig entity, and the ones the plugin keeps there.

use std::sync::Arc;

use bevy::animation::{AnimatedBy, AnimationTargetId};
use bevy::ecs::lifecycle::HookContext;
use bevy::ecs::world::DeferredWorld;
use bevy::prelude::*;
use harmonic_cage::{Binding, Clearance, DeformError, Method, PoseCheck, Problem, SolverKind};
use harmonic_cage_rig::Socket;

use crate::animation::cage_pose_target;
use crate::asset::CageAsset;
use crate::error::CageRigError;

/// Makes an entity a rig: a mesh deformed by the cage of a `.cage.ron` asset. The plugin gives the
/// entity its own mesh (a `Mesh2d` no other rig shares), a [`CagePose`] and a [`RigStatus`].
///
/// A rig is also the target of its file's clips ([`cage_pose_target`]), animated by an
/// `AnimationPlayer` on the rig itself (`AnimatedBy` naming the rig, unless the game set another
/// player): put an `AnimationPlayer` and the file's `AnimationGraphHandle` on it and play.
#[derive(Component, Reflect, Debug, Clone)]
#[reflect(Component)]
#[require(RigStatus, RigState, CagePose, AnimationTargetId = cage_pose_target())]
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

/// The current cage pose, one point per cage vertex. Game code, clips and the editor write it; the
/// deform stage reads it. Starts as the rest cage, and becomes the rest cage again when a reload
/// changes the cage's vertex count. A pose of any other wrong length is reported as a
/// [`RigFailed`](crate::RigFailed) message and replaced by the rest pose.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct CagePose(pub Vec<Vec2>);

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
    /// Why `GridSolver::Auto` ran the direct solver instead of the multigrid one it had picked:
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

/// The sockets a rig's binding was made with: their names and definitions (in name order) and
/// the binding of their frame points, three rows per socket.
#[derive(Debug)]
pub(crate) struct BoundSockets {
    /// Names, sorted.
    pub names: Vec<String>,
    /// The sockets, in the same order.
    pub sockets: Vec<Socket>,
    /// The frame points' weights.
    pub binding: Binding,
}

impl BoundSockets {
    /// The index of socket `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.binary_search_by(|n| n.as_str().cmp(name)).ok()
    }
}

/// The plugin's own state on a rig entity.
#[derive(Component, Default)]
pub(crate) struct RigState {
    /// The binding in use (the last good one during a re-solve).
    pub binding: Option<Arc<Binding>>,
    /// The sockets bound with it.
    pub sockets: Option<Arc<BoundSockets>>,
    /// The sockets' frame points as last deformed, three per socket (empty when there is no
    /// deformed pose).
    pub socket_points: Vec<Vec2>,
    /// The animated pose the constraints last started from (see `rig::constrain`).
    pub animated: Vec<Vec2>,
    /// The pose the constraints last wrote: a pose that still equals it was not written anew.
    pub constrained: Vec<Vec2>,
    /// The constraints' working copy of this frame's pose.
    pub working: Vec<Vec2>,
    /// Whether the constraint stage is working on this rig this frame.
    pub constraining: bool,
    /// The file's springs in motion.
    pub springs: SpringMotion,
    /// Per-frame containment checks for the bound mesh (made for its binding, so that poses
    /// that cannot have problems are skipped).
    pub pose_check: Option<Arc<PoseCheck>>,
    /// What this rig's last clean full check proved about the poses near it.
    pub clearance: Clearance,
    /// The mesh this rig owns.
    pub mesh: Option<Handle<Mesh>>,
    /// The asset and version the binding is for (`None`: no binding yet, or the rig's handle was
    /// swapped for another file's).
    pub bound: Option<(AssetId<CageAsset>, u64)>,
    /// The asset and version the mesh and pose were last prepared for by the label stage.
    pub prepared: Option<(AssetId<CageAsset>, u64)>,
    /// The rest pose of the version last prepared: a pose still equal to it follows the rest cage
    /// of the next version.
    pub rest: Vec<Vec2>,
    /// Set when the deform stage must write the mesh even if the pose did not change.
    pub dirty: bool,
    /// Set when the validate stage must check the pose even if it did not change (new binding).
    pub revalidate: bool,
    /// The failed load of the rig's file last reported (so that it is reported once), while the
    /// file's newest version is refused.
    pub refused: Option<Arc<CageRigError>>,
    /// The mesh positions last written (for the containment checks).
    pub posed: Vec<Vec2>,
    /// What the parallel half of the deform stage left for its sequential half.
    pub deformed: Deformed,
    /// Problems the parallel half of the validate stage found, for its sequential half to report.
    pub found: Vec<Problem>,
}

impl RigState {
    /// Drops the binding and what was made for it (the rig's file was swapped for another).
    pub fn forget_binding(&mut self) {
        self.binding = None;
        self.sockets = None;
        self.socket_points.clear();
        self.pose_check = None;
        self.clearance = Clearance::default();
        self.bound = None;
        self.posed.clear();
        self.found.clear();
    }
}

/// The motion of a rig's springs (see `rig::springs`): per sprung cage vertex, its stiffness and
/// damping, and its position, velocity and last target in world space.
#[derive(Debug, Default)]
pub(crate) struct SpringMotion {
    /// The asset and version the springs were started for.
    pub started_for: Option<(AssetId<CageAsset>, u64)>,
    /// Each sprung cage vertex, with its spring's stiffness and damping.
    pub vertices: Vec<(usize, f32, f32)>,
    /// Where each is, in the world.
    pub position: Vec<Vec2>,
    /// How fast each moves.
    pub velocity: Vec<Vec2>,
    /// Where the pose put each last frame.
    pub target: Vec<Vec2>,
    /// Time not yet stepped (less than a step).
    pub carry: f32,
}

/// The outcome of deforming one rig this frame, handed from the parallel pass to the one that
/// writes meshes and messages.
#[derive(Debug, Default)]
pub(crate) enum Deformed {
    /// Nothing to write.
    #[default]
    Unchanged,
    /// `posed` holds new positions for the mesh.
    Written,
    /// The binding refused the pose.
    Failed(DeformError),
}

/// Registers the rig components for reflection. Their fields' types (the core's `Method`,
/// `SolverKind` and `Problem` among them, through its `bevy_reflect` feature) are registered
/// with them.
pub(crate) fn register(app: &mut App) {
    app.register_type::<CageRig>()
        .register_type::<CagePose>()
        .register_type::<RigStatus>()
        .register_type::<RigBinding>()
        .register_type::<crate::parts::CageSocket>()
        .register_type::<crate::parts::CageHandle>()
        .register_type::<crate::parts::CageIk>()
        .register_type::<crate::parts::SpringsOff>();
}
