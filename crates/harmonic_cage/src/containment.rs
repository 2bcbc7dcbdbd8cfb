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
use crate::geometry::orient;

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

/// The unique edges of a triangle list, each as `[smaller, larger]`, sorted.
pub fn mesh_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges.dedup();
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
        positions,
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
    positions: &[DVec2],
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
        let (p, q) = (positions[edge[0] as usize], positions[edge[1] as usize]);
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
#[derive(Debug, Clone)]
pub struct PoseCheck {
    triangles: Vec<[u32; 3]>,
    /// Sign of each triangle's rest area (-1, 0, 1); degenerate rest triangles are not checked.
    rest_signs: Vec<f64>,
    edges: Vec<[u32; 2]>,
}

impl PoseCheck {
    /// Prepares the checks for a mesh (its rest positions give each triangle's orientation).
    /// Triangles naming missing vertices are reported by [`check_rest`]; here they are dropped.
    pub fn new(rest: &[DVec2], triangles: &[[u32; 3]]) -> Self {
        let triangles: Vec<[u32; 3]> = triangles
            .iter()
            .copied()
            .filter(|t| t.iter().all(|&v| (v as usize) < rest.len()))
            .collect();
        let rest_signs = triangles
            .iter()
            .map(|t| signed_area(rest, t).signum() * f64::from(signed_area(rest, t) != 0.0))
            .collect();
        let edges = mesh_edges(&triangles);
        Self {
            triangles,
            rest_signs,
            edges,
        }
    }

    /// Checks one frame: the posed cage (simple?), the posed mesh (triangles flipped? edges
    /// crossing the posed cage? vertices outside it?). `posed` must have the rest mesh's length.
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
        let positions: Vec<DVec2> = posed.iter().map(|v| v.as_dvec2()).collect();
        if self
            .triangles
            .iter()
            .flatten()
            .any(|&v| v as usize >= positions.len())
        {
            return problems;
        }
        for (t, (tri, rest_sign)) in self.triangles.iter().zip(&self.rest_signs).enumerate() {
            let area = signed_area(&positions, tri);
            if *rest_sign != 0.0 && area * rest_sign <= 0.0 {
                problems.push(Problem::FlippedTriangle { triangle: t as u32 });
            }
        }
        edge_crossings(&cage, &positions, &self.edges, &mut problems);
        problems
    }
}

fn signed_area(positions: &[DVec2], t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    orient(a, b, c)
}
