//! The loader of `.cage.ron` files, and the settings a game loads them with.

use std::collections::BTreeMap;
use std::sync::Arc;

use bevy::asset::Handle;
use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, AssetPath, LoadContext, UnapprovedPathMode};
use bevy::image::Image;
use bevy::log::warn;
use bevy::reflect::TypePath;
use harmonic_cage::{HarmonicSolver, Method};
use harmonic_cage_rig::{
    AlphaMask, CageFile, CageFileError, ImageError, Limits, Masks, Rig, SpriteError, baked_path,
    escaped, parse_bytes,
};
use serde::{Deserialize, Serialize};

use super::CageAsset;

/// The pictures a file (or a part) names, read and decoded: its image and its attachments'.
pub(super) struct ReadPictures {
    /// The sprite's image or mesh's texture.
    pub image: Option<ReadImage>,
    /// Each attachment's texture: its own image's sub-asset, or the sprite's image.
    pub attachments: BTreeMap<String, Handle<Image>>,
    /// The alpha the mesh is cut from.
    pub masks: Masks,
}

/// An image a file names, read and decoded.
pub(super) struct ReadImage {
    /// Its asset path, resolved against the file's folder.
    pub path: AssetPath<'static>,
    /// The texture sub-asset.
    pub texture: Handle<Image>,
    /// Its alpha, for a sprite.
    pub alpha: Option<AlphaMask>,
}

/// Loads `.cage.ron` files. (Its type path, which `.meta` files name, is
/// `bevy_harmonic_cage::asset::CageAssetLoader`.)
///
/// The paths a file names (its image, its baked weights) obey the game's
/// `AssetPlugin::unapproved_path_mode`, as Bevy's own loads do: a path that leaves the asset
/// source (`../secret.png`, an absolute path) is refused under `Forbid` (Bevy's default), and
/// under `Deny` unless the load's [`CageLoaderSettings::allow_unapproved_paths`] says otherwise;
/// `Allow` reads it. [`CageAssetPlugin`](super::CageAssetPlugin) reads the mode from the app's
/// `AssetPlugin` (added before it, as in `DefaultPlugins`).
#[derive(Debug, Default, TypePath)]
#[type_path = "bevy_harmonic_cage::asset"]
pub struct CageAssetLoader {
    unapproved: PathPolicy,
}

/// What a loader does with a path that leaves the asset source: Bevy's `UnapprovedPathMode`,
/// which is neither `Debug` nor comparable.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
enum PathPolicy {
    Allow,
    Deny,
    #[default]
    Forbid,
}

impl CageAssetLoader {
    /// A loader that treats paths leaving the asset source as `mode` says.
    pub fn new(mode: &UnapprovedPathMode) -> Self {
        Self {
            unapproved: match mode {
                UnapprovedPathMode::Allow => PathPolicy::Allow,
                UnapprovedPathMode::Deny => PathPolicy::Deny,
                UnapprovedPathMode::Forbid => PathPolicy::Forbid,
            },
        }
    }

    /// The pictures `parsed` names: its image ([`Self::read_image`], the sub-asset
    /// `{prefix}texture`) and each attachment's with an image of its own (the sub-asset
    /// `{prefix}attachment/NAME`), decoded with their alpha.
    pub(super) async fn read_pictures(
        &self,
        settings: &CageLoaderSettings,
        load_context: &mut LoadContext<'_>,
        parsed: &CageFile,
        prefix: &str,
    ) -> Result<ReadPictures, CageFileError> {
        let file = load_context.path().to_string();
        let mut image = self
            .read_image(settings, load_context, parsed, &format!("{prefix}texture"))
            .await?;
        let mut masks = Masks {
            sprite: image.as_mut().and_then(|i| i.alpha.take()),
            attachments: BTreeMap::new(),
        };
        let mut attachments = BTreeMap::new();
        for (name, spec) in &parsed.attachments {
            let Some(named) = &spec.image else {
                // A `rect` of the sprite's own image.
                if let Some(image) = &image {
                    attachments.insert(name.clone(), image.texture.clone());
                }
                continue;
            };
            let path = beside(load_context, named)?;
            let path = self.approved(settings, &file, named, path)?;
            let bytes = read_bytes(load_context, &path).await?;
            let (decoded, alpha) =
                super::image::decode(&bytes, &settings.limits(), true).map_err(|source| {
                    CageFileError::Sprite {
                        file: file.clone(),
                        image: named.to_string(),
                        source: SpriteError::Image(source),
                    }
                })?;
            let label = format!("{prefix}attachment/{}", escaped(name));
            attachments.insert(name.clone(), load_context.add_labeled_asset(label, decoded));
            if let Some(alpha) = alpha {
                masks.attachments.insert(name.clone(), alpha);
            }
        }
        Ok(ReadPictures {
            image,
            attachments,
            masks,
        })
    }

    /// The image `parsed` names, read as a loader dependency (editing it reloads the cage file)
    /// and decoded once: its alpha for a sprite, and the texture, added as the sub-asset
    /// `label`. `None` when the file names no image.
    pub(super) async fn read_image(
        &self,
        settings: &CageLoaderSettings,
        load_context: &mut LoadContext<'_>,
        parsed: &CageFile,
        label: &str,
    ) -> Result<Option<ReadImage>, CageFileError> {
        let file = load_context.path().to_string();
        let Some(named) = parsed.image() else {
            return Ok(None);
        };
        let path = beside(load_context, named)?;
        let path = self.approved(settings, &file, named, path)?;
        // Named as the file names it: a sprite's image, or a mesh's texture.
        let sprite = parsed.sprite.is_some();
        let refused = |source: ImageError| match sprite {
            true => CageFileError::Sprite {
                file: file.clone(),
                image: named.to_string(),
                source: SpriteError::Image(source),
            },
            false => CageFileError::Texture {
                file: file.clone(),
                image: named.to_string(),
                source,
            },
        };
        let bytes = read_bytes(load_context, &path).await?;
        let (image, alpha) =
            super::image::decode(&bytes, &settings.limits(), sprite).map_err(refused)?;
        let texture = load_context.add_labeled_asset(label.to_string(), image);
        Ok(Some(ReadImage {
            path,
            texture,
            alpha,
        }))
    }

    /// Reads the baked weights `baked_name` (beside the file) into `asset` when the load may
    /// use them and they were made for it; a missing file is the usual case and not worth a
    /// word, a refused one is (a warning, and [`CageAsset::baked_refused`]).
    pub(super) async fn read_baked(
        &self,
        settings: &CageLoaderSettings,
        load_context: &mut LoadContext<'_>,
        baked_name: &str,
        asset: &mut CageAsset,
    ) -> Result<(), CageFileError> {
        let file = load_context.path().to_string();
        let baked = beside(load_context, baked_name)?;
        // Baked weights beside a file read from outside the asset source are not looked for
        // unless such paths may be read (they are optional: the rig solves instead).
        let baked = self.approved(settings, &file, baked_name, baked).ok();
        if settings.use_baked
            && let Some(baked) = baked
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
        Ok(())
    }

    /// `path` (named `named` in the file `file`), or why it may not be read.
    fn approved(
        &self,
        settings: &CageLoaderSettings,
        file: &str,
        named: &str,
        path: AssetPath<'static>,
    ) -> Result<AssetPath<'static>, CageFileError> {
        let allowed = match self.unapproved {
            PathPolicy::Allow => true,
            PathPolicy::Deny => settings.allow_unapproved_paths,
            PathPolicy::Forbid => false,
        };
        if allowed || !path.is_unapproved() {
            return Ok(path);
        }
        Err(CageFileError::UnapprovedPath {
            file: file.to_string(),
            path: named.to_string(),
            why: match self.unapproved {
                PathPolicy::Deny => {
                    "the game's `AssetPlugin::unapproved_path_mode` is `Deny` and the load's \
                     `CageLoaderSettings::allow_unapproved_paths` is off"
                }
                _ => "the game's `AssetPlugin::unapproved_path_mode` is `Forbid`",
            }
            .to_string(),
        })
    }
}

/// The bytes at `path`, read as a dependency of the file being loaded (editing them reloads it).
async fn read_bytes(
    load_context: &mut LoadContext<'_>,
    path: &AssetPath<'static>,
) -> Result<Vec<u8>, CageFileError> {
    load_context
        .read_asset_bytes(path.clone())
        .await
        .map_err(|e| CageFileError::Io {
            file: path.to_string(),
            source: std::io::Error::other(e.to_string()),
        })
}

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
    /// The harmonic solver, instead of the file's `solver.harmonic_solver` (`.meta` files
    /// written before the rename say `grid_solver`, read the same).
    #[serde(alias = "grid_solver")]
    pub harmonic_solver: Option<HarmonicSolver>,
    /// Use the baked weights next to the file when they match it (the default); `false` always
    /// solves.
    pub use_baked: bool,
    /// Most pixels the file's image may claim ([`Limits::max_image_pixels`]).
    pub max_image_pixels: u64,
    /// Most grid nodes a sprite tessellation may have ([`Limits::max_sprite_nodes`]).
    pub max_sprite_nodes: u64,
    /// Largest estimated solve, in bytes ([`Limits::memory_budget`]).
    pub memory_budget: u64,
    /// Read paths the file names that leave the asset source (`../art/hero.png`) when the
    /// game's `AssetPlugin::unapproved_path_mode` is `Deny` (as Bevy's
    /// `LoadBuilder::override_unapproved` does for its own loads). Off by default; under
    /// `Forbid` such paths are refused whatever this says, under `Allow` read.
    pub allow_unapproved_paths: bool,
}

impl Default for CageLoaderSettings {
    fn default() -> Self {
        let limits = Limits::default();
        Self {
            method: None,
            cells: None,
            tolerance: None,
            harmonic_solver: None,
            use_baked: true,
            max_image_pixels: limits.max_image_pixels,
            max_sprite_nodes: limits.max_sprite_nodes,
            memory_budget: limits.memory_budget,
            allow_unapproved_paths: false,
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
            ..Limits::default()
        }
    }

    /// The file's solver settings with these overrides.
    pub(super) fn apply(&self, solver: &mut harmonic_cage_rig::SolverSpec) {
        solver.method = self.method.unwrap_or(solver.method);
        solver.cells = self.cells.unwrap_or(solver.cells);
        solver.tolerance = self.tolerance.unwrap_or(solver.tolerance);
        solver.harmonic_solver = self.harmonic_solver.unwrap_or(solver.harmonic_solver);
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
        if !parsed.parts.is_empty() {
            return super::character::load_character(self, settings, load_context, parsed).await;
        }
        settings.apply(&mut parsed.solver);
        let pictures = self
            .read_pictures(settings, load_context, &parsed, "")
            .await?;
        let rig = Rig::from_file_with_masks(&file, parsed, &pictures.masks, &limits)?;
        let mut asset = CageAsset::from_rig(rig);
        if let Some(image) = pictures.image {
            asset.texture = Some(image.texture);
            asset.image_path = Some(image.path);
        }
        asset.attachment_textures = pictures.attachments;
        asset.use_baked = settings.use_baked;
        let graph = asset.make_animation(|label, clip| load_context.add_labeled_asset(label, clip));
        asset.animation_graph = Some(load_context.add_labeled_asset("Graph".to_string(), graph));
        let name = load_context
            .path()
            .path()
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        let baked_name = baked_path(&name.unwrap_or_default());
        self.read_baked(settings, load_context, &baked_name, &mut asset)
            .await?;
        Ok(asset)
    }

    fn extensions(&self) -> &[&str] {
        &["cage.ron"]
    }
}
