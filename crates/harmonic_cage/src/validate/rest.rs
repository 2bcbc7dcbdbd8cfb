//! The checks at bind time: triangles naming vertices the mesh lacks, rest vertices outside the
//! cage (with their distance), and mesh edges that leave a concave cage between two inside
//! vertices.

use glam::DVec2;

use super::crossings::edge_crossings;
use super::{Problem, mesh_edges};
use crate::cage::{Cage, Location};
use crate::coordinates::BOUNDARY_TOLERANCE;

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
    edge_crossings(
        cage.vertices(),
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
