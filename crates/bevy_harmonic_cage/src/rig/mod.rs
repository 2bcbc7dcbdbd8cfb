//! The rig plugin: its system sets in `PostUpdate`, their order, the plugin-wide settings, and the
//! plugin that wires one stage module to each set.
//!
//! Each stage is a module of its own, so that what one stage keeps from frame to frame is visible
//! where it is used: [`constrain`] with [`handles`], [`ik`] and [`springs`] (what moves the pose
//! after animation), [`label`] (new rigs and new asset
//! versions), [`solve`] (the background solves), [`deform`] (writing meshes), [`sockets`]
//! (socket transforms) and [`validate`] (the per-frame checks). The modules
//! depend on each other in one direction only: the solve stage reads the versions the label
//! stage counts and builds meshes the way it does; nothing else is shared between them but the
//! components on the rig entity.

mod constrain;
mod deform;
mod handles;
mod ik;
mod label;
mod sockets;
mod solve;
mod springs;
mod validate;

pub use solve::SolveStats;
pub use springs::{MOST_STEPS as SPRING_MOST_STEPS, STEP as SPRING_STEP};

use bevy::app::AnimationSystems;
use bevy::asset::AssetEventSystems;
use bevy::camera::visibility::VisibilitySystems;
use bevy::prelude::*;
use bevy::transform::TransformSystems;

use crate::parts::{CageHandle, CageIk};

/// The plugin's stages, in `PostUpdate`, in this order, around Bevy's `AnimationSystems` and all
/// before Bevy propagates transforms (`TransformSystems::Propagate`) and announces the frame's
/// changed assets (`AssetEventSystems`, and so before it computes 2D bounds,
/// `VisibilitySystems::CalculateBounds`): the renderer and culling see a deformed mesh, and what
/// hangs on a socket, the frame its pose is set. (A hot-reloaded cage file is noticed the frame
/// after Bevy replaces it, when its message has been sent; the rig keeps its last good binding
/// meanwhile.)
///
/// ```text
/// Animate -> (AnimationSystems) -> Pose -> Constrain -> Label -> Solve -> Deform -> Sockets
///     -> Validate -> (TransformSystems::Propagate, AssetEventSystems, CalculateBounds)
/// ```
///
/// 1. [`CageSystems::Animate`]: [`ClipPlayer`](crate::ClipPlayer)s set their rigs'
///    `AnimationPlayer`s; then Bevy's `AnimationSystems` write the [`CagePose`](crate::CagePose)
///    of every rig whose player plays a cage clip (blends, layers, transitions).
/// 2. [`CageSystems::Pose`]: empty; for game code that adjusts the pose after animation
///    (procedural offsets, look-at, moving handles): put such systems `in_set(CageSystems::Pose)`
///    and they see this frame's animated pose, and their result is deformed the same frame.
/// 3. [`CageSystems::Constrain`]: from the pose animation and game code left,
///    [`CageHandle`](crate::CageHandle)s move their groups, then [`CageIk`](crate::CageIk) chains
///    bend toward their targets, then the file's springs swing their groups behind the rig's
///    motion (fixed steps of [`SPRING_STEP`](crate::SPRING_STEP) seconds).
/// 4. [`CageSystems::Label`]: notices new rigs and new or changed cage assets, gives each rig its
///    own mesh and a rest [`CagePose`](crate::CagePose), and reports a pose of the wrong length.
/// 5. [`CageSystems::Solve`]: starts what must be (re)solved in the background (one solve per
///    cage asset version, shared by every rig of that asset), reports its progress, and polls
///    the running solves; a finished one replaces the rigs' binding if it is for the asset's
///    current version (stale results are dropped).
/// 6. [`CageSystems::Deform`]: writes the rig's mesh positions (and its sockets' frame points),
///    only when its pose or its binding changed.
/// 7. [`CageSystems::Sockets`]: writes the `Transform` of each [`CageSocket`](crate::CageSocket)
///    child from the deformation.
/// 8. [`CageSystems::Validate`]: checks the final poses and sends
///    [`CageProblem`](crate::CageProblem) messages (skipping, with a proof, the poses a rig's
///    last clean check vouches for); then triggers the frame's [`RigReady`](crate::RigReady),
///    [`RigFailed`](crate::RigFailed) and [`RigWarning`](crate::RigWarning) messages as entity
///    events on their rigs, for observers.
///
/// Game code that writes [`CagePose`](crate::CagePose) of a rig nothing animates may also run
/// before `PostUpdate` (in `Update`, say); a rig whose clip plays gets its pose overwritten by
/// animation, so adjust it in `Pose`. Code that reads the deformed mesh, a socket's place or this
/// frame's problems runs after `Deform`, `Sockets` or `Validate`.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CageSystems {
    /// Clip players set their rigs' animation players (before Bevy's animation).
    Animate,
    /// Game code adjusts poses after animation (the plugin adds nothing here).
    Pose,
    /// Handles move their groups, IK chains reach, springs swing.
    Constrain,
    /// Prepare rigs: their meshes and rest poses.
    Label,
    /// Start, poll and apply background solves.
    Solve,
    /// Deform meshes and socket points.
    Deform,
    /// Write socket transforms.
    Sockets,
    /// Containment checks.
    Validate,
}

/// Plugin-wide settings.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct CageSettings {
    /// Check every posed frame for flipped triangles, mesh edges leaving the cage and a tangled
    /// cage (the [`CageSystems::Validate`] stage). On by default. Poses close to the last one
    /// checked clean are proved clean from the weights rather than checked in full, so the stage
    /// costs about a pass over the cage per rig on most frames of a smooth animation; a game can
    /// still turn it off and keep the bind-time checks.
    pub validate_poses: bool,
    /// While the asset server watches for changes (hot reload), how often to look for baked
    /// weights saved next to a cage file after it loaded (seconds; 1 by default). A look is one
    /// read attempt per cage file without baked weights, on Bevy's IO pool.
    pub baked_poll_seconds: f32,
}

impl Default for CageSettings {
    fn default() -> Self {
        Self {
            validate_poses: true,
            baked_poll_seconds: 1.0,
        }
    }
}

/// Registers the rig components, messages and settings, orders the [`CageSystems`] sets (all
/// eight, the clip plugin's `Animate` included) and adds the stages' systems.
pub struct CageRigPlugin;

impl Plugin for CageRigPlugin {
    fn build(&self, app: &mut App) {
        app.configure_sets(
            PostUpdate,
            (
                CageSystems::Animate,
                CageSystems::Pose,
                CageSystems::Constrain,
                CageSystems::Label,
                CageSystems::Solve,
                CageSystems::Deform,
                CageSystems::Sockets,
                CageSystems::Validate,
            )
                .chain()
                // Sockets are children whose transforms must be propagated the frame they move.
                .before(TransformSystems::Propagate)
                // Bevy announces changed assets in `AssetEventSystems`, and the renderer and the
                // 2D bounds learn of changed meshes from those messages: deforming before it gets
                // a pose on screen (and into culling) the frame it is set.
                .before(AssetEventSystems)
                .before(VisibilitySystems::CalculateBounds),
        )
        // Bevy's animation writes poses between the clip players and the game's adjustments.
        .configure_sets(PostUpdate, CageSystems::Animate.before(AnimationSystems))
        .configure_sets(PostUpdate, CageSystems::Pose.after(AnimationSystems))
        .register_type::<CageSettings>()
        .init_resource::<CageSettings>()
        .init_resource::<label::CageVersions>()
        .init_resource::<crate::watch::BakedWatch>()
        .init_resource::<solve::Solves>()
        .register_type::<SolveStats>()
        .init_resource::<SolveStats>()
        .add_systems(
            PostUpdate,
            (
                (
                    label::track_versions,
                    label::prepare_rigs,
                    crate::watch::watch_baked,
                )
                    .chain()
                    .in_set(CageSystems::Label),
                (
                    solve::start_solves,
                    solve::collect_solves,
                    solve::apply_solves,
                )
                    .chain()
                    .in_set(CageSystems::Solve),
                (
                    constrain::place_new::<CageHandle>,
                    constrain::place_new::<CageIk>,
                    constrain::begin,
                    handles::apply_handles,
                    ik::apply_ik,
                    springs::apply_springs,
                    constrain::end,
                )
                    .chain()
                    .in_set(CageSystems::Constrain),
                deform::deform_rigs.in_set(CageSystems::Deform),
                sockets::place_sockets.in_set(CageSystems::Sockets),
                (
                    validate::validate_rigs
                        .run_if(|settings: Res<CageSettings>| settings.validate_poses),
                    crate::messages::trigger_rig_events,
                )
                    .chain()
                    .in_set(CageSystems::Validate),
            ),
        );
        crate::components::register(app);
        crate::messages::register(app);
    }
}
