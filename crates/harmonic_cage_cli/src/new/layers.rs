//! Layered art for `new`: a folder of part pictures and its `layers.ron`, which lists them back
//! to front (what a paint program's layer stack exports):
//!
//! ```ron
//! (
//!     canvas: (320, 480),   // the full picture's size in pixels (default: what holds every layer)
//!     layers: [
//!         (name: "arm_back", image: "arm_back.png", at: (150, 120), parent: "torso", pivot: (170, 130)),
//!         (name: "torso", image: "torso.png", at: (100, 100)),
//!         (name: "head", image: "head.png", at: (110, 10), parent: "torso", pivot: (160, 105)),
//!     ],
//! )
//! ```
//!
//! `at` is a layer's top-left pixel on the canvas. A layer with a `parent` hangs from it by a
//! socket at `pivot` (canvas pixels, inside the parent's cage) that the parent gets, named after
//! the child: the child turns and moves with the parent's deformation there.

use std::collections::BTreeMap;
use std::path::Path;

use harmonic_cage_rig::{Attach, CageFile, PartSpec, SocketSpec, quoted};
use serde::Deserialize;

use crate::input::InputError;

/// `layers.ron`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layers {
    /// The canvas's size in pixels.
    #[serde(default)]
    pub canvas: Option<(u32, u32)>,
    /// The layers, back to front.
    pub layers: Vec<Layer>,
}

/// One layer: a part.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Layer {
    /// The part's name.
    pub name: String,
    /// Its picture, relative to the folder.
    pub image: String,
    /// Its top-left pixel on the canvas.
    #[serde(default)]
    pub at: (u32, u32),
    /// The part it hangs from.
    #[serde(default)]
    pub parent: Option<String>,
    /// Where on the canvas it hangs from the parent (pixels).
    #[serde(default)]
    pub pivot: Option<(f32, f32)>,
}

/// Reads `folder/layers.ron`, with the canvas filled in (what holds every layer when the file
/// does not say).
pub fn read(folder: &Path) -> Result<Layers, InputError> {
    let path = folder.join("layers.ron");
    let name = path.display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{name}: {e}"))?;
    let mut layers: Layers = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(&text)
        .map_err(|e| {
            format!(
                "{name}:{}:{}: {}",
                e.span.start.line, e.span.start.col, e.code
            )
        })?;
    if layers.layers.is_empty() {
        return Err(format!("{name}: `layers` lists no layer").into());
    }
    if layers.canvas.is_none() {
        let mut size = (0, 0);
        for layer in &layers.layers {
            let path = folder.join(&layer.image);
            let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let (w, h) = harmonic_cage_rig::check_png(&bytes, &Default::default())
                .map_err(|e| format!("{}: {e}", path.display()))?;
            size = (
                size.0.max(layer.at.0.saturating_add(w)),
                size.1.max(layer.at.1.saturating_add(h)),
            );
        }
        layers.canvas = Some(size);
    }
    Ok(layers)
}

/// The parted file of the traced `parts` (each layer with its traced body), back to front: a
/// child hangs from its parent by a socket at its pivot, `scale` world units a pixel.
pub fn parted(
    layers: &Layers,
    parts: Vec<(&Layer, PartSpec)>,
    scale: f32,
) -> Result<CageFile, InputError> {
    let (cw, ch) = layers.canvas.unwrap_or_default();
    let world = |(x, y): (f32, f32)| ((x - cw as f32 / 2.0) * scale, (ch as f32 / 2.0 - y) * scale);
    let mut specs: Vec<PartSpec> = Vec::with_capacity(parts.len());
    let mut sockets: BTreeMap<String, Vec<(String, (f32, f32))>> = BTreeMap::new();
    for (layer, mut body) in parts {
        body.name = layer.name.clone();
        if let Some(parent) = &layer.parent {
            let pivot = layer.pivot.ok_or_else(|| {
                format!(
                    "layers.ron: layer {} names a `parent` but no `pivot` (where on the canvas \
                     it hangs from it)",
                    quoted(&layer.name)
                )
            })?;
            body.parent = Some(parent.clone());
            body.attach = Attach::Socket(layer.name.clone());
            sockets
                .entry(parent.clone())
                .or_default()
                .push((layer.name.clone(), world(pivot)));
        }
        specs.push(body);
    }
    for (parent, hung) in sockets {
        let Some(spec) = specs.iter_mut().find(|s| s.name == parent) else {
            return Err(format!("layers.ron: `parent` {} is not a layer", quoted(&parent)).into());
        };
        for (child, at) in hung {
            spec.sockets.insert(
                child,
                SocketSpec {
                    at,
                    direction: None,
                },
            );
        }
    }
    Ok(CageFile::parted(specs))
}
