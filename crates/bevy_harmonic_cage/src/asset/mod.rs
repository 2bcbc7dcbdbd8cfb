//! The `.cage.ron` asset ([`CageAsset`]) and where it comes from. The file format and its
//! validation live in the Bevy-free [`harmonic_cage_rig`] crate (so the command-line tool reads
//! files the same way); this module wraps a validated [`Rig`] as a Bevy asset. In it:
//! [`loader`] reads a file (the image it may name through the asset system, decoded once by
//! [`image`]: the sprite's alpha and the texture sub-asset; baked weights saved next to it;
//! [`CageLoaderSettings`] from `load_builder().with_settings(..)` or a `.meta` file),
//! [`from_code`] makes assets from a Bevy mesh or image, and [`baked_watch`] notices baked
//! weights saved after their file loaded.

mod baked_watch;
mod character;
mod from_code;
mod image;
mod loader;

pub use loader::{CageAssetLoader, CageLoaderSettings};

use std::collections::BTreeMap;
use std::sync::Arc;

use bevy::animation::AnimationClip;
use bevy::animation::graph::{AnimationGraph, AnimationNodeIndex};

use bevy::app::{App, Plugin, PostUpdate};
use bevy::asset::{Asset, AssetApp, AssetPath, AssetPlugin, Assets, Handle};
use bevy::ecs::schedule::IntoScheduleConfigs;
use bevy::image::Image;
use bevy::reflect::TypePath;
use harmonic_cage::Binding;
use harmonic_cage_rig::{CageFileError, Character, Finding, Limits, Rig, parse};

use crate::attachment::AttachmentCurve;
use crate::messages::WarningKind;
use crate::pose::{CagePoseCurve, cage_pose_target};
use crate::schedule::{self, CageSystems};

/// Registers the `.cage.ron` asset and its loader, and (while the asset server watches for
/// changes) looks for baked weights saved next to a loaded file, in
/// [`CageSystems::Prepare`].
pub struct CageAssetPlugin;

impl Plugin for CageAssetPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        // The game's policy for paths leaving the asset source, for the paths files name.
        let loader = match app.get_added_plugins::<AssetPlugin>().first() {
            Some(assets) => CageAssetLoader::new(&assets.unapproved_path_mode),
            None => CageAssetLoader::default(),
        };
        app.init_asset::<CageAsset>()
            .register_asset_loader(loader)
            .init_resource::<baked_watch::BakedWatch>()
            .add_systems(
                PostUpdate,
                baked_watch::watch_baked.in_set(CageSystems::Prepare),
            );
        // The texture sub-assets are `Image`s: an app without Bevy's `ImagePlugin` (a headless
        // server, a test) gets the asset type here. (Added after this plugin, `ImagePlugin`
        // sets it up afresh, before anything is loaded.)
        if !app.world().contains_resource::<Assets<Image>>() {
            app.init_asset::<Image>();
        }
        // Likewise the clips' sub-assets, `AnimationClip`s and an `AnimationGraph` (Bevy's
        // `AnimationPlugin`, which plays them, sets these up again when it is added later).
        if !app.world().contains_resource::<Assets<AnimationClip>>() {
            app.init_asset::<AnimationClip>();
        }
        if !app.world().contains_resource::<Assets<AnimationGraph>>() {
            app.init_asset::<AnimationGraph>();
        }
    }
}

/// A loaded, validated cage file: the [`Rig`] (cage, mesh, settings, clips), the path of its
/// texture, and the baked weights found next to it, if they match. Derefs to the [`Rig`].
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CageAsset {
    /// The validated file.
    pub rig: Rig,
    /// The sprite image or texture the file names, decoded (once, also for the sprite's alpha)
    /// as the labelled sub-asset `FILE#texture`: a material for the rig takes this handle. `None`
    /// when the file names no image (or was made in code without one).
    #[dependency]
    pub texture: Option<Handle<Image>>,
    /// Each attachment's picture by name (see [`harmonic_cage_rig::Attachment`]): the sub-asset
    /// `FILE#attachment/NAME` of an attachment with an image of its own, the sprite's
    /// [`texture`](CageAsset::texture) for a `rect` of it. A material shows one with the
    /// attachment's [`uv`](harmonic_cage_rig::Attachment::uv) map.
    pub attachment_textures: BTreeMap<String, Handle<Image>>,
    /// The image's asset path, resolved against the cage file's folder.
    pub image_path: Option<AssetPath<'static>>,
    /// Weights read from the baked file next to the cage file, when it exists and matches.
    pub baked: Option<Arc<Binding>>,
    /// Why a baked file next to the cage file was not used (stale, corrupted, ...), if one exists:
    /// `baked weights `hero.cage.weights`: ...`, as `validate` says it.
    pub baked_refused: Option<String>,
    /// What the file is wrong about without being refused ([`Rig::findings`]), found when it
    /// was loaded (off the main thread: the clip checks visit every pair of cage vertex and edge).
    pub findings: Vec<Finding>,
    /// Whether baked weights next to the file are used ([`CageLoaderSettings::use_baked`]), and
    /// so looked for when they appear later.
    pub use_baked: bool,
    /// Each clip as a Bevy [`AnimationClip`] over the rig's pose ([`CagePoseCurve`](crate::CagePoseCurve)),
    /// by name: the labelled sub-assets `FILE#Clip/NAME`. Empty for an asset made in code until
    /// [`CageAsset::add_animation`].
    pub animation_clips: BTreeMap<String, Handle<AnimationClip>>,
    /// Every clip under the root of one [`AnimationGraph`], the sub-asset `FILE#Graph`: give it
    /// to a rig's `AnimationGraphHandle` and play [`CageAsset::clip_nodes`] with its
    /// `AnimationPlayer`. `None` for an asset made in code until [`CageAsset::add_animation`].
    pub animation_graph: Option<Handle<AnimationGraph>>,
    /// The node of each clip in [`CageAsset::animation_graph`], by name.
    pub clip_nodes: BTreeMap<String, AnimationNodeIndex>,
    /// A layered file's parts (`None` for a one-part file): each part's own asset, which the
    /// plugin binds on a part entity of its own ([`CagePart`](crate::CagePart)). The asset of
    /// a layered file is then the character: its clips play every part's clip of their name,
    /// and its [`rig`](CageAsset::rig) is its first part's (each part's rig is in its asset).
    pub parts: Option<CageParts>,
}

/// The parts of a layered file's asset.
#[derive(Debug, Clone)]
pub struct CageParts {
    /// The file validated as a character: the parts' tree, how each is carried, their draw
    /// order and the parts' rigs.
    pub character: Arc<Character>,
    /// Each part's asset, the sub-asset `FILE#Part/NAME`, in the file's order.
    pub assets: Vec<Handle<CageAsset>>,
}

impl std::ops::Deref for CageAsset {
    type Target = Rig;
    fn deref(&self) -> &Rig {
        &self.rig
    }
}

impl CageAsset {
    /// Parses and validates a cage file's text (with no sprite image and no baked weights). `file`
    /// names it in errors.
    pub fn from_ron(file: &str, text: &str) -> Result<Self, CageFileError> {
        let rig = Rig::from_file(file, parse(file, text)?, None, &Limits::default())?;
        Ok(Self::from_rig(rig))
    }

    /// Wraps a validated rig, with its findings.
    pub fn from_rig(rig: Rig) -> Self {
        Self {
            findings: rig.findings(),
            rig,
            texture: None,
            attachment_textures: BTreeMap::new(),
            image_path: None,
            baked: None,
            baked_refused: None,
            use_baked: true,
            animation_clips: BTreeMap::new(),
            animation_graph: None,
            clip_nodes: BTreeMap::new(),
            parts: None,
        }
    }

    /// Gives an asset made in code its clips as Bevy animation, as the loader gives a file's:
    /// one [`AnimationClip`] per clip and a graph holding them all.
    pub fn add_animation(
        &mut self,
        clips: &mut Assets<AnimationClip>,
        graphs: &mut Assets<AnimationGraph>,
    ) {
        let graph = self.make_animation(|_, clip| clips.add(clip));
        self.animation_graph = Some(graphs.add(graph));
    }

    /// The clips, each handed to `add_clip` with its label, and the graph of them all (for the
    /// caller to add and set as [`CageAsset::animation_graph`]).
    pub(crate) fn make_animation(
        &mut self,
        mut add_clip: impl FnMut(String, AnimationClip) -> Handle<AnimationClip>,
    ) -> AnimationGraph {
        self.animation_clips = self
            .rig
            .clips
            .iter()
            .map(|(name, clip)| {
                let mut animation = CagePoseCurve::new(clip.clone()).into_animation_clip();
                // Every clip of a rig with attachments keys them (a clip without keys keys
                // none, handing the rig back to its skin).
                if !self.rig.attachments.is_empty() {
                    animation.add_curve_to_target(
                        cage_pose_target(),
                        AttachmentCurve::animating(Some(clip.clone())),
                    );
                }
                (name.clone(), add_clip(format!("Clip/{name}"), animation))
            })
            .collect();
        let (graph, nodes) = AnimationGraph::from_clips(self.animation_clips.values().cloned());
        self.clip_nodes = self.animation_clips.keys().cloned().zip(nodes).collect();
        graph
    }

    /// What a binding of this asset reports ([`crate::RigWarning`]): each finding and a refused
    /// baked file, their lines prefixed with the file's name as `harmonic-cage validate` prints
    /// them.
    pub fn warning_messages(&self) -> impl Iterator<Item = (WarningKind, String)> + '_ {
        let name = &self.rig.name;
        self.findings
            .iter()
            .enumerate()
            .map(move |(index, f)| (WarningKind::Finding { index }, format!("{name}: {f}")))
            .chain(self.baked_refused.iter().map(move |why| {
                (
                    WarningKind::BakedRefused,
                    format!("{name}: {why} (the game solves instead)"),
                )
            }))
    }
}
