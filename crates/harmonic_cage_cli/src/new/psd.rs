//! A PSD's layer stack for `new`: each visible layer with pixels becomes a part, back to front
//! as the stack is, its pixels written beside the rig file as a PNG (`hero.torso.png`) that its
//! sprite names. The `psd` crate reads the file; it was written for files Photoshop made and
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
    // Index 0 is the bottom layer: the stack's order is the draw order back to front.
    for layer in psd.layers() {
        let (left, top) = (layer.layer_left().max(0), layer.layer_top().max(0));
        let right = (layer.layer_right() + 1).min(width as i32);
        let bottom = (layer.layer_bottom() + 1).min(height as i32);
        // psd 0.3.5 reports the visibility flag inverted (`visible()` is true for a hidden
        // layer; fixed after that release, chinedufn/psd#56), so the version is pinned and the
        // flag read the right way round here.
        let shown = !layer.visible();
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
    Ok(Layers {
        canvas: Some((width, height)),
        layers,
    })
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
