//! Harmonic coordinates on a grid, and their continuous look-up at any point of the cage.
//!
//! # Look-up
//! - A *full* cell (four valued corners, and the cage boundary meets the closed cell only at its
//!   corners or along whole sides) interpolates its corners bilinearly.
//! - Any other cell is *cut*: the cell square is triangulated with the pieces of cage edges inside it
//!   as constraints (a constrained Delaunay triangulation, by `spade`), every triangle inside the cage
//!   interpolates linearly between its corners' values: solved values at grid nodes, exact boundary
//!   values (linear along the edge, `e_i` at cage vertex `i`) at crossings and cage vertices.
//!
//! Both pieces agree along every cell side (linear between the same points), so the look-up is
//! continuous across the whole cage, equals the linear edge interpolation on the boundary, and, as
//! a convex combination of non-negative partitions of unity, is itself non-negative and sums to one.
//! It reproduces linear functions wherever the grid values do.

use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::cage::{Cage, point_on_edge};
use crate::coordinates::Coordinates;
use crate::coordinates::table::WeightTable;
use crate::error::{LookupError, SolveError};
use crate::geometry::{barycentric, clip_segment_to_box};
use crate::grid::Grid;
use crate::grid::labels::{Label, Labels, SNAP};

use crate::grid::NONE;

/// Harmonic coordinates of a cage, sampled on a grid and interpolated continuously.
#[derive(Debug, Clone)]
pub struct HarmonicCoordinates {
    cage: Cage,
    labels: Labels,
    /// Per node: its row in `weights`, or `NONE` for exterior nodes.
    slots: Vec<u32>,
    /// One row of `n` weights per valued node (interior nodes first, then boundary nodes).
    weights: WeightTable,
}

impl HarmonicCoordinates {
    /// Builds the field from a solver's unknowns (`x`: one row per unknown, one column per vertex)
    /// and fills boundary nodes with their exact boundary values.
    pub(crate) fn from_solution(
        cage: Cage,
        labels: Labels,
        ids: &[u32],
        x: &faer::Mat<f64>,
    ) -> Result<Self, SolveError> {
        let rows = Self::table_rows(&labels, x.nrows());
        let mut table = WeightTable::zeros(rows, (0..cage.len()).collect())?;
        table.fill_from_columns(x);
        Ok(Self::from_table(cage, labels, ids, table, x.nrows()))
    }

    /// The rows of the weights table for `unknowns` solved nodes: one per unknown and one per
    /// boundary node, and at least one past the unknowns (see [`crate::coordinates::table`]). A solver that
    /// writes its rows straight into a table of this size never copies it.
    pub(crate) fn table_rows(labels: &Labels, unknowns: usize) -> usize {
        let boundary_nodes = labels
            .nodes()
            .iter()
            .filter(|l| **l == Label::Boundary)
            .count();
        unknowns + boundary_nodes.max(1)
    }

    /// Builds the field from a table of [`HarmonicCoordinates::table_rows`] rows whose first
    /// `unknowns` rows are solved (row `ids[node]` holds that node's weights), filling the
    /// boundary nodes' rows with their exact boundary values.
    pub(crate) fn from_table(
        cage: Cage,
        labels: Labels,
        ids: &[u32],
        mut weights: WeightTable,
        unknowns: usize,
    ) -> Self {
        let grid = *labels.grid();
        let mut slots = ids.to_vec();
        let mut next = unknowns;
        let mut values = vec![0.0; cage.len()];
        for (k, label) in labels.nodes().iter().enumerate() {
            if *label == Label::Boundary {
                let p = grid.node_position(k % grid.nodes_x(), k / grid.nodes_x());
                let at = cage.closest_boundary_point(p);
                cage.boundary_coordinates(&at, &mut values);
                weights.set_row(next, &values);
                slots[k] = next as u32;
                next += 1;
            }
        }
        Self {
            cage,
            labels,
            slots,
            weights,
        }
    }

    /// The grid the coordinates were solved on.
    pub fn grid(&self) -> &Grid {
        self.labels.grid()
    }

    /// The node and cell labels (for overlays).
    pub fn labels(&self) -> &Labels {
        &self.labels
    }

    /// The weights at node `(i, j)` (a copy, in vertex order, projected like every look-up: see
    /// `project`), or `None` outside the cage.
    pub fn node_weights(&self, i: usize, j: usize) -> Option<Vec<f64>> {
        self.slot(i, j).map(|slot| {
            let mut out = vec![0.0; self.cage.len()];
            self.weights.row(slot, &mut out);
            project(&mut out);
            out
        })
    }

    /// The row of node `(i, j)` in the table, or `None` outside the cage.
    fn slot(&self, i: usize, j: usize) -> Option<usize> {
        let slot = self.slots[self.grid().node_index(i, j)];
        (slot != NONE).then_some(slot as usize)
    }

    /// Bytes held by the weights table.
    pub fn weights_bytes(&self) -> usize {
        self.weights.bytes()
    }

    /// Values at a cell corner: solved or boundary values, or, for a corner outside the cage (which
    /// an inside triangle can only touch through rounding), its closest boundary point's values.
    fn corner_values(&self, i: usize, j: usize, out: &mut [f64]) {
        match self.slot(i, j) {
            Some(slot) => self.weights.row(slot, out),
            None => {
                let p = self.grid().node_position(i, j);
                let at = self.cage.closest_boundary_point(p);
                self.cage.boundary_coordinates(&at, out);
            }
        }
    }

    /// Whether cell `(i, j)` can be interpolated bilinearly (see the module docs).
    fn is_full(&self, i: usize, j: usize, lo: DVec2, hi: DVec2) -> bool {
        let corners = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)];
        if corners.iter().any(|&(a, b)| self.slot(a, b).is_none()) {
            return false;
        }
        let snap = SNAP * self.grid().spacing;
        let at_corner = |p: DVec2| {
            [lo, DVec2::new(hi.x, lo.y), DVec2::new(lo.x, hi.y), hi]
                .iter()
                .any(|c| c.distance(p) <= snap)
        };
        self.cage
            .edges()
            .all(|(_, a, b)| match clip_segment_to_box(a, b, lo, hi) {
                None => true,
                Some((t0, t1)) => {
                    at_corner(point_on_edge(a, b, t0)) && at_corner(point_on_edge(a, b, t1))
                }
            })
    }

    fn bilinear(&self, i: usize, j: usize, u: DVec2, out: &mut [f64]) {
        let u = u.clamp(DVec2::ZERO, DVec2::ONE);
        let corners = [
            ((i, j), (1.0 - u.x) * (1.0 - u.y)),
            ((i + 1, j), u.x * (1.0 - u.y)),
            ((i, j + 1), (1.0 - u.x) * u.y),
            ((i + 1, j + 1), u.x * u.y),
        ];
        out.fill(0.0);
        for ((a, b), f) in corners {
            // (Full cells have valued corners: `is_full` checked.)
            if f != 0.0
                && let Some(slot) = self.slot(a, b)
            {
                self.weights.add_row(slot, f, out);
            }
        }
    }

    /// Linear interpolation over the constrained triangulation of a cut cell.
    fn cut_cell(
        &self,
        i: usize,
        j: usize,
        lo: DVec2,
        hi: DVec2,
        p: DVec2,
        out: &mut [f64],
    ) -> Result<(), LookupError> {
        let n = self.cage.len();
        let snap = SNAP * self.grid().spacing;
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        // Values of each triangulation vertex, by vertex index.
        let mut values: Vec<f64> = Vec::new();
        let mut positions: Vec<DVec2> = Vec::new();
        let mut insert = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>,
                          q: DVec2,
                          fill: &dyn Fn(&mut [f64])|
         -> Option<spade::handles::FixedVertexHandle> {
            if let Some(k) = positions.iter().position(|v| v.distance(q) <= snap) {
                return Some(spade::handles::FixedVertexHandle::from_index(k));
            }
            let handle = cdt.insert(Point2::new(q.x, q.y)).ok()?;
            if handle.index() == positions.len() {
                positions.push(q);
                let start = values.len();
                values.resize(start + n, 0.0);
                fill(&mut values[start..]);
            }
            Some(handle)
        };
        for (a, b) in [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)] {
            let q = self.grid().node_position(a, b);
            insert(&mut cdt, q, &|out| self.corner_values(a, b, out));
        }
        for (edge, a, b) in self.cage.edges() {
            let Some((t0, t1)) = clip_segment_to_box(a, b, lo, hi) else {
                continue;
            };
            let mut end = |t: f64| {
                let q = point_on_edge(a, b, t).clamp(lo, hi);
                insert(&mut cdt, q, &|out| {
                    out.fill(0.0);
                    out[edge] += 1.0 - t;
                    out[(edge + 1) % n] += t;
                })
            };
            let (Some(v0), Some(v1)) = (end(t0), end(t1)) else {
                continue;
            };
            if v0 != v1 {
                // Pieces of a simple polygon never cross; should rounding make two touch, the
                // constraint is skipped rather than risking a panic.
                if cdt.can_add_constraint(v0, v1) {
                    cdt.add_constraint(v0, v1);
                }
            }
        }
        let mut best: Option<(f64, [usize; 3], [f64; 3])> = None;
        for face in cdt.inner_faces() {
            let vs = face.vertices();
            let idx = vs.map(|v| v.fix().index());
            let pts = idx.map(|k| positions[k]);
            let centroid = (pts[0] + pts[1] + pts[2]) / 3.0;
            if !self.cage.parity_inside(centroid) {
                continue;
            }
            let bary = barycentric(pts[0], pts[1], pts[2], p);
            let worst = bary[0].min(bary[1]).min(bary[2]);
            if best.is_none_or(|(b, _, _)| worst > b) {
                best = Some((worst, idx, bary));
            }
        }
        let Some((_, idx, bary)) = best else {
            return Err(LookupError::NoValueHere { point: p });
        };
        // `p` is inside the cage, so it lies in an inside triangle up to rounding: clamp the
        // rounding away, keeping the weights a convex combination.
        let bary = bary.map(|b| b.max(0.0));
        let total: f64 = bary.iter().sum();
        out.fill(0.0);
        for (k, b) in idx.iter().zip(bary) {
            let f = b / total;
            for (o, v) in out.iter_mut().zip(&values[k * n..(k + 1) * n]) {
                *o += f * v;
            }
        }
        Ok(())
    }
}

impl Coordinates for HarmonicCoordinates {
    fn cage(&self) -> &Cage {
        &self.cage
    }

    fn evaluate_inside(&self, p: DVec2, out: &mut [f64]) -> Result<(), LookupError> {
        let grid = self.grid();
        let ((i, j), u) = grid.cell_of(p);
        let lo = grid.node_position(i, j);
        let hi = grid.node_position(i + 1, j + 1);
        if self.is_full(i, j, lo, hi) {
            self.bilinear(i, j, u, out);
        } else {
            self.cut_cell(i, j, lo, hi, p, out)?;
        }
        project(out);
        Ok(())
    }
}

/// Makes looked-up weights what the exact ones are: negative round-off set to zero, the row
/// divided by its sum. The table keeps the solver's solution as it is, so the residual the solve
/// reports is that of the weights in use; projecting there instead would move rows next to the
/// boundary, whose diagonal is up to `1 / SNAP` times the others', far in the residual while
/// moving them by round-off only. Moves no weight by more than the solve's error.
pub(crate) fn project(row: &mut [f64]) {
    // (`if w < 0`, not `max`: a NaN stays NaN.)
    row.iter_mut().filter(|w| **w < 0.0).for_each(|w| *w = 0.0);
    let sum: f64 = row.iter().sum();
    if sum > 0.0 {
        row.iter_mut().for_each(|w| *w /= sum);
    }
}
