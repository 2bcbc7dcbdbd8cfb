//! The graded mesh's points: along the cage's edges at the local size, and inside from a
//! quadtree whose leaves have the local size.
//!
//! The quadtree's root is the far size times a power of two, so far from the corners its leaves
//! are the grid's cell size (one point per leaf) and the mesh changes with the resolution
//! setting as the grid does; near the corners leaves halve until they are no larger than
//! [`SPLIT`] times the size anywhere in them.

use glam::DVec2;

use super::sizing::Sizing;
use crate::cage::{Cage, point_on_edge};

/// Interior points keep at least this fraction of their leaf's side from the boundary, so no
/// triangle between them and the boundary points is a sliver.
const KEEP: f64 = 0.5;

/// The parameters in `(0, 1)` of the points along the edge from `a` to `b`, spaced at the local
/// size. Walks in from both ends (each step the local size at the end that is finer) and fills
/// the gap between the walks evenly, so a graded corner at either end gets its rings whichever
/// way the edge runs. The points are the same whichever way the edge runs (walked from the
/// lesser end), so a cage and its reverse get the same mesh.
pub(crate) fn edge_points(a: DVec2, b: DVec2, sizing: &Sizing, limit: usize) -> Option<Vec<f64>> {
    if (b.x, b.y) < (a.x, a.y) {
        let mut params = edge_points(b, a, sizing, limit)?;
        params.reverse();
        return Some(params.into_iter().map(|t| 1.0 - t).collect());
    }
    let length = a.distance(b);
    let at = |s: f64| point_on_edge(a, b, s / length);
    let (mut low, mut high) = (Vec::new(), Vec::new());
    let (mut s, mut e) = (0.0, length);
    loop {
        let (hs, he) = (sizing.at(at(s)), sizing.at(at(e)));
        if e - s <= 1.5 * hs.max(he) {
            let gap = e - s;
            let extra = (gap / (0.5 * (hs + he))).round().max(1.0) as usize - 1;
            let mut params: Vec<f64> = low;
            params.extend((1..=extra).map(|k| s + gap * k as f64 / (extra + 1) as f64));
            params.extend(high.into_iter().rev());
            return Some(params.into_iter().map(|s| s / length).collect());
        }
        if hs <= he {
            s += hs;
            low.push(s);
        } else {
            e -= he;
            high.push(e);
        }
        if low.len() + high.len() > limit {
            return None;
        }
    }
}

/// A leaf is split while its side is more than this many times the smallest size anywhere in
/// it, so leaves end between 0.85 and 1.7 times that size (the size is a lower bound over the
/// leaf, so splitting down to it makes most leaves finer than asked for). It trades points for
/// error: at 128 cells on the seed human cage, 1.4 gave 19 900 unknowns and a largest error of
/// 5.8e-4, 1.7 14 000 and 8.0e-4, 2.0 10 400 and 1.0e-3 (`docs/design.md`, *The graded
/// mesh*); 1.7 keeps both example cages under 1e-3 in about 50 ms.
const SPLIT: f64 = 1.7;

/// The interior points: one per quadtree leaf that is inside the cage and at least [`KEEP`] of
/// its side from the boundary, at its centre or, in every other row, half a side along (and
/// nudged, see [`nudge`]). `None` past `limit` points.
pub(crate) fn interior_points<E>(
    cage: &Cage,
    sizing: &Sizing,
    limit: usize,
    check: &dyn Fn() -> Result<(), E>,
) -> Result<Option<Vec<DVec2>>, E> {
    let (lo, hi) = cage.bounds();
    let far = sizing.far();
    let extent = (hi - lo).max_element() + 2.0 * far;
    let mut side = far;
    while side < extent {
        side *= 2.0;
    }
    let mut points = Vec::new();
    let mut stack = vec![Cell {
        centre: (lo + hi) * 0.5,
        side,
        known: None,
    }];
    let mut visited = 0usize;
    while let Some(Cell {
        centre,
        side,
        known,
    }) = stack.pop()
    {
        visited += 1;
        if visited.is_multiple_of(4096) {
            check()?;
        }
        // Every leaf with a point had a parent and three siblings; leaves without one lie along
        // the boundary, as many as its points. Past this, something is wrong with the sizes.
        if visited > 8 * limit + 64 {
            return Ok(None);
        }
        let radius = side * std::f64::consts::FRAC_1_SQRT_2;
        // Inside, and at least this far from the boundary: the parent's distance less the way
        // from its centre to this one, when that is enough for every test below; else measured.
        let (inside, clearance) = match known {
            Some(clear) if clear >= radius.max(KEEP * side) => (true, clear),
            _ => (
                cage.parity_inside(centre),
                cage.closest_boundary_point(centre).distance,
            ),
        };
        if !inside && clearance > radius {
            continue;
        }
        if side > SPLIT * sizing.least_within(centre, radius) {
            let quarter = side * 0.25;
            let moved = quarter * std::f64::consts::SQRT_2;
            let known = (inside && clearance > moved).then_some(clearance - moved);
            for (dx, dy) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
                stack.push(Cell {
                    centre: centre + DVec2::new(dx, dy) * quarter,
                    side: side * 0.5,
                    known,
                });
            }
        } else if inside && clearance >= KEEP * side {
            // Every other row of equal leaves moves half a side along: triangles of sides 1,
            // 1.1 and 1.1 leaves rather than the right triangles of a square lattice, whose
            // longer sides make a larger interpolation error for the same points (measured
            // 10 to 20 % less error at 128 cells on the seed human cage and the character).
            let odd = (centre.y / side).floor().rem_euclid(2.0) == 1.0;
            let point = if odd {
                centre + DVec2::new(0.5 * side, 0.0)
            } else {
                centre
            };
            // (The moved point is half a side from the centre: clear of the boundary for sure
            // when the centre is clear by that much more.)
            let clear = |p: DVec2| {
                clearance >= (KEEP + 0.5) * side
                    || (cage.parity_inside(p)
                        && cage.closest_boundary_point(p).distance >= KEEP * side)
            };
            if !odd || clear(point) {
                points.push(point + nudge(centre, side));
            }
            if points.len() > limit {
                return Ok(None);
            }
        }
    }
    Ok(Some(points))
}

/// A quadtree cell waiting to be visited.
struct Cell {
    centre: DVec2,
    side: f64,
    /// A lower bound on the distance from the centre to the boundary, for a cell known inside.
    known: Option<f64>,
}

/// A small displacement of a leaf's centre, a fixed function of where the leaf is: the centres
/// of equal leaves form a square lattice, whose every four neighbours lie on one circle, and
/// that tie sends every Delaunay test there to exact arithmetic (and leaves the choice of
/// diagonal to rounding). A thousandth of the side breaks the ties and moves no angle by more
/// than a fraction of a degree.
fn nudge(centre: DVec2, side: f64) -> DVec2 {
    let cell = (centre / side).floor();
    let mut h = (cell.x as i64 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (cell.y as i64 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    let unit = |bits: u64| (bits & 0xFFFF) as f64 / 65535.0 - 0.5;
    DVec2::new(unit(h), unit(h >> 16)) * (2e-3 * side)
}
