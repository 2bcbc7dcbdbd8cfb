//! The graded triangle mesh the [`GradedSolver`](crate::GradedSolver) solves on: a constrained
//! Delaunay triangulation (by `spade`) of points spaced at the local size of [`sizing`], with
//! the cage's edges as constraints.
//!
//! # Why Delaunay
//! Linear elements on a Delaunay triangulation give a stiffness matrix whose off-diagonal
//! entries are never positive (each interior edge's weight is `(cot a + cot b) / 2` for the two
//! angles facing it, and `a + b <= pi` is the Delaunay condition), so the discrete solution
//! obeys the maximum principle: weights in `[0, 1]`, with no clamping. Edges on the boundary
//! join two known values and do not enter the matrix, so the constraints cost nothing there.

pub(crate) mod points;
pub(crate) mod sizing;

use glam::DVec2;
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Point2, PositionInTriangulation, Triangulation};

use crate::cage::Cage;
use crate::error::SolveError;
use crate::progress::Progress;
use sizing::Sizing;

/// The triangulation type: `f64` points, nothing else on the vertices (their values live in the
/// field, by vertex index).
pub(crate) type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A graded constrained Delaunay mesh of a cage's inside.
#[derive(Debug, Clone)]
pub(crate) struct GradedMesh {
    cdt: Cdt,
    /// Per vertex (by index): where on the boundary it lies, `(edge, t)`, or `None` inside.
    boundary: Vec<Option<(u32, f64)>>,
    /// Per face (by index, the outer face's too): whether it is inside the cage.
    inside: Vec<bool>,
}

/// Per face (by index, the outer face's too): whether it is inside the cage. The cage's edges are
/// constraints and close one region, so the faces reached from the outer face without crossing a
/// constraint are the outside ones (a walk over the faces, not a point-in-polygon test each).
fn inside_faces(cdt: &Cdt) -> Vec<bool> {
    let mut inside = vec![true; cdt.num_all_faces()];
    inside[cdt.outer_face().fix().index()] = false;
    let crossable = |e: &spade::handles::DirectedEdgeHandle<'_, _, _, _, _>| {
        !cdt.is_constraint_edge(e.as_undirected().fix())
    };
    let mut stack = Vec::new();
    for edge in cdt.convex_hull().filter(crossable) {
        for face in [edge.face(), edge.rev().face()] {
            if let Some(face) = face.as_inner()
                && std::mem::replace(&mut inside[face.fix().index()], false)
            {
                stack.push(face);
            }
        }
    }
    while let Some(face) = stack.pop() {
        for edge in face.adjacent_edges().into_iter().filter(crossable) {
            if let Some(next) = edge.rev().face().as_inner()
                && std::mem::replace(&mut inside[next.fix().index()], false)
            {
                stack.push(next);
            }
        }
    }
    inside
}

/// Where a point fell in the mesh.
pub(crate) enum Found {
    /// In (or on the sides of) an inside triangle: its vertices and barycentric coordinates.
    Triangle([usize; 3], [f64; 3]),
    /// Not in any inside triangle (a point within rounding of the boundary, or outside).
    Nowhere,
}

/// The mesh's points before they are triangulated: what [`GradedMesh::new`] will triangulate,
/// and all an estimate of the solve needs (its size is known from them exactly).
pub(crate) struct MeshPoints {
    positions: Vec<DVec2>,
    /// Per point: where on the boundary it lies, `(edge, t)`, or `None` inside.
    boundary: Vec<Option<(u32, f64)>>,
    /// The cage's edges as chains of point indices.
    constraints: Vec<[usize; 2]>,
}

/// Where [`MeshPoints::place`] stopped: the points it had placed on the boundary and inside
/// when the next one would not fit (the mesh has at least these).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped {
    /// Points on the boundary.
    pub boundary: usize,
    /// Points inside.
    pub interior: usize,
}

impl MeshPoints {
    /// Places the points of `cage`'s mesh at the sizes of `sizing`, within what the caller can
    /// afford: at most `boundary_limit` points on the boundary, and then at most
    /// `interior_room(b)` inside for `b` on the boundary (the solve's unknowns, which cost the
    /// most). Past either, the placing stops at once and says how far it got
    /// ([`Stopped`]), so refusing a mesh far over a budget costs no more than the budget.
    /// `check` is called every few thousand steps and stops the placing when it fails (a
    /// cancelled solve).
    pub fn place<E>(
        cage: &Cage,
        sizing: &Sizing,
        boundary_limit: usize,
        interior_room: &dyn Fn(usize) -> usize,
        check: &dyn Fn() -> Result<(), E>,
    ) -> Result<Result<Self, Stopped>, E> {
        let n = cage.len();
        let mut positions: Vec<DVec2> = cage.vertices().to_vec();
        let mut boundary: Vec<Option<(u32, f64)>> = (0..n).map(|i| Some((i as u32, 0.0))).collect();
        let mut constraints = Vec::new();
        let over_boundary = Stopped {
            boundary: boundary_limit + 1,
            interior: 0,
        };
        for (edge, a, b) in cage.edges() {
            let Some(params) = points::edge_points(a, b, sizing, boundary_limit) else {
                return Ok(Err(over_boundary));
            };
            let mut last = edge;
            for t in params {
                positions.push(a + (b - a) * t);
                boundary.push(Some((edge as u32, t)));
                constraints.push([last, positions.len() - 1]);
                last = positions.len() - 1;
            }
            constraints.push([last, (edge + 1) % n]);
            if positions.len() > boundary_limit {
                return Ok(Err(over_boundary));
            }
        }
        check()?;
        let room = interior_room(positions.len());
        let Some(inner) = points::interior_points(cage, sizing, room, check)? else {
            return Ok(Err(Stopped {
                boundary: positions.len(),
                interior: room + 1,
            }));
        };
        boundary.resize(positions.len() + inner.len(), None);
        positions.extend(inner);
        Ok(Ok(Self {
            positions,
            boundary,
            constraints,
        }))
    }

    /// All points.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// The points inside the cage (the solve's unknowns).
    pub fn interior(&self) -> usize {
        self.boundary.iter().filter(|b| b.is_none()).count()
    }
}

impl GradedMesh {
    /// Triangulates `points`, the cage's edges as constraints.
    pub fn new(points: MeshPoints, progress: &Progress) -> Result<Self, SolveError> {
        let MeshPoints {
            positions,
            boundary,
            constraints,
        } = points;
        progress.check()?;
        let vertices: Vec<Point2<f64>> = positions.iter().map(|p| Point2::new(p.x, p.y)).collect();
        let mut conflicts = 0usize;
        let cdt = Cdt::try_bulk_load_cdt(vertices, constraints, |_| conflicts += 1)
            .map_err(|e| SolveError::Mesh(format!("{e:?}")))?;
        // Points of a simple polygon and the quadtree never coincide, and its edges never cross;
        // should rounding make them, the mesh would not follow the cage: refuse it.
        if conflicts > 0 || cdt.num_vertices() != positions.len() {
            return Err(SolveError::Mesh(format!(
                "{conflicts} constraint conflicts, {} of {} points kept",
                cdt.num_vertices(),
                positions.len()
            )));
        }
        let inside = inside_faces(&cdt);
        Ok(Self {
            cdt,
            boundary,
            inside,
        })
    }

    /// Vertices, boundary and inside ones.
    pub fn vertex_count(&self) -> usize {
        self.boundary.len()
    }

    /// Where vertex `v` lies on the boundary, or `None` for an interior vertex.
    pub fn on_boundary(&self, v: usize) -> Option<(usize, f64)> {
        self.boundary[v].map(|(e, t)| (e as usize, t))
    }

    /// The position of vertex `v`.
    pub fn position(&self, v: usize) -> DVec2 {
        let p = self.cdt.vertex(FixedVertexHandle::from_index(v)).position();
        DVec2::new(p.x, p.y)
    }

    /// Inside triangles.
    pub fn triangle_count(&self) -> usize {
        self.inside.iter().filter(|i| **i).count()
    }

    /// Every edge with an inside triangle on either side, with its stiffness: half the sum of
    /// the cotangents of the angles facing it in those triangles.
    pub fn edge_weights(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        self.cdt.undirected_edges().filter_map(|edge| {
            let directed = edge.as_directed();
            let mut weight = 0.0;
            let mut any = false;
            for half in [directed, directed.rev()] {
                if let Some(face) = half.face().as_inner()
                    && self.inside[face.fix().index()]
                    && let Some(opposite) = half.opposite_vertex()
                {
                    let [a, b] = [half.from(), half.to()].map(|v| v.position());
                    let o = opposite.position();
                    let (u, w) = (
                        DVec2::new(a.x - o.x, a.y - o.y),
                        DVec2::new(b.x - o.x, b.y - o.y),
                    );
                    weight += 0.5 * u.dot(w) / u.perp_dot(w).abs();
                    any = true;
                }
            }
            let [from, to] = directed.vertices().map(|v| v.fix().index());
            any.then_some((from, to, weight))
        })
    }

    /// Bytes of the triangulation's own arrays, roughly (spade's vertices, half-edges and faces).
    pub fn bytes(&self) -> usize {
        self.cdt.num_vertices() * 24
            + self.cdt.num_directed_edges() * 24
            + self.cdt.num_all_faces() * 8
            + self.boundary.len() * 16
            + self.inside.len()
    }

    /// The inside triangle holding `p`.
    pub fn find(&self, p: DVec2) -> Found {
        let at = Point2::new(p.x, p.y);
        let face = match self.cdt.locate(at) {
            PositionInTriangulation::OnFace(face) => Some(face),
            PositionInTriangulation::OnEdge(edge) => {
                let edge = self.cdt.directed_edge(edge);
                [edge, edge.rev()]
                    .into_iter()
                    .filter_map(|half| half.face().as_inner())
                    .find(|face| self.inside[face.fix().index()])
                    .map(|face| face.fix())
            }
            PositionInTriangulation::OnVertex(v) => {
                return Found::Triangle([v.index(); 3], [1.0, 0.0, 0.0]);
            }
            _ => None,
        };
        let Some(face) = face.filter(|f| self.inside[f.index()]) else {
            return Found::Nowhere;
        };
        let face = self.cdt.face(face);
        let idx = face.vertices().map(|v| v.fix().index());
        let [a, b, c] = face.positions().map(|q| DVec2::new(q.x, q.y));
        let bary = crate::geometry::barycentric(a, b, c, p).map(|w| w.max(0.0));
        let total: f64 = bary.iter().sum();
        Found::Triangle(idx, bary.map(|w| w / total))
    }
}
