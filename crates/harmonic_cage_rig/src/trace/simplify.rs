//! From a region's pixel outline to a cage of a few vertices: the outline (a staircase along
//! pixel edges), then vertices removed one at a time, the one whose removal changes the least
//! area first, while the polygon stays simple, never cuts an opaque pixel and never covers a
//! pixel far from the region (so a gap between two legs stays a notch).

use std::collections::BinaryHeap;

use glam::DVec2;

use super::raster::Bits;

/// The outline of a single 4-connected region with no holes and no pinches, as the corners
/// where it turns, in pixel-corner coordinates (`y` down), clockwise on screen.
pub(crate) fn outline(region: &Bits) -> Vec<DVec2> {
    let (w, h) = (region.width, region.height);
    let corner = |x: usize, y: usize| y * (w + 1) + x;
    let mut next = vec![u32::MAX; (w + 1) * (h + 1)];
    let mut start = None;
    let on = |x: isize, y: isize| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && region.get(x as usize, y as usize)
    };
    for y in 0..h {
        for x in 0..w {
            if !region.get(x, y) {
                continue;
            }
            let (xi, yi) = (x as isize, y as isize);
            // Each pixel's sides facing outside, clockwise on screen around the pixel.
            let sides = [
                (!on(xi, yi - 1), corner(x, y), corner(x + 1, y)),
                (!on(xi + 1, yi), corner(x + 1, y), corner(x + 1, y + 1)),
                (!on(xi, yi + 1), corner(x + 1, y + 1), corner(x, y + 1)),
                (!on(xi - 1, yi), corner(x, y + 1), corner(x, y)),
            ];
            for (outside, from, to) in sides {
                if outside {
                    next[from] = to as u32;
                    start.get_or_insert(from);
                }
            }
        }
    }
    let Some(start) = start else {
        return Vec::new();
    };
    let point = |c: usize| DVec2::new((c % (w + 1)) as f64, (c / (w + 1)) as f64);
    let mut loop_points = vec![point(start)];
    let mut c = next[start] as usize;
    while c != start {
        loop_points.push(point(c));
        c = next[c] as usize;
    }
    // Keep the corners where the outline turns.
    let n = loop_points.len();
    (0..n)
        .filter(|&i| {
            let (a, b, c) = (
                loop_points[(i + n - 1) % n],
                loop_points[i],
                loop_points[(i + 1) % n],
            );
            (b - a).perp_dot(c - b) != 0.0
        })
        .map(|i| loop_points[i])
        .collect()
}

/// Per-row prefix counts of a pixel set: how many set pixels a row's span holds, in O(1).
pub(crate) struct RowCounts {
    width: usize,
    height: usize,
    prefix: Vec<u32>,
}

impl RowCounts {
    pub fn new(set: &Bits) -> Self {
        let w = set.width;
        let mut prefix = vec![0; (w + 1) * set.height];
        for y in 0..set.height {
            for x in 0..w {
                prefix[y * (w + 1) + x + 1] = prefix[y * (w + 1) + x] + set.get(x, y) as u32;
            }
        }
        Self {
            width: w,
            height: set.height,
            prefix,
        }
    }

    /// Whether any set pixel's square meets the triangle (touching counts: the test errs on the
    /// side of keeping a vertex).
    fn meets_triangle(&self, t: [DVec2; 3]) -> bool {
        let y_min = t.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
        let y_max = t.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
        let first = (y_min.floor().max(0.0)) as usize;
        let last = (y_max.ceil().min(self.height as f64)) as usize;
        for row in first..last {
            let Some((x0, x1)) = strip_span(t, row as f64, row as f64 + 1.0) else {
                continue;
            };
            let a = x0.floor().clamp(0.0, self.width as f64) as usize;
            let b = (x1.ceil().clamp(0.0, self.width as f64) as usize).max(a);
            let base = row * (self.width + 1);
            // Pixels a..b meet the span; include the one a touches on its left edge too.
            let a = a.saturating_sub(usize::from(x0 == x0.floor() && a > 0));
            if self.prefix[base + b] > self.prefix[base + a] {
                return true;
            }
        }
        false
    }
}

/// The x extent of the triangle's part within the strip `y0 <= y <= y1`, if it has one.
fn strip_span(t: [DVec2; 3], y0: f64, y1: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut take = |x: f64| {
        lo = lo.min(x);
        hi = hi.max(x);
    };
    for i in 0..3 {
        let (a, b) = (t[i], t[(i + 1) % 3]);
        if (y0..=y1).contains(&a.y) {
            take(a.x);
        }
        // Where the edge crosses each of the strip's lines.
        for y in [y0, y1] {
            if (a.y - y) * (b.y - y) < 0.0 {
                take(a.x + (b.x - a.x) * (y - a.y) / (b.y - a.y));
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Whether segments `ab` and `cd` share a point.
fn segments_meet(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let orient = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let on = |p: DVec2, q: DVec2, r: DVec2| {
        r.x >= p.x.min(q.x) && r.x <= p.x.max(q.x) && r.y >= p.y.min(q.y) && r.y <= p.y.max(q.y)
    };
    let (d1, d2, d3, d4) = (
        orient(c, d, a),
        orient(c, d, b),
        orient(a, b, c),
        orient(a, b, d),
    );
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

/// A candidate removal: the vertex, the area it changes, and the version of its neighbourhood
/// it was priced at (a stale entry is skipped).
#[derive(PartialEq)]
struct Candidate {
    area: f64,
    vertex: usize,
    version: u32,
}

impl Eq for Candidate {}

impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // The smallest area first.
        other
            .area
            .total_cmp(&self.area)
            .then(other.vertex.cmp(&self.vertex))
    }
}

impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// Removes vertices of the clockwise (on screen) `outline` until at most `target` are left or
/// none can go, and past `target` while a removal changes at most `fine` square pixels (the
/// margin's staircase is not a shape worth a vertex): a vertex goes when the segment joining
/// its neighbours crosses no other edge, the corner it cuts meets no pixel of `keep`, and the
/// area it adds meets no pixel of `avoid`.
pub(crate) fn simplify(
    points: &mut Vec<DVec2>,
    target: usize,
    fine: f64,
    keep: &RowCounts,
    avoid: &RowCounts,
) {
    let n = points.len();
    if n <= 4 {
        return;
    }
    let mut prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
    let mut next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
    let mut alive = vec![true; n];
    let mut version = vec![0u32; n];
    let mut count = n;
    let area = |p: &[DVec2], a: usize, b: usize, c: usize| (p[b] - p[a]).perp_dot(p[c] - p[b]);
    let mut heap: BinaryHeap<Candidate> = (0..n)
        .map(|v| Candidate {
            area: area(points, prev[v], v, next[v]).abs(),
            vertex: v,
            version: 0,
        })
        .collect();
    while count > 4 {
        let Some(Candidate {
            vertex: v,
            version: seen,
            area: changed,
        }) = heap.pop()
        else {
            break;
        };
        if count <= target && changed > fine {
            break;
        }
        if !alive[v] || seen != version[v] {
            continue;
        }
        let (a, c) = (prev[v], next[v]);
        let (pa, pv, pc) = (points[a], points[v], points[c]);
        let turn = (pv - pa).perp_dot(pc - pv);
        // Clockwise on screen with y down is a positive turn at a convex corner.
        let legal = if turn > 0.0 {
            !keep.meets_triangle([pa, pv, pc])
        } else if turn < 0.0 {
            !avoid.meets_triangle([pa, pv, pc])
        } else {
            true
        } && {
            // The new edge crosses no edge but the two it replaces and their neighbours at
            // the shared ends.
            let mut e = next[c];
            let mut clear = true;
            while e != a {
                let f = next[e];
                let touches_end = f == a || e == c;
                if !touches_end && segments_meet(pa, pc, points[e], points[f]) {
                    clear = false;
                    break;
                }
                e = f;
            }
            clear
                && !segments_meet(pa, pc, points[prev[a]], points[prev[a]])
                && !segments_meet(pa, pc, points[next[c]], points[next[c]])
        };
        if !legal {
            // Priced again when a neighbour changes.
            continue;
        }
        alive[v] = false;
        next[a] = c;
        prev[c] = a;
        count -= 1;
        for u in [a, c] {
            version[u] += 1;
            heap.push(Candidate {
                area: area(points, prev[u], u, next[u]).abs(),
                vertex: u,
                version: version[u],
            });
        }
    }
    let start = (0..n).find(|&i| alive[i]).expect("three vertices are kept");
    let mut out = vec![points[start]];
    let mut i = next[start];
    while i != start {
        out.push(points[i]);
        i = next[i];
    }
    *points = out;
}
