//! What the plugin tells a game: containment problems and failed bindings, as Bevy messages naming
//! the rig entity and the indices at fault.

use bevy::prelude::*;
use harmonic_cage::Problem;

/// When a problem was found.
#[derive(Reflect, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProblemStage {
    /// When the mesh was bound to the rest cage.
    Bind,
    /// While posed.
    Pose,
}

/// A containment problem, with its indices.
#[derive(Reflect, Debug, Clone, PartialEq)]
pub enum ProblemKind {
    /// A mesh vertex outside the cage.
    VertexOutside {
        /// Mesh vertex index.
        vertex: u32,
        /// Distance outside.
        distance: f64,
    },
    /// A mesh edge crossing the cage boundary.
    EdgeCrossesCage {
        /// Mesh vertex indices of the edge.
        edge: [u32; 2],
        /// The cage edge crossed.
        cage_edge: usize,
    },
    /// A triangle folded over by the pose.
    FlippedTriangle {
        /// Triangle index.
        triangle: u32,
    },
    /// The posed cage crosses itself.
    CageSelfIntersection {
        /// One edge.
        first: usize,
        /// The other.
        second: usize,
    },
    /// The posed cage is degenerate otherwise.
    CageDegenerate {
        /// Why.
        reason: String,
    },
    /// A triangle names a vertex the mesh lacks.
    BadTriangle {
        /// Triangle index.
        triangle: u32,
        /// Missing vertex.
        vertex: u32,
    },
}

impl From<&Problem> for ProblemKind {
    fn from(problem: &Problem) -> Self {
        match problem.clone() {
            Problem::VertexOutside { vertex, distance } => Self::VertexOutside { vertex, distance },
            Problem::EdgeCrossesCage { edge, cage_edge } => {
                Self::EdgeCrossesCage { edge, cage_edge }
            }
            Problem::FlippedTriangle { triangle } => Self::FlippedTriangle { triangle },
            Problem::CageSelfIntersection { first, second } => {
                Self::CageSelfIntersection { first, second }
            }
            Problem::CageDegenerate { reason } => Self::CageDegenerate { reason },
            Problem::BadTriangle { triangle, vertex } => Self::BadTriangle { triangle, vertex },
        }
    }
}

/// A rig's mesh is not (or no longer) inside its cage.
#[derive(Message, Reflect, Debug, Clone, PartialEq)]
pub struct CageProblem {
    /// The rig entity.
    pub entity: Entity,
    /// At bind time or while posed.
    pub stage: ProblemStage,
    /// What, with indices.
    pub kind: ProblemKind,
}

/// A rig could not be bound (bad cage file, failed solve). The mesh keeps its last good shape.
#[derive(Message, Reflect, Debug, Clone, PartialEq)]
pub struct RigFailed {
    /// The rig entity.
    pub entity: Entity,
    /// Why, naming the file and the index at fault where there is one.
    pub error: String,
}
