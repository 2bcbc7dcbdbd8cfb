//! Small exact-sign predicates on points and segments. Signs come from Shewchuk's adaptive
//! predicates (the `robust` crate), so "do these edges touch" never depends on rounding.

use glam::DVec2;

/// Twice the signed area of triangle `a b c`, with an exact sign: positive when `c` lies to the
/// left of `a -> b`.
pub(crate) fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let coord = |p: DVec2| robust::Coord { x: p.x, y: p.y };
    robust::orient2d(coord(a), coord(b), coord(c))
}

fn within_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments `a-b` and `c-d` share at least one point (touching and collinear
/// overlap included). `c == d` tests a point.
pub(crate) fn segments_touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if c == d {
        return o1 == 0.0 && within_box(a, b, c);
    }
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    (o1 == 0.0 && within_box(a, b, c))
        || (o2 == 0.0 && within_box(a, b, d))
        || (o3 == 0.0 && within_box(c, d, a))
        || (o4 == 0.0 && within_box(c, d, b))
}

/// A point shared by two touching segments (for error messages), if the lines are not parallel;
/// for parallel overlapping segments, an end point inside the other segment.
pub(crate) fn segment_intersection(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Option<DVec2> {
    let r = b - a;
    let s = d - c;
    let denom = r.perp_dot(s);
    if denom != 0.0 {
        let t = (c - a).perp_dot(s) / denom;
        return Some(a + r * t.clamp(0.0, 1.0));
    }
    [c, d, a, b]
        .into_iter()
        .find(|&p| within_box(a, b, p) && within_box(c, d, p))
}

/// Clips segment `a-b` to the closed axis-aligned box `[lo, hi]` (Liang-Barsky). Returns the
/// parameters `(t0, t1)` of the part inside, or `None` when the segment misses the box.
pub(crate) fn clip_segment_to_box(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> Option<(f64, f64)> {
    let d = b - a;
    let mut t0 = 0.0_f64;
    let mut t1 = 1.0_f64;
    for (p, q) in [
        (-d.x, a.x - lo.x),
        (d.x, hi.x - a.x),
        (-d.y, a.y - lo.y),
        (d.y, hi.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// Barycentric coordinates of `p` in triangle `a b c` (non-degenerate).
pub(crate) fn barycentric(a: DVec2, b: DVec2, c: DVec2, p: DVec2) -> [f64; 3] {
    let area = orient(a, b, c);
    let la = orient(b, c, p) / area;
    let lb = orient(c, a, p) / area;
    let lc = orient(a, b, p) / area;
    [la, lb, lc]
}
