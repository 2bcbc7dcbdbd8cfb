//! Binding a mesh to a cage once, and deforming it for any cage pose.
//!
//! A [`Binding`] holds `f32` weights in blocks of [`BLOCK`] mesh vertices, each block's weights
//! stored cage vertex by cage vertex, so that a deformation streams through them once and
//! computes a block's eight vertices in vector lanes (see [`block_sums`]).
//! [`Binding::deform_into`] is a pure function of the weights and the pose: the same pose gives bit-identical positions whatever poses came before (the
//! prototype deformed the already-deformed model, so its results depended on the order of key
//! presses).

use glam::{DVec2, Vec2, Vec4};
use thiserror::Error;

use crate::cage::Location;
use crate::coordinates::green::GreenCoordinates;
use crate::coordinates::mean_value::MeanValueCoordinates;
use crate::coordinates::{Coordinates, Outside};
use crate::error::LookupError;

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
#[non_exhaustive]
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
    mesh_vertices: usize,
    /// The weights in [`Blocks`] layout.
    weights: Blocks,
    /// The edge-normal terms of Green coordinates, for bindings made with them.
    green: Option<GreenTerms>,
}

/// A binding's deformation written as a linear map of the pose: mesh vertex `v` goes to
/// `sum_i (phi_vi C_i + kappa_vi J C_i)`, `J` a quarter turn (Green coordinates' edge terms;
/// `kappa` is zero for other bindings). Each `phi I + kappa J` scales and turns, so its size is
/// `sqrt(phi^2 + kappa^2)`: that is what bounds how far a pose change moves a vertex.
pub(crate) struct LinearMap {
    /// Cage vertices (the length of each vertex's row).
    pub cage_vertices: usize,
    /// `(phi, kappa)` for each mesh vertex and cage vertex, row by row.
    pub coefficients: Vec<(f64, f64)>,
    /// Per mesh vertex, the sum of the sizes of the terms its `f32` deformation adds, per unit of
    /// the pose's largest coordinate: what its rounding error is proportional to.
    pub magnitude: Vec<f64>,
    /// Terms in each of those sums.
    pub terms: usize,
}

impl LinearMap {
    /// Mesh vertex `v`'s coefficients.
    pub fn row(&self, v: usize) -> &[(f64, f64)] {
        &self.coefficients[v * self.cage_vertices..(v + 1) * self.cage_vertices]
    }
}

/// What Green coordinates add to a binding: one `psi` per mesh vertex and cage edge, and what the
/// posed normals are scaled by.
#[derive(Debug, Clone, PartialEq)]
struct GreenTerms {
    /// The edge weights, in the same layout as the vertex weights.
    psi: Blocks,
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
            mesh_vertices: rest.len(),
            weights: Blocks::from_rows(&weights, n),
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
            mesh_vertices: rest.len(),
            weights: Blocks::from_rows(&weights, n),
            green: Some(GreenTerms {
                psi: Blocks::from_rows(&psi, n),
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
        (cage_vertices > 0 && weights.len().is_multiple_of(cage_vertices)).then(|| Self {
            cage_vertices,
            mesh_vertices: weights.len() / cage_vertices,
            weights: Blocks::from_rows(&weights, cage_vertices),
            green: None,
        })
    }

    /// Number of mesh vertices.
    pub fn mesh_vertices(&self) -> usize {
        self.mesh_vertices
    }

    /// Number of cage vertices.
    pub fn cage_vertices(&self) -> usize {
        self.cage_vertices
    }

    /// The weight table, one row of `cage_vertices` per mesh vertex (a copy: the binding keeps
    /// its weights in deformation order).
    pub fn weights(&self) -> Vec<f32> {
        self.weights.to_rows(self.mesh_vertices, self.cage_vertices)
    }

    /// The weight of cage vertex `cage_vertex` at mesh vertex `vertex`.
    ///
    /// # Panics
    /// If either index is out of range.
    pub fn weight(&self, vertex: usize, cage_vertex: usize) -> f32 {
        assert!(vertex < self.mesh_vertices && cage_vertex < self.cage_vertices);
        self.weights.get(vertex, cage_vertex, self.cage_vertices)
    }

    /// Mesh vertex `v`'s weights (a copy).
    ///
    /// # Panics
    /// If `v` is out of range.
    pub fn row(&self, v: usize) -> Vec<f32> {
        (0..self.cage_vertices).map(|i| self.weight(v, i)).collect()
    }

    /// Splits the binding in two at row `at`, as `Vec::split_off` does: `self` keeps the points
    /// before it, the returned binding holds the rest (each with Green coordinates' edge terms
    /// for its own rows). One bind of a mesh together with a few extra points (a rig's sockets)
    /// solves once for both, and the two deform separately: the mesh into its vertex buffer, the
    /// points into wherever they are needed.
    ///
    /// # Panics
    /// If `at` is past the last row.
    pub fn split_off(&mut self, at: usize) -> Binding {
        assert!(at <= self.mesh_vertices, "split past the binding's rows");
        let n = self.cage_vertices;
        let split = |blocks: &mut Blocks, rows: usize| {
            let mut all = blocks.to_rows(rows, n);
            let tail = all.split_off(at * n);
            *blocks = Blocks::from_rows(&all, n);
            Blocks::from_rows(&tail, n)
        };
        let rows = self.mesh_vertices;
        let weights = split(&mut self.weights, rows);
        let green = self.green.as_mut().map(|green| GreenTerms {
            psi: split(&mut green.psi, rows),
            rest_lengths: green.rest_lengths.clone(),
            counter_clockwise: green.counter_clockwise,
        });
        self.mesh_vertices = at;
        Binding {
            cage_vertices: n,
            mesh_vertices: rows - at,
            weights,
            green,
        }
    }

    /// The deformation as a linear map of the pose, for bounds on how far a change of pose can
    /// move the mesh (see [`LinearMap`]).
    pub(crate) fn linear_map(&self) -> LinearMap {
        let n = self.cage_vertices;
        let mut coefficients = Vec::with_capacity(self.mesh_vertices * n);
        let mut magnitude = Vec::with_capacity(self.mesh_vertices);
        for v in 0..self.mesh_vertices {
            let phi = |i: usize| f64::from(self.weights.get(v, i, n));
            let mut size: f64 = (0..n).map(|i| phi(i).abs()).sum();
            match &self.green {
                None => coefficients.extend((0..n).map(|i| (phi(i), 0.0))),
                Some(green) => {
                    // Edge `j`'s term moves with `C_{j+1} - C_j`, turned a quarter and divided by
                    // its rest length: `C_i` gets `psi_{i-1} / l_{i-1} - psi_i / l_i` of it.
                    let per_length = |j: usize| {
                        f64::from(green.psi.get(v, j, n)) / f64::from(green.rest_lengths[j])
                    };
                    size += (0..n).map(|j| 2.0 * per_length(j).abs()).sum::<f64>();
                    coefficients.extend(
                        (0..n).map(|i| (phi(i), per_length((i + n - 1) % n) - per_length(i))),
                    );
                }
            }
            magnitude.push(size);
        }
        LinearMap {
            cage_vertices: n,
            coefficients,
            magnitude,
            terms: if self.green.is_some() { 2 * n } else { n },
        }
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
        match &self.green {
            None => self.weights.deform(pose, None, out),
            Some(green) => {
                let normals = green.scaled_normals(pose);
                self.weights.deform(pose, Some((&green.psi, &normals)), out);
            }
        }
        Ok(())
    }

    /// [`Binding::deform_into`] spread over threads (rayon), in runs of 4096 vertices. The same
    /// bits as the single-threaded version: each vertex is computed the same way. (Green bindings
    /// run on one thread.)
    pub fn deform_into_parallel(&self, pose: &[Vec2], out: &mut [Vec2]) -> Result<(), DeformError> {
        use rayon::prelude::*;
        if self.green.is_some() {
            return self.deform_into(pose, out);
        }
        self.check(pose, out)?;
        const RUN: usize = 4096;
        let block_len = self.cage_vertices * BLOCK;
        out.par_chunks_mut(RUN)
            .zip(self.weights.0.par_chunks(RUN / BLOCK * block_len))
            .for_each(|(out, weights)| {
                for (block, out) in weights.chunks_exact(block_len).zip(out.chunks_mut(BLOCK)) {
                    write_block(block_sums(block, pose), out);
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
        let rows = self.weights();
        let mut weights = vec![0.0f32; rows.len()];
        let mut order: Vec<usize> = (0..n).collect();
        for (row, out) in rows.chunks_exact(n).zip(weights.chunks_exact_mut(n)) {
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
            mesh_vertices: self.mesh_vertices,
            weights: Blocks::from_rows(&weights, n),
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

/// Mesh vertices per block of a [`Binding`]'s weights.
pub const BLOCK: usize = 8;

/// Weights in blocks of [`BLOCK`] mesh vertices: block `b` holds, for each cage vertex `i` in
/// turn, the weights of vertices `BLOCK * b ..` for `i` (zero past the last vertex). A block's
/// deformation then reads one contiguous run and multiplies whole lanes by one pose coordinate.
#[derive(Debug, Clone, PartialEq)]
struct Blocks(Vec<f32>);

impl Blocks {
    fn from_rows(rows: &[f32], n: usize) -> Self {
        let vertices = rows.len() / n;
        let mut blocks = vec![0.0; vertices.div_ceil(BLOCK) * BLOCK * n];
        for (v, row) in rows.chunks_exact(n).enumerate() {
            for (i, w) in row.iter().enumerate() {
                blocks[Self::index(v, i, n)] = *w;
            }
        }
        Self(blocks)
    }

    fn to_rows(&self, vertices: usize, n: usize) -> Vec<f32> {
        (0..vertices)
            .flat_map(|v| (0..n).map(move |i| self.get(v, i, n)))
            .collect()
    }

    fn index(v: usize, i: usize, n: usize) -> usize {
        (v / BLOCK) * BLOCK * n + i * BLOCK + v % BLOCK
    }

    fn get(&self, v: usize, i: usize, n: usize) -> f32 {
        self.0[Self::index(v, i, n)]
    }

    /// `out = W pose`, plus `Psi normals` for Green coordinates' edge terms.
    fn deform(&self, pose: &[Vec2], normals: Option<(&Blocks, &[Vec2])>, out: &mut [Vec2]) {
        let block_len = pose.len() * BLOCK;
        let blocks = self.0.chunks_exact(block_len).zip(out.chunks_mut(BLOCK));
        match normals {
            None => {
                for (block, out) in blocks {
                    write_block(block_sums(block, pose), out);
                }
            }
            Some((psi, normals)) => {
                for ((block, out), psi) in blocks.zip(psi.0.chunks_exact(block_len)) {
                    let (w, p) = (block_sums(block, pose), block_sums(psi, normals));
                    write_block(std::array::from_fn(|k| w[k] + p[k]), out);
                }
            }
        }
    }
}

/// A block's eight positions as four lane vectors: x of vertices 0-3, x of 4-7, y of 0-3, y of
/// 4-7.
type BlockSums = [Vec4; 4];

/// The weighted sums of one block: for every cage vertex, its weights (two lane vectors) times
/// its posed x and y. This is the innermost loop of every frame. Even and odd cage vertices add
/// into separate sums, so consecutive multiply-adds do not wait on each other.
#[inline]
fn block_sums(block: &[f32], pose: &[Vec2]) -> BlockSums {
    let lanes = |w: &[f32]| (Vec4::from_slice(&w[..4]), Vec4::from_slice(&w[4..BLOCK]));
    let (mut even, mut odd) = ([Vec4::ZERO; 4], [Vec4::ZERO; 4]);
    let pairs = block.chunks_exact(2 * BLOCK).zip(pose.chunks_exact(2));
    for (w, c) in pairs {
        let (w0, w1) = (lanes(&w[..BLOCK]), lanes(&w[BLOCK..]));
        even[0] += w0.0 * c[0].x;
        even[1] += w0.1 * c[0].x;
        even[2] += w0.0 * c[0].y;
        even[3] += w0.1 * c[0].y;
        odd[0] += w1.0 * c[1].x;
        odd[1] += w1.1 * c[1].x;
        odd[2] += w1.0 * c[1].y;
        odd[3] += w1.1 * c[1].y;
    }
    if let Some(c) = pose.last().filter(|_| pose.len() % 2 == 1) {
        let w = lanes(&block[(pose.len() - 1) * BLOCK..]);
        even[0] += w.0 * c.x;
        even[1] += w.1 * c.x;
        even[2] += w.0 * c.y;
        even[3] += w.1 * c.y;
    }
    std::array::from_fn(|k| even[k] + odd[k])
}

/// Writes a block's positions to its (up to eight) output vertices.
#[inline]
fn write_block(sums: BlockSums, out: &mut [Vec2]) {
    let [x0, x1, y0, y1] = sums.map(|v| v.to_array());
    for (k, o) in out.iter_mut().enumerate() {
        *o = if k < 4 {
            Vec2::new(x0[k], y0[k])
        } else {
            Vec2::new(x1[k - 4], y1[k - 4])
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Cage, GreenCoordinates, MeanValueCoordinates, Outside};

    /// The linear map is the deformation: moving the pose by `dC` moves each vertex by
    /// `sum_i (phi_i dC_i + kappa_i J dC_i)`, `J` the quarter turn of the (counter-clockwise)
    /// cage's outward edge normals; and each position is within its magnitude times the pose's
    /// size (what the rounding bound of the per-frame check builds on).
    #[test]
    fn the_linear_map_is_the_deformation() {
        let corners = [[0.0, 0.0], [5.0, -0.5], [6.5, 3.0], [3.0, 5.5], [-0.5, 3.5]];
        let cage = Cage::new(corners.map(DVec2::from)).unwrap();
        let rest: Vec<DVec2> = [[1.0, 1.0], [3.0, 2.0], [5.0, 2.5], [2.0, 4.0], [3.2, 0.4]]
            .map(DVec2::from)
            .to_vec();
        let mean_value = MeanValueCoordinates::new(cage.clone());
        let green = GreenCoordinates::new(cage.clone());
        let bindings = [
            Binding::new(&mean_value, &rest, Outside::Error).unwrap(),
            Binding::new_green(&green, &rest, Outside::Error).unwrap(),
        ];
        let pose: Vec<Vec2> = cage.vertices().iter().map(|v| v.as_vec2()).collect();
        let change: Vec<Vec2> = (0..pose.len())
            .map(|i| Vec2::new((i as f32 * 1.7).sin(), (i as f32 * 0.9).cos()) * 0.3)
            .collect();
        let moved: Vec<Vec2> = pose.iter().zip(&change).map(|(p, d)| *p + *d).collect();
        for binding in &bindings {
            let map = binding.linear_map();
            let (before, after) = (
                binding.deform(&pose).unwrap(),
                binding.deform(&moved).unwrap(),
            );
            let size = moved
                .iter()
                .fold(0.0_f32, |m, p| m.max(p.abs().max_element()));
            for v in 0..rest.len() {
                let predicted =
                    map.row(v)
                        .iter()
                        .zip(&change)
                        .fold(DVec2::ZERO, |sum, (&(phi, kappa), d)| {
                            let d = d.as_dvec2();
                            sum + d * phi + DVec2::new(d.y, -d.x) * kappa
                        });
                let actual = (after[v] - before[v]).as_dvec2();
                assert!(
                    actual.distance(predicted) < 1e-5,
                    "green {}: vertex {v} moved {actual}, the map says {predicted}",
                    binding.is_green()
                );
                let bound = map.magnitude[v] * f64::from(size) * std::f64::consts::SQRT_2;
                assert!(f64::from(after[v].length()) <= bound * (1.0 + 1e-6));
            }
            assert_eq!(map.terms, if binding.is_green() { 10 } else { 5 });
        }
    }
}
