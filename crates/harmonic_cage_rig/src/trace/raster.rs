//! The pixel stage of tracing: from the opaque pixels to one solid region a cage can follow.
//! Distances are exact Euclidean (Felzenszwalb and Huttenlocher's two-pass transform), so a
//! gap's width and the margin mean the same in every direction.

use std::collections::VecDeque;

/// A boolean image on the padded working grid, row-major, `y` down.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Bits {
    pub width: usize,
    pub height: usize,
    pub bits: Vec<bool>,
}

impl Bits {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            bits: vec![false; width * height],
        }
    }

    pub fn get(&self, x: usize, y: usize) -> bool {
        self.bits[y * self.width + x]
    }

    pub fn set(&mut self, x: usize, y: usize, on: bool) {
        self.bits[y * self.width + x] = on;
    }

    /// The 4-neighbours of pixel `k` inside the grid.
    fn neighbours(&self, k: usize) -> impl Iterator<Item = usize> + use<> {
        let (w, h) = (self.width, self.height);
        let (x, y) = (k % w, k / w);
        [
            (x > 0).then(|| k - 1),
            (x + 1 < w).then(|| k + 1),
            (y > 0).then(|| k - w),
            (y + 1 < h).then(|| k + w),
        ]
        .into_iter()
        .flatten()
    }
}

/// The squared Euclidean distance from every pixel's centre to the nearest set pixel's centre
/// (`f64::INFINITY` everywhere when none is set).
pub(crate) fn squared_distance(set: &Bits) -> Vec<f64> {
    let (w, h) = (set.width, set.height);
    let mut d: Vec<f64> = set
        .bits
        .iter()
        .map(|&b| if b { 0.0 } else { f64::INFINITY })
        .collect();
    let mut line = Vec::new();
    let mut out = Vec::new();
    for x in 0..w {
        line.clear();
        line.extend((0..h).map(|y| d[y * w + x]));
        transform_1d(&line, &mut out);
        for y in 0..h {
            d[y * w + x] = out[y];
        }
    }
    for y in 0..h {
        line.clear();
        line.extend_from_slice(&d[y * w..(y + 1) * w]);
        transform_1d(&line, &mut out);
        d[y * w..(y + 1) * w].copy_from_slice(&out);
    }
    d
}

/// The lower envelope of the parabolas `(q - p)^2 + f(p)`: one line of the distance transform.
fn transform_1d(f: &[f64], out: &mut Vec<f64>) {
    let n = f.len();
    out.clear();
    out.resize(n, f64::INFINITY);
    let finite: Vec<usize> = (0..n).filter(|&q| f[q].is_finite()).collect();
    if finite.is_empty() {
        return;
    }
    // Parabola roots `v` and the boundaries `z` between them.
    let mut v = vec![finite[0]];
    let mut z = vec![f64::NEG_INFINITY];
    for &q in &finite[1..] {
        loop {
            let p = *v.last().expect("the envelope is never empty");
            let s = ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q - p) as f64);
            if s <= *z.last().expect("one boundary per parabola") && v.len() > 1 {
                v.pop();
                z.pop();
            } else {
                v.push(q);
                z.push(s);
                break;
            }
        }
    }
    let mut k = 0;
    for (q, slot) in out.iter_mut().enumerate() {
        while k + 1 < v.len() && z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        *slot = dq * dq + f[p];
    }
}

/// The pixels within `radius` of a set pixel, from that set's [`squared_distance`].
pub(crate) fn within(distance: &[f64], width: usize, height: usize, radius: f64) -> Bits {
    Bits {
        width,
        height,
        bits: distance.iter().map(|&d| d <= radius * radius).collect(),
    }
}

/// Adds to `region` every pixel the grid's border cannot reach through pixels outside it
/// (4-connected): its holes. Returns how many separate holes were filled.
pub(crate) fn fill_holes(region: &mut Bits) -> usize {
    let (w, h) = (region.width, region.height);
    let mut outside = vec![false; w * h];
    let mut queue = VecDeque::new();
    for x in 0..w {
        for y in [0, h - 1] {
            queue.push_back(y * w + x);
        }
    }
    for y in 0..h {
        for x in [0, w - 1] {
            queue.push_back(y * w + x);
        }
    }
    while let Some(k) = queue.pop_front() {
        if outside[k] || region.bits[k] {
            continue;
        }
        outside[k] = true;
        queue.extend(
            region
                .neighbours(k)
                .filter(|&n| !outside[n] && !region.bits[n]),
        );
    }
    let holes = Bits {
        width: w,
        height: h,
        bits: (0..w * h).map(|k| !outside[k] && !region.bits[k]).collect(),
    };
    let count = components(&holes).1;
    for (k, &hole) in holes.bits.iter().enumerate() {
        if hole {
            region.bits[k] = true;
        }
    }
    count
}

/// Each set pixel's 4-connected component (`usize::MAX` for unset pixels) and their count.
pub(crate) fn components(set: &Bits) -> (Vec<usize>, usize) {
    let mut label = vec![usize::MAX; set.bits.len()];
    let mut count = 0;
    let mut stack = Vec::new();
    for start in 0..set.bits.len() {
        if !set.bits[start] || label[start] != usize::MAX {
            continue;
        }
        label[start] = count;
        stack.push(start);
        while let Some(k) = stack.pop() {
            for n in set.neighbours(k) {
                if set.bits[n] && label[n] == usize::MAX {
                    label[n] = count;
                    stack.push(n);
                }
            }
        }
        count += 1;
    }
    (label, count)
}

/// Joins the components of `region` by 4-connected paths through the pixels outside it, three
/// pixels wide, so one simple cage can enclose pieces that do not touch (a floating hat). One
/// breadth-first pass grows every component at once; where two growths meet and their
/// components are not joined yet, the two paths back to their components are laid (Kruskal's
/// rule on the meeting order: short bridges first). Returns how many bridges were laid.
pub(crate) fn bridge(region: &mut Bits) -> usize {
    let (label, count) = components(region);
    if count <= 1 {
        return 0;
    }
    let n = region.bits.len();
    let mut joined: Vec<usize> = (0..count).collect();
    fn root(joined: &mut [usize], mut a: usize) -> usize {
        while joined[a] != a {
            joined[a] = joined[joined[a]];
            a = joined[a];
        }
        a
    }
    let mut from = vec![usize::MAX; n];
    let mut grown = label.clone();
    let mut queue: VecDeque<usize> = (0..n).filter(|&k| label[k] != usize::MAX).collect();
    for &k in &queue {
        from[k] = k;
    }
    let mut paths: Vec<(usize, usize)> = Vec::new();
    let mut bridges = 0;
    while let Some(k) = queue.pop_front() {
        for next in region.neighbours(k) {
            if grown[next] == usize::MAX {
                grown[next] = grown[k];
                from[next] = k;
                queue.push_back(next);
                continue;
            }
            let (a, b) = (root(&mut joined, grown[k]), root(&mut joined, grown[next]));
            if a != b {
                joined[a] = b;
                paths.push((k, next));
                bridges += 1;
            }
        }
        if bridges + 1 == count {
            break;
        }
    }
    // Lay each path back to both components, widened by a pixel each way.
    for (k, next) in paths {
        for mut p in [k, next] {
            while label[p] == usize::MAX {
                let widened: Vec<usize> = region.neighbours(p).collect();
                region.bits[p] = true;
                for w in widened {
                    region.bits[w] = true;
                }
                p = from[p];
            }
        }
    }
    bridges
}

/// Fills one pixel of every 2 x 2 block whose set pixels touch only at a corner (the outline
/// would touch itself there, and a cage must be simple), until none is left.
pub(crate) fn remove_pinches(region: &mut Bits) {
    let (w, h) = (region.width, region.height);
    loop {
        let mut changed = false;
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                let (a, b, c, d) = (
                    region.get(x, y),
                    region.get(x + 1, y),
                    region.get(x, y + 1),
                    region.get(x + 1, y + 1),
                );
                if a && d && !b && !c {
                    region.set(x + 1, y, true);
                    changed = true;
                } else if b && c && !a && !d {
                    region.set(x, y, true);
                    changed = true;
                }
            }
        }
        if !changed {
            return;
        }
    }
}
