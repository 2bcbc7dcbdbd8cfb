//! Is the mesh inside its cage? At bind time (every rest vertex and every mesh edge) and for every
//! posed frame (flipped triangles, mesh edges crossing the posed cage, a self-intersecting posed
//! cage). Each problem names the indices at fault.
//!
//! An edge between two inside vertices can still leave a concave cage (the prototype's model poked
//! out of the cage like that), so edges are checked against every cage edge, not just vertices.

use glam::{DVec2, Vec2};
use serde::{Deserialize, Serialize};

use crate::cage::{Cage, Location};
use crate::coordinates::BOUNDARY_TOLERANCE;
use crate::error::CageError;
use crate::geometry::{orient, orient_fast, orient_fast_f32};

/// One containment problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Problem {
    /// A mesh vertex lies outside the cage, `distance` from its boundary.
    VertexOutside {
        /// Mesh vertex index.
        vertex: u32,
        /// Distance outside.
        distance: f64,
    },
    /// A mesh edge crosses the cage boundary (it leaves the cage and comes back, or ends outside).
    EdgeCrossesCage {
        /// The mesh edge's two vertex indices (smaller first).
        edge: [u32; 2],
        /// The cage edge it crosses.
        cage_edge: usize,
    },
    /// A mesh triangle's orientation differs from its rest orientation: the pose folded the mesh.
    FlippedTriangle {
        /// Triangle index.
        triangle: u32,
    },
    /// The posed cage intersects itself.
    CageSelfIntersection {
        /// One edge.
        first: usize,
        /// The other edge.
        second: usize,
    },
    /// The posed cage is degenerate in another way (a collapsed edge or no area).
    CageDegenerate {
        /// What is wrong, as the cage validation reports it.
        reason: String,
    },
    /// A triangle names a vertex the mesh does not have.
    BadTriangle {
        /// Triangle index.
        triangle: u32,
        /// The out-of-range vertex index.
        vertex: u32,
    },
}

impl std::fmt::Display for Problem {
    /// One line naming the indices at fault, as tools print it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::VertexOutside { vertex, distance } => {
                write!(f, "vertex {vertex} is outside the cage by {distance:.3e}")
            }
            Problem::EdgeCrossesCage { edge, cage_edge } => {
                write!(
                    f,
                    "edge {}-{} crosses cage edge {cage_edge}",
                    edge[0], edge[1]
                )
            }
            Problem::FlippedTriangle { triangle } => write!(f, "triangle {triangle} is flipped"),
            Problem::CageSelfIntersection { first, second } => {
                write!(f, "the cage intersects itself: edges {first} and {second}")
            }
            Problem::CageDegenerate { reason } => write!(f, "the cage is degenerate: {reason}"),
            Problem::BadTriangle { triangle, vertex } => {
                write!(f, "triangle {triangle} names missing vertex {vertex}")
            }
        }
    }
}

/// The unique edges of a triangle list, each as `[smaller, larger]`, sorted.
pub fn mesh_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges = edges_with_repeats(triangles);
    edges.dedup();
    edges
}

/// Every triangle's three edges as `[smaller, larger]`, sorted, an edge shared by two triangles
/// appearing twice.
fn edges_with_repeats(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges
}

/// Checks a rest mesh against its cage: vertices outside, and edges crossing the boundary.
pub fn check_rest(cage: &Cage, positions: &[DVec2], triangles: &[[u32; 3]]) -> Vec<Problem> {
    let mut problems = bad_triangles(positions.len(), triangles);
    if !problems.is_empty() {
        return problems;
    }
    let tolerance = BOUNDARY_TOLERANCE * cage.diagonal();
    for (vertex, p) in positions.iter().enumerate() {
        if let Location::Outside(at) = cage.locate(*p, tolerance) {
            problems.push(Problem::VertexOutside {
                vertex: vertex as u32,
                distance: at.distance,
            });
        }
    }
    let cage_points: Vec<DVec2> = cage.vertices().to_vec();
    edge_crossings(
        &cage_points,
        |v| positions[v as usize],
        &mesh_edges(triangles),
        &mut problems,
    );
    problems
}

fn bad_triangles(vertex_count: usize, triangles: &[[u32; 3]]) -> Vec<Problem> {
    triangles
        .iter()
        .enumerate()
        .filter_map(|(t, tri)| {
            tri.iter()
                .find(|&&v| v as usize >= vertex_count)
                .map(|&vertex| Problem::BadTriangle {
                    triangle: t as u32,
                    vertex,
                })
        })
        .collect()
}

/// Mesh edges that properly cross a cage edge (touching at an end point, e.g. a mesh vertex on the
/// boundary, is allowed). A bounding-box test rejects most pairs before any predicate runs.
fn edge_crossings(
    cage: &[DVec2],
    position: impl Fn(u32) -> DVec2,
    edges: &[[u32; 2]],
    problems: &mut Vec<Problem>,
) {
    let n = cage.len();
    let boxes: Vec<(DVec2, DVec2)> = (0..n)
        .map(|i| {
            let (a, b) = (cage[i], cage[(i + 1) % n]);
            (a.min(b), a.max(b))
        })
        .collect();
    for edge in edges {
        let (p, q) = (position(edge[0]), position(edge[1]));
        let (lo, hi) = (p.min(q), p.max(q));
        for (i, (clo, chi)) in boxes.iter().enumerate() {
            if hi.x < clo.x || lo.x > chi.x || hi.y < clo.y || lo.y > chi.y {
                continue;
            }
            let (a, b) = (cage[i], cage[(i + 1) % n]);
            let (o1, o2) = (orient(a, b, p), orient(a, b, q));
            let (o3, o4) = (orient(p, q, a), orient(p, q, b));
            if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
                problems.push(Problem::EdgeCrossesCage {
                    edge: *edge,
                    cage_edge: i,
                });
                break;
            }
        }
    }
}

/// Per-frame checks of a posed mesh, with what they need from the rest pose computed once.
///
/// Only the mesh's *boundary* (edges of one triangle, and their vertices) is tested against the
/// posed cage, which makes the check an order of magnitude cheaper than testing every edge. That
/// is enough: when no triangle is flipped the deformation is locally injective, so every point of
/// the posed mesh has winding number one about the posed boundary; a point enclosed by a curve
/// that lies in the (simply connected) cage lies in the cage too. Flipped triangles are reported
/// on their own, so a fold is never missed either.
#[derive(Debug, Clone)]
pub struct PoseCheck {
    /// The rest mesh's vertex count: a posed mesh must have at least as many.
    vertex_count: usize,
    /// The non-degenerate triangles, each listed counter-clockwise in the rest pose (two of its
    /// vertices swapped where the caller's was clockwise), so "flipped" is "not positive".
    oriented: Vec<[u32; 3]>,
    /// Each oriented triangle's index in the caller's list (problems name those).
    indices: Vec<u32>,
    /// Edges of exactly one triangle.
    boundary_edges: Vec<[u32; 2]>,
    /// Their vertices.
    boundary_vertices: Vec<u32>,
}

impl PoseCheck {
    /// Prepares the checks for a mesh (its rest positions give each triangle's orientation).
    /// Triangles naming missing vertices are reported by [`check_rest`]; here they are dropped,
    /// and so are triangles of zero rest area (they have no orientation to keep).
    pub fn new(rest: &[DVec2], triangles: &[[u32; 3]]) -> Self {
        let (kept, triangles): (Vec<u32>, Vec<[u32; 3]>) = triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| t.iter().all(|&v| (v as usize) < rest.len()))
            .map(|(i, t)| (i as u32, *t))
            .unzip();
        let rest_signs: Vec<f64> = triangles
            .iter()
            .map(|t| {
                let area = signed_area(rest, t);
                area.signum() * f64::from(area != 0.0)
            })
            .collect();
        let (indices, oriented) = triangles
            .iter()
            .zip(&rest_signs)
            .zip(&kept)
            .filter(|((_, sign), _)| **sign != 0.0)
            .map(|((&[a, b, c], sign), &i)| (i, if *sign > 0.0 { [a, b, c] } else { [a, c, b] }))
            .unzip();
        let edges = edges_with_repeats(&triangles);
        let manifold = edges.chunk_by(|a, b| a == b).all(|run| run.len() <= 2);
        let boundary_edges = if manifold {
            boundary(&triangles, &rest_signs)
        } else {
            // An edge of three or more triangles: the winding argument does not hold; check all.
            mesh_edges(&triangles)
        };
        let mut boundary_vertices: Vec<u32> = boundary_edges.iter().flatten().copied().collect();
        // Vertices of no triangle are checked on their own.
        let mut used = vec![false; rest.len()];
        triangles
            .iter()
            .flatten()
            .for_each(|&v| used[v as usize] = true);
        boundary_vertices.extend((0..rest.len() as u32).filter(|&v| !used[v as usize]));
        boundary_vertices.sort_unstable();
        boundary_vertices.dedup();
        Self {
            vertex_count: rest.len(),
            oriented,
            indices,
            boundary_edges,
            boundary_vertices,
        }
    }

    /// How many mesh edges the per-frame check tests against the cage (the boundary's).
    pub fn checked_edges(&self) -> usize {
        self.boundary_edges.len()
    }

    /// Checks one frame: the posed cage (simple?), the posed mesh (triangles flipped? edges
    /// crossing the posed cage? vertices outside it?). `posed` must have the rest mesh's length;
    /// a shorter one gets the cage check only.
    pub fn check(&self, cage_pose: &[Vec2], posed: &[Vec2]) -> Vec<Problem> {
        let mut problems = Vec::new();
        let cage: Vec<DVec2> = cage_pose.iter().map(|v| v.as_dvec2()).collect();
        match Cage::new(cage.iter().copied()) {
            Ok(_) => {}
            Err(CageError::SelfIntersection { first, second, .. }) => {
                problems.push(Problem::CageSelfIntersection { first, second })
            }
            Err(e) => problems.push(Problem::CageDegenerate {
                reason: e.to_string(),
            }),
        }
        if posed.len() < self.vertex_count {
            return problems;
        }
        let at = |v: u32| posed[v as usize].as_dvec2();
        // This loop is most of the per-frame cost. The plain `f32` determinant settles almost
        // every triangle; the exact predicate decides the nearly degenerate rest.
        for (tri, index) in self.oriented.iter().zip(&self.indices) {
            let [a, b, c] = tri.map(|v| posed[v as usize]);
            let positive = match orient_fast_f32(a, b, c) {
                Some(det) => det > 0.0,
                None => orient(a.as_dvec2(), b.as_dvec2(), c.as_dvec2()) > 0.0,
            };
            if !positive {
                problems.push(Problem::FlippedTriangle { triangle: *index });
            }
        }
        for &v in &self.boundary_vertices {
            let p = at(v);
            if !inside_polygon(&cage, p) {
                problems.push(Problem::VertexOutside {
                    vertex: v,
                    distance: distance_to_polygon(&cage, p),
                });
            }
        }
        edge_crossings(&cage, at, &self.boundary_edges, &mut problems);
        problems
    }
}

/// The boundary of a mesh: each triangle's directed edges, turned counter-clockwise by its rest
/// orientation, summed per edge; an edge whose sum is not zero is on the boundary. Interior edges
/// cancel even where triangles are wound differently, and a doubled (two-sided or stacked)
/// triangle keeps its edges, since its two copies add rather than cancel.
fn boundary(triangles: &[[u32; 3]], rest_signs: &[f64]) -> Vec<[u32; 2]> {
    let mut directed: Vec<([u32; 2], i32)> = Vec::with_capacity(3 * triangles.len());
    for (t, sign) in triangles.iter().zip(rest_signs) {
        if *sign == 0.0 {
            continue;
        }
        for [a, b] in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
            let along = if a < b { 1 } else { -1 };
            directed.push(([a.min(b), a.max(b)], along * *sign as i32));
        }
    }
    directed.sort_unstable_by_key(|(edge, _)| *edge);
    directed
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|run| run.iter().map(|(_, d)| d).sum::<i32>() != 0)
        .map(|run| run[0].0)
        .collect()
}

/// Even-odd test against a polygon that may not be simple (a posed cage); points on the boundary
/// count as inside. Exact: a crossing of the ray to `+x` is decided by an orientation sign, not by
/// a rounded intersection point, and the boundary is looked at only for points the parity puts
/// outside (most tested points are inside).
fn inside_polygon(polygon: &[DVec2], p: DVec2) -> bool {
    let n = polygon.len();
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
    inside || (0..n).any(|k| on_segment(polygon[k], polygon[(k + 1) % n], p))
}

fn on_segment(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.cmpge(a.min(b)).all() && p.cmple(a.max(b)).all() && orient(a, b, p) == 0.0
}

fn distance_to_polygon(polygon: &[DVec2], p: DVec2) -> f64 {
    (0..polygon.len())
        .map(|k| {
            let (a, b) = (polygon[k], polygon[(k + 1) % polygon.len()]);
            let d = b - a;
            let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            p.distance(a + d * t)
        })
        .fold(f64::INFINITY, f64::min)
}

fn signed_area(positions: &[DVec2], t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    orient(a, b, c)
}
