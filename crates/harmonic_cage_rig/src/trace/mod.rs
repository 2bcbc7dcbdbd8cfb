//! A cage traced from a picture's alpha: what `harmonic-cage new` makes a rig from.
//!
//! The opaque pixels (alpha at or above the threshold) are closed over gaps narrower than
//! [`TraceSettings::gap`] (a one-pixel slit between two legs is not a notch worth a cage), grown
//! by [`TraceSettings::margin`], their holes filled and their separate pieces joined by narrow
//! bridges, so one simple polygon can follow the region's outline. The outline (along pixel
//! edges) is then simplified one vertex at a time, the least area first, under three rules: the
//! polygon stays simple, no opaque pixel is cut, and no pixel farther than a band's width from
//! the region is covered, so a gap wider than the band stays a notch and the legs get separate
//! lobes (what gives harmonic coordinates their interior locality). When the band is too narrow
//! for the vertex budget it is widened, doubling, and the widths of the gaps still kept are
//! reported ([`TracedCage::notch_width`]).

mod raster;
mod simplify;

use glam::DVec2;
use thiserror::Error;

use crate::sprite::AlphaMask;
use raster::{Bits, bridge, components, fill_holes, remove_pinches, squared_distance, within};
use simplify::{RowCounts, outline, simplify};

/// How to trace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceSettings {
    /// Alpha (0 to 1) from which a pixel counts as opaque: a sprite's `threshold`.
    pub threshold: f32,
    /// Most vertices the cage may have (at least 4).
    pub max_vertices: usize,
    /// How far the cage keeps outside the opaque pixels, in pixels.
    pub margin: f64,
    /// Gaps narrower than this (in pixels) are closed over; wider ones may become notches.
    pub gap: f64,
}

impl Default for TraceSettings {
    fn default() -> Self {
        Self {
            threshold: 0.5,
            max_vertices: 24,
            margin: 2.0,
            gap: 4.0,
        }
    }
}

/// A traced cage, and what the tracing found.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedCage {
    /// The cage's vertices in pixel coordinates of the image (`y` down, corners of pixels, so
    /// pixel `(x, y)` is the square `[x, x + 1] x [y, y + 1]`), counter-clockwise in a `y`-up
    /// world (the order a rig file's cage is usually written in).
    pub vertices: Vec<DVec2>,
    /// Opaque pixels.
    pub opaque_pixels: usize,
    /// Separate opaque pieces (4-connected, at the working resolution) before they were joined.
    pub pieces: usize,
    /// Bridges laid to join them.
    pub bridges: usize,
    /// Holes filled (a cage has no holes: what lies in one is inside the cage).
    pub holes: usize,
    /// Gaps at least this wide (pixels) between opaque pixels are kept as notches: the band
    /// the simplification kept to, which the vertex budget may have widened.
    pub notch_width: f64,
    /// The cage's area over the opaque pixels' area.
    pub area_ratio: f64,
    /// The margin the cage keeps (pixels): the one asked for, or wider where the vertex budget
    /// needed a rounder outline.
    pub margin: f64,
}

impl TracedCage {
    /// Moves every edge of the cage `pixels` outwards (each vertex where its moved edges meet),
    /// when the cage stays simple; returns whether it did. The simplification may lay an edge
    /// along the art's outermost pixels, and a sprite's mesh stops [`crate::SPRITE_INSET`]
    /// spacings inside its cage: `harmonic-cage new` grows the cage by that much, so the mesh
    /// reaches every opaque pixel. A gap must be twice `pixels` wider to stay a notch, and the margin
    /// widens by it.
    pub fn grow(&mut self, pixels: f64) -> bool {
        if !(pixels.is_finite() && pixels > 0.0) {
            return pixels == 0.0;
        }
        let grown = crate::sprite::region::inset(&self.vertices, -pixels);
        if harmonic_cage::Cage::new(grown.iter().copied()).is_err() {
            return false;
        }
        let opaque_area =
            polygon_area(&self.vertices).abs() / self.area_ratio.max(f64::MIN_POSITIVE);
        self.area_ratio = polygon_area(&grown).abs() / opaque_area.max(f64::MIN_POSITIVE);
        self.vertices = grown;
        self.notch_width += 2.0 * pixels;
        self.margin += pixels;
        true
    }
}

/// Why a picture could not be traced.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TraceError {
    /// No pixel reaches the threshold.
    #[error("no pixel has alpha at or above the threshold {threshold}: nothing to trace")]
    Empty {
        /// The threshold used.
        threshold: f32,
    },
    /// A setting is out of its range.
    #[error("`{setting}` {problem}")]
    Setting {
        /// Which setting.
        setting: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// The longer side, in pixels, past which a picture is traced on blocks of pixels (a
/// 2048-pixel picture on blocks of 4).
pub const WORKING_SIZE: usize = 512;

/// Traces the opaque region of `mask` as [`TraceSettings`] says.
pub fn trace(mask: &AlphaMask, settings: &TraceSettings) -> Result<TracedCage, TraceError> {
    let bad = |setting, problem: String| Err(TraceError::Setting { setting, problem });
    if !(4..=4096).contains(&settings.max_vertices) {
        return bad(
            "max_vertices",
            format!("must be from 4 to 4096, got {}", settings.max_vertices),
        );
    }
    for (setting, value) in [("margin", settings.margin), ("gap", settings.gap)] {
        if !(value.is_finite() && (0.0..=256.0).contains(&value)) {
            return bad(
                setting,
                format!("must be from 0 to 256 pixels, got {value}"),
            );
        }
    }
    if !(settings.threshold.is_finite() && (0.0..=1.0).contains(&settings.threshold)) {
        return bad(
            "threshold",
            format!("must be from 0 to 1, got {}", settings.threshold),
        );
    }
    let threshold = ((settings.threshold * 255.0).round() as u8).max(1);
    // A picture larger than the working size is traced on blocks of `factor` pixels, a block
    // opaque where any of its pixels is: the cage still encloses every opaque pixel, at a
    // cage's coarseness the blocks do not show, and the work stays bounded.
    let factor = (mask.width().max(mask.height()) as usize)
        .div_ceil(WORKING_SIZE)
        .max(1);
    let scale = factor as f64;
    let (iw, ih) = (
        (mask.width() as usize).div_ceil(factor),
        (mask.height() as usize).div_ceil(factor),
    );
    let (asked_margin, gap) = (settings.margin / scale, settings.gap / scale);
    // The margin grows (doubling) up to this when the vertex budget needs it: a wider margin
    // rounds the outline, so convex details cost fewer vertices.
    let widest = asked_margin
        .max(0.03 * iw.max(ih) as f64)
        .min(256.0)
        .round();
    // Room around the image for the margin, the closing and the band.
    let pad = (widest + gap).ceil() as usize + 3;
    let (w, h) = (iw + 2 * pad, ih + 2 * pad);
    let mut opaque = Bits::new(w, h);
    let mut opaque_pixels = 0;
    for y in 0..mask.height() {
        for x in 0..mask.width() {
            if mask.alpha(x, y) >= threshold {
                opaque_pixels += 1;
                opaque.set(x as usize / factor + pad, y as usize / factor + pad, true);
            }
        }
    }
    if opaque_pixels == 0 {
        return Err(TraceError::Empty {
            threshold: settings.threshold,
        });
    }
    let pieces = components(&opaque).1;
    // Closing: grow by half the gap, shrink back.
    let half = gap / 2.0;
    let grown = within(&squared_distance(&opaque), w, h, half);
    let mut outside_grown = grown.clone();
    outside_grown.bits.iter_mut().for_each(|b| *b = !*b);
    let to_outside = squared_distance(&outside_grown);
    let mut closed = Bits {
        width: w,
        height: h,
        bits: to_outside.iter().map(|&d| d > half * half).collect(),
    };
    for (c, &o) in closed.bits.iter_mut().zip(&opaque.bits) {
        *c |= o;
    }
    let to_closed = squared_distance(&closed);
    let keep = RowCounts::new(&opaque);
    let mut margin = asked_margin;
    let (region, mut points, mut band, holes, bridges) = loop {
        let (region, holes, bridges) = solid_region(&to_closed, w, h, margin);
        let last = margin >= widest;
        // Within the band only, unless this is the widest margin: then widening the band.
        let (points, band) = fit(&region, &keep, settings, margin, !last);
        if points.len() <= settings.max_vertices || last {
            break (region, points, band, holes, bridges);
        }
        margin = (margin.max(0.5) * 2.0).min(widest);
    };
    if points.len() > settings.max_vertices {
        // Nothing left to avoid and still too many corners the opaque pixels pin: the box
        // around the region, which encloses everything.
        points = bounding_box(&region);
        band = f64::INFINITY;
    }
    // Back to image pixels, and reversed: clockwise on a y-down screen is clockwise in a y-up
    // world too once y is flipped, so reverse to counter-clockwise there.
    let offset = DVec2::splat(pad as f64);
    let mut vertices: Vec<DVec2> = points.iter().map(|&p| (p - offset) * scale).collect();
    vertices.reverse();
    let area = polygon_area(&vertices).abs();
    Ok(TracedCage {
        vertices,
        opaque_pixels,
        pieces,
        bridges,
        holes,
        notch_width: ((2.0 * (margin + band) + 1.0) * scale).max(settings.gap),
        margin: margin * scale,
        area_ratio: area / opaque_pixels as f64,
    })
}

/// The corners of the box around the region's pixels, clockwise on screen.
fn bounding_box(region: &Bits) -> Vec<DVec2> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in 0..region.height {
        for x in 0..region.width {
            if region.get(x, y) {
                (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
            }
        }
    }
    let (x0, y0, x1, y1) = (x0 as f64, y0 as f64, x1 as f64, y1 as f64);
    vec![
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ]
}

/// The shoelace area (positive for counter-clockwise in the coordinates' own sense).
pub(crate) fn polygon_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f64>()
        / 2.0
}

/// The closed opaque region grown by `margin` (from the squared distances to it), its holes
/// filled and its pieces bridged: one 4-connected region without pinches, and how many holes
/// and bridges that took.
fn solid_region(to_closed: &[f64], w: usize, h: usize, margin: f64) -> (Bits, usize, usize) {
    let mut region = within(to_closed, w, h, margin);
    let (mut holes, mut bridges) = (0, 0);
    loop {
        remove_pinches(&mut region);
        holes += fill_holes(&mut region);
        let laid = bridge(&mut region);
        bridges += laid;
        if laid == 0 {
            break;
        }
    }
    (region, holes, bridges)
}

/// The region's outline simplified to the vertex budget within a band of one pixel around the
/// region (`fixed`), or within a band doubled until the budget is met: the outline and the
/// band.
fn fit(
    region: &Bits,
    keep: &RowCounts,
    settings: &TraceSettings,
    margin: f64,
    fixed: bool,
) -> (Vec<DVec2>, f64) {
    let (w, h) = (region.width, region.height);
    let mut points = outline(region);
    let to_region = squared_distance(region);
    let diagonal = ((w * w + h * h) as f64).sqrt();
    // A removal changing twice the area of the margin's square is below what a cage shows.
    let fine = 2.0 * margin.max(1.0).powi(2);
    let mut band = 1.0f64;
    loop {
        let far = Bits {
            width: w,
            height: h,
            bits: to_region.iter().map(|&d| d > band * band).collect(),
        };
        simplify(
            &mut points,
            settings.max_vertices,
            fine,
            keep,
            &RowCounts::new(&far),
        );
        if points.len() <= settings.max_vertices || band > diagonal || fixed {
            return (points, band);
        }
        band *= 2.0;
    }
}
