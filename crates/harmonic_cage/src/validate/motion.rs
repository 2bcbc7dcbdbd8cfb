//! Exact checks of a straight-line motion from one pose to another: the first `t` in `[0, 1]` at
//! which a polygon whose vertices move as `p + t d` stops being simple ([`first_cage_fault`]),
//! and the first at which a moving mesh triangle folds flat ([`first_triangle_fold`]).
//!
//! ## Why not sample
//! A clip interpolates its keys linearly, and a fold can last an instant: a key that mirrors the
//! rest pose collapses the cage onto a line exactly half way, which no odd number of evenly spaced
//! samples (nor, in general, any fixed set of samples) ever lands on. Sampling finds what it happens
//! to hit; these functions find the first time, whatever it is.
//!
//! ## How
//! With every vertex moving linearly in `t`, the orientation `(b - a) x (c - a)` of any three
//! vertices is a quadratic in `t`. A polygon that is simple at `t = 0` stays simple until, for the
//! first time, one of these happens:
//!
//! - two consecutive vertices meet (an edge shrinks to nothing);
//! - the two edges at a vertex fold onto each other: their orientation is zero with both pointing
//!   the same way from the vertex (the angle there closes to zero);
//! - a vertex reaches an edge it does not belong to: its orientation against the edge is zero
//!   with the vertex within the edge's extent.
//!
//! The list is complete. Two edges that share no vertex can only *start* to meet where an end of
//! one reaches the other: had their interiors crossed with all four ends clear of the other edge,
//! the four orientations would have had the same signs a moment before, so they would have
//! crossed then too. (Vertex-on-vertex contact is a vertex reaching an edge at its end.) And a
//! polygon that stays simple keeps a non-zero area, so no degeneracy comes without one of the
//! three. The first event is therefore the smallest root in `(0, 1]`, over all vertices and all
//! (vertex, edge) pairs, of a few quadratics, each root confirmed where it is found (the vertex
//! within the edge's extent, the edges pointing the same way). The roots at `t = 0` are never
//! events: the start pose is checked with [`Cage::new`] first, so anything touching there would
//! have been refused.
//!
//! A triangle of a mesh whose positions are linear in the pose (any [`crate::Binding`]: each
//! position is a fixed linear map of the cage's vertices) folds when its signed area, again a
//! quadratic in `t`, first reaches zero.
//!
//! ## Rounding
//! Inputs are `f32` (Bevy's and the clips' points); the coefficients are computed in `f64`, where
//! differences of `f32` coordinates are exact (for coordinates within a factor of `2^29` of one
//! another) and products of two such differences are exact too, so each coefficient is rounded
//! once or twice. Roots come from the cancellation-free form of the quadratic formula
//! (`q = -(c1 + sign(c1) sqrt(disc)) / 2`, roots `q / c2` and `c0 / q`), which also covers the
//! linear case `c2 = 0`. Touching without crossing is a double root, which rounding may turn into
//! two close roots or none: when the discriminant comes out negative the quadratic is evaluated at
//! its extremum, and a value within its rounding error counts as a touch there. A vertex is
//! "within an edge's extent" up to [`EXTENT_SLACK`] of the edge's length beyond either end, so a
//! vertex that reaches another exactly (an end of two edges) is never lost between the two edges
//! by a rounding of its parameter. Both tolerances are far below `f32` resolution: a reported
//! time is one at which the pose is non-simple or within round-off of it.
//!
//! ## Cost
//! Bounding boxes of the swept vertices and edges (an edge's positions over the motion lie in the
//! box of its ends' start and end positions) prune the (vertex, edge) pairs: a sweep along `x`
//! visits only the pairs whose boxes overlap, so a cage of thousands of vertices moving a little
//! costs `O(n log n)` plus the few close pairs, not `n^2` quadratics.

use glam::{DVec2, Vec2};
use thiserror::Error;

use crate::cage::Cage;
use crate::error::CageError;

/// How far past an edge's ends, as a fraction of its length, a vertex on the edge's line still
/// counts as on the edge. A vertex that reaches another vertex is at parameter 0 of one edge and
/// 1 of the next, and rounding could put it just outside both; `1e-9` of an edge is 60 times
/// below `f32` resolution, so no contact `f32` poses can show is lost or invented.
pub const EXTENT_SLACK: f64 = 1e-9;

/// What goes wrong, first, in a straight-line motion between two poses.
///
/// Vertex and edge indices are the caller's: edge `i` joins vertex `i` to vertex `(i + 1) % n`.
/// `x` and `y` give where it happens, at the time it happens.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MotionFault {
    /// A cage vertex reaches an edge it does not belong to.
    #[error("cage vertex {vertex} touches edge {edge} ({edge}-{edge_end}) near ({x}, {y})")]
    VertexTouchesEdge {
        /// The vertex.
        vertex: usize,
        /// The edge it touches.
        edge: usize,
        /// That edge's end vertex (`(edge + 1) % n`).
        edge_end: usize,
        /// Where (the vertex's position then).
        x: f64,
        /// Where.
        y: f64,
    },
    /// Two consecutive cage vertices meet: edge `vertex` shrinks to zero length.
    #[error(
        "cage vertices {vertex} and {next} meet near ({x}, {y}): edge {vertex} shrinks to zero length"
    )]
    VerticesMeet {
        /// The first vertex (and the edge that vanishes).
        vertex: usize,
        /// The next one (`(vertex + 1) % n`).
        next: usize,
        /// Where they meet.
        x: f64,
        /// Where they meet.
        y: f64,
    },
    /// The two cage edges at a vertex fold onto each other (the angle there closes to zero).
    #[error(
        "cage edges {before} and {vertex} fold onto each other at vertex {vertex} near ({x}, {y})"
    )]
    EdgesFold {
        /// The edge that ends at the vertex (`(vertex + n - 1) % n`).
        before: usize,
        /// The vertex, which is also the edge that starts there.
        vertex: usize,
        /// The vertex's position then.
        x: f64,
        /// The vertex's position then.
        y: f64,
    },
    /// A mesh triangle's signed area reaches zero: it folds flat (and would turn over after).
    #[error("mesh triangle {triangle} folds flat near ({x}, {y})")]
    TriangleFolds {
        /// Index in the caller's triangle list.
        triangle: u32,
        /// Its centroid then.
        x: f64,
        /// Its centroid then.
        y: f64,
    },
}

/// The first fault of a motion and when it happens.
#[derive(Debug, Clone, PartialEq)]
pub struct FirstFault {
    /// The motion's parameter, in `(0, 1]`: the pose is `start + t (end - start)`.
    pub t: f64,
    /// What happens then.
    pub fault: MotionFault,
}

impl std::fmt::Display for FirstFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "at t = {}: {}", self.t, self.fault)
    }
}

/// Why a motion could not be checked.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MotionError {
    /// The two poses have different vertex counts.
    #[error("the start pose has {start} vertices, the end pose {end}")]
    LengthMismatch {
        /// Vertices of the start pose.
        start: usize,
        /// Vertices of the end pose.
        end: usize,
    },
    /// A coordinate of either pose is NaN or infinite.
    #[error("vertex {vertex} is not finite in the {pose} pose")]
    NonFinite {
        /// The vertex.
        vertex: usize,
        /// `"start"` or `"end"`.
        pose: &'static str,
    },
    /// The start pose is not a simple polygon (what [`Cage::new`] says about it): there is no
    /// first time it stops being one.
    #[error("the start pose is not a cage: {0}")]
    StartNotACage(CageError),
}

/// The first time in `(0, 1]` at which the polygon moving from `start` to `end` (every vertex in a
/// straight line, `start + t (end - start)`) stops being simple, with what happens; `None` if it
/// stays simple all the way (the end pose included).
///
/// The start pose must be a cage ([`Cage::new`] accepts it), else [`MotionError::StartNotACage`];
/// `t = 0` is then never reported. "Not simple" is what [`Cage::new`] refuses: consecutive
/// vertices meeting, consecutive edges folding onto each other, a vertex touching another edge.
/// Touching and backing off (a double root) is reported like crossing. See the module
/// documentation for why these quadratics' roots are enough, and for the rounding.
pub fn first_cage_fault(start: &[Vec2], end: &[Vec2]) -> Result<Option<FirstFault>, MotionError> {
    check_poses(start, end)?;
    Cage::from_vec2(start).map_err(MotionError::StartNotACage)?;
    let motion = Motion::new(start, end);
    let n = start.len();
    let mut best = None;
    for vertex in 0..n {
        let next = (vertex + 1) % n;
        if let Some(t) = motion.meet(vertex, next) {
            let at = motion.at(vertex, t);
            let fault = MotionFault::VerticesMeet {
                vertex,
                next,
                x: at.x,
                y: at.y,
            };
            keep(&mut best, t, fault);
        }
    }
    for vertex in 0..n {
        if let Some(t) = motion.fold(vertex) {
            let at = motion.at(vertex, t);
            let fault = MotionFault::EdgesFold {
                before: (vertex + n - 1) % n,
                vertex,
                x: at.x,
                y: at.y,
            };
            keep(&mut best, t, fault);
        }
    }
    motion.for_each_close_pair(|vertex, edge| {
        if let Some(t) = motion.vertex_edge(vertex, edge) {
            let at = motion.at(vertex, t);
            let fault = MotionFault::VertexTouchesEdge {
                vertex,
                edge,
                edge_end: (edge + 1) % n,
                x: at.x,
                y: at.y,
            };
            keep(&mut best, t, fault);
        }
    });
    Ok(best)
}

/// The first time in `(0, 1]` at which a triangle of a mesh moving from `start` to `end` (every
/// vertex in a straight line) folds flat: its signed area reaches zero, crossing or touching.
/// `None` if none does.
///
/// Triangles flat at the start have no orientation to lose and are skipped, and so are triangles
/// naming vertices the poses do not have (bind-time checks report those). Positions of a bound
/// mesh are a fixed linear map of the cage pose, so for a clip's straight-line cage motion between
/// two keys the mesh moves in straight lines from its pose at one key to its pose at the next: this
/// finds the first fold between keys exactly.
pub fn first_triangle_fold(
    start: &[Vec2],
    end: &[Vec2],
    triangles: &[[u32; 3]],
) -> Result<Option<FirstFault>, MotionError> {
    check_poses(start, end)?;
    let motion = Motion::new(start, end);
    let mut best = None;
    for (triangle, &[a, b, c]) in triangles.iter().enumerate() {
        let [a, b, c] = [a, b, c].map(|v| v as usize);
        if a.max(b).max(c) >= start.len() {
            continue;
        }
        let area = Quadratic::cross(motion.relative(a, b), motion.relative(a, c));
        // One rounding of an exact difference of exact products: zero only when truly flat.
        if area.c[0] == 0.0 {
            continue;
        }
        if let Some(t) = area.zeros().into_iter().flatten().next()
            && best.as_ref().is_none_or(|b: &FirstFault| t < b.t)
        {
            let centroid = (motion.at(a, t) + motion.at(b, t) + motion.at(c, t)) / 3.0;
            let fault = MotionFault::TriangleFolds {
                triangle: triangle as u32,
                x: centroid.x,
                y: centroid.y,
            };
            keep(&mut best, t, fault);
        }
    }
    Ok(best)
}

fn check_poses(start: &[Vec2], end: &[Vec2]) -> Result<(), MotionError> {
    if start.len() != end.len() {
        return Err(MotionError::LengthMismatch {
            start: start.len(),
            end: end.len(),
        });
    }
    for (pose, points) in [("start", start), ("end", end)] {
        if let Some(vertex) = points.iter().position(|p| !p.is_finite()) {
            return Err(MotionError::NonFinite { vertex, pose });
        }
    }
    Ok(())
}

/// Keeps the earlier of two faults (the first found on a tie).
fn keep(best: &mut Option<FirstFault>, t: f64, fault: MotionFault) {
    if best.as_ref().is_none_or(|b| t < b.t) {
        *best = Some(FirstFault { t, fault });
    }
}

/// A vector that changes linearly: `p + t d`.
#[derive(Debug, Clone, Copy)]
struct Linear {
    p: DVec2,
    d: DVec2,
}

impl Linear {
    fn at(self, t: f64) -> DVec2 {
        self.p + self.d * t
    }
}

/// The two poses in `f64` (exactly: they are `f32` values).
struct Motion {
    start: Vec<DVec2>,
    end: Vec<DVec2>,
}

impl Motion {
    fn new(start: &[Vec2], end: &[Vec2]) -> Self {
        Self {
            start: start.iter().map(|p| p.as_dvec2()).collect(),
            end: end.iter().map(|p| p.as_dvec2()).collect(),
        }
    }

    /// Vertex `i`'s position at `t`, exactly the end pose at `t = 1`.
    fn at(&self, i: usize, t: f64) -> DVec2 {
        if t >= 1.0 {
            self.end[i]
        } else {
            self.start[i] + (self.end[i] - self.start[i]) * t
        }
    }

    /// Vertex `j` relative to vertex `i`, as it changes. The differences are taken between
    /// coordinates of the same pose (exact for `f32` inputs), then between the poses.
    fn relative(&self, i: usize, j: usize) -> Linear {
        let p = self.start[j] - self.start[i];
        Linear {
            p,
            d: (self.end[j] - self.end[i]) - p,
        }
    }

    /// The first time in `(0, 1]` at which vertices `i` and `j` coincide (up to the rounding of
    /// their difference): where the distance between them, which changes linearly, is least.
    fn meet(&self, i: usize, j: usize) -> Option<f64> {
        let g = self.relative(i, j);
        let speed = g.d.length_squared();
        if speed == 0.0 {
            return None;
        }
        let t = -g.p.dot(g.d) / speed;
        let rounding = 8.0 * f64::EPSILON * (g.p.abs() + g.d.abs()).max_element();
        (t > 0.0 && t <= 1.0 && g.at(t).abs().max_element() <= rounding).then_some(t)
    }

    /// The first time in `(0, 1]` at which the edges at vertex `i` fold onto each other: they
    /// are collinear and point the same way from it.
    fn fold(&self, i: usize) -> Option<f64> {
        let n = self.start.len();
        let before = self.relative(i, (i + n - 1) % n);
        let after = self.relative(i, (i + 1) % n);
        let turn = Quadratic::cross(before, after);
        // Collinear all along: the edges can only come to point the same way through one of them
        // shrinking to nothing, which `meet` reports.
        if turn.vanishes() {
            return None;
        }
        turn.zeros()
            .into_iter()
            .flatten()
            .find(|&t| before.at(t).dot(after.at(t)) > 0.0)
    }

    /// The first time in `(0, 1]` at which `vertex` lies on edge `edge` (which it is not an end
    /// of).
    fn vertex_edge(&self, vertex: usize, edge: usize) -> Option<f64> {
        let n = self.start.len();
        let (a, b) = (edge, (edge + 1) % n);
        let along = self.relative(a, b);
        let to_vertex = self.relative(a, vertex);
        let side = Quadratic::cross(along, to_vertex);
        if side.vanishes() {
            // On the edge's line all along: it can only come onto the edge through one of its
            // ends.
            return [a, b]
                .into_iter()
                .filter_map(|end| self.meet(end, vertex))
                .min_by(f64::total_cmp);
        }
        side.zeros().into_iter().flatten().find(|&t| {
            let (u, w) = (along.at(t), to_vertex.at(t));
            let length_squared = u.length_squared();
            // A collapsed edge is `meet`'s to report.
            length_squared > 0.0 && {
                let s = u.dot(w) / length_squared;
                (-EXTENT_SLACK..=1.0 + EXTENT_SLACK).contains(&s)
            }
        })
    }

    /// Calls `f(vertex, edge)` for every vertex and every edge it is not an end of whose
    /// bounding boxes over the motion overlap (boxes padded by the tolerances of the contact
    /// tests): a sweep along `x`, so only pairs close in `x` are compared in `y`.
    fn for_each_close_pair(&self, mut f: impl FnMut(usize, usize)) {
        let n = self.start.len();
        let vertex_box = |i: usize| {
            (
                self.start[i].min(self.end[i]),
                self.start[i].max(self.end[i]),
            )
        };
        let (lo, hi) = (0..n).fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), i| {
            let (a, b) = vertex_box(i);
            (lo.min(a), hi.max(b))
        });
        // An edge is at most the whole extent long: this covers `EXTENT_SLACK` of any edge, and
        // the rounding tolerance of the orientation (far smaller) with it.
        let pad = DVec2::splat(4.0 * EXTENT_SLACK * (hi - lo).max_element());
        // Items `0..n` are vertices, `n..2n` edges, each with its padded box.
        let boxes: Vec<(DVec2, DVec2)> = (0..2 * n)
            .map(|k| {
                let (lo, hi) = if k < n {
                    vertex_box(k)
                } else {
                    let (a, b) = (vertex_box(k - n), vertex_box((k - n + 1) % n));
                    (a.0.min(b.0), a.1.max(b.1))
                };
                (lo - pad, hi + pad)
            })
            .collect();
        let mut order: Vec<usize> = (0..2 * n).collect();
        order.sort_unstable_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x));
        let (mut vertices, mut edges): (Vec<usize>, Vec<usize>) = (Vec::new(), Vec::new());
        for k in order {
            let (lo, hi) = boxes[k];
            // Boxes that end before this one starts can meet no later one either.
            vertices.retain(|&v| boxes[v].1.x >= lo.x);
            edges.retain(|&e| boxes[e].1.x >= lo.x);
            let overlaps_y = |other: usize| boxes[other].0.y <= hi.y && boxes[other].1.y >= lo.y;
            if k < n {
                let vertex = k;
                for &e in edges.iter().filter(|&&e| overlaps_y(e)) {
                    let edge = e - n;
                    if vertex != edge && vertex != (edge + 1) % n {
                        f(vertex, edge);
                    }
                }
                vertices.push(k);
            } else {
                let edge = k - n;
                for &vertex in vertices.iter().filter(|&&v| overlaps_y(v)) {
                    if vertex != edge && vertex != (edge + 1) % n {
                        f(vertex, edge);
                    }
                }
                edges.push(k);
            }
        }
    }
}

/// `c[0] + c[1] t + c[2] t^2`, with the sum of the sizes of the products that make up its
/// coefficients (what their rounding is proportional to).
#[derive(Debug, Clone, Copy)]
struct Quadratic {
    c: [f64; 3],
    scale: f64,
}

impl Quadratic {
    /// The cross product `u(t) x w(t)` of two linearly changing vectors.
    fn cross(u: Linear, w: Linear) -> Self {
        let size = |a: DVec2, b: DVec2| (a.x * b.y).abs() + (a.y * b.x).abs();
        Self {
            c: [
                u.p.perp_dot(w.p),
                u.p.perp_dot(w.d) + u.d.perp_dot(w.p),
                u.d.perp_dot(w.d),
            ],
            scale: size(u.p, w.p) + size(u.p, w.d) + size(u.d, w.p) + size(u.d, w.d),
        }
    }

    fn at(&self, t: f64) -> f64 {
        (self.c[2] * t + self.c[1]) * t + self.c[0]
    }

    /// A bound on the rounding error of the quadratic's value anywhere in `[0, 1]`: of its
    /// coefficients (the inputs' differences, the products, their sums) and of its evaluation.
    fn rounding(&self) -> f64 {
        16.0 * f64::EPSILON * self.scale
    }

    /// Whether it is zero everywhere, up to rounding.
    fn vanishes(&self) -> bool {
        let rounding = self.rounding();
        self.c.iter().all(|c| c.abs() <= rounding)
    }

    /// Its zeros in `(0, 1]`, ascending: crossings, and touches (double roots), which rounding
    /// can hide as a slightly negative discriminant.
    fn zeros(&self) -> [Option<f64>; 2] {
        let [c0, c1, c2] = self.c;
        let inside = |t: f64| (t > 0.0 && t <= 1.0).then_some(t);
        let discriminant = c1 * c1 - 4.0 * c0 * c2;
        if discriminant >= 0.0 {
            // No cancellation: `c1` and the root have the same sign. `c2 = 0` gives `q = -c1`
            // and the linear root `c0 / q`; the other is infinite or NaN and dropped.
            let q = -0.5 * (c1 + discriminant.sqrt().copysign(c1));
            let (r, s) = (inside(q / c2), inside(c0 / q));
            match (r, s) {
                (Some(r), Some(s)) if s < r => [Some(s), Some(r)],
                (None, s) => [s, None],
                (r, s) => [r, s],
            }
        } else {
            // The extremum, where a double root would be.
            let t = -c1 / (2.0 * c2);
            [
                inside(t).filter(|&t| self.at(t).abs() <= self.rounding()),
                None,
            ]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The sweep visits every (vertex, edge) pair whose swept boxes overlap, each once, and
        /// never a vertex against its own edges.
        #[test]
        fn the_sweep_misses_no_overlapping_pair(
            points in proptest::collection::vec(((-10.0f32..10.0, -10.0f32..10.0), (-3.0f32..3.0, -3.0f32..3.0)), 3..40),
        ) {
            let start: Vec<Vec2> = points.iter().map(|p| Vec2::from(p.0)).collect();
            let end: Vec<Vec2> = points.iter().map(|p| Vec2::from(p.0) + Vec2::from(p.1)).collect();
            let motion = Motion::new(&start, &end);
            let n = start.len();
            let mut visited = Vec::new();
            motion.for_each_close_pair(|v, e| visited.push((v, e)));
            let count = visited.len();
            visited.sort_unstable();
            visited.dedup();
            prop_assert_eq!(visited.len(), count, "a pair visited twice");
            let bounds = |ps: &[usize]| {
                ps.iter().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &i| {
                    (lo.min(motion.start[i]).min(motion.end[i]), hi.max(motion.start[i]).max(motion.end[i]))
                })
            };
            for v in 0..n {
                for e in 0..n {
                    let own = v == e || v == (e + 1) % n;
                    let (a, b) = (bounds(&[v]), bounds(&[e, (e + 1) % n]));
                    let overlap = a.0.cmple(b.1).all() && b.0.cmple(a.1).all();
                    if own {
                        prop_assert!(visited.binary_search(&(v, e)).is_err());
                    } else if overlap {
                        prop_assert!(visited.binary_search(&(v, e)).is_ok(), "missed {v}, {e}");
                    }
                }
            }
        }
    }

    #[test]
    fn zeros_are_found_stably_and_in_order() {
        let q = |c: [f64; 3]| Quadratic { c, scale: 1.0 };
        // (t - 0.25)(t - 0.75)
        assert_eq!(q([0.1875, -1.0, 1.0]).zeros(), [Some(0.25), Some(0.75)]);
        assert_eq!(q([-0.1875, 1.0, -1.0]).zeros(), [Some(0.25), Some(0.75)]);
        // Linear: 0.5 - t.
        assert_eq!(q([0.5, -1.0, 0.0]).zeros(), [Some(0.5), None]);
        // A double root at 0.5, and one nudged below zero by less than rounding.
        assert_eq!(q([0.25, -1.0, 1.0]).zeros()[0], Some(0.5));
        assert_eq!(q([0.25 + 1e-16, -1.0, 1.0]).zeros()[0], Some(0.5));
        // Clear of zero: no root; roots outside (0, 1] dropped, t = 0 included.
        assert_eq!(q([0.3, -1.0, 1.0]).zeros(), [None, None]);
        assert_eq!(q([0.0, -1.0, 1.0]).zeros(), [Some(1.0), None]);
        assert_eq!(q([-2.0, 1.0, 1.0]).zeros(), [Some(1.0), None]);
        assert_eq!(q([3.0, -4.0, 1.0]).zeros(), [Some(1.0), None]);
        // Tiny roots of a nearly linear quadratic are not lost to cancellation.
        let [r, _] = q([1e-20, -1.0, 1e-30]).zeros();
        assert!((r.unwrap() - 1e-20).abs() < 1e-35);
    }
}
