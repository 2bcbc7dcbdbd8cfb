//! Is the mesh inside its cage? At bind time ([`check_rest`]: every rest vertex and every mesh
//! edge) and for every posed frame ([`PoseCheck`]: flipped triangles, mesh edges crossing the
//! posed cage, a self-intersecting posed cage). Each [`Problem`] names the indices at fault.
//!
//! An edge between two inside vertices can still leave a concave cage (the prototype's model poked
//! out of the cage like that), so edges are checked against every cage edge, not just vertices.
//!
//! - [`rest`]: the checks at bind time;
//! - [`pose`]: the per-frame check, which tests only the mesh's boundary against the posed cage;
//! - [`clearance`]: what a clean full check proves about the poses near it, so that
//!   [`PoseCheck::check_moving`] skips the poses that cannot have problems;
//! - [`crossings`]: mesh edges against a polygon, and the polygon predicates both checks use;
//! - [`motion`]: between two poses rather than at one: the first time a straight-line motion makes
//!   the cage non-simple or folds a mesh triangle, found exactly (a clip's keys are interpolated
//!   that way, and a fold between keys can last an instant no sampling lands on).

pub(crate) mod clearance;
pub(crate) mod crossings;
pub(crate) mod motion;
pub(crate) mod pose;
pub(crate) mod rest;

use serde::{Deserialize, Serialize};

pub use clearance::{Clearance, MeshMismatch};
pub use motion::{
    EXTENT_SLACK, FirstFault, MotionError, MotionFault, first_cage_fault, first_triangle_fold,
};
pub use pose::PoseCheck;
pub use rest::check_rest;

/// One containment problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "bevy_reflect", derive(bevy_reflect::Reflect))]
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

/// Where `p` lies against a posed cage (any polygon, simple or not): `None` inside or on its
/// boundary (exactly: the per-frame check's even-odd test), else its distance to the boundary.
/// What a layered character's carried parts are checked against their parent with.
pub fn outside_polygon(polygon: &[glam::DVec2], p: glam::DVec2) -> Option<f64> {
    (!crossings::inside_polygon(polygon, p)).then(|| crossings::distance_to_polygon(polygon, p))
}

/// The unique edges of a triangle list, each as `[smaller, larger]`, sorted.
pub fn mesh_edges(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges = edges_with_repeats(triangles);
    edges.dedup();
    edges
}

/// Every triangle's three edges as `[smaller, larger]`, sorted, an edge shared by two triangles
/// appearing twice.
pub(super) fn edges_with_repeats(triangles: &[[u32; 3]]) -> Vec<[u32; 2]> {
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|t| [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges
}
