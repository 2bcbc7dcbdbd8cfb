//! # bevy_harmonic_cage
//!
//! Cage deformation of 2D meshes in Bevy, with harmonic coordinates (and mean value or Green
//! coordinates, one setting away). The math lives in the Bevy-free [`harmonic_cage`] crate; this
//! crate schedules it.
//!
//! ## Adding it
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_harmonic_cage::prelude::*;
//!
//! fn setup(mut commands: Commands, server: Res<AssetServer>) {
//!     // The rig gets its own Mesh2d, a CagePose (the rest cage) and a RigStatus. Its file's
//!     // clips are Bevy animation: the graph `FILE#Graph` holds one node per clip.
//!     let rig = commands
//!         .spawn((
//!             CageRig::new(server.load("hero.cage.ron")),
//!             AnimationPlayer::default(),
//!             AnimationGraphHandle(server.load("hero.cage.ron#Graph")),
//!             AnimationTransitions::new(),
//!         ))
//!         .id();
//!     // A sword in the hand: the plugin places the socket entity every frame.
//!     commands.spawn((CageSocket::new("grip_r"), ChildOf(rig)));
//!     // The left hand pulled toward a place of the game's choosing, half way; the right foot
//!     // reaching for the ground (move the child to where the ground is).
//!     commands.spawn((CageHandle::group("hand_l").with_weight(0.5), ChildOf(rig)));
//!     commands.spawn((CageIk::two_bone("hip_r", "knee_r", "foot_r"), ChildOf(rig)));
//! }
//!
//! // Once the file has loaded, `CageAsset::clip_nodes` names each clip's node:
//! fn walk(
//!     cages: Res<Assets<CageAsset>>,
//!     mut rigs: Query<(&CageRig, &mut AnimationPlayer, &mut AnimationTransitions)>,
//! ) {
//!     for (rig, mut player, mut transitions) in &mut rigs {
//!         if let Some(&node) = cages.get(&rig.asset).and_then(|c| c.clip_nodes.get("walk"))
//!             && transitions.get_main_animation() != Some(node)
//!         {
//!             let fade = std::time::Duration::from_millis(150);
//!             transitions.play(&mut player, node, fade).repeat();
//!         }
//!     }
//! }
//!
//! App::new()
//!     .add_plugins(DefaultPlugins)
//!     .add_plugins(HarmonicCagePlugins)
//!     .add_systems(Startup, setup)
//!     .add_systems(Update, walk)
//!     .run();
//! ```
//!
//! (For one clip at a time with its own timeline, [`ClipPlayer::new("walk")`](ClipPlayer) on the
//! rig does the same through the same graph. A headless app adds `MinimalPlugins`, `AssetPlugin`,
//! Bevy's `MeshPlugin`, `AnimationPlugin` and `TransformPlugin` instead of `DefaultPlugins`.)
//!
//! ## What happens each frame
//! In `PostUpdate`, eight [`CageSystems`] sets run in a chain around Bevy's animation, all before
//! Bevy propagates transforms and announces the frame's changed assets, so a pose is drawn, culled
//! and carries what hangs on its sockets the frame it is set. The [`schedule`] module draws the
//! order and says what each set does; in short: clip players, Bevy's animation (writing
//! [`CagePose`]), game code (`CageSystems::Pose`), prepare, constrain ([`CagePose`] ->
//! [`ConstrainedPose`]), solve, deform ([`ConstrainedPose`] -> [`PosedCage`] -> the mesh),
//! sockets, validate.
//!
//! Game code that adjusts a pose after animation (procedural offsets, look-at, moving a handle)
//! goes `in_set(CageSystems::Pose)`: it sees the frame's animated pose, and what it writes is
//! constrained, deformed and checked the same frame. (Code writing the pose of a rig nothing
//! animates may as well run in `Update`.) Solves run on Bevy's async compute pool and never stall
//! a frame; a rig keeps its last good shape while a hot-reloaded cage re-solves, and stale results
//! are dropped. Deformation writes the rig's own mesh only when its [`ConstrainedPose`] or binding
//! changed; it is a pure function of the rest mesh, the weights and the pose, and the constrained
//! pose is a function of the animated one.
//!
//! Each stage is a plugin of [`HarmonicCagePlugins`], keeping its working state in a component
//! of its own module, so a stage can be left out without touching the others
//! (`HarmonicCagePlugins.build().disable::<CageValidatePlugin>()`: no per-frame check, and no
//! check state on the rigs). A stage that reads and writes only public components (constrain,
//! validate) can be replaced by a plugin of the game's in the same set; the solve, deform and
//! socket stages hand each other the binding and the deformed points inside the crate, where a
//! replacement (the planned GPU deformation) goes.
//!
//! ## Modules
//! Following the pipeline, each importing only from the ones above it:
//!
//! ```text
//! schedule      the CageSystems sets, their order, CageSettings
//! error         CageRigError
//! messages      RigReady, RigFailed, RigWarning (+ WarningKind), CageProblem
//! pose          CagePose, ConstrainedPose, the AnimationCurve over a pose, animation targets
//! attachment    KeyedAttachment (animated by a clip's attachment keys), CageSkin
//! asset/        CageAsset; loader (CageAssetLoader, CageLoaderSettings), character (a
//!               layered file's parts as sub-assets), image (decoding within limits),
//!               from_code (from a Bevy Mesh or Image), baked_watch
//! rig           CageRig, RigStatus, RigBinding, CageRigPlugin
//! clip_player   ClipPlayer (CageSystems::Animate)
//! prepare/      CageSystems::Prepare: asset versions, each rig's own mesh and rest pose
//! parts         CageCharacter, CagePart: a layered file's part entities, the character's
//!               status
//! constrain/    CageSystems::Constrain: CageHandle, CageIk, SpringsOff; handles, ik, springs
//! solve/        CageSystems::Solve: background solves, shared per asset version
//! deform/       CageSystems::Deform: each part carried by its parent (PosedCage), then
//!               mesh positions and socket points
//! sockets       CageSystems::Sockets: CageSocket transforms
//! validate      CageSystems::Validate: the per-frame containment check
//! debug         CageDebugPlugin (feature `debug`)
//! material      RigTexture (feature `material`)
//! ```
//!
//! ## Groups, sockets, handles, IK and springs
//! A file's `groups` (named lists of cage vertices) and `sockets` (named points inside the rest
//! cage, with a direction) are its [`Rigging`], checked when it loads. A [`CageHandle`] child of the rig moves a
//! group rigidly to its `Transform` (translation where the group's rest centroid goes, rotation
//! about it), `weight` of the way from the animated pose. A [`CageSocket`] child gets a
//! `Transform` from the deformation: the socket's deformed point, and the rotation (optionally the
//! stretch) of the deformation's local frame there. A socket is bound with the mesh, by the same
//! solve (three points: the socket and two beside it, for the frame), and baked files hold its
//! weights too. A [`CageIk`] child bends a chain of two or three groups (hip, knee, foot) to put
//! the last on the child's place, bones at their rest lengths, straightening toward a target out
//! of reach. The file's `springs` make a group trail the rig's motion in the world (fixed steps of
//! [`SPRING_STEP`], each implicit, so stable at any frame rate and the same frames giving the
//! same poses); [`SpringsOff`] on the rig holds them still. Handles, then IK, then springs all
//! work from the pose animation and game code left ([`CagePose`]) and write the
//! [`ConstrainedPose`], so what they make is a function of it (a constraint taken away leaves
//! nothing behind), and the containment check sees their result.
//!
//! ## Layered characters
//! A file with `parts` (each its own cage, mesh or sprite, clips and rigging, carried by a
//! parent part through its field or by its socket) is a character. A [`CageRig`] on it is the
//! character's entity: the plugin spawns a child entity per part ([`CagePart`], listed in
//! [`CageCharacter`]), each a rig of the part's sub-asset `FILE#Part/NAME`, with its own mesh,
//! binding, `CagePose` and `ConstrainedPose`, drawn at z [`PART_Z_STEP`] times its place in the
//! file. The deform stage carries each part's constrained pose by its parent into its
//! [`PosedCage`] with [`Character::carry`](harmonic_cage_rig::Character::carry), the function `harmonic-cage render` composes with,
//! so the plugin and the tool draw the same character. The character's clips
//! (`FILE#Clip/NAME`, in `FILE#Graph`) play every part's clip of that name, each part its own
//! animation target ([`cage_pose_target_named`]), so the character's `AnimationPlayer` (or a
//! [`ClipPlayer`] on it) drives them all. The character's [`RigStatus`] sums up its parts',
//! and it gets one [`RigReady`] when every part is bound.
//!
//! ## A rig's life
//! A rig is bound to the current version of its file. [`RigStatus`] says where it stands:
//! `Solving { progress }`, `Ready`, `Failed { error }`, or `Stale { error }` (a hot reload broke
//! the file; the rig runs on the last good version). Swapping [`CageRig::asset`] rebinds and
//! starts the pose from the new rest cage; every binding rebuilds the rig's mesh (positions,
//! triangles, UVs); a rig at rest follows an edited rest cage. Solves superseded by a newer save,
//! or whose file went unused, are cancelled, and results are freed with their file
//! ([`SolveStats`] counts them). Each change is a message and, on the rig, an entity event:
//! [`RigReady`], [`RigFailed`], [`RigWarning`].
//!
//! ## Assets
//! A `.cage.ron` file is a [`CageAsset`]. The image it names is decoded once, through the asset
//! server: the sprite's alpha for the tessellation, and the texture as the sub-asset
//! `FILE#texture` (`RigTexture`, feature `material`, draws a rig with it). Each clip is the
//! sub-asset `FILE#Clip/NAME`, an `AnimationClip` over the rig's pose ([`CagePoseCurve`]), and
//! `FILE#Graph` is an `AnimationGraph` with every clip under its root
//! ([`CageAsset::clip_nodes`] names the nodes). [`CageLoaderSettings`]
//! override the file's solver settings, the use of baked weights and the read [`Limits`]
//! (`load_builder().with_settings(..)` or a `.meta` file). Rigs can also be made in code:
//! [`CageAsset::from_mesh`] (any Bevy triangle mesh) and [`CageAsset::from_image`].
//!
//! ## Features
//! `debug`: `CageDebugPlugin`, gizmo drawings of cages, wireframes and problems in their own
//! config group. `material`: `RigTexture`. `file_watcher`: Bevy's hot reload of cage files (and
//! baked weights saved while the game runs are picked up). The library asks Bevy for nothing
//! else: threads, image formats and rendering are the game's choice. On `wasm32` a solve runs on
//! the frame's thread: bake the weights for a web build.
//!
//! ## Problems
//! Nothing here panics on user data. A bad cage file fails to load with a [`CageFileError`] naming
//! the file, the line and column, and the vertex at fault; rigs using it get
//! [`RigStatus::Failed`] and a [`RigFailed`] message, both holding one shared [`CageRigError`]
//! (typed, so a game can match on what failed; `{}` prints it for a log). Mesh vertices or edges
//! outside the cage, and posed frames with flipped triangles, edges leaving the cage or a tangled
//! cage, are [`CageProblem`] messages naming the entity and the core crate's
//! [`Problem`](harmonic_cage::Problem) with its indices. What a file that loads is still wrong
//! about (an edge leaving the cage, a triangle wound against the others, a clip whose poses tangle
//! the cage, a refused baked file) is a [`RigWarning`] per binding, in the words
//! `harmonic-cage validate` prints for that file. Each posed frame gets the problems a full
//! check would find, but a pose close enough to the last one checked clean is vouched for by the
//! binding's weights instead of checked triangle by triangle
//! ([`PoseCheck::check_moving`](harmonic_cage::PoseCheck::check_moving)), so validating every
//! frame costs little more than not validating.

#![warn(missing_docs)]

mod asset;
mod attachment;
mod clip_player;
mod constrain;
#[cfg(feature = "debug")]
mod debug;
mod deform;
mod error;
#[cfg(feature = "material")]
mod material;
mod messages;
mod parts;
mod pose;
mod prepare;
mod rig;
pub mod schedule;
mod sockets;
mod solve;
mod validate;

use bevy::app::{PluginGroup, PluginGroupBuilder};

pub use asset::{CageAsset, CageAssetLoader, CageAssetPlugin, CageLoaderSettings, CageParts};
pub use attachment::{CageSkin, KeyedAttachment};
pub use clip_player::{CageClipPlugin, ClipPlayer};
pub use constrain::{
    CageConstrainPlugin, CageHandle, CageIk, JointLimits, SPRING_MOST_STEPS, SPRING_STEP,
    SpringsOff,
};
#[cfg(feature = "debug")]
pub use debug::{CageDebug, CageDebugPlugin, CageGizmos, RigProblems};
pub use deform::CageDeformPlugin;
pub use error::CageRigError;
pub use harmonic_cage;
pub use harmonic_cage_rig::{
    self, AttachmentKey, AttachmentSpec, CageFile, CageFileError, Clip, ClipSpec, KeySpec, Limits,
    MeshSpec, Rig, Rigging, Socket, SocketFrame, SocketSpec, SolverSpec, Spring, SpringSpec,
    SpriteSpec,
};
#[cfg(feature = "material")]
pub use material::{CageMaterialPlugin, RigTexture};
pub use messages::{CageProblem, ProblemStage, RigFailed, RigReady, RigWarning, WarningKind};
pub use parts::{CageCharacter, CagePart, CagePartsPlugin, PART_Z_STEP};
pub use pose::{
    CagePose, CagePoseCurve, ConstrainedPose, DrawOrder, PosedCage, cage_pose_target,
    cage_pose_target_named,
};
pub use prepare::CagePreparePlugin;
pub use rig::{CageRig, CageRigPlugin, RigBinding, RigStatus};
pub use schedule::{CageSettings, CageSystems};
pub use sockets::{CageSocket, CageSocketsPlugin};
pub use solve::{CageSolvePlugin, SolveStats};
pub use validate::CageValidatePlugin;

/// Everything: assets, rigs, each stage, clips (and, with the `material` feature,
/// `RigTexture`'s materials). Needs `AssetPlugin`, Bevy's `MeshPlugin`, and its `AnimationPlugin`
/// to play clips and `TransformPlugin` to place what hangs on sockets (all in `DefaultPlugins`).
///
/// One plugin per stage, each in its [`CageSystems`] set, so one can be left out or replaced:
/// `HarmonicCagePlugins.build().disable::<CageValidatePlugin>()`.
pub struct HarmonicCagePlugins;

impl PluginGroup for HarmonicCagePlugins {
    fn build(self) -> PluginGroupBuilder {
        let group = PluginGroupBuilder::start::<Self>()
            .add(CageAssetPlugin)
            .add(CageRigPlugin)
            .add(CageClipPlugin)
            .add(CagePreparePlugin)
            .add(CagePartsPlugin)
            .add(CageConstrainPlugin)
            .add(CageSolvePlugin)
            .add(CageDeformPlugin)
            .add(CageSocketsPlugin)
            .add(CageValidatePlugin);
        #[cfg(feature = "material")]
        let group = group.add(CageMaterialPlugin);
        group
    }
}

/// The names a game needs.
pub mod prelude {
    #[cfg(feature = "material")]
    pub use crate::RigTexture;
    pub use crate::{
        CageAsset, CageCharacter, CageHandle, CageIk, CagePart, CagePose, CageProblem, CageRig,
        CageRigError, CageSettings, CageSkin, CageSocket, CageSystems, ClipPlayer, ConstrainedPose,
        HarmonicCagePlugins, JointLimits, PosedCage, RigBinding, RigFailed, RigReady, RigStatus,
        RigWarning, SolveStats, SpringsOff, WarningKind,
    };
}
