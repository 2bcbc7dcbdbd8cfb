//! Binding a mesh to a cage once, and deforming it for any cage pose.
//!
//! A [`Binding`] holds one row of `f32` weights per mesh vertex, the rows contiguous so that a
//! deformation streams through them once. [`Binding::deform_into`] is a pure function of the weights
//! and the pose: the same pose gives bit-identical positions whatever poses came before (the
//! prototype deformed the already-deformed model, so its results depended on the order of key
//! presses).

use glam::{DVec2, Vec2, Vec4};
use thiserror::Error;

use crate::cage::Location;
use crate::coordinates::{Coordinates, Outside};
use crate::error::LookupError;
use crate::green::GreenCoordinates;
use crate::mean_value::MeanValueCoordinates;

/// Why a mesh could not be bound.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("mesh vertex {vertex}: {source}")]
pub struct BindError {
    /// Index of the mesh vertex at fault.
    pub vertex: usize,
    /// What went wrong there.
    pub source: LookupError,
}

/// Why a pose could not be applied.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DeformError {
    /// The pose has a different vertex count from the cage the mesh was bound to.
    #[error("the pose has {got} vertices, the cage has {expected}")]
    PoseLength {
        /// Cage vertices.
        expected: usize,
        /// Pose vertices given.
        got: usize,
    },
    /// The output slice's length is not the mesh's vertex count.
    #[error("the output has room for {got} vertices, the mesh has {expected}")]
    OutputLength {
        /// Mesh vertices.
        expected: usize,
        /// Output length given.
        got: usize,
    },
}

/// The weights of one mesh bound to one cage.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    cage_vertices: usize,
    /// `mesh_vertices * cage_vertices` weights, one row per mesh vertex.
    weights: Vec<f32>,
    /// The edge-normal terms of Green coordinates, for bindings made with them.
    green: Option<GreenTerms>,
}

/// What Green coordinates add to a binding: one `psi` per mesh vertex and cage edge, and what the
/// posed normals are scaled by.
#[derive(Debug, Clone, PartialEq)]
struct GreenTerms {
    /// `mesh_vertices * cage_vertices` edge weights, one row per mesh vertex.
    psi: Vec<f32>,
    /// Rest length of each cage edge.
    rest_lengths: Vec<f32>,
    /// Orientation of the rest cage (which side of an edge is outside).
    counter_clockwise: bool,
}

impl Binding {
    /// Binds `rest` (mesh vertex positions in the rest pose) to the cage of `coordinates`. Vertices
    /// outside the cage follow `outside`; with [`Outside::Error`] the first one is reported by index.
    pub fn new(
        coordinates: &dyn Coordinates,
        rest: &[DVec2],
        outside: Outside,
    ) -> Result<Self, BindError> {
        let n = coordinates.vertex_count();
        let mut weights = Vec::with_capacity(rest.len() * n);
        let mut row = vec![0.0; n];
        for (vertex, p) in rest.iter().enumerate() {
            coordinates
                .coordinates_at(*p, outside, &mut row)
                .map_err(|source| BindError { vertex, source })?;
            weights.extend(row.iter().map(|w| *w as f32));
        }
        Ok(Self {
            cage_vertices: n,
            weights,
            green: None,
        })
    }

    /// Binds `rest` with Green coordinates (vertex weights `phi` and edge-normal weights `psi`).
    /// Vertices on or outside the cage boundary, where Green coordinates do not reproduce the point,
    /// follow `outside` like other coordinates do and get mean value weights and no normal terms.
    pub fn new_green(
        green: &GreenCoordinates,
        rest: &[DVec2],
        outside: Outside,
    ) -> Result<Self, BindError> {
        let cage = green.cage();
        let n = cage.len();
        let fallback = MeanValueCoordinates::new(cage.clone());
        let tolerance = 1e-6 * cage.diagonal();
        let mut weights = Vec::with_capacity(rest.len() * n);
        let mut psi = Vec::with_capacity(rest.len() * n);
        let mut row = vec![0.0; n];
        for (vertex, p) in rest.iter().enumerate() {
            if cage.locate(*p, tolerance) == Location::Inside {
                let w = green.evaluate(*p);
                weights.extend(w.phi.iter().map(|x| *x as f32));
                psi.extend(w.psi.iter().map(|x| *x as f32));
            } else {
                fallback
                    .coordinates_at(*p, outside, &mut row)
                    .map_err(|source| BindError { vertex, source })?;
                weights.extend(row.iter().map(|x| *x as f32));
                psi.extend(std::iter::repeat_n(0.0, n));
            }
        }
        let rest_lengths = cage.edges().map(|(_, a, b)| a.distance(b) as f32).collect();
        Ok(Self {
            cage_vertices: n,
            weights,
            green: Some(GreenTerms {
                psi,
                rest_lengths,
                counter_clockwise: cage.is_counter_clockwise(),
            }),
        })
    }

    /// Whether this binding has Green coordinates' edge-normal terms.
    pub fn is_green(&self) -> bool {
        self.green.is_some()
    }

    /// Builds a binding from a weight table (`mesh_vertices * cage_vertices`, row-major).
    pub fn from_weights(cage_vertices: usize, weights: Vec<f32>) -> Option<Self> {
        (cage_vertices > 0 && weights.len().is_multiple_of(cage_vertices)).then_some(Self {
            cage_vertices,
            weights,
            green: None,
        })
    }

    /// Number of mesh vertices.
    pub fn mesh_vertices(&self) -> usize {
        self.weights.len() / self.cage_vertices
    }

    /// Number of cage vertices.
    pub fn cage_vertices(&self) -> usize {
        self.cage_vertices
    }

    /// The weight table, one row of `cage_vertices` per mesh vertex.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// Mesh vertex `v`'s weights.
    pub fn row(&self, v: usize) -> &[f32] {
        &self.weights[v * self.cage_vertices..(v + 1) * self.cage_vertices]
    }

    /// Positions of the mesh for a cage pose: `p'_v = sum_i w_vi C'_i`.
    pub fn deform(&self, pose: &[Vec2]) -> Result<Vec<Vec2>, DeformError> {
        let mut out = vec![Vec2::ZERO; self.mesh_vertices()];
        self.deform_into(pose, &mut out)?;
        Ok(out)
    }

    /// [`Binding::deform`] into a caller's buffer (no allocation: for every frame).
    pub fn deform_into(&self, pose: &[Vec2], out: &mut [Vec2]) -> Result<(), DeformError> {
        self.check(pose, out)?;
        let n = self.cage_vertices;
        match &self.green {
            None => {
                for (row, o) in self.weights.chunks_exact(n).zip(out.iter_mut()) {
                    *o = deform_row(row, pose);
                }
            }
            Some(green) => {
                let normals = green.scaled_normals(pose);
                let rows = self.weights.chunks_exact(n).zip(green.psi.chunks_exact(n));
                for ((row, psi), o) in rows.zip(out.iter_mut()) {
                    *o = deform_row(row, pose) + deform_row(psi, &normals);
                }
            }
        }
        Ok(())
    }

    /// [`Binding::deform_into`] spread over threads (rayon), in blocks of 4096 vertices. The same
    /// bits as the single-threaded version: each vertex is computed the same way. (Green bindings
    /// run on one thread.)
    pub fn deform_into_parallel(&self, pose: &[Vec2], out: &mut [Vec2]) -> Result<(), DeformError> {
        use rayon::prelude::*;
        if self.green.is_some() {
            return self.deform_into(pose, out);
        }
        self.check(pose, out)?;
        const BLOCK: usize = 4096;
        let n = self.cage_vertices;
        out.par_chunks_mut(BLOCK)
            .zip(self.weights.par_chunks(BLOCK * n))
            .for_each(|(out, weights)| {
                for (row, o) in weights.chunks_exact(n).zip(out.iter_mut()) {
                    *o = deform_row(row, pose);
                }
            });
        Ok(())
    }

    fn check(&self, pose: &[Vec2], out: &[Vec2]) -> Result<(), DeformError> {
        if pose.len() != self.cage_vertices {
            return Err(DeformError::PoseLength {
                expected: self.cage_vertices,
                got: pose.len(),
            });
        }
        if out.len() != self.mesh_vertices() {
            return Err(DeformError::OutputLength {
                expected: self.mesh_vertices(),
                got: out.len(),
            });
        }
        Ok(())
    }

    /// Keeps only the `k` largest weights of each vertex, renormalised to sum to one (for GPU
    /// skinning with a fixed number of influences; a Green binding keeps its normal terms whole). Returns the truncated binding and the largest
    /// displacement it causes at the given pose (typically the rest cage), the error it costs.
    pub fn truncated(&self, k: usize, pose: &[Vec2]) -> Result<(Binding, f32), DeformError> {
        let n = self.cage_vertices;
        let k = k.max(1);
        if k >= n {
            return Ok((self.clone(), 0.0));
        }
        let mut weights = vec![0.0f32; self.weights.len()];
        let mut order: Vec<usize> = (0..n).collect();
        for (row, out) in self
            .weights
            .chunks_exact(n)
            .zip(weights.chunks_exact_mut(n))
        {
            order.sort_by(|a, b| row[*b].total_cmp(&row[*a]));
            let kept: f32 = order[..k].iter().map(|&i| row[i]).sum();
            for &i in &order[..k] {
                out[i] = if kept > 0.0 {
                    row[i] / kept
                } else {
                    1.0 / k as f32
                };
            }
        }
        let truncated = Binding {
            cage_vertices: n,
            weights,
            green: self.green.clone(),
        };
        let full = self.deform(pose)?;
        let cut = truncated.deform(pose)?;
        let error = full
            .iter()
            .zip(&cut)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f32::max);
        Ok((truncated, error))
    }
}

impl GreenTerms {
    /// The posed cage's outward edge normals, each scaled by its edge's stretch: `|e'| / |e| * n'`,
    /// which is the outward perpendicular of `e'` divided by the rest length.
    fn scaled_normals(&self, pose: &[Vec2]) -> Vec<Vec2> {
        let n = pose.len();
        (0..n)
            .map(|j| {
                let e = pose[(j + 1) % n] - pose[j];
                let outward = if self.counter_clockwise {
                    Vec2::new(e.y, -e.x)
                } else {
                    Vec2::new(-e.y, e.x)
                };
                outward / self.rest_lengths[j]
            })
            .collect()
    }
}

/// One output vertex: the weighted sum of the pose's vertices.
///
/// This is the innermost loop of every frame. A plain running sum is a chain of dependent
/// additions (each waits for the last); two four-lane partial sums (the x and y of two columns
/// per lane pair) let the additions overlap and use the vector unit.
#[inline]
fn deform_row(row: &[f32], pose: &[Vec2]) -> Vec2 {
    let (rows, poses) = (row.chunks_exact(4), pose.chunks_exact(4));
    let (row_rest, pose_rest) = (rows.remainder(), poses.remainder());
    let (mut a, mut b) = (Vec4::ZERO, Vec4::ZERO);
    for (w, c) in rows.zip(poses) {
        a += Vec4::new(w[0], w[0], w[1], w[1]) * Vec4::new(c[0].x, c[0].y, c[1].x, c[1].y);
        b += Vec4::new(w[2], w[2], w[3], w[3]) * Vec4::new(c[2].x, c[2].y, c[3].x, c[3].y);
    }
    let sum = a + b;
    let mut v = Vec2::new(sum.x + sum.z, sum.y + sum.w);
    for (w, c) in row_rest.iter().zip(pose_rest) {
        v += *w * *c;
    }
    v
}
