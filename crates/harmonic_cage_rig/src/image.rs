//! The PNG images a rig file names (a sprite's image, a mesh's texture), decoded within
//! [`Limits`]: the size the header claims is checked before any pixel buffer is allocated.

use thiserror::Error;

use crate::limits::Limits;

/// Why an image was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImageError {
    /// Its first bytes are those of no image format the reader decodes (a text file, a format
    /// the game's image features leave out). The same words from every reader of the file.
    #[error("not an image in a format this reader decodes (its first bytes match none)")]
    Unrecognised,
    /// Not a PNG this crate can read, or a damaged one.
    #[error("cannot decode the image: {0}")]
    Decode(String),
    /// The header claims more pixels than the limit allows.
    #[error(
        "the image claims {width} x {height} pixels, more than the limit of {limit} pixels \
         (`Limits::max_image_pixels`)"
    )]
    TooLarge {
        /// Width the header claims.
        width: u32,
        /// Height the header claims.
        height: u32,
        /// The limit in force.
        limit: u64,
    },
}

/// The size a PNG's header claims, checked against `limits`; nothing but the header is read.
pub fn check_png(bytes: &[u8], limits: &Limits) -> Result<(u32, u32), ImageError> {
    if !bytes.starts_with(&PNG_SIGNATURE) {
        return Err(ImageError::Unrecognised);
    }
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().map_err(decode)?;
    within(reader.info().size(), limits)
}

/// The first eight bytes of every PNG file.
const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

fn within((width, height): (u32, u32), limits: &Limits) -> Result<(u32, u32), ImageError> {
    if width as u64 * height as u64 > limits.max_image_pixels {
        return Err(ImageError::TooLarge {
            width,
            height,
            limit: limits.max_image_pixels,
        });
    }
    Ok((width, height))
}

fn decode(e: png::DecodingError) -> ImageError {
    ImageError::Decode(e.to_string())
}

/// A PNG's alpha channel, row-major from the top (an image without alpha is fully opaque),
/// with its width and height. The header's size is checked before the pixels are decoded, and
/// the decoder may allocate no more than the checked image needs.
pub(crate) fn decode_alpha(
    bytes: &[u8],
    limits: &Limits,
) -> Result<(u32, u32, Vec<u8>), ImageError> {
    let header = check_png(bytes, limits)?;
    // RGBA at 8 bits after the transformations below, plus the decoder's row buffers.
    let most = (header.0 as usize)
        .saturating_mul(header.1 as usize)
        .saturating_mul(4)
        .saturating_add(1 << 20);
    let mut decoder =
        png::Decoder::new_with_limits(std::io::Cursor::new(bytes), png::Limits { bytes: most });
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().map_err(decode)?;
    let size = reader
        .output_buffer_size()
        .filter(|&size| size <= most)
        .ok_or(ImageError::TooLarge {
            width: header.0,
            height: header.1,
            limit: limits.max_image_pixels,
        })?;
    let mut buffer = vec![0; size];
    let info = reader.next_frame(&mut buffer).map_err(decode)?;
    let channels = info.color_type.samples();
    let has_alpha = matches!(
        info.color_type,
        png::ColorType::Rgba | png::ColorType::GrayscaleAlpha
    );
    let alpha = buffer[..info.buffer_size()]
        .chunks_exact(channels)
        .map(|px| if has_alpha { px[channels - 1] } else { 255 })
        .collect();
    Ok((info.width, info.height, alpha))
}
