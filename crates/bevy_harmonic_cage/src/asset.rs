//! The `.cage.ron` asset and its loader. The file format and its validation live in the Bevy-free
//! [`harmonic_cage_rig`] crate (so the command-line tool reads files the same way); this module
//! wraps a validated [`Rig`] as a Bevy asset, reads the image it may name through the asset
//! system (decoded once: the sprite's alpha and the texture sub-asset), picks up baked weights
//! saved next to it, and takes [`CageLoaderSettings`] from `load_builder().with_settings(..)` or a `.meta` file.

use std::collections::BTreeMap;
use std::sync::Arc;

use bevy::animation::AnimationClip;
use bevy::animation::graph::{AnimationGraph, AnimationNodeIndex};

use bevy::asset::io::Reader;
use bevy::asset::{Asset, AssetLoader, AssetPath, Assets, Handle, LoadContext};
use bevy::image::Image;
use bevy::log::warn;
use bevy::reflect::TypePath;
use harmonic_cage::{Binding, GridSolver, Method};
use harmonic_cage_rig::{
    CageFileError, Finding, Limits, Rig, SpriteError, baked_path, parse, parse_bytes,
};
use serde::{Deserialize, Serialize};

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
            image_path: None,
            baked: None,
            baked_refused: None,
            use_baked: true,
            animation_clips: BTreeMap::new(),
            animation_graph: None,
            clip_nodes: BTreeMap::new(),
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
    fn make_animation(
        &mut self,
        mut add_clip: impl FnMut(String, AnimationClip) -> Handle<AnimationClip>,
    ) -> AnimationGraph {
        self.animation_clips = self
            .rig
            .clips
            .iter()
            .map(|(name, clip)| {
                let animation = crate::CagePoseCurve::new(clip.clone()).into_animation_clip();
                (name.clone(), add_clip(format!("Clip/{name}"), animation))
            })
            .collect();
        let (graph, nodes) = AnimationGraph::from_clips(self.animation_clips.values().cloned());
        self.clip_nodes = self.animation_clips.keys().cloned().zip(nodes).collect();
        graph
    }

    /// The lines a binding of this asset reports ([`crate::RigWarning`]): each finding and a
    /// refused baked file, prefixed with the file's name as `harmonic-cage validate` prints them.
    pub fn warning_messages(&self) -> impl Iterator<Item = String> + '_ {
        let name = &self.rig.name;
        self.findings
            .iter()
            .map(move |f| format!("{name}: {f}"))
            .chain(
                self.baked_refused
                    .iter()
                    .map(move |why| format!("{name}: {why} (the game solves instead)")),
            )
    }
}

/// Loads `.cage.ron` files.
#[derive(Debug, Default, TypePath)]
pub struct CageAssetLoader;

/// How a cage file is loaded: overrides of the file's solver settings, whether baked weights next
/// to it are used, and the [`Limits`] it is read within. Given to
/// `AssetServer::load_builder().with_settings(..)`, or in a `.meta` file beside the cage file:
///
/// ```ron
/// (
///     meta_format_version: "1.0",
///     asset: Load(
///         loader: "bevy_harmonic_cage::asset::CageAssetLoader",
///         settings: (cells: Some(128), use_baked: false),
///     ),
/// )
/// ```
///
/// (Bevy hands out the handle of a path already loaded whatever settings a second load asks
/// for: a second binding of one file with other settings is a second asset, made with
/// [`CageAsset::from_ron`] or edited from a copy.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CageLoaderSettings {
    /// The coordinates, instead of the file's `solver.method`.
    pub method: Option<Method>,
    /// Grid cells along the cage's longer side, instead of the file's `solver.cells`.
    pub cells: Option<u32>,
    /// The solve's relative residual, instead of the file's `solver.tolerance`.
    pub tolerance: Option<f64>,
    /// The grid solver, instead of the file's `solver.grid_solver`.
    pub grid_solver: Option<GridSolver>,
    /// Use the baked weights next to the file when they match it (the default); `false` always
    /// solves.
    pub use_baked: bool,
    /// Most pixels the file's image may claim ([`Limits::max_image_pixels`]).
    pub max_image_pixels: u64,
    /// Most grid nodes a sprite tessellation may have ([`Limits::max_sprite_nodes`]).
    pub max_sprite_nodes: u64,
    /// Largest estimated solve, in bytes ([`Limits::memory_budget`]).
    pub memory_budget: u64,
}

impl Default for CageLoaderSettings {
    fn default() -> Self {
        let limits = Limits::default();
        Self {
            method: None,
            cells: None,
            tolerance: None,
            grid_solver: None,
            use_baked: true,
            max_image_pixels: limits.max_image_pixels,
            max_sprite_nodes: limits.max_sprite_nodes,
            memory_budget: limits.memory_budget,
        }
    }
}

impl CageLoaderSettings {
    /// The limits a file is read within.
    pub fn limits(&self) -> Limits {
        Limits {
            max_image_pixels: self.max_image_pixels,
            max_sprite_nodes: self.max_sprite_nodes,
            memory_budget: self.memory_budget,
        }
    }

    /// The file's solver settings with these overrides.
    fn apply(&self, solver: &mut harmonic_cage_rig::SolverSpec) {
        solver.method = self.method.unwrap_or(solver.method);
        solver.cells = self.cells.unwrap_or(solver.cells);
        solver.tolerance = self.tolerance.unwrap_or(solver.tolerance);
        solver.grid_solver = self.grid_solver.unwrap_or(solver.grid_solver);
    }
}

/// `relative` resolved against the folder of the asset being loaded.
fn beside(
    load_context: &LoadContext<'_>,
    relative: &str,
) -> Result<AssetPath<'static>, CageFileError> {
    load_context
        .path()
        .resolve_embed_str(relative)
        .map_err(|e| CageFileError::Io {
            file: format!("{}: {relative}", load_context.path()),
            source: std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string()),
        })
}

impl AssetLoader for CageAssetLoader {
    type Asset = CageAsset;
    type Settings = CageLoaderSettings;
    type Error = CageFileError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        settings: &CageLoaderSettings,
        load_context: &mut LoadContext<'_>,
    ) -> Result<CageAsset, CageFileError> {
        let file = load_context.path().to_string();
        let limits = settings.limits();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|source| CageFileError::Io {
                file: file.clone(),
                source,
            })?;
        let mut parsed = parse_bytes(&file, &bytes)?;
        settings.apply(&mut parsed.solver);
        let image_path = parsed
            .image()
            .map(|image| beside(load_context, image))
            .transpose()?;
        // The image, read as a loader dependency (editing it reloads the cage file) and decoded
        // once: its alpha for a sprite, the texture for every file that names one.
        let (mut texture, mut mask) = (None, None);
        if let Some(path) = &image_path {
            let named = parsed.image().unwrap_or_default().to_string();
            let refused = |source: SpriteError| CageFileError::Sprite {
                file: file.clone(),
                image: named.clone(),
                source,
            };
            let bytes = load_context
                .read_asset_bytes(path.clone())
                .await
                .map_err(|e| CageFileError::Io {
                    file: path.to_string(),
                    source: std::io::Error::other(e.to_string()),
                })?;
            let (image, alpha) = crate::texture::decode(&bytes, &limits, parsed.sprite.is_some())
                .map_err(|e| refused(e.into()))?;
            texture = Some(load_context.add_labeled_asset("texture".to_string(), image));
            mask = alpha;
        }
        let rig = Rig::from_file_with_mask(&file, parsed, mask.as_ref(), &limits)?;
        let mut asset = CageAsset::from_rig(rig);
        asset.texture = texture;
        asset.image_path = image_path;
        asset.use_baked = settings.use_baked;
        let graph = asset.make_animation(|label, clip| load_context.add_labeled_asset(label, clip));
        asset.animation_graph = Some(load_context.add_labeled_asset("Graph".to_string(), graph));
        let name = load_context
            .path()
            .path()
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        let baked = beside(load_context, &baked_path(&name.unwrap_or_default()))?;
        // A missing baked file is the usual case and not worth a word; a refused one is.
        if settings.use_baked
            && let Ok(bytes) = load_context.read_asset_bytes(baked.clone()).await
        {
            match asset.rig.read_baked(&bytes) {
                Ok(binding) => asset.baked = Some(Arc::new(binding)),
                Err(e) => {
                    warn!("{baked}: not used, solving instead: {e}");
                    let file = baked.path().file_name().map(|n| n.to_string_lossy());
                    asset.baked_refused =
                        Some(format!("baked weights `{}`: {e}", file.unwrap_or_default()));
                }
            }
        }
        Ok(asset)
    }

    fn extensions(&self) -> &[&str] {
        &["cage.ron"]
    }
}
