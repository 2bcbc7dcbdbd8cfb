//! Triangles filling the sprite's region: a constrained Delaunay triangulation (by `spade`) of the
//! sprite's grid nodes inside the region, with the region's edges and the image's border as
//! constraints.
//!
//! Why this shape: a cell of a regular grid that the cage's edge crosses can be neither kept
//! whole (it would leave the cage) nor dropped (its opaque pixels would vanish: hair tips, toes,
//! the art a traced cage hugs). With the region's edges as constraints every triangle is wholly
//! inside or wholly outside it, so the mesh reaches the region's edge everywhere, and its inside
//! stays the regular grid the sprite asks for. Grid nodes closer than [`CLEARANCE`] spacings to
//! the edge are left out and the edge is cut into pieces about a spacing long, so the triangles
//! by the edge are about as large as the grid's and none is a sliver (a sliver would be near
//! flipping in every pose). The image's border is a constraint too, so no triangle overhangs the
//! image (its texture would smear there).

use glam::DVec2;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::region::{contains, inside_row, row_crossings};

/// Grid nodes nearer the region's edge than this many spacings are not meshed.
const CLEARANCE: f64 = 0.3;

/// The sprite's grid: node `(i, j)` at `(left + i s, top - j s)`, the last column and row
/// clamped to the image.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid {
    pub left: f64,
    pub top: f64,
    pub spacing: f64,
    pub width: f64,
    pub height: f64,
    pub cells_x: usize,
    pub cells_y: usize,
}

impl Grid {
    pub fn x(&self, i: usize) -> f64 {
        self.left + (i as f64 * self.spacing).min(self.width)
    }

    pub fn y(&self, j: usize) -> f64 {
        self.top - (j as f64 * self.spacing).min(self.height)
    }

    /// The corners of the part of the image the grid covers (least, greatest).
    fn window(&self) -> (DVec2, DVec2) {
        (
            DVec2::new(self.x(0), self.y(self.cells_y)),
            DVec2::new(self.x(self.cells_x), self.y(0)),
        )
    }
}

/// A constraint that could not be added: the region crosses itself (it was moved in too far for
/// one of the cage's features).
#[derive(Debug)]
pub(super) struct Crossed;

type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// The triangulation of the region (counter-clockwise, simple) within the grid's window: every
/// vertex of the triangulation and the triangles inside both, counter-clockwise.
pub(super) fn triangulate(
    region: &[DVec2],
    grid: &Grid,
) -> Result<(Vec<DVec2>, Vec<[u32; 3]>), Crossed> {
    let mut cdt = Cdt::new();
    let insert = |cdt: &mut Cdt, p: DVec2| cdt.insert(Point2::new(p.x, p.y)).map_err(|_| Crossed);
    let (lo, hi) = grid.window();
    let near = near_the_edge(region, grid);
    // The grid nodes inside, clear of the edge; those on the window's border remembered per side.
    let mut border: [Vec<(f64, DVec2)>; 4] = Default::default();
    let mut crossings = Vec::new();
    for j in 0..=grid.cells_y {
        let y = grid.y(j);
        row_crossings(region, y, &mut crossings);
        for i in 0..=grid.cells_x {
            let p = DVec2::new(grid.x(i), y);
            if near[j * (grid.cells_x + 1) + i] || !inside_row(&crossings, p.x) {
                continue;
            }
            insert(&mut cdt, p)?;
            push_on_border(&mut border, p, lo, hi);
        }
    }
    for corner in [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)] {
        push_on_border(&mut border, corner, lo, hi);
    }
    // The region's edges, cut where they cross the window's border (so the border's pieces
    // and the edges meet only at shared points) and into pieces about a spacing long.
    let n = region.len();
    for k in 0..n {
        let (a, b) = (region[k], region[(k + 1) % n]);
        let mut cuts: Vec<(f64, DVec2)> = border_crossings(a, b, lo, hi);
        for &(_, p) in &cuts {
            push_on_border(&mut border, p, lo, hi);
        }
        push_on_border(&mut border, a, lo, hi);
        cuts.sort_by(|x, y| x.0.total_cmp(&y.0));
        let stops: Vec<DVec2> = std::iter::once(a)
            .chain(cuts.into_iter().map(|(_, p)| p))
            .chain(std::iter::once(b))
            .collect();
        for pair in stops.windows(2) {
            let (p, q) = (pair[0], pair[1]);
            let pieces = (p.distance(q) / grid.spacing).ceil().max(1.0) as usize;
            let mut from = insert(&mut cdt, p)?;
            for m in 1..=pieces {
                let point = if m == pieces {
                    q
                } else {
                    p + (q - p) * (m as f64 / pieces as f64)
                };
                let to = insert(&mut cdt, point)?;
                constrain(&mut cdt, from, to)?;
                from = to;
            }
        }
    }
    // The window's border, a constraint between each two points along it.
    for points in &mut border {
        points.sort_by(|x, y| x.0.total_cmp(&y.0));
        points.dedup_by(|later, kept| later.1 == kept.1);
        for pair in points.windows(2) {
            let from = insert(&mut cdt, pair[0].1)?;
            let to = insert(&mut cdt, pair[1].1)?;
            constrain(&mut cdt, from, to)?;
        }
    }
    let positions: Vec<DVec2> = cdt
        .vertices()
        .map(|v| DVec2::new(v.position().x, v.position().y))
        .collect();
    let mut triangles = Vec::new();
    for face in cdt.inner_faces() {
        let [a, b, c] = face.vertices().map(|v| v.fix().index() as u32);
        let centroid =
            (positions[a as usize] + positions[b as usize] + positions[c as usize]) / 3.0;
        let in_window = centroid.cmpgt(lo).all() && centroid.cmplt(hi).all();
        if in_window && contains(region, centroid, &mut crossings) {
            triangles.push([a, b, c]);
        }
    }
    Ok((positions, triangles))
}

/// Adds the constraint `from -> to`; an existing constraint it would cross means the region
/// crosses itself.
fn constrain(cdt: &mut Cdt, from: FixedVertexHandle, to: FixedVertexHandle) -> Result<(), Crossed> {
    if from == to || !cdt.try_add_constraint(from, to).is_empty() {
        Ok(())
    } else {
        Err(Crossed)
    }
}

/// Records `p` on each side of the window `[lo, hi]` it lies on (exactly), keyed by its place
/// along that side: sides left, right, bottom, top.
fn push_on_border(border: &mut [Vec<(f64, DVec2)>; 4], p: DVec2, lo: DVec2, hi: DVec2) {
    let within = |v: f64, a: f64, b: f64| v >= a && v <= b;
    if within(p.y, lo.y, hi.y) {
        if p.x == lo.x {
            border[0].push((p.y, p));
        }
        if p.x == hi.x {
            border[1].push((p.y, p));
        }
    }
    if within(p.x, lo.x, hi.x) {
        if p.y == lo.y {
            border[2].push((p.x, p));
        }
        if p.y == hi.y {
            border[3].push((p.x, p));
        }
    }
}

/// Where segment `a b` crosses the window's border lines strictly between its ends, within the
/// border's extent: `(t along a b, point)`, the point exactly on its line.
fn border_crossings(a: DVec2, b: DVec2, lo: DVec2, hi: DVec2) -> Vec<(f64, DVec2)> {
    let mut cuts = Vec::new();
    for x in [lo.x, hi.x] {
        if (a.x - x) * (b.x - x) < 0.0 {
            let t = (x - a.x) / (b.x - a.x);
            let y = a.y + t * (b.y - a.y);
            if y >= lo.y && y <= hi.y {
                cuts.push((t, DVec2::new(x, y)));
            }
        }
    }
    for y in [lo.y, hi.y] {
        if (a.y - y) * (b.y - y) < 0.0 {
            let t = (y - a.y) / (b.y - a.y);
            let x = a.x + t * (b.x - a.x);
            if x >= lo.x && x <= hi.x {
                cuts.push((t, DVec2::new(x, y)));
            }
        }
    }
    cuts
}

/// Per grid node (row by row from the top): whether it is nearer the region's edge than
/// [`CLEARANCE`] spacings. Each edge visits only the nodes of its own box, widened by that.
fn near_the_edge(region: &[DVec2], grid: &Grid) -> Vec<bool> {
    let columns = grid.cells_x + 1;
    let mut near = vec![false; columns * (grid.cells_y + 1)];
    let reach = CLEARANCE * grid.spacing;
    let n = region.len();
    let span = |from: f64, to: f64, last: usize| {
        let a = (from / grid.spacing).floor().max(0.0) as usize;
        let b = ((to / grid.spacing).ceil().max(0.0) as usize).min(last);
        a..=b
    };
    for k in 0..n {
        let (a, b) = (region[k], region[(k + 1) % n]);
        let (min, max) = (a.min(b) - reach, a.max(b) + reach);
        let columns_span = span(min.x - grid.left, max.x - grid.left, grid.cells_x);
        let rows_span = span(grid.top - max.y, grid.top - min.y, grid.cells_y);
        for j in rows_span {
            for i in columns_span.clone() {
                let p = DVec2::new(grid.x(i), grid.y(j));
                if segment_distance(p, a, b) < reach {
                    near[j * columns + i] = true;
                }
            }
        }
    }
    near
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    p.distance(a + d * t)
}
