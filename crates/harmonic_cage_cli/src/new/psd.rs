//! A PSD's layer stack for `new`: each visible layer with pixels becomes a part, back to front
//! as the stack is, its pixels written beside the rig file as a PNG (`hero.torso.png`) that its
//! sprite names; layer groups become parents (see [`hang_groups`]). The `psd` crate reads the file; it was written for files Photoshop made and
//! panics on some malformed ones, so the header is checked here first (signature, version,
//! 8-bit RGB, the canvas within the image limit, which bounds every layer's pixels) and a panic
//! while parsing is reported as the file's error.

use std::path::{Path, PathBuf};

use harmonic_cage_rig::{DEFAULT_MAX_IMAGE_PIXELS, DEFAULT_MAX_PARTS};

use super::layers::{Layer, Layers};
use crate::input::InputError;

/// Reads the PSD at `path`, writes its layers' pixels beside `rig` and returns the stack as
/// [`Layers`] whose images are the written files (absolute paths).
pub fn import(path: &Path, rig: &Path) -> Result<Layers, InputError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
    let (width, height) = check_header(&bytes).map_err(|e| format!("{name}: {e}"))?;
    let psd = parse(&bytes).map_err(|e| format!("{name}: {e}"))?;
    let stem = rig
        .to_string_lossy()
        .strip_suffix(".cage.ron")
        .unwrap_or_default()
        .to_string();
    let mut layers = Vec::new();
    let mut names: Vec<String> = Vec::new();
    // Per kept layer: its group, and its opaque pixels on the canvas (for the pivots).
    let mut kept: Vec<(Option<u32>, Opaque)> = Vec::new();
    // A layer in a hidden group is hidden (its own flag says nothing of its groups').
    let shown_group = |mut id: Option<u32>| {
        let mut depth = 0;
        while let Some(g) = id.and_then(|g| psd.groups().get(&g)) {
            // The same inverted flag as the layers' (below).
            if g.visible() || depth > psd.groups().len() {
                return false;
            }
            id = g.parent_id();
            depth += 1;
        }
        true
    };
    // Photoshop stores the layers bottom first and the `psd` crate lists them reversed, top
    // first (its own flattening reads them in that order, whatever `layer_by_idx` says):
    // reversed again, the stack is the draw order back to front.
    for layer in psd.layers().iter().rev() {
        let (left, top) = (layer.layer_left().max(0), layer.layer_top().max(0));
        let right = (layer.layer_right() + 1).min(width as i32);
        let bottom = (layer.layer_bottom() + 1).min(height as i32);
        // psd 0.3.5 reports the visibility flag inverted (`visible()` is true for a hidden
        // layer; fixed after that release, chinedufn/psd#56), so the version is pinned and the
        // flag read the right way round here.
        let shown = !layer.visible() && shown_group(layer.parent_id());
        if !shown || right <= left || bottom <= top {
            continue;
        }
        if layers.len() == DEFAULT_MAX_PARTS {
            return Err(format!(
                "{name}: more than {DEFAULT_MAX_PARTS} visible layers (`Limits::max_parts`)"
            )
            .into());
        }
        let canvas = std::panic::catch_unwind(|| layer.rgba())
            .map_err(|_| format!("{name}: layer `{}` could not be read", layer.name()))?;
        let (w, h) = ((right - left) as u32, (bottom - top) as u32);
        let mut pixels = Vec::with_capacity((w * h * 4) as usize);
        for y in top as u32..bottom as u32 {
            let row = (y * width + left as u32) as usize * 4;
            pixels.extend_from_slice(&canvas[row..row + w as usize * 4]);
        }
        if pixels.chunks_exact(4).all(|p| p[3] == 0) {
            continue;
        }
        // Names as the stack gives them, made unique (`arm`, `arm 2`).
        let mut unique = if layer.name().is_empty() {
            "layer".to_string()
        } else {
            layer.name().to_string()
        };
        let base = unique.clone();
        let mut k = 2;
        while names.contains(&unique) {
            unique = format!("{base} {k}");
            k += 1;
        }
        names.push(unique.clone());
        let image = PathBuf::from(format!("{stem}.{}.png", file_safe(&unique)));
        write_png(&image, w, h, &pixels)?;
        kept.push((
            layer.parent_id(),
            Opaque::new((left as u32, top as u32), w, &pixels),
        ));
        layers.push(Layer {
            name: unique,
            image: image.to_string_lossy().into_owned(),
            at: (left as u32, top as u32),
            parent: None,
            pivot: None,
        });
    }
    if layers.is_empty() {
        return Err(format!("{name}: no visible layer has pixels").into());
    }
    hang_groups(&psd, &mut layers, &kept);
    Ok(Layers {
        canvas: Some((width, height)),
        layers,
    })
}

/// A layer's opaque pixels (alpha from one half) on the canvas.
struct Opaque(Vec<(u32, u32)>);

impl Opaque {
    fn new((left, top): (u32, u32), width: u32, rgba: &[u8]) -> Self {
        Self(
            rgba.chunks_exact(4)
                .enumerate()
                .filter(|(_, p)| p[3] >= 128)
                .map(|(k, _)| (left + k as u32 % width, top + k as u32 / width))
                .collect(),
        )
    }

    /// Their centre (pixel centres), if any.
    fn centroid(&self) -> Option<(f64, f64)> {
        let n = self.0.len() as f64;
        (n > 0.0).then(|| {
            let (x, y) = self.0.iter().fold((0.0, 0.0), |(x, y), &(px, py)| {
                (x + px as f64 + 0.5, y + py as f64 + 0.5)
            });
            (x / n, y / n)
        })
    }

    /// The centre of the pixel nearest `to`.
    fn nearest(&self, to: (f64, f64)) -> Option<(f32, f32)> {
        let d = |&&(x, y): &&(u32, u32)| (x as f64 + 0.5 - to.0).hypot(y as f64 + 0.5 - to.1);
        self.0
            .iter()
            .min_by(|a, b| d(a).total_cmp(&d(b)))
            .map(|&(x, y)| (x as f32 + 0.5, y as f32 + 0.5))
    }
}

/// Layer groups as parents: in each group the bottom layer (its subgroups' layers included) is
/// the group's root, the group's other layers and its subgroups' roots hang
/// from it; a top-level layer hangs from nothing. A child hangs by a socket at its pivot: the
/// parent's opaque pixel nearest the middle of where the two overlap (a shoulder under a
/// sleeve), or nearest the child's middle when they do not; an opaque pixel of the parent lies
/// inside its traced cage, as a socket must.
fn hang_groups(psd: &psd::Psd, layers: &mut [Layer], kept: &[(Option<u32>, Opaque)]) {
    // Each group's root: a kept layer's index.
    let mut roots: std::collections::HashMap<u32, usize> = std::collections::HashMap::new();
    let parent_of = |g: u32| psd.groups().get(&g).and_then(|g| g.parent_id());
    for (k, (group, _)) in kept.iter().enumerate() {
        // The first layer met in a group is its root, and the root of every enclosing group that
        // has none yet (a group whose own layers lie above a subgroup's takes the subgroup's).
        let mut id = *group;
        let mut depth = 0;
        while let Some(g) = id {
            if roots.contains_key(&g) || depth > psd.groups().len() {
                break;
            }
            roots.insert(g, k);
            id = parent_of(g);
            depth += 1;
        }
    }
    for (k, (group, opaque)) in kept.iter().enumerate() {
        // The group whose root this layer hangs from: its own, or, for a group's root, the
        // enclosing group's.
        let mut id = *group;
        let mut parent = None;
        let mut depth = 0;
        while let Some(g) = id {
            match roots.get(&g) {
                Some(&root) if root != k => {
                    parent = Some(root);
                    break;
                }
                _ => {}
            }
            id = parent_of(g);
            depth += 1;
            if depth > psd.groups().len() {
                break;
            }
        }
        let Some(p) = parent else { continue };
        let theirs = &kept[p].1;
        let mine: std::collections::HashSet<(u32, u32)> = opaque.0.iter().copied().collect();
        let overlap = Opaque(
            theirs
                .0
                .iter()
                .copied()
                .filter(|q| mine.contains(q))
                .collect(),
        );
        let pivot = overlap
            .centroid()
            .and_then(|c| overlap.nearest(c))
            .or_else(|| opaque.centroid().and_then(|c| theirs.nearest(c)));
        if let Some(pivot) = pivot {
            layers[k].parent = Some(layers[p].name.clone());
            layers[k].pivot = Some(pivot);
        }
    }
}

/// The canvas's size, after checking what the `psd` crate would otherwise trip on.
fn check_header(bytes: &[u8]) -> Result<(u32, u32), String> {
    let field = |at: usize, len: usize| {
        bytes
            .get(at..at + len)
            .ok_or("the file ends inside its header")
    };
    if field(0, 4)? != b"8BPS" {
        return Err("not a PSD file (it does not start with `8BPS`)".into());
    }
    let u16_at = |at| field(at, 2).map(|b| u16::from_be_bytes([b[0], b[1]]));
    let u32_at = |at| field(at, 4).map(|b| u32::from_be_bytes([b[0], b[1], b[2], b[3]]));
    match u16_at(4)? {
        1 => {}
        2 => return Err("a large document (PSB), which is not read: save it as a PSD".into()),
        v => return Err(format!("unknown PSD version {v}")),
    }
    let (height, width) = (u32_at(14)?, u32_at(18)?);
    let (depth, mode) = (u16_at(22)?, u16_at(24)?);
    if depth != 8 || mode != 3 {
        return Err(format!(
            "{depth}-bit colour mode {mode}: only 8-bit RGB files are read (mode 3)"
        ));
    }
    if u64::from(width) * u64::from(height) > DEFAULT_MAX_IMAGE_PIXELS || width == 0 || height == 0
    {
        return Err(format!(
            "the canvas claims {width} x {height} pixels, more than the limit of \
             {DEFAULT_MAX_IMAGE_PIXELS} pixels (`Limits::max_image_pixels`)"
        ));
    }
    Ok((width, height))
}

/// The `psd` crate's parse, its panics on malformed files caught and named.
fn parse(bytes: &[u8]) -> Result<psd::Psd, String> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let parsed = std::panic::catch_unwind(|| psd::Psd::from_bytes(bytes));
    std::panic::set_hook(hook);
    match parsed {
        Ok(Ok(psd)) => Ok(psd),
        Ok(Err(e)) => Err(format!("not a readable PSD: {e}")),
        Err(_) => Err("not a readable PSD: it is truncated or malformed".into()),
    }
}

/// A layer name as part of a file name: letters, digits, `-` and `_` kept, anything else `_`.
fn file_safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), InputError> {
    let name = path.display().to_string();
    let file = std::fs::File::create(path).map_err(|e| format!("{name}: {e}"))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| format!("{name}: {e}"))?;
    writer
        .write_image_data(rgba)
        .map_err(|e| format!("{name}: {e}"))?;
    writer.finish().map_err(|e| format!("{name}: {e}"))?;
    Ok(())
}
