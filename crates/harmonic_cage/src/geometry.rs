//! Small exact-sign predicates on points and segments. Signs come from Shewchuk's adaptive
//! predicates (the `robust` crate), so "do these edges touch" never depends on rounding.

use glam::DVec2;

/// Twice the signed area of triangle `a b c`, with an exact sign: positive when `c` lies to the
/// left of `a -> b`.
pub(crate) fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let coord = |p: DVec2| robust::Coord { x: p.x, y: p.y };
    robust::orient2d(coord(a), coord(b), coord(c))
}

/// The orientation determinant of `a b c` in plain `f64` arithmetic, when its sign is certain:
/// `Some(det)` if `|det|` exceeds Shewchuk's forward error bound for this expression (his
/// `ccwerrboundA`), `None` when only the exact predicate can tell. This is the first stage of
/// [`orient`], kept inline so a loop over thousands of triangles vectorises and calls the
/// adaptive predicate only for the nearly degenerate few.
#[inline]
pub(crate) fn orient_fast(a: DVec2, b: DVec2, c: DVec2) -> Option<f64> {
    const EPSILON: f64 = f64::EPSILON / 2.0;
    const BOUND: f64 = (3.0 + 16.0 * EPSILON) * EPSILON;
    let left = (a.x - c.x) * (b.y - c.y);
    let right = (a.y - c.y) * (b.x - c.x);
    let det = left - right;
    let sum = left.abs() + right.abs();
    // Below `1e-290` products may have lost bits to underflow, which the bound does not cover.
    (sum >= 1e-290 && det.abs() > BOUND * sum).then_some(det)
}

/// [`orient_fast`] for `f32` points, in `f32` arithmetic with the same bound for `f32`'s unit
/// round-off (Shewchuk's bound holds for any binary floating point with round-to-nearest). The
/// per-frame flip check runs it on every triangle of every posed mesh.
#[inline]
pub(crate) fn orient_fast_f32(a: glam::Vec2, b: glam::Vec2, c: glam::Vec2) -> Option<f32> {
    let (det, certain) = orient_f32_filtered(a, b, c);
    certain.then_some(det)
}

/// Whether [`orient_fast_f32`] says surely positive for four triangles at once (lane `k` of
/// each corner's x and y vectors is triangle `k`): the same operations lane by lane, and one
/// mask test for all four, without a branch. A NaN anywhere is "not surely".
#[inline(always)]
pub(crate) fn surely_counter_clockwise_x4(a: Lanes, b: Lanes, c: Lanes) -> bool {
    let (det, error, certain) = orient_x4(a, b, c);
    // Certain and positive: `det > error` implies `det > 0`.
    (certain & det.cmpgt(error)).all()
}

/// For four triangles that are all surely counter-clockwise, a measure per lane of how much
/// their edges may change before one could turn clockwise or flat; `None` if any is not surely
/// counter-clockwise.
///
/// For a triangle with `u = a - c`, `v = b - c` and `D = u x v > 0`, if `u` and `v` each change
/// by at most `r`, the determinant stays above `D - r s - r^2` with `s = |u| + |v|`, which is
/// positive while `r < 2 D / (s + sqrt(s^2 + 4 D))`. Since `D <= |u| |v| <= s^2 / 4` and
/// `s^2 <= 2 q` with `q = |u|^2 + |v|^2`, that bound is at least
/// `sqrt 2 / (1 + sqrt 2) * sqrt(D^2 / q)`. Each lane is a lower bound on `D^2 / q` (the
/// determinant less its rounding error, `q` rounded up): one division per four triangles, and no
/// square root; the caller takes the root of the least.
#[inline(always)]
pub(crate) fn fold_room_x4(a: Lanes, b: Lanes, c: Lanes) -> Option<glam::Vec4> {
    let (det, error, certain) = orient_x4(a, b, c);
    if !(certain & det.cmpgt(error)).all() {
        return None;
    }
    let ((ax, ay), (bx, by), (cx, cy)) = (a, b, c);
    let (ux, uy, vx, vy) = (ax - cx, ay - cy, bx - cx, by - cy);
    // The `f32` differences and squares are each within a few units of round-off of the exact
    // ones; 2^-20 covers them.
    let q = (ux * ux + uy * uy + vx * vx + vy * vy) * (1.0 + 1.0 / (1 << 20) as f32);
    // The determinant's rounding error is at most `error` (Shewchuk's bound); twice that is
    // taken off to stay clear of the bound's own rounding. `D / q <= 1/2`, so the product
    // overflows only where `D` itself would.
    let least = det - error * 2.0;
    // Subnormal quotients and products lose the relative precision the margins count on: they
    // count as no room (and so does a negative `least`).
    let normal = |v: glam::Vec4| {
        glam::Vec4::select(
            v.cmpge(glam::Vec4::splat(f32::MIN_POSITIVE)),
            v,
            glam::Vec4::ZERO,
        )
    };
    Some(normal(normal(least / q) * least))
}

/// `sqrt 2 / (1 + sqrt 2)`, rounded down: how far a triangle's two edges from its third corner
/// may each change, per unit of the square root of its [`fold_room_x4`] lane, before it could
/// flip.
pub(crate) const FOLD_ROOM: f64 = 0.585_786_437;

/// One corner of four triangles: its x and y lanes.
pub(crate) type Lanes = (glam::Vec4, glam::Vec4);

/// The orientation determinants of four triangles in `f32` lanes, a bound on each one's
/// rounding error, and which lanes' products are large enough for that bound to hold.
#[inline(always)]
fn orient_x4(
    (ax, ay): Lanes,
    (bx, by): Lanes,
    (cx, cy): Lanes,
) -> (glam::Vec4, glam::Vec4, glam::BVec4A) {
    const EPSILON: f32 = f32::EPSILON / 2.0;
    const BOUND: f32 = (3.0 + 16.0 * EPSILON) * EPSILON;
    let left = (ax - cx) * (by - cy);
    let right = (ay - cy) * (bx - cx);
    let det = left - right;
    let sum = left.abs() + right.abs();
    // Below `1e-30` products may have lost bits to underflow (see `orient_f32_filtered`).
    (det, sum * BOUND, sum.cmpge(glam::Vec4::splat(1e-30)))
}

/// The `f32` determinant and whether its sign is certain.
#[inline(always)]
fn orient_f32_filtered(a: glam::Vec2, b: glam::Vec2, c: glam::Vec2) -> (f32, bool) {
    const EPSILON: f32 = f32::EPSILON / 2.0;
    const BOUND: f32 = (3.0 + 16.0 * EPSILON) * EPSILON;
    let left = (a.x - c.x) * (b.y - c.y);
    let right = (a.y - c.y) * (b.x - c.x);
    let det = left - right;
    let sum = left.abs() + right.abs();
    // Below `1e-30` products may have lost bits to underflow, which the bound does not cover.
    (det, (sum >= 1e-30) & (det.abs() > BOUND * sum))
}

pub(crate) fn within_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn point() -> impl Strategy<Value = DVec2> {
        (-1e3..1e3f64, -1e3..1e3f64).prop_map(|(x, y)| DVec2::new(x, y))
    }

    proptest! {
        /// Whenever the fast determinant answers, its sign is the exact predicate's; on points
        /// placed on a line (up to round-off) it must be allowed to decline.
        #[test]
        fn fast_orientation_never_contradicts_the_exact_one(
            a in point(), b in point(), c in point(), t in -2.0..3.0f64, nudge in -1e-12..1e-12f64,
        ) {
            for c in [c, a + (b - a) * t + DVec2::splat(nudge)] {
                if let Some(det) = orient_fast(a, b, c) {
                    prop_assert_eq!(det.signum(), orient(a, b, c).signum());
                }
            }
        }
    }

    proptest! {
        /// The same for the `f32` filter the per-frame flip check uses, on `f32` points.
        #[test]
        fn fast_f32_orientation_never_contradicts_the_exact_one(
            a in point(), b in point(), c in point(), t in -2.0..3.0f64, scale in -30..30i32,
        ) {
            let s = 2f64.powi(scale);
            let f = |p: DVec2| (p * s).as_vec2();
            for c in [c, a + (b - a) * t] {
                let (a, b, c) = (f(a), f(b), f(c));
                let exact = orient(a.as_dvec2(), b.as_dvec2(), c.as_dvec2());
                if let Some(det) = orient_fast_f32(a, b, c) {
                    prop_assert_eq!(f64::from(det.signum()), exact.signum());
                }
                // The four-lane test, every lane this triangle: "surely" exactly when the
                // filter is certain and positive, and then truly positive.
                let lanes = |p: glam::Vec2| (glam::Vec4::splat(p.x), glam::Vec4::splat(p.y));
                let surely = surely_counter_clockwise_x4(lanes(a), lanes(b), lanes(c));
                prop_assert_eq!(surely, orient_fast_f32(a, b, c).is_some_and(|d| d > 0.0));
                if surely {
                    prop_assert!(exact > 0.0);
                }
            }
        }
    }

    proptest! {
        /// The room [`fold_room_x4`] reports is real: changing both edges from the third corner
        /// by less than `FOLD_ROOM sqrt(room)` each, in any directions, never makes the triangle
        /// clockwise or flat (by the exact predicate), and for a well-shaped triangle the room
        /// is not far below the largest the bound allows.
        #[test]
        fn the_fold_room_of_a_triangle_is_never_too_generous(
            a in point(), b in point(), c in point(), turn in 0.0..6.3f64, other in 0.0..6.3f64,
            scale in -20..20i32, share in 0.5..1.0f64,
        ) {
            let s = 2f64.powi(scale);
            let f = |p: DVec2| (p * s).as_vec2();
            let (a, b, c) = (f(a), f(b), f(c));
            let lanes = |p: glam::Vec2| (glam::Vec4::splat(p.x), glam::Vec4::splat(p.y));
            let room = fold_room_x4(lanes(a), lanes(b), lanes(c));
            // Surely counter-clockwise is exactly when there is a room.
            prop_assert_eq!(room.is_some(), orient_fast_f32(a, b, c).is_some_and(|d| d > 0.0));
            if let Some(room) = room {
                let r = FOLD_ROOM * f64::from(room.x).sqrt() * share;
                let (a, b, c) = (a.as_dvec2(), b.as_dvec2(), c.as_dvec2());
                let (u, v) = (a - c, b - c);
                // The exact largest room of the bound, `2 D / (s + sqrt(s^2 + 4 D))`: the lane
                // gives at least half of it (`FOLD_ROOM s / sqrt q >= 0.58`, less rounding)
                // unless the triangle is so flat that rounding is most of its determinant.
                let (d, s) = (u.perp_dot(v), u.length() + v.length());
                let largest = 2.0 * d / (s + (s * s + 4.0 * d).sqrt());
                if d > 1e-3 * s * s {
                    prop_assert!(r / share >= 0.5 * largest, "room {} of {largest}", r / share);
                }
                // Random changes, and the ones that shrink the determinant fastest to first
                // order: each edge moved across the other, `du x v = -|v|`, `u x dv = -|u|`
                // (for flat triangles this comes within a fifth of the room given).
                let (uh, vh) = (u.normalize(), v.normalize());
                let changes = [
                    (DVec2::from_angle(turn), DVec2::from_angle(other)),
                    (DVec2::new(-vh.y, vh.x), DVec2::new(uh.y, -uh.x)),
                ];
                for (du, dv) in changes {
                    // The changed triangle with `c` kept: corners `c + u + du`, `c + v + dv`, `c`.
                    let det = orient(c + u + du * r, c + v + dv * r, c);
                    prop_assert!(det > 0.0, "room {} r {r} det {det}", room.x);
                }
            }
        }
    }

    #[test]
    fn fast_orientation_declines_collinear_points() {
        let (a, b) = (DVec2::new(0.1, 0.2), DVec2::new(0.7, 0.3));
        let c = a + (b - a) * 3.0;
        assert_eq!(orient_fast(a, b, a), None);
        assert!(orient_fast(a, b, c).is_none() || orient(a, b, c) != 0.0);
        assert_eq!(
            orient_fast(a, b, DVec2::new(0.0, 1.0)).map(f64::signum),
            Some(1.0)
        );
    }
}
