//! A cage file's image, decoded once for both of its uses: the alpha the sprite tessellation
//! reads, and the texture the rig is drawn with (a labelled sub-asset of the cage file,
//! `hero.cage.ron#texture`). It is decoded by the `image` crate Bevy itself decodes with, so
//! every format the game's Bevy features turn on (`png`, `jpeg`, `webp`, ...) will do.
//!
//! Bevy's own image loader sets no limit on the size an image claims, and a header may claim far
//! more pixels than its file holds; so here the header is read first and checked against
//! [`Limits::max_image_pixels`], and the decoder may allocate no more than such an image needs.

use bevy::asset::RenderAssetUsages;
use bevy::image::Image;
use harmonic_cage_rig::{AlphaMask, ImageError, Limits};

/// Decodes `bytes` within `limits`: the texture, and (when `with_alpha`: a sprite's image) its
/// alpha, row 0 at the top (an image without alpha is opaque).
pub(super) fn decode(
    bytes: &[u8],
    limits: &Limits,
    with_alpha: bool,
) -> Result<(Image, Option<AlphaMask>), ImageError> {
    let failed = |e: image::ImageError| ImageError::Decode(e.to_string());
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| ImageError::Decode(e.to_string()))
    };
    if reader()?.format().is_none() {
        return Err(ImageError::Unrecognised);
    }
    let (width, height) = reader()?.into_dimensions().map_err(failed)?;
    if u64::from(width) * u64::from(height) > limits.max_image_pixels {
        return Err(ImageError::TooLarge {
            width,
            height,
            limit: limits.max_image_pixels,
        });
    }
    let mut reader = reader()?;
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_image_width = Some(width);
    decoder_limits.max_image_height = Some(height);
    // RGBA at 16 bits a channel, and the decoder's working rows.
    decoder_limits.max_alloc =
        Some((u64::from(width) * u64::from(height)).saturating_mul(8) + (1 << 20));
    reader.limits(decoder_limits);
    let decoded = reader.decode().map_err(failed)?;
    let mask = with_alpha.then(|| alpha(&decoded)).transpose()?;
    Ok((
        Image::from_dynamic(decoded, true, RenderAssetUsages::default()),
        mask,
    ))
}

/// The alpha of an image already in memory (a rig made in code from an `Image`).
pub(super) fn alpha_of(image: &Image) -> Result<AlphaMask, ImageError> {
    let decoded = image
        .clone()
        .try_into_dynamic()
        .map_err(|e| ImageError::Decode(e.to_string()))?;
    alpha(&decoded)
}

/// A decoded image's alpha, row 0 at the top (an image without alpha is opaque).
fn alpha(decoded: &image::DynamicImage) -> Result<AlphaMask, ImageError> {
    let (width, height) = (decoded.width(), decoded.height());
    let alpha = if decoded.color().has_alpha() {
        decoded.to_rgba8().pixels().map(|px| px.0[3]).collect()
    } else {
        vec![u8::MAX; width as usize * height as usize]
    };
    AlphaMask::new(width, height, alpha)
        .ok_or_else(|| ImageError::Decode("the image has no pixels".into()))
}
