//! The region a sprite's mesh fills: the cage moved inwards by a fraction of a pixel.
//!
//! Why not the cage itself: a mesh vertex on a cage edge stays on the posed edge only up to `f32`
//! rounding, so the exact per-frame containment check would find it a hair outside, and a mesh
//! touching its cage leaves the check no clearance to skip still poses with. A quarter of a pixel
//! inside, nothing visible is lost and every posed mesh keeps a margin.

use glam::DVec2;

/// `polygon` (a simple cage, either orientation) with every edge moved `distance` inwards
/// (outwards for a negative distance), each vertex where its two moved edges meet, in the same
/// order. The result is simple when `distance` is small beside the polygon's features; the
/// caller checks what it builds from it.
pub(crate) fn inset(polygon: &[DVec2], distance: f64) -> Vec<DVec2> {
    let n = polygon.len();
    let area: f64 = (0..n)
        .map(|k| polygon[k].perp_dot(polygon[(k + 1) % n]))
        .sum();
    // Inwards is left of each edge on a counter-clockwise polygon, right on a clockwise one.
    let inwards = if area >= 0.0 { 1.0 } else { -1.0 };
    // The inward unit normal of edge `k` (from vertex `k` to `k + 1`).
    let normal = |k: usize| {
        let d = polygon[(k + 1) % n] - polygon[k];
        d.perp().normalize_or_zero() * inwards
    };
    (0..n)
        .map(|k| {
            let (before, after) = (normal((k + n - 1) % n), normal(k));
            // The miter: the offset `m` with `m . before = m . after = 1`. Two edges folding back
            // on each other have no miter; step along the later edge's normal.
            let join = 1.0 + before.dot(after);
            let miter = if join > 1e-6 {
                (before + after) / join
            } else {
                after
            };
            polygon[k] + miter * distance
        })
        .collect()
}

/// The x coordinates, sorted, where `polygon`'s edges cross the horizontal line at `y` (an edge
/// counts when its ends are on different sides, a vertex exactly on the line on the upper side):
/// between the first and second, third and fourth, ... the line is inside.
pub(super) fn row_crossings(polygon: &[DVec2], y: f64, crossings: &mut Vec<f64>) {
    crossings.clear();
    let n = polygon.len();
    for k in 0..n {
        let (a, b) = (polygon[k], polygon[(k + 1) % n]);
        if (a.y > y) != (b.y > y) {
            crossings.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
        }
    }
    crossings.sort_by(f64::total_cmp);
}

/// Whether `x` is inside by the crossings [`row_crossings`] found on its row.
pub(super) fn inside_row(crossings: &[f64], x: f64) -> bool {
    crossings.partition_point(|&c| c < x) % 2 == 1
}

/// Whether `p` is inside `polygon` (even-odd).
pub(super) fn contains(polygon: &[DVec2], p: DVec2, scratch: &mut Vec<f64>) -> bool {
    row_crossings(polygon, p.y, scratch);
    inside_row(scratch, p.x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_moves_in_on_every_side_in_either_orientation() {
        let square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]].map(DVec2::from);
        let reversed: Vec<DVec2> = square.iter().rev().copied().collect();
        for polygon in [square.to_vec(), reversed] {
            let inner = inset(&polygon, 0.5);
            let outer = inset(&inner, -0.5);
            for (o, p) in outer.iter().zip(&polygon) {
                assert!(o.distance(*p) < 1e-12, "{outer:?}");
            }
            let mut expected = [[0.5, 0.5], [3.5, 0.5], [3.5, 3.5], [0.5, 3.5]].map(DVec2::from);
            let mut got = inner.clone();
            let key = |p: &DVec2| (p.x + 10.0 * p.y) as i64;
            got.sort_by_key(key);
            expected.sort_by_key(key);
            for (g, e) in got.iter().zip(&expected) {
                assert!(g.distance(*e) < 1e-12, "{inner:?}");
            }
        }
    }

    #[test]
    fn a_notch_keeps_its_width_less_twice_the_distance() {
        // A U: the notch between the legs is 2 wide.
        let u = [
            [0.0, 0.0],
            [3.0, 0.0],
            [3.0, 4.0],
            [5.0, 4.0],
            [5.0, 0.0],
            [8.0, 0.0],
            [8.0, 8.0],
            [0.0, 8.0],
        ]
        .map(DVec2::from);
        let inner = inset(&u, 0.25);
        assert!(inner[1].distance(DVec2::new(2.75, 0.25)) < 1e-12);
        assert!(inner[2].distance(DVec2::new(2.75, 4.25)) < 1e-12);
        assert!(inner[3].distance(DVec2::new(5.25, 4.25)) < 1e-12);
        let mut scratch = Vec::new();
        assert!(!contains(&inner, DVec2::new(4.0, 2.0), &mut scratch));
        assert!(contains(&inner, DVec2::new(1.0, 2.0), &mut scratch));
        assert!(!contains(&inner, DVec2::new(0.1, 2.0), &mut scratch));
    }
}
