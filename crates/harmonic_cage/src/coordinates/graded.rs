//! Harmonic coordinates on a graded mesh, and their look-up: linear over the triangle holding
//! the point.
//!
//! Linear interpolation between the vertices' values is continuous across the mesh, equals the
//! linear edge interpolation on the boundary (the boundary vertices carry exact boundary values
//! and the triangles' sides follow the edges), and, the values being non-negative partitions of
//! unity, is one too.

use glam::DVec2;

use crate::cage::Cage;
use crate::coordinates::Coordinates;
use crate::coordinates::harmonic::project;
use crate::error::{LookupError, SolveError};
use crate::grid::NONE;
use crate::mesh::{Found, GradedMesh};

/// Harmonic coordinates of a cage, solved on a graded triangle mesh
/// ([`GradedSolver`](crate::GradedSolver)) and interpolated linearly over its triangles.
#[derive(Debug, Clone)]
pub struct GradedCoordinates {
    cage: Cage,
    mesh: GradedMesh,
    /// One row of `n` weights per mesh vertex, by vertex index.
    values: Vec<f64>,
}

impl GradedCoordinates {
    /// The field from a solve's unknowns (`x`: row `ids[v]` for interior vertex `v`), with the
    /// exact boundary values at boundary vertices.
    pub(crate) fn new(
        cage: Cage,
        mesh: GradedMesh,
        ids: &[u32],
        x: &faer::Mat<f64>,
    ) -> Result<Self, SolveError> {
        let n = cage.len();
        let count = mesh.vertex_count() * n;
        let mut values = Vec::new();
        values
            .try_reserve_exact(count)
            .map_err(|e| SolveError::Factorisation(format!("weights: {e}")))?;
        values.resize(count, 0.0);
        for (v, row) in values.chunks_exact_mut(n).enumerate() {
            match mesh.on_boundary(v) {
                Some((edge, t)) => {
                    row[edge] += 1.0 - t;
                    row[(edge + 1) % n] += t;
                }
                None => {
                    let id = ids[v];
                    debug_assert_ne!(id, NONE);
                    for (c, w) in row.iter_mut().enumerate() {
                        *w = x[(id as usize, c)];
                    }
                }
            }
        }
        Ok(Self { cage, mesh, values })
    }

    /// Mesh vertices (boundary and interior).
    pub fn vertex_count_of_mesh(&self) -> usize {
        self.mesh.vertex_count()
    }

    /// Triangles inside the cage.
    pub fn triangle_count(&self) -> usize {
        self.mesh.triangle_count()
    }

    /// The position of mesh vertex `v` and its weights (a copy, projected like every look-up),
    /// for overlays and tests.
    pub fn vertex(&self, v: usize) -> (DVec2, Vec<f64>) {
        let n = self.cage.len();
        let mut row = self.values[v * n..(v + 1) * n].to_vec();
        project(&mut row);
        (self.mesh.position(v), row)
    }

    /// Bytes held: the values and the triangulation.
    pub fn weights_bytes(&self) -> usize {
        self.values.len() * 8 + self.mesh.bytes()
    }
}

impl Coordinates for GradedCoordinates {
    fn cage(&self) -> &Cage {
        &self.cage
    }

    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError> {
        let n = self.cage.len();
        match self.mesh.find(p) {
            Found::Triangle(idx, bary) => {
                out.fill(0.0);
                for (v, f) in idx.into_iter().zip(bary) {
                    if f != 0.0 {
                        for (o, w) in out.iter_mut().zip(&self.values[v * n..(v + 1) * n]) {
                            *o += f * w;
                        }
                    }
                }
            }
            // Strictly inside the cage but in no inside triangle: within rounding of the
            // boundary, where the boundary's own values are the right ones.
            Found::Nowhere => {
                let at = self.cage.closest_boundary_point(p);
                self.cage.boundary_coordinates(&at, out);
            }
        }
        project(out);
        Ok(())
    }
}
