//! When the plugin's work runs: the [`CageSystems`] sets in `PostUpdate`, their order around
//! Bevy's own sets, and the plugin-wide [`CageSettings`]. This is the one place the order is
//! written down; the crate docs and the README link here.
//!
//! ```text
//! PostUpdate:
//!   CageSystems::Animate    ClipPlayers set their rigs' AnimationPlayers
//!         |
//!   AnimationSystems        (Bevy) AnimationPlayer + AnimationGraph write CagePose:
//!         |                 blends, additive layers, transitions; clip events fire
//!   CageSystems::Pose       (empty) game code adjusting the animated pose
//!         |
//!   CageSystems::Prepare    new rigs and new cage versions: own mesh, rest pose, a pose of
//!         |                 the wrong length reported and replaced; a layered file's part
//!         |                 entities
//!   CageSystems::Constrain  CagePose -> ConstrainedPose: CageHandles move their groups, CageIk
//!         |                 chains reach, the file's springs swing their groups
//!   CageSystems::Solve      start, poll and apply the background solves
//!         |
//!   CageSystems::Deform     carry each part of a layered character by its parent
//!         |                 (ConstrainedPose -> PosedCage), then write the meshes (and
//!         |                 socket points) whose PosedCage or binding changed
//!   CageSystems::Sockets    write CageSocket children's Transforms from the deformation
//!         |
//!   CageSystems::Validate   check the final poses, send CageProblem messages; trigger the
//!         |                 frame's lifecycle messages as entity events
//!   TransformSystems::Propagate, AssetEventSystems, VisibilitySystems::CalculateBounds   (Bevy)
//! ```
//!
//! Each set but `Animate` and `Pose` is one stage, added by its own plugin of
//! [`HarmonicCagePlugins`](crate::HarmonicCagePlugins) (`CagePreparePlugin`,
//! `CageConstrainPlugin`, `CageSolvePlugin`, `CageDeformPlugin`, `CageSocketsPlugin`,
//! `CageValidatePlugin`; `CagePartsPlugin` adds a layered file's part entities in `Prepare`
//! and its character's status in `Validate`; the clip player's `CageClipPlugin` fills
//! `Animate`), which keeps what it needs from frame to frame in a
//! component of its own module. A stage can be left out (disable its plugin in the group), and one
//! that reads and writes only public components replaced by a plugin whose systems run in the same
//! set (the crate docs say which).

use bevy::app::AnimationSystems;
use bevy::asset::AssetEventSystems;
use bevy::camera::visibility::VisibilitySystems;
use bevy::prelude::*;
use bevy::transform::TransformSystems;

/// The plugin's stages, in `PostUpdate`, in this order, around Bevy's `AnimationSystems` and all
/// before Bevy propagates transforms (`TransformSystems::Propagate`) and announces the frame's
/// changed assets (`AssetEventSystems`, and so before it computes 2D bounds,
/// `VisibilitySystems::CalculateBounds`): the renderer and culling see a deformed mesh, and what
/// hangs on a socket, the frame its pose is set. (A hot-reloaded cage file is noticed the frame
/// after Bevy replaces it, when its message has been sent; the rig keeps its last good binding
/// meanwhile.) The [module docs](self) draw the order.
///
/// Game code that writes [`CagePose`](crate::CagePose) of a rig nothing animates may also run
/// before `PostUpdate` (in `Update`, say); a rig whose clip plays gets its pose overwritten by
/// animation, so adjust it in `Pose`. Code that reads the
/// [`ConstrainedPose`](crate::ConstrainedPose) runs after `Constrain`; code that reads the
/// deformed mesh, a socket's place or this frame's problems runs after `Deform`, `Sockets` or
/// `Validate`.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CageSystems {
    /// [`ClipPlayer`](crate::ClipPlayer)s set their rigs' `AnimationPlayer`s; then Bevy's
    /// `AnimationSystems` write the [`CagePose`](crate::CagePose) of every rig whose player plays
    /// a cage clip (blends, layers, transitions).
    Animate,
    /// Empty: for game code that adjusts the pose after animation (procedural offsets, look-at,
    /// moving handles). Systems `in_set(CageSystems::Pose)` see this frame's animated pose, and
    /// what they write is constrained, deformed and checked the same frame.
    Pose,
    /// Notices new rigs and new or changed cage assets, gives each rig its own mesh and a rest
    /// [`CagePose`](crate::CagePose), and reports (and replaces) a pose of the wrong length; a
    /// rig on a layered file gets its part entities ([`CagePart`](crate::CagePart)).
    Prepare,
    /// From the [`CagePose`](crate::CagePose) animation and game code left, makes the
    /// [`ConstrainedPose`](crate::ConstrainedPose): [`CageHandle`](crate::CageHandle)s move
    /// their groups, then [`CageIk`](crate::CageIk) chains bend toward their targets, then the
    /// file's springs swing their groups behind the rig's motion (fixed steps of
    /// [`SPRING_STEP`](crate::SPRING_STEP) seconds). A rig with none of these gets its
    /// `CagePose` as it is.
    Constrain,
    /// Starts what must be (re)solved in the background (one solve per cage asset version,
    /// shared by every rig of that asset), reports its progress, and polls the running solves;
    /// a finished one replaces the rigs' binding if it is for the asset's current version
    /// (stale results are dropped).
    Solve,
    /// Places every rig's [`PosedCage`](crate::PosedCage) (its
    /// [`ConstrainedPose`](crate::ConstrainedPose), carried by its parent for a part of a
    /// layered character), then writes the rig's mesh positions (and its sockets' frame
    /// points), only when that cage or its binding changed.
    Deform,
    /// Writes the `Transform` of each [`CageSocket`](crate::CageSocket) child from the
    /// deformation.
    Sockets,
    /// Checks the final poses and sends [`CageProblem`](crate::CageProblem) messages (skipping,
    /// with a proof, the poses a rig's last clean check vouches for); then triggers the frame's
    /// [`RigReady`](crate::RigReady), [`RigFailed`](crate::RigFailed) and
    /// [`RigWarning`](crate::RigWarning) messages as entity events on their rigs, for observers.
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

/// Orders the [`CageSystems`] sets (all eight) and registers [`CageSettings`]. Idempotent, so
/// every stage plugin may call it and any subset of them orders itself.
pub(crate) fn configure(app: &mut App) {
    if app.world().contains_resource::<CageSettings>() {
        return;
    }
    app.configure_sets(
        PostUpdate,
        (
            CageSystems::Animate,
            CageSystems::Pose,
            CageSystems::Prepare,
            CageSystems::Constrain,
            CageSystems::Solve,
            CageSystems::Deform,
            CageSystems::Sockets,
            CageSystems::Validate,
        )
            .chain()
            // Sockets are children whose transforms must be propagated the frame they move.
            .before(TransformSystems::Propagate)
            // Bevy announces changed assets in `AssetEventSystems`, and the renderer and the 2D
            // bounds learn of changed meshes from those messages: deforming before it gets a
            // pose on screen (and into culling) the frame it is set.
            .before(AssetEventSystems)
            .before(VisibilitySystems::CalculateBounds),
    )
    // Bevy's animation writes poses between the clip players and the game's adjustments.
    .configure_sets(PostUpdate, CageSystems::Animate.before(AnimationSystems))
    .configure_sets(PostUpdate, CageSystems::Pose.after(AnimationSystems))
    .register_type::<CageSettings>()
    .init_resource::<CageSettings>();
}
