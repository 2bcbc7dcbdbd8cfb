//! Words on a render: vertex indices, group and socket names, a pose check's findings. The glyphs
//! are the public-domain 8 x 8 bitmap font (`font8x8`), drawn as squares on a pale halo so they
//! read over the art and the cage alike; no font file, no shaping (names are ASCII in practice;
//! anything else is drawn as `?`).

use tiny_skia::{Paint, Pixmap, Rect, Transform};

use super::draw::rgb;

/// Screen pixels per font pixel: small print, a character 8 x 8 screen pixels.
const SCALE: f32 = 1.0;

/// A line's width in pixels.
pub(super) fn width(text: &str) -> f32 {
    text.chars().count() as f32 * 8.0 * SCALE
}

/// The height of a line in pixels.
pub(super) const LINE: f32 = 8.0 * SCALE;

/// Draws `text` with its top-left at `(left, top)`, in `ink` over a pale halo.
pub(super) fn draw(pixmap: &mut Pixmap, (left, top): (f32, f32), text: &str, ink: &Paint) {
    let mut halo = rgb(255, 255, 255);
    halo.set_color_rgba8(255, 255, 255, 215);
    if let Some(rect) = Rect::from_xywh(left - 2.0, top - 2.0, width(text) + 4.0, LINE + 4.0) {
        pixmap.fill_rect(rect, &halo, Transform::identity(), None);
    }
    for (i, c) in text.chars().enumerate() {
        let code = if c.is_ascii() {
            c as usize
        } else {
            b'?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let x0 = left + i as f32 * 8.0 * SCALE;
        for (r, row) in glyph.iter().enumerate() {
            for col in 0..8 {
                // Bit 0 is the glyph's leftmost pixel.
                if row & (1 << col) != 0 {
                    let (x, y) = (x0 + col as f32 * SCALE, top + r as f32 * SCALE);
                    if let Some(rect) = Rect::from_xywh(x, y, SCALE, SCALE) {
                        pixmap.fill_rect(rect, ink, Transform::identity(), None);
                    }
                }
            }
        }
    }
}

/// Draws `text` centred on `(x, y)`.
pub(super) fn draw_centred(pixmap: &mut Pixmap, (x, y): (f32, f32), text: &str, ink: &Paint) {
    draw(pixmap, (x - width(text) / 2.0, y - LINE / 2.0), text, ink);
}
