//! A mesh from a sprite: the opaque part of an image, tessellated on a regular grid and cut to the
//! cage.
//!
//! A grid of the requested spacing covers the image. The mesh fills the cage moved a quarter pixel
//! inwards ([`region`]) within the image: the grid's nodes inside it, its edge cut into pieces of
//! about a spacing, triangulated with that edge as a constraint ([`triangulate`]), so a cell the
//! cage crosses is cut to the cage rather than dropped. A triangle is kept when some pixel under it
//! is opaque. So every opaque pixel whose centre the cage holds (more than a quarter pixel in) is
//! drawn, every vertex is bindable, and every mesh edge stays inside the rest cage, which
//! `harmonic_cage::check_rest` confirms before the mesh is returned.

pub(crate) mod region;
mod triangulate;

use glam::{DVec2, Vec2};
use harmonic_cage::{Cage, check_rest};
use thiserror::Error;
use triangulate::{Grid, triangulate};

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
    /// The cage has a feature so thin that the mesh cannot keep inside it (moved in by less
    /// than `inset` world units, the cage's edges still cross).
    #[error(
        "the cage has a slit or spike too thin to mesh the sprite inside (moved in by {inset:e} \
         units its edges still cross): widen the cage's narrowest part"
    )]
    TooThin {
        /// The last inset tried.
        inset: f64,
    },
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

    /// Raises the alpha at `(x, y)` to `a` where it is lower (pictures united).
    pub(crate) fn raise(&mut self, x: u32, y: u32, a: u8) {
        let at = y as usize * self.width as usize + x as usize;
        self.alpha[at] = self.alpha[at].max(a);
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
    /// The opaque pixels whose centres lie outside the cage or within a quarter pixel of its
    /// edge (the mesh cannot draw them), if any.
    pub cut_off: Option<CutOff>,
}

/// Opaque pixels of a sprite that its cage leaves out: how many, of how many, and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutOff {
    /// Opaque pixels whose centres are outside the rest cage (or within a quarter pixel of its
    /// edge, where the mesh stops).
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

/// The opaque pixels (alpha at least `threshold`) of `rect` whose centres lie outside `region`
/// (what the mesh fills), the rect mapped to `size` world units with its top-left at `corner`: a
/// scanline per pixel row, so the cost is the rows times the region's edges plus one test a
/// pixel.
fn cut_off(
    region: &[DVec2],
    mask: &AlphaMask,
    rect: (u32, u32, u32, u32),
    threshold: u8,
    (left, top): (f64, f64),
    (w, h): (f64, f64),
) -> Option<CutOff> {
    let (mut pixels, mut opaque) = (0, 0);
    let (mut min, mut max) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
    let mut crossings = Vec::new();
    for row in 0..rect.3 {
        let y = top - (row as f64 + 0.5) * h / rect.3 as f64;
        region::row_crossings(region, y, &mut crossings);
        for column in 0..rect.2 {
            if mask.alpha(rect.0 + column, rect.1 + row) < threshold {
                continue;
            }
            opaque += 1;
            let x = left + (column as f64 + 0.5) * w / rect.2 as f64;
            if !region::inside_row(&crossings, x) {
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

/// How far inside the cage a sprite's mesh stays, in grid spacings: a mesh vertex on the cage would
/// fold out of it in a pose that closes a concave corner, and the per-frame check needs room.
pub const SPRITE_INSET: f64 = 0.25;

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
    let grid = Grid {
        left: spec.center.0 as f64 - w / 2.0,
        top: spec.center.1 as f64 + h / 2.0,
        spacing: s,
        width: w,
        height: h,
        cells_x: cells(w),
        cells_y: cells(h),
    };
    let threshold = (spec.threshold.clamp(0.0, 1.0) * 255.0).round() as u8;
    // A cage with a feature thinner than the inset (a slit under a pixel) is moved in less.
    let mut inset = SPRITE_INSET * s;
    for _ in 0..INSET_TRIES {
        let region = region::inset(cage.vertices(), inset);
        if let Some(mesh) = mesh_in(cage, &region, &grid, mask, rect, threshold.max(1))? {
            return Ok(mesh);
        }
        inset /= 8.0;
    }
    Err(SpriteError::TooThin { inset: inset * 8.0 })
}

/// Insets tried, each an eighth of the one before, before a cage is called too thin to mesh in.
const INSET_TRIES: usize = 4;

/// The mesh of the opaque triangles filling `region` within the grid's window, or `None` if the
/// region crosses itself or the cage (it was moved in too far for some feature of the cage).
fn mesh_in(
    cage: &Cage,
    region: &[DVec2],
    grid: &Grid,
    mask: &AlphaMask,
    rect: (u32, u32, u32, u32),
    threshold: u8,
) -> Result<Option<SpriteMesh>, SpriteError> {
    let Ok((all, mut triangles)) = triangulate(region, grid) else {
        return Ok(None);
    };
    let (left, top, w, h) = (grid.left, grid.top, grid.width, grid.height);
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
    // A triangle is kept when a pixel under its box is opaque: every opaque pixel whose centre
    // the region holds is in some triangle, and that triangle's box holds the pixel.
    let f32_point = |v: u32| all[v as usize].as_vec2();
    triangles.retain(|t| {
        let [a, b, c] = t.map(|v| all[v as usize]);
        let (min, max) = (a.min(b).min(c), a.max(b).max(c));
        let xs = pixel_span(min.x - left, max.x - left, w, (rect.0, rect.2));
        let ys = pixel_span(top - max.y, top - min.y, h, (rect.1, rect.3));
        // In `f32`, as the mesh is stored, every triangle keeps an area.
        let [p, q, r] = t.map(f32_point);
        mask.any_at_least(xs, ys, threshold) && (q - p).perp_dot(r - p) > 0.0
    });
    if triangles.is_empty() {
        return Err(SpriteError::Empty);
    }
    // Keep only the vertices the triangles use, in the triangulation's order.
    let mut remap = vec![u32::MAX; all.len()];
    let mut used: Vec<usize> = triangles.iter().flatten().map(|&v| v as usize).collect();
    used.sort_unstable();
    used.dedup();
    let mut mesh = SpriteMesh {
        positions: Vec::with_capacity(used.len()),
        triangles,
        uvs: Vec::with_capacity(used.len()),
        cut_off: cut_off(region, mask, rect, threshold, (left, top), (w, h)),
    };
    for (new, &old) in used.iter().enumerate() {
        remap[old] = new as u32;
        let p = all[old];
        mesh.positions.push(p.as_vec2());
        // Into the sheet: the rect's share of the image, offset to where the rect starts.
        let u = (rect.0 as f64 + (p.x - left) / w * rect.2 as f64) / mask.width as f64;
        let v = (rect.1 as f64 + (top - p.y) / h * rect.3 as f64) / mask.height as f64;
        mesh.uvs
            .push([(u as f32).clamp(0.0, 1.0), (v as f32).clamp(0.0, 1.0)]);
    }
    for t in &mut mesh.triangles {
        *t = t.map(|v| remap[v as usize]);
    }
    // The guard that makes the mesh's containment a fact, not a hope: its `f32` vertices in the
    // closed cage and no edge leaving it (what `check_rest` asks of every rig).
    let rest: Vec<DVec2> = mesh.positions.iter().map(|p| p.as_dvec2()).collect();
    Ok(check_rest(cage, &rest, &mesh.triangles)
        .is_empty()
        .then_some(mesh))
}
