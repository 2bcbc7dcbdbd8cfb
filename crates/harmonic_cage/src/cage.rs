//! The cage: a validated simple polygon, and the geometric queries every stage needs
//! (inside test, closest boundary point, the linear boundary values of the coordinates).

use glam::{DVec2, Vec2};
use serde::{Deserialize, Serialize};

use crate::error::CageError;
use crate::geometry::{orient, segments_touch};

mod contact;
mod sweep;

/// A point on the cage boundary, given by the edge it lies on and the parameter along that edge.
///
/// Edge `edge` runs from vertex `edge` (at `t = 0`) to vertex `(edge + 1) % n` (at `t = 1`). On the
/// boundary the coordinates are the linear interpolation along the edge: `1 - t` for the start vertex,
/// `t` for the end vertex and `0` elsewhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryPoint {
    /// Edge index.
    pub edge: usize,
    /// Parameter along the edge, in `[0, 1]`.
    pub t: f64,
    /// The point itself.
    pub point: DVec2,
    /// Distance from the query point to `point`.
    pub distance: f64,
}

/// Where a point lies relative to the cage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Location {
    /// Strictly inside.
    Inside,
    /// On the boundary, within the tolerance asked for.
    OnBoundary(BoundaryPoint),
    /// Outside, with the closest boundary point.
    Outside(BoundaryPoint),
}

/// A simple polygon that encloses the character.
///
/// Vertices are kept in the caller's order and orientation: column `i` of every weight table belongs
/// to vertex `i` as given. Construction checks everything the solvers rely on, so a `Cage` value is
/// always usable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<[f64; 2]>", into = "Vec<[f64; 2]>")]
pub struct Cage {
    vertices: Vec<DVec2>,
    signed_area: f64,
}

impl TryFrom<Vec<[f64; 2]>> for Cage {
    type Error = CageError;
    fn try_from(points: Vec<[f64; 2]>) -> Result<Self, CageError> {
        Cage::new(points.into_iter().map(DVec2::from))
    }
}

impl From<Cage> for Vec<[f64; 2]> {
    fn from(cage: Cage) -> Self {
        cage.vertices.iter().map(|v| v.to_array()).collect()
    }
}

impl Cage {
    /// Validates a polygon and makes it a cage.
    ///
    /// Refuses fewer than 3 vertices, non-finite coordinates, repeated consecutive vertices, zero
    /// area and self-intersection, naming the vertex or the two edges at fault.
    ///
    /// The self-intersection test is exact (touching, collinear overlap, a vertex on another edge
    /// and a repeated vertex all count) and takes `O(n log n)` time: a 200 000-vertex cage is
    /// accepted or refused in a fraction of a second. Up to 64 vertices it is the all-pairs test,
    /// the faster one at that size.
    pub fn new(points: impl IntoIterator<Item = DVec2>) -> Result<Self, CageError> {
        let vertices: Vec<DVec2> = points.into_iter().collect();
        let n = vertices.len();
        if n < 3 {
            return Err(CageError::TooFewVertices { count: n });
        }
        if let Some((vertex, v)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CageError::NonFinite {
                vertex,
                x: v.x,
                y: v.y,
            });
        }
        for vertex in 0..n {
            let next = (vertex + 1) % n;
            if vertices[vertex] == vertices[next] {
                let v = vertices[vertex];
                return Err(CageError::RepeatedVertex {
                    vertex,
                    next,
                    x: v.x,
                    y: v.y,
                });
            }
        }
        let signed_area = signed_area(&vertices);
        let (min, max) = bounds(&vertices);
        let extent = (max - min).max_element();
        let degenerate = signed_area.abs() <= 1e-12 * extent * extent;
        // A polygon on one line is reported as having no area; any other degenerate one (a bow tie
        // whose lobes cancel) as the self-intersection it is.
        if degenerate && all_collinear(&vertices) {
            return Err(CageError::ZeroArea { area: signed_area });
        }
        check_simple(&vertices)?;
        if degenerate {
            return Err(CageError::ZeroArea { area: signed_area });
        }
        Ok(Self {
            vertices,
            signed_area,
        })
    }

    /// The same as [`Cage::new`], from single-precision points (Bevy's `Vec2`).
    pub fn from_vec2(points: &[Vec2]) -> Result<Self, CageError> {
        Self::new(points.iter().map(|p| p.as_dvec2()))
    }

    /// The vertices, in the caller's order.
    pub fn vertices(&self) -> &[DVec2] {
        &self.vertices
    }

    /// Number of vertices (and of edges).
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Always false: a cage has at least three vertices. Present for API symmetry with `len`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// End points of edge `i` (from vertex `i` to vertex `(i + 1) % n`).
    pub fn edge(&self, i: usize) -> (DVec2, DVec2) {
        let n = self.vertices.len();
        (self.vertices[i], self.vertices[(i + 1) % n])
    }

    /// Iterates over `(edge index, start, end)`.
    pub fn edges(&self) -> impl Iterator<Item = (usize, DVec2, DVec2)> + '_ {
        (0..self.len()).map(|i| {
            let (a, b) = self.edge(i);
            (i, a, b)
        })
    }

    /// Signed area: positive for counter-clockwise vertex order.
    pub fn signed_area(&self) -> f64 {
        self.signed_area
    }

    /// Whether the vertices run counter-clockwise (y up).
    pub fn is_counter_clockwise(&self) -> bool {
        self.signed_area > 0.0
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        bounds(&self.vertices)
    }

    /// Length of the bounding box's diagonal: the natural length scale of the cage.
    pub fn diagonal(&self) -> f64 {
        let (min, max) = self.bounds();
        (max - min).length()
    }

    /// Whether `p` is inside the closed cage (boundary included, up to rounding).
    pub fn contains(&self, p: DVec2) -> bool {
        !matches!(self.locate(p, 0.0), Location::Outside(_))
    }

    /// Crossing-number parity test: true when `p` is inside. Points exactly on the boundary may go
    /// either way; use [`Cage::locate`] when that matters.
    pub fn parity_inside(&self, p: DVec2) -> bool {
        let mut inside = false;
        for (_, a, b) in self.edges() {
            if (a.y > p.y) != (b.y > p.y) {
                let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// The boundary point closest to `p`.
    pub fn closest_boundary_point(&self, p: DVec2) -> BoundaryPoint {
        let mut best = BoundaryPoint {
            edge: 0,
            t: 0.0,
            point: self.vertices[0],
            distance: f64::INFINITY,
        };
        for (edge, a, b) in self.edges() {
            let (t, point) = closest_on_segment(p, a, b);
            let distance = p.distance(point);
            if distance < best.distance {
                best = BoundaryPoint {
                    edge,
                    t,
                    point,
                    distance,
                };
            }
        }
        best
    }

    /// Classifies `p`: on the boundary if it is within `tolerance` of it, else inside or outside.
    pub fn locate(&self, p: DVec2, tolerance: f64) -> Location {
        let closest = self.closest_boundary_point(p);
        if closest.distance <= tolerance || self.on_edge_exactly(p, closest.edge) {
            Location::OnBoundary(closest)
        } else if self.parity_inside(p) {
            Location::Inside
        } else {
            Location::Outside(closest)
        }
    }

    fn on_edge_exactly(&self, p: DVec2, edge: usize) -> bool {
        let (a, b) = self.edge(edge);
        orient(a, b, p) == 0.0 && segments_touch(a, b, p, p)
    }

    /// Writes the boundary coordinates of a boundary point into `out` (length `n`): linear along the
    /// edge, zero elsewhere.
    pub fn boundary_coordinates(&self, at: &BoundaryPoint, out: &mut [f64]) {
        out.fill(0.0);
        let n = self.len();
        let (start, end) = (at.edge, (at.edge + 1) % n);
        out[start] += 1.0 - at.t;
        out[end] += at.t;
    }
}

/// The point of segment `a`-`b` closest to `p`, with its parameter along the segment.
pub(crate) fn closest_on_segment(p: DVec2, a: DVec2, b: DVec2) -> (f64, DVec2) {
    let d = b - a;
    let t = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    (t, point_on_edge(a, b, t))
}

/// The point at parameter `t` on segment `a`-`b`, exact at both ends.
pub(crate) fn point_on_edge(a: DVec2, b: DVec2, t: f64) -> DVec2 {
    if t <= 0.0 {
        a
    } else if t >= 1.0 {
        b
    } else {
        a + (b - a) * t
    }
}

fn signed_area(vertices: &[DVec2]) -> f64 {
    let n = vertices.len();
    // Shoelace formula about the first vertex, which keeps rounding small for cages far from 0.
    let o = vertices[0];
    let mut twice = 0.0;
    for i in 0..n {
        let a = vertices[i] - o;
        let b = vertices[(i + 1) % n] - o;
        twice += a.perp_dot(b);
    }
    0.5 * twice
}

fn all_collinear(vertices: &[DVec2]) -> bool {
    let a = vertices[0];
    let far = vertices
        .iter()
        .copied()
        .max_by(|p, q| p.distance_squared(a).total_cmp(&q.distance_squared(a)))
        .unwrap_or(a);
    vertices.iter().all(|&p| orient(a, far, p) == 0.0)
}

fn bounds(vertices: &[DVec2]) -> (DVec2, DVec2) {
    vertices.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    )
}

/// Cages with up to this many vertices are checked pair by pair, larger ones by the sweep.
///
/// [`Cage::new`] runs on every posed cage every frame, and game cages have a few dozen vertices.
/// There the all-pairs search (no allocation, mostly one bounding-box test per pair) is the
/// faster: timed through `Cage::new` in a release build on circles, spiky stars and slanted
/// combs (where most bounding boxes overlap), it is 1.1 to 4 times as fast as the sweep up to 64
/// vertices; the sweep (sorting, an ordered set) is the faster from about 70 vertices on the
/// slanted combs, 100 on circles and 120 on the stars. `harmonic-cage bench` times both sides of
/// the switch (*Cage validation*).
const ALL_PAIRS_UP_TO: usize = 64;

/// Checks that no two edges meet except consecutive ones at their shared vertex (nor fold back
/// along each other), naming two edges that do: pair by pair for small cages, by a sweep line in
/// `O(n log n)` for large ones. Both are exact and refuse the same polygons.
fn check_simple(vertices: &[DVec2]) -> Result<(), CageError> {
    let found = if vertices.len() <= ALL_PAIRS_UP_TO {
        contact::all_pairs(vertices)
    } else {
        sweep::first_contact(vertices)
    };
    match found {
        Some(contact) => Err(contact.error(vertices.len())),
        None => Ok(()),
    }
}
