//! The `.cage.ron` asset and its loader. The file format and its validation live in the Bevy-free
//! [`harmonic_cage_rig`] crate (so the command-line tool reads files the same way); this module
//! wraps a validated [`Rig`] as a Bevy asset, reads the sprite image it may name through the asset
//! system, loads its texture, and picks up baked weights saved next to it.

use std::sync::Arc;

use bevy::asset::io::Reader;
use bevy::asset::{Asset, AssetLoader, AssetPath, LoadContext};
use bevy::log::warn;
use bevy::reflect::TypePath;
use harmonic_cage::Binding;
use harmonic_cage_rig::{CageFileError, Finding, Limits, Rig, baked_path, parse, parse_bytes};

/// A loaded, validated cage file: the [`Rig`] (cage, mesh, settings, clips), the path of its
/// texture, and the baked weights found next to it, if they match. Derefs to the [`Rig`].
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CageAsset {
    /// The validated file.
    pub rig: Rig,
    /// The sprite image or texture the file names, as an asset path resolved against the cage
    /// file's folder. The plugin draws nothing, so it does not load it: a game loads it as an
    /// `Image` for its material (`server.load(path.clone())`).
    pub texture: Option<AssetPath<'static>>,
    /// Weights read from the baked file next to the cage file, when it exists and matches.
    pub baked: Option<Arc<Binding>>,
    /// Why a baked file next to the cage file was not used (stale, corrupted, ...), if one exists:
    /// `baked weights `hero.cage.weights`: ...`, as `validate` says it.
    pub baked_refused: Option<String>,
    /// What the file is wrong about without being refused ([`Rig::findings`]), found when it
    /// was loaded (off the main thread: the clip checks visit every pair of cage vertex and edge).
    pub findings: Vec<Finding>,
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
            baked: None,
            baked_refused: None,
        }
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
    type Settings = ();
    type Error = CageFileError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<CageAsset, CageFileError> {
        let file = load_context.path().to_string();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|source| CageFileError::Io {
                file: file.clone(),
                source,
            })?;
        let parsed = parse_bytes(&file, &bytes)?;
        let image = parsed
            .image()
            .map(|image| beside(load_context, image))
            .transpose()?;
        let sprite_png = match (&parsed.sprite, &image) {
            (Some(_), Some(path)) => Some(
                load_context
                    .read_asset_bytes(path.clone())
                    .await
                    .map_err(|e| CageFileError::Io {
                        file: path.to_string(),
                        source: std::io::Error::other(e.to_string()),
                    })?,
            ),
            _ => None,
        };
        let rig = Rig::from_file(&file, parsed, sprite_png.as_deref(), &Limits::default())?;
        let mut asset = CageAsset::from_rig(rig);
        asset.texture = image;
        let name = load_context
            .path()
            .path()
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        let baked = beside(load_context, &baked_path(&name.unwrap_or_default()))?;
        // A missing baked file is the usual case and not worth a word; a refused one is.
        if let Ok(bytes) = load_context.read_asset_bytes(baked.clone()).await {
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
