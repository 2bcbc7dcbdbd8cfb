//! A mesh from a sprite: the opaque part of an image, tessellated on a regular grid and cut to the
//! cage.
//!
//! A grid of the requested spacing covers the image; a cell is kept when some pixel under it is
//! opaque, its four corners lie in the closed cage, and none of its two triangles' edges crosses the
//! cage (a concave cage, like the gap between two legs, can pass between two inside corners). Every
//! kept vertex is therefore bindable, and every mesh edge stays inside the rest cage: what
//! `harmonic_cage::check_rest` checks.

use glam::{DVec2, Vec2};
use harmonic_cage::{Cage, Location, Problem, check_rest};
use thiserror::Error;

use crate::file::SpriteSpec;
use crate::image::{ImageError, decode_alpha};
use crate::limits::Limits;

/// The alpha channel of an image, row 0 at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct AlphaMask {
    width: u32,
    height: u32,
    alpha: Vec<u8>,
}

/// Why a sprite could not be made into a mesh.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpriteError {
    /// The image could not be read, or claims more pixels than the limits allow.
    #[error(transparent)]
    Image(#[from] ImageError),
    /// A setting is not a positive finite number.
    #[error("sprite `{setting}` must be a positive finite number, got {value}")]
    BadSetting {
        /// The setting's name.
        setting: &'static str,
        /// Its value.
        value: f32,
    },
    /// The spacing would make too many vertices.
    #[error(
        "sprite spacing {spacing} over a size of {width} x {height} gives about {nodes:.3e} grid \
         nodes, more than the limit of {limit} (`Limits::max_sprite_nodes`): raise `spacing`"
    )]
    TooFine {
        /// The spacing asked for.
        spacing: f32,
        /// The sprite's width in world units.
        width: f32,
        /// The sprite's height in world units.
        height: f32,
        /// Nodes it would need (a float: a huge size must not overflow the count).
        nodes: f64,
        /// The limit in force.
        limit: u64,
    },
    /// The sprite's `rect` does not lie within its image.
    #[error(
        "sprite `rect` {rect:?} (x, y, width, height) does not fit in the {width} x {height} \
         pixel image"
    )]
    RectOutside {
        /// The rectangle asked for.
        rect: (u32, u32, u32, u32),
        /// The image's width in pixels.
        width: u32,
        /// The image's height in pixels.
        height: u32,
    },
    /// No opaque pixel lies inside the cage.
    #[error("no opaque part of the sprite lies inside the cage")]
    Empty,
}

impl AlphaMask {
    /// A mask of `width x height` alpha values, row-major from the top. `None` if the sizes disagree.
    pub fn new(width: u32, height: u32, alpha: Vec<u8>) -> Option<Self> {
        (alpha.len() == width as usize * height as usize && width > 0 && height > 0).then_some(
            Self {
                width,
                height,
                alpha,
            },
        )
    }

    /// Decodes a PNG's alpha (an image without alpha is fully opaque), refusing an image whose
    /// header claims more pixels than `limits` allow before decoding it.
    pub fn from_png(bytes: &[u8], limits: &Limits) -> Result<Self, SpriteError> {
        let (width, height, alpha) = decode_alpha(bytes, limits)?;
        Self::new(width, height, alpha)
            .ok_or_else(|| ImageError::Decode("image has no pixels".into()).into())
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Alpha at pixel `(x, y)`, `y` from the top.
    pub fn alpha(&self, x: u32, y: u32) -> u8 {
        self.alpha[y as usize * self.width as usize + x as usize]
    }

    /// Whether any pixel in the half-open rectangle `[x0, x1) x [y0, y1)` reaches `threshold`.
    fn any_at_least(&self, (x0, x1): (u32, u32), (y0, y1): (u32, u32), threshold: u8) -> bool {
        (y0..y1).any(|y| (x0..x1).any(|x| self.alpha(x, y) >= threshold))
    }
}

/// A tessellated sprite: positions in world units, counter-clockwise triangles, uvs with `(0, 0)`
/// at the image's top-left (of the whole sheet, when the sprite is a `rect` of it).
#[derive(Debug, Clone, PartialEq)]
pub struct SpriteMesh {
    /// Vertex positions.
    pub positions: Vec<Vec2>,
    /// Triangles (counter-clockwise in a y-up world).
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, one per vertex.
    pub uvs: Vec<[f32; 2]>,
    /// The opaque pixels whose centres lie outside the cage (the mesh cannot draw them), if
    /// any.
    pub cut_off: Option<CutOff>,
}

/// Opaque pixels of a sprite that its cage leaves out: how many, of how many, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutOff {
    /// Opaque pixels whose centres are outside the rest cage.
    pub pixels: usize,
    /// All the sprite's opaque pixels.
    pub opaque: usize,
    /// The corner of the box around the cut pixels' centres with the least x and y (world).
    pub min: Vec2,
    /// Its opposite corner.
    pub max: Vec2,
}

impl std::fmt::Display for CutOff {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of its {} opaque pixels ({:.2} %) lie outside the cage, between ({}, {}) and \
             ({}, {}): the mesh leaves them out",
            self.pixels,
            self.opaque,
            100.0 * self.pixels as f64 / self.opaque.max(1) as f64,
            self.min.x,
            self.min.y,
            self.max.x,
            self.max.y
        )
    }
}

/// The opaque pixels (alpha at least `threshold`) of `rect` whose centres lie outside `cage`,
/// the rect mapped to `size` world units with its top-left at `corner`: a scanline per pixel
/// row (the cage's crossings sorted; even-odd), so the cost is the rows times the cage's edges
/// plus one test a pixel.
fn cut_off(
    cage: &Cage,
    mask: &AlphaMask,
    rect: (u32, u32, u32, u32),
    threshold: u8,
    (left, top): (f64, f64),
    (w, h): (f64, f64),
) -> Option<CutOff> {
    let vertices = cage.vertices();
    let n = vertices.len();
    let (mut pixels, mut opaque) = (0, 0);
    let (mut min, mut max) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    let mut crossings = Vec::new();
    for row in 0..rect.3 {
        let y = top - (row as f64 + 0.5) * h / rect.3 as f64;
        crossings.clear();
        for k in 0..n {
            let (a, b) = (vertices[k], vertices[(k + 1) % n]);
            if (a.y > y) != (b.y > y) {
                crossings.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        crossings.sort_by(f64::total_cmp);
        for column in 0..rect.2 {
            if mask.alpha(rect.0 + column, rect.1 + row) < threshold {
                continue;
            }
            opaque += 1;
            let x = left + (column as f64 + 0.5) * w / rect.2 as f64;
            let inside = crossings.partition_point(|&c| c < x) % 2 == 1;
            if !inside {
                pixels += 1;
                min = min.min(DVec2::new(x, y));
                max = max.max(DVec2::new(x, y));
            }
        }
    }
    (pixels > 0).then(|| CutOff {
        pixels,
        opaque,
        min: min.as_vec2(),
        max: max.as_vec2(),
    })
}

/// Tessellates the opaque part of `mask` that lies inside `cage`, as `spec` places and spaces it.
pub fn tessellate(
    cage: &Cage,
    mask: &AlphaMask,
    spec: &SpriteSpec,
    limits: &Limits,
) -> Result<SpriteMesh, SpriteError> {
    for (setting, value) in [
        ("size.0", spec.size.0),
        ("size.1", spec.size.1),
        ("spacing", spec.spacing),
    ] {
        if !(value.is_finite() && value > 0.0) {
            return Err(SpriteError::BadSetting { setting, value });
        }
    }
    // The part of the image the sprite is (the whole image by default), checked to fit.
    let rect = spec.rect.unwrap_or((0, 0, mask.width, mask.height));
    let fits = |at: u32, extent: u32, limit: u32| {
        extent > 0 && at.checked_add(extent).is_some_and(|end| end <= limit)
    };
    if !(fits(rect.0, rect.2, mask.width) && fits(rect.1, rect.3, mask.height)) {
        return Err(SpriteError::RectOutside {
            rect,
            width: mask.width,
            height: mask.height,
        });
    }
    let (w, h) = (spec.size.0 as f64, spec.size.1 as f64);
    let s = spec.spacing as f64;
    // Count in floating point first: a huge size or a tiny spacing must not overflow a cast.
    let nodes = ((w / s).ceil() + 1.0) * ((h / s).ceil() + 1.0);
    if nodes > limits.max_sprite_nodes as f64 {
        return Err(SpriteError::TooFine {
            spacing: spec.spacing,
            width: spec.size.0,
            height: spec.size.1,
            nodes,
            limit: limits.max_sprite_nodes,
        });
    }
    // A side that is a whole number of spacings up to the file's f32 rounding (160 over a
    // spacing of 160 / 48 is 48.000001) has that many cells, not one more of no height: a last
    // cell under a thousandth of the spacing is dropped.
    let cells = |extent: f64| (extent / s - 1e-3).ceil().max(1.0) as usize;
    let (cells_x, cells_y) = (cells(w), cells(h));
    let left = spec.center.0 as f64 - w / 2.0;
    let top = spec.center.1 as f64 + h / 2.0;
    // The last column and row are clamped to the image, so no vertex overhangs it (uvs <= 1).
    let node =
        |i: usize, j: usize| DVec2::new(left + (i as f64 * s).min(w), top - (j as f64 * s).min(h));
    let tolerance = harmonic_cage::BOUNDARY_TOLERANCE * cage.diagonal();
    // Every grid node, row by row from the top, and whether it lies in the closed cage.
    let all: Vec<DVec2> = (0..=cells_y)
        .flat_map(|j| (0..=cells_x).map(move |i| (i, j)))
        .map(|(i, j)| node(i, j))
        .collect();
    let outside = |p: DVec2| matches!(cage.locate(p, tolerance), Location::Outside(_));
    let inside: Vec<bool> = all.iter().map(|p| !outside(*p)).collect();
    let index = |i: usize, j: usize| j * (cells_x + 1) + i;
    // The pixels under `[from, to]` (world units along the sprite) of a rect's side starting at
    // pixel `at` and `pixels` long.
    let pixel_span = |from: f64, to: f64, extent: f64, (at, pixels): (u32, u32)| {
        let a = ((from / extent) * pixels as f64)
            .floor()
            .clamp(0.0, pixels as f64) as u32;
        let b = ((to / extent) * pixels as f64)
            .ceil()
            .clamp(0.0, pixels as f64) as u32;
        (at + a, at + b)
    };
    let threshold = (spec.threshold.clamp(0.0, 1.0) * 255.0).round() as u8;
    let mut triangles = Vec::new();
    for j in 0..cells_y {
        for i in 0..cells_x {
            let corners = [
                index(i, j + 1),
                index(i + 1, j + 1),
                index(i + 1, j),
                index(i, j),
            ];
            if !corners.iter().all(|&c| inside[c]) {
                continue;
            }
            let xs = pixel_span(
                i as f64 * s,
                ((i + 1) as f64 * s).min(w),
                w,
                (rect.0, rect.2),
            );
            let ys = pixel_span(
                j as f64 * s,
                ((j + 1) as f64 * s).min(h),
                h,
                (rect.1, rect.3),
            );
            if mask.any_at_least(xs, ys, threshold.max(1)) {
                let [a, b, c, d] = corners.map(|c| c as u32);
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            }
        }
    }
    // Drop the triangles with an edge that leaves a concave cage between two inside corners.
    let crossing: std::collections::HashSet<[u32; 2]> = check_rest(cage, &all, &triangles)
        .into_iter()
        .filter_map(|p| match p {
            Problem::EdgeCrossesCage { edge, .. } => Some(edge),
            _ => None,
        })
        .collect();
    // The containment check finds edges that leave through cage vertices too; the midpoint and
    // centroid tests stay as a second, independent guard for the triangles kept.
    triangles.retain(|t| {
        let [a, b, c] = t.map(|v| all[v as usize]);
        [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]]
            .iter()
            .all(|&[a, b]| !crossing.contains(&[a.min(b), a.max(b)]))
            && ![
                (a + b) / 2.0,
                (b + c) / 2.0,
                (c + a) / 2.0,
                (a + b + c) / 3.0,
            ]
            .into_iter()
            .any(outside)
    });
    if triangles.is_empty() {
        return Err(SpriteError::Empty);
    }
    // Keep only the nodes the triangles use, in grid order.
    let mut remap = vec![u32::MAX; all.len()];
    let mut used: Vec<usize> = triangles.iter().flatten().map(|&v| v as usize).collect();
    used.sort_unstable();
    used.dedup();
    let cut_off = cut_off(cage, mask, rect, threshold.max(1), (left, top), (w, h));
    let mut mesh = SpriteMesh {
        positions: Vec::with_capacity(used.len()),
        triangles,
        uvs: Vec::with_capacity(used.len()),
        cut_off,
    };
    for (new, &old) in used.iter().enumerate() {
        remap[old] = new as u32;
        let p = all[old];
        mesh.positions.push(p.as_vec2());
        // Into the sheet: the rect's share of the image, offset to where the rect starts.
        let u = (rect.0 as f64 + (p.x - left) / w * rect.2 as f64) / mask.width as f64;
        let v = (rect.1 as f64 + (top - p.y) / h * rect.3 as f64) / mask.height as f64;
        mesh.uvs.push([u as f32, v as f32]);
    }
    for t in &mut mesh.triangles {
        *t = t.map(|v| remap[v as usize]);
    }
    Ok(mesh)
}
