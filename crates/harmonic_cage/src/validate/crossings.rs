//! Mesh edges against a polygon (the rest cage or a posed one), and the exact polygon predicates
//! both the bind-time and the per-frame checks use.

use glam::{DVec2, Vec2};

use super::Problem;
use crate::geometry::{orient, orient_fast, within_box};

/// Mesh edges that leave the cage: an edge crossing a cage edge properly, or one that only touches
/// the boundary (at a cage vertex on it, an end point on a cage edge, along a cage edge) and is
/// outside between two of those contacts. Touching alone is allowed: a mesh vertex on the
/// boundary, an edge along a cage edge. Returns whether any edge touched the boundary.
///
/// Bounding boxes reject most pairs before any predicate runs: first the box of each run of
/// [`EDGE_GROUP`] consecutive mesh edges against every cage edge's (eight cage edges at a time),
/// then each edge of the run against the cage edges that survived. Runs of nearby edges (the
/// per-frame check orders its edges so) make the first test reject nearly everything.
pub(super) fn edge_crossings(
    cage: &[DVec2],
    position: impl Fn(u32) -> DVec2,
    edges: &[[u32; 2]],
    problems: &mut Vec<Problem>,
) -> bool {
    let n = cage.len();
    let boxes = EdgeBoxes::new(cage);
    let mut touched_any = false;
    let mut found: Vec<([u32; 2], usize)> = Vec::new();
    let mut ends = Vec::with_capacity(EDGE_GROUP);
    for group in edges.chunks(EDGE_GROUP) {
        ends.clear();
        ends.extend(group.iter().map(|e| (position(e[0]), position(e[1]))));
        let (lo, hi) = ends.iter().fold(
            (DVec2::INFINITY, DVec2::NEG_INFINITY),
            |(lo, hi), &(p, q)| (lo.min(p).min(q), hi.max(p).max(q)),
        );
        boxes.for_each_overlapping(lo, hi, |i| {
            let (a, b) = (cage[i], cage[(i + 1) % n]);
            let (clo, chi) = (a.min(b), a.max(b));
            for (edge, &(p, q)) in group.iter().zip(&ends) {
                if p.max(q).cmplt(clo).any() || p.min(q).cmpgt(chi).any() {
                    continue;
                }
                let (o1, o2) = (orient(a, b, p), orient(a, b, q));
                let (o3, o4) = (orient(p, q, a), orient(p, q, b));
                let crossed = o1 * o2 < 0.0 && o3 * o4 < 0.0;
                let touched = !crossed && (o1 == 0.0 || o2 == 0.0 || o3 == 0.0 || o4 == 0.0);
                touched_any |= touched;
                if crossed || (touched && outside_between_contacts(cage, p, q)) {
                    found.push((*edge, i));
                }
            }
        });
    }
    // One problem per mesh edge, naming the first cage edge it leaves by, in edge order.
    found.sort_unstable();
    found.dedup_by_key(|(edge, _)| *edge);
    problems.extend(
        found
            .into_iter()
            .map(|(edge, cage_edge)| Problem::EdgeCrossesCage { edge, cage_edge }),
    );
    touched_any
}

/// Mesh edges per run in [`edge_crossings`]' first bounding-box test.
pub(super) const EDGE_GROUP: usize = 8;

/// Whether segment `p q`, which crosses no edge of `polygon` properly, is outside it anywhere
/// between two of its contacts with the boundary. Those contacts are polygon vertices on the
/// segment and the segment's end points where they lie on the boundary, so they cut it into
/// stretches that are each on the boundary (along one edge), wholly inside or wholly outside; a
/// stretch's midpoint tells which (for `f32` points, as every posed mesh has, that midpoint is
/// exact in `f64`, so it lies on the segment; for `f64` rest points it is within round-off of
/// it). A stretch from an end point off the boundary is on that end point's side: the vertex
/// tests' business.
fn outside_between_contacts(polygon: &[DVec2], p: DVec2, q: DVec2) -> bool {
    let n = polygon.len();
    let edge = |k: usize| (polygon[k], polygon[(k + 1) % n]);
    let along_x = (q.x - p.x).abs() >= (q.y - p.y).abs();
    let key = |v: &DVec2| if along_x { v.x } else { v.y };
    // Points on the segment, each with whether it is a contact.
    let mut cuts: Vec<(DVec2, bool)> = polygon
        .iter()
        .filter(|&&v| within_box(p, q, v) && orient(p, q, v) == 0.0)
        .map(|&v| (v, true))
        .chain([(p, on_boundary(polygon, p)), (q, on_boundary(polygon, q))])
        .collect();
    cuts.sort_by(|a, b| key(&a.0).total_cmp(&key(&b.0)).then(b.1.cmp(&a.1)));
    cuts.dedup_by(|later, kept| later.0 == kept.0);
    let on_one_edge = |c: DVec2, d: DVec2| {
        (0..n).any(|k| {
            let (a, b) = edge(k);
            on_segment(a, b, c) && on_segment(a, b, d)
        })
    };
    cuts.windows(2).any(|w| {
        let ((c, c_on), (d, d_on)) = (w[0], w[1]);
        c_on && d_on && !on_one_edge(c, d) && !inside_polygon(polygon, (c + d) * 0.5)
    })
}

/// A polygon's edges' bounding boxes in `f32` (rounded outwards, so no overlap is missed), in
/// blocks of [`BOX_LANES`] so that testing one segment against all of them runs in vector lanes.
pub(super) struct EdgeBoxes {
    blocks: Vec<BoxBlock>,
    /// The polygon's edge count: lanes past it are never reported (an infinite query box would
    /// overlap even their empty boxes).
    len: usize,
}

const BOX_LANES: usize = 8;

/// Lanes past the polygon's last edge hold an empty box (`lo = +inf`, `hi = -inf`).
#[derive(Clone, Copy)]
struct BoxBlock {
    lo_x: [f32; BOX_LANES],
    lo_y: [f32; BOX_LANES],
    hi_x: [f32; BOX_LANES],
    hi_y: [f32; BOX_LANES],
}

impl EdgeBoxes {
    pub(super) fn new(polygon: &[DVec2]) -> Self {
        let n = polygon.len();
        let empty = BoxBlock {
            lo_x: [f32::INFINITY; BOX_LANES],
            lo_y: [f32::INFINITY; BOX_LANES],
            hi_x: [f32::NEG_INFINITY; BOX_LANES],
            hi_y: [f32::NEG_INFINITY; BOX_LANES],
        };
        let mut blocks = vec![empty; n.div_ceil(BOX_LANES)];
        for i in 0..n {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            let (lo, hi) = outward_box(a, b);
            let block = &mut blocks[i / BOX_LANES];
            let k = i % BOX_LANES;
            (block.lo_x[k], block.lo_y[k]) = (lo.x, lo.y);
            (block.hi_x[k], block.hi_y[k]) = (hi.x, hi.y);
        }
        Self { blocks, len: n }
    }

    /// Calls `f` with each edge (in index order) whose box overlaps the box `lo`-`hi`.
    pub(super) fn for_each_overlapping(&self, lo: DVec2, hi: DVec2, mut f: impl FnMut(usize)) {
        let (lo, hi) = outward_box(lo, hi);
        for (b, block) in self.blocks.iter().enumerate() {
            let mut mask = 0u32;
            for k in 0..BOX_LANES {
                let overlaps = (hi.x >= block.lo_x[k])
                    & (lo.x <= block.hi_x[k])
                    & (hi.y >= block.lo_y[k])
                    & (lo.y <= block.hi_y[k]);
                mask |= u32::from(overlaps) << k;
            }
            let lanes = self.len.saturating_sub(b * BOX_LANES).min(BOX_LANES);
            mask &= (1u32 << lanes) - 1;
            while mask != 0 {
                f(b * BOX_LANES + mask.trailing_zeros() as usize);
                mask &= mask - 1;
            }
        }
    }
}

/// The bounding box of `a b` in `f32`, its corners rounded outwards.
fn outward_box(a: DVec2, b: DVec2) -> (Vec2, Vec2) {
    let down = |v: f64| {
        let f = v as f32;
        if f64::from(f) > v { f.next_down() } else { f }
    };
    let up = |v: f64| {
        let f = v as f32;
        if f64::from(f) < v { f.next_up() } else { f }
    };
    let (lo, hi) = (a.min(b), a.max(b));
    (
        Vec2::new(down(lo.x), down(lo.y)),
        Vec2::new(up(hi.x), up(hi.y)),
    )
}

/// Even-odd test against a polygon that may not be simple (a posed cage); points on the boundary
/// count as inside. Exact: a crossing of the ray to `+x` is decided by an orientation sign, not by
/// a rounded intersection point, and the boundary is looked at only for points the parity puts
/// outside (most tested points are inside).
pub(super) fn inside_polygon(polygon: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    // Edges as (previous vertex, vertex) pairs: no `% n` per edge, which in this per-frame test
    // cost more than the test itself.
    let Some(mut a) = polygon.last().copied() else {
        return false;
    };
    for &b in polygon {
        let a = std::mem::replace(&mut a, b);
        if (a.y > p.y) != (b.y > p.y) {
            let side = orient_fast(a, b, p).unwrap_or_else(|| orient(a, b, p));
            // Upward edges cross the ray when `p` is to their left, downward ones to their right.
            if (side > 0.0) == (b.y > a.y) {
                inside = !inside;
            }
        }
    }
    inside || on_boundary(polygon, p)
}

/// Whether `p` lies on an edge of `polygon` (exactly).
pub(super) fn on_boundary(polygon: &[DVec2], p: DVec2) -> bool {
    let n = polygon.len();
    (0..n).any(|k| on_segment(polygon[k], polygon[(k + 1) % n], p))
}

fn on_segment(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.cmpge(a.min(b)).all() && p.cmple(a.max(b)).all() && orient(a, b, p) == 0.0
}

pub(super) fn distance_to_polygon(polygon: &[DVec2], p: DVec2) -> f64 {
    (0..polygon.len())
        .map(|k| point_segment_distance(p, polygon[k], polygon[(k + 1) % polygon.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// The distance from `p` to the segment `a b` (a point when `a == b`).
pub(super) fn point_segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    p.distance(a + d * t)
}
