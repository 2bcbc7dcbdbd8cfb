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
//!     // The rig gets its own Mesh2d, a CagePose (the rest cage) and a RigStatus.
//!     commands.spawn((CageRig::new(server.load("flag.cage.ron")), ClipPlayer::new("wave")));
//! }
//!
//! App::new()
//!     .add_plugins((MinimalPlugins, AssetPlugin::default(), bevy::mesh::MeshPlugin))
//!     .add_plugins(HarmonicCagePlugins)
//!     .add_systems(Startup, setup)
//!     .run();
//! ```
//!
//! ## What happens each frame
//! In `PostUpdate`, six [`CageSystems`] sets run in a chain, all before Bevy announces the frame's
//! changed assets, so a pose is drawn and culled the frame it is set:
//!
//! ```text
//! PostUpdate:
//!   CageSystems::Animate    clip playback writes the poses of playing rigs
//!         |
//!   CageSystems::Pose       (empty) game code adjusting poses after animation
//!         |
//!   CageSystems::Label      new rigs and new cage versions: own mesh, rest pose
//!         |
//!   CageSystems::Solve      start, poll and apply the background solves
//!         |
//!   CageSystems::Deform     write the meshes whose pose or binding changed
//!         |
//!   CageSystems::Validate   check the changed poses, send CageProblem messages
//!         |
//!   AssetEventSystems, VisibilitySystems::CalculateBounds   (Bevy: mesh changes, 2D bounds)
//! ```
//!
//! Game code that adjusts a pose after animation (constraints, look-at, procedural offsets) goes
//! `in_set(CageSystems::Pose)`: it sees the frame's clip pose, and what it writes is deformed the
//! same frame. (Code writing the pose of a rig no clip plays may as well run in `Update`.) Solves
//! run on Bevy's async compute pool and never stall a frame; a rig keeps its last good shape
//! while a hot-reloaded cage re-solves, and stale results are dropped. Deformation writes the
//! rig's own mesh only when its [`CagePose`] or binding changed; it is a pure function of the rest
//! mesh, the weights and the pose.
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
//! `FILE#texture` (`RigTexture`, feature `material`, draws a rig with it). [`CageLoaderSettings`]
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
mod build;
mod clip;
mod components;
#[cfg(feature = "debug")]
mod debug;
mod error;
#[cfg(feature = "material")]
mod material;
mod messages;
mod rig;
mod texture;
mod watch;

use bevy::app::{PluginGroup, PluginGroupBuilder};
use bevy::prelude::*;

pub use asset::{CageAsset, CageAssetLoader, CageLoaderSettings};
pub use clip::{CageClipPlugin, ClipPlayer};
pub use components::{CagePose, CageRig, RigBinding, RigStatus};
#[cfg(feature = "debug")]
pub use debug::{CageDebug, CageDebugPlugin, CageGizmos, RigProblems};
pub use error::CageRigError;
pub use harmonic_cage;
pub use harmonic_cage_rig::{
    self, CageFile, CageFileError, Clip, ClipSpec, KeySpec, Limits, MeshSpec, Rig, SolverSpec,
    SpriteSpec,
};
#[cfg(feature = "material")]
pub use material::{CageMaterialPlugin, RigTexture};
pub use messages::{CageProblem, ProblemStage, RigFailed, RigReady, RigWarning};
pub use rig::{CageRigPlugin, CageSettings, CageSystems, SolveStats};

/// Registers the `.cage.ron` asset and its loader.
pub struct CageAssetPlugin;

impl Plugin for CageAssetPlugin {
    fn build(&self, app: &mut App) {
        app.init_asset::<CageAsset>()
            .register_asset_loader(CageAssetLoader);
        // The texture sub-assets are `Image`s: an app without Bevy's `ImagePlugin` (a headless
        // server, a test) gets the asset type here. (Added after this plugin, `ImagePlugin`
        // sets it up afresh, before anything is loaded.)
        if !app.world().contains_resource::<Assets<Image>>() {
            app.init_asset::<Image>();
        }
    }
}

/// Everything: assets, rigs, clips (and, with the `material` feature, `RigTexture`'s
/// materials). Needs `AssetPlugin` and Bevy's `MeshPlugin` (both in `DefaultPlugins`).
pub struct HarmonicCagePlugins;

impl PluginGroup for HarmonicCagePlugins {
    fn build(self) -> PluginGroupBuilder {
        let group = PluginGroupBuilder::start::<Self>()
            .add(CageAssetPlugin)
            .add(CageRigPlugin)
            .add(CageClipPlugin);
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
        CageAsset, CagePose, CageProblem, CageRig, CageRigError, CageSettings, CageSystems,
        ClipPlayer, HarmonicCagePlugins, RigBinding, RigFailed, RigReady, RigStatus, RigWarning,
        SolveStats,
    };
}
