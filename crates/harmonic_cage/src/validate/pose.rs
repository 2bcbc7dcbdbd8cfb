//! The per-frame check of a posed mesh ([`PoseCheck`]): flipped triangles in blocks of four, the
//! mesh's boundary against the posed cage, a tangled posed cage; and, for a rig played frame after
//! frame, the skipping of poses a clean full check proves clean ([`PoseCheck::check_moving`],
//! with the argument in [`super::clearance`]).

use glam::{DVec2, Vec2, Vec4};

use super::clearance::{self, Clearance, MeshMismatch, Motion};
use super::crossings::{
    EDGE_GROUP, EdgeBoxes, distance_to_polygon, edge_crossings, inside_polygon,
    point_segment_distance,
};
use super::{Problem, edges_with_repeats, mesh_edges};
use crate::bind::binding::Binding;
use crate::cage::Cage;
use crate::error::CageError;
use crate::geometry::{Lanes, fold_room_x4, orient, orient_fast_f32, surely_counter_clockwise_x4};

/// Per-frame checks of a posed mesh, with what they need from the rest pose computed once.
///
/// Only the mesh's *boundary* (edges of one triangle, and their vertices) is tested against the
/// posed cage, which makes the check an order of magnitude cheaper than testing every edge. That
/// is enough: when no triangle is flipped the deformation is locally injective, so every point of
/// the posed mesh has winding number one about the posed boundary; a point enclosed by a curve
/// that lies in the (simply connected) cage lies in the cage too. Flipped triangles are reported
/// on their own, so a fold is never missed either.
#[derive(Debug, Clone)]
pub struct PoseCheck {
    /// The rest mesh's vertex count: a posed mesh must have at least as many.
    pub(super) vertex_count: usize,
    /// The non-degenerate triangles, each listed counter-clockwise in the rest pose (two of its
    /// vertices swapped where the caller's was clockwise), so "flipped" is "not positive".
    pub(super) oriented: Vec<[u32; 3]>,
    /// Each oriented triangle's index in the caller's list (problems name those).
    pub(super) indices: Vec<u32>,
    /// Edges of exactly one triangle.
    pub(super) boundary_edges: Vec<[u32; 2]>,
    /// Their vertices, and the lone vertices.
    pub(super) boundary_vertices: Vec<u32>,
    /// Vertices of no triangle with an area, so on no boundary edge: checked on their own.
    pub(super) lone_vertices: Vec<u32>,
    /// One vertex of each connected piece of the boundary (the smallest; a lone vertex is a piece
    /// of its own). See [`PoseCheck::check`] for why one per piece is enough in the common case.
    pub(super) pieces: Vec<u32>,
    /// How the mesh moves with its cage, when the check was made for a binding: what lets
    /// [`PoseCheck::check_moving`] skip poses.
    pub(super) motion: Option<Motion>,
}

impl PoseCheck {
    /// Prepares the checks for a mesh (its rest positions give each triangle's orientation).
    /// Triangles naming missing vertices are reported by `check_rest`; here they are dropped,
    /// and so are triangles of zero rest area (they have no orientation to keep).
    pub fn new(rest: &[DVec2], triangles: &[[u32; 3]]) -> Self {
        let (kept, triangles): (Vec<u32>, Vec<[u32; 3]>) = triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| t.iter().all(|&v| (v as usize) < rest.len()))
            .map(|(i, t)| (i as u32, *t))
            .unzip();
        let rest_signs: Vec<f64> = triangles
            .iter()
            .map(|t| {
                let area = signed_area(rest, t);
                area.signum() * f64::from(area != 0.0)
            })
            .collect();
        let (indices, oriented) = triangles
            .iter()
            .zip(&rest_signs)
            .zip(&kept)
            .filter(|((_, sign), _)| **sign != 0.0)
            .map(|((&[a, b, c], sign), &i)| {
                let turned = if *sign > 0.0 { [a, b, c] } else { [a, c, b] };
                (i, longest_edge_first(turned, rest))
            })
            .unzip();
        let edges = edges_with_repeats(&triangles);
        let manifold = edges.chunk_by(|a, b| a == b).all(|run| run.len() <= 2);
        let boundary_edges = if manifold {
            boundary(&triangles, &rest_signs)
        } else {
            // An edge of three or more triangles: the winding argument does not hold; check all.
            mesh_edges(&triangles)
        };
        let boundary_edges = nearby_in_sequence(boundary_edges, rest);
        let mut boundary_vertices: Vec<u32> = boundary_edges.iter().flatten().copied().collect();
        // Vertices of no triangle with an area (so on no boundary edge) are checked on their own.
        let mut used = vec![false; rest.len()];
        triangles
            .iter()
            .zip(&rest_signs)
            .filter(|(_, sign)| **sign != 0.0)
            .flat_map(|(t, _)| t)
            .for_each(|&v| used[v as usize] = true);
        let lone_vertices: Vec<u32> = (0..rest.len() as u32)
            .filter(|&v| !used[v as usize])
            .collect();
        boundary_vertices.extend(&lone_vertices);
        boundary_vertices.sort_unstable();
        boundary_vertices.dedup();
        let pieces = first_of_each_piece(rest.len(), &boundary_edges, &boundary_vertices);
        Self {
            vertex_count: rest.len(),
            oriented,
            indices,
            boundary_edges,
            boundary_vertices,
            lone_vertices,
            pieces,
            motion: None,
        }
    }

    /// [`PoseCheck::new`] for a mesh that moves by `binding` (bound to these rest positions):
    /// the same checks, and with them what [`PoseCheck::check_moving`] needs to skip a pose
    /// that cannot have problems. Fails if the binding binds another number of vertices.
    pub fn for_binding(
        rest: &[DVec2],
        triangles: &[[u32; 3]],
        binding: &Binding,
    ) -> Result<Self, MeshMismatch> {
        let mut check = Self::new(rest, triangles);
        check.motion = Some(Motion::new(
            check.vertex_count,
            &check.oriented,
            &check.boundary_vertices,
            binding,
        )?);
        Ok(check)
    }

    /// How many mesh edges the per-frame check tests against the cage (the boundary's).
    pub fn checked_edges(&self) -> usize {
        self.boundary_edges.len()
    }

    /// Checks one frame: the posed cage (simple?), the posed mesh (triangles flipped? edges
    /// crossing the posed cage? vertices outside it?). `posed` must have the rest mesh's length;
    /// a shorter one gets the cage check only.
    ///
    /// Boundary vertices are tested one per connected piece of the boundary, not all of them,
    /// when no boundary edge meets the cage's boundary: a connected set that never meets it lies
    /// wholly on one side, so one of its points tells. Any crossing or contact, or a piece found
    /// outside, and every boundary vertex is tested, so the problems are the same as testing all.
    pub fn check(&self, cage_pose: &[Vec2], posed: &[Vec2]) -> Vec<Problem> {
        let (cage, mut problems) = posed_cage(cage_pose);
        if posed.len() >= self.vertex_count {
            self.mesh_problems::<false>(&cage, posed, &mut problems);
        }
        problems
    }

    /// [`PoseCheck::check`] for one of a sequence of poses of the same rig: the same problems,
    /// found for less when the pose has moved little since the last one checked in full and
    /// found clean.
    ///
    /// `posed` must be the deformation of `cage_pose` by the binding this check was made for
    /// ([`PoseCheck::for_binding`]); `clearance` is the sequence's memory (start with
    /// [`Clearance::default`], one per rig). A full check that finds nothing records how far
    /// the pose may move from there before anything could be found; a later pose within that
    /// is skipped, costing one pass over the cage's vertices (the posed cage's own check, which
    /// is cheap, always runs). The margins are proved from the binding's weights, with an
    /// allowance for `f32` rounding (see [`Clearance`] for the argument): the problems returned
    /// are the ones [`PoseCheck::check`] returns for the same pose. A check made with
    /// [`PoseCheck::new`] (no binding) checks every pose in full.
    pub fn check_moving(
        &self,
        clearance: &mut Clearance,
        cage_pose: &[Vec2],
        posed: &[Vec2],
    ) -> Vec<Problem> {
        // No binding to vouch for the mesh, or positions too few for it: the plain check.
        let (Some(motion), Some(posed)) = (&self.motion, posed.get(..self.vertex_count)) else {
            clearance.forget();
            clearance.full += 1;
            return self.check(cage_pose, posed);
        };
        let (cage, mut problems) = posed_cage(cage_pose);
        if problems.is_empty() && clearance.covers(motion, cage_pose) {
            clearance.skipped += 1;
            return problems;
        }
        clearance.full += 1;
        let (room, spread_room) = self.mesh_problems::<true>(&cage, posed, &mut problems);
        if problems.is_empty() {
            // A gap wider than twice what the fold margin lets the pose use is not needed.
            let reach = clearance::fold_distance(spread_room);
            let extent = cage
                .iter()
                .fold(0.0_f64, |m, v| m.max(v.abs().max_element()));
            let cap = (2.0 * motion.gap_needed(reach)).min(4.0 * extent);
            let gap = self.gap(&cage, extent, posed, cap);
            clearance.remember(motion, cage_pose, room, spread_room, gap);
        } else {
            clearance.forget();
        }
        problems
    }

    /// The mesh's problems against the posed `cage` (flips, crossings, vertices outside).
    /// With `MEASURE`, also the triangles' least room to change before one could flip, plain
    /// and per unit of weight difference (see [`PoseCheck::flips`]).
    fn mesh_problems<const MEASURE: bool>(
        &self,
        cage: &[DVec2],
        posed: &[Vec2],
        problems: &mut Vec<Problem>,
    ) -> (f32, f32) {
        let rooms = self.flips::<MEASURE>(posed, problems);
        let at = |v: u32| posed[v as usize].as_dvec2();
        let mut crossings = Vec::new();
        let touched = edge_crossings(cage, at, &self.boundary_edges, &mut crossings);
        // Non-finite positions break the box tests the shortcut relies on: test every vertex.
        let finite = self
            .boundary_vertices
            .iter()
            .all(|&v| posed[v as usize].is_finite());
        let all = touched
            || !finite
            || !crossings.is_empty()
            || self.pieces.iter().any(|&v| !inside_polygon(cage, at(v)));
        if all {
            for &v in &self.boundary_vertices {
                let p = at(v);
                if !inside_polygon(cage, p) {
                    problems.push(Problem::VertexOutside {
                        vertex: v,
                        distance: distance_to_polygon(cage, p),
                    });
                }
            }
        }
        problems.append(&mut crossings);
        rooms
    }

    /// The least distance between the mesh's checked boundary (its boundary edges and lone
    /// vertices) and the cage's edges, or `cap` if that is less. Only for a pose whose check
    /// found nothing: crossing segments are not looked for (their distance is zero, and the
    /// check reports them), so two segments' distance is their end points' least distance to
    /// the other segment. `extent` is the cage's largest coordinate (for the rounding allowance).
    fn gap(&self, cage: &[DVec2], extent: f64, posed: &[Vec2], cap: f64) -> f64 {
        let n = cage.len();
        let boxes = EdgeBoxes::new(cage);
        let at = |v: u32| posed[v as usize].as_dvec2();
        let lone: Vec<[u32; 2]> = self.lone_vertices.iter().map(|&v| [v, v]).collect();
        let mut gap = cap;
        let mut ends = Vec::with_capacity(EDGE_GROUP);
        for group in self.boundary_edges.chunks(EDGE_GROUP).chain(lone.chunks(1)) {
            ends.clear();
            ends.extend(group.iter().map(|e| (at(e[0]), at(e[1]))));
            let (lo, hi) = ends.iter().fold(
                (DVec2::INFINITY, DVec2::NEG_INFINITY),
                |(lo, hi), &(p, q)| (lo.min(p).min(q), hi.max(p).max(q)),
            );
            // A cage edge whose box is farther than `gap` from the group's box is farther
            // than `gap` from every edge of the group.
            let reach = DVec2::splat(gap);
            boxes.for_each_overlapping(lo - reach, hi + reach, |i| {
                let (a, b) = (cage[i], cage[(i + 1) % n]);
                for &(p, q) in &ends {
                    let near = point_segment_distance(p, a, b)
                        .min(point_segment_distance(q, a, b))
                        .min(point_segment_distance(a, p, q))
                        .min(point_segment_distance(b, p, q));
                    gap = gap.min(near);
                }
            });
        }
        // Distances are computed from exact (`f32`) coordinates to within a few units of
        // round-off of the cage's extent.
        (gap - 1e-9 * (gap + extent)).max(0.0)
    }

    /// Flipped triangles. This is most of the per-frame cost: blocks of [`FLIP_LANES`]
    /// triangles whose plain `f32` determinants are all surely positive (nearly every block) are
    /// settled without a branch per triangle; the others go triangle by triangle, the exact
    /// predicate deciding the nearly degenerate ones.
    /// With `MEASURE` (only for a check made for a binding), also returns the least
    /// [`fold_room_x4`] lane over the triangles, plain and times each triangle's inverse squared
    /// weight difference (zero if one is flipped or too flat to tell); without it, infinities.
    fn flips<const MEASURE: bool>(
        &self,
        posed: &[Vec2],
        problems: &mut Vec<Problem>,
    ) -> (f32, f32) {
        // The least rooms per lane, taken over the lanes at the end.
        let (mut room, mut spread_room) = (Vec4::INFINITY, Vec4::INFINITY);
        let spreads: &[f32] = match &self.motion {
            Some(motion) if MEASURE => &motion.inverse_spread,
            _ => &[],
        };
        let blocks = self
            .oriented
            .chunks(FLIP_LANES)
            .zip(self.indices.chunks(FLIP_LANES))
            .enumerate();
        for (number, (block, indices)) in blocks {
            let first = number * FLIP_LANES;
            if let Ok(block) = <&[[u32; 3]; FLIP_LANES]>::try_from(block) {
                let [a, b, c] = corners(block, posed);
                if MEASURE {
                    if let Some(lanes) = fold_room_x4(a, b, c) {
                        room = room.min(lanes);
                        let spread = Vec4::from_slice(&spreads[first..first + FLIP_LANES]);
                        spread_room = spread_room.min(lanes * spread);
                        continue;
                    }
                } else if surely_counter_clockwise_x4(a, b, c) {
                    continue;
                }
            }
            for (k, (tri, index)) in block.iter().zip(indices).enumerate() {
                let [a, b, c] = tri.map(|v| posed[v as usize]);
                let positive = match orient_fast_f32(a, b, c) {
                    Some(det) => det > 0.0,
                    None => orient(a.as_dvec2(), b.as_dvec2(), c.as_dvec2()) > 0.0,
                };
                if !positive {
                    problems.push(Problem::FlippedTriangle { triangle: *index });
                }
                if MEASURE {
                    // The triangle in every lane: a block of one.
                    let lanes = |p: Vec2| (Vec4::splat(p.x), Vec4::splat(p.y));
                    let one = fold_room_x4(lanes(a), lanes(b), lanes(c)).unwrap_or(Vec4::ZERO);
                    room = room.min(one);
                    spread_room = spread_room.min(one * spreads[first + k]);
                }
            }
        }
        // A subnormal product has lost the precision the margins count on: no room.
        let normal = |x: f32| if x >= f32::MIN_POSITIVE { x } else { 0.0 };
        (
            normal(room.min_element()),
            normal(spread_room.min_element()),
        )
    }
}

/// A counter-clockwise triangle's corners turned (keeping the orientation) so that its longest
/// rest edge comes first: the third corner is then opposite it, and the two edges from that
/// corner, which [`fold_room_x4`] measures, are the shortest two (the tightest bound).
fn longest_edge_first([a, b, c]: [u32; 3], rest: &[DVec2]) -> [u32; 3] {
    let length = |p: u32, q: u32| rest[p as usize].distance_squared(rest[q as usize]);
    let (ab, bc, ca) = (length(a, b), length(b, c), length(c, a));
    if ab >= bc && ab >= ca {
        [a, b, c]
    } else if bc >= ca {
        [b, c, a]
    } else {
        [c, a, b]
    }
}

/// The posed cage's problems (not simple, degenerate), and its vertices in `f64`.
fn posed_cage(cage_pose: &[Vec2]) -> (Vec<DVec2>, Vec<Problem>) {
    let cage: Vec<DVec2> = cage_pose.iter().map(|v| v.as_dvec2()).collect();
    let problems = match Cage::new(cage.iter().copied()) {
        Ok(_) => Vec::new(),
        Err(CageError::SelfIntersection { first, second, .. }) => {
            vec![Problem::CageSelfIntersection { first, second }]
        }
        Err(e) => vec![Problem::CageDegenerate {
            reason: e.to_string(),
        }],
    };
    (cage, problems)
}

/// Triangles per block of the flip test.
const FLIP_LANES: usize = 4;

/// The corners of four triangles as lane vectors: `[a, b, c]`, lane `k` of each is triangle `k`.
#[inline(always)]
fn corners(block: &[[u32; 3]; FLIP_LANES], posed: &[Vec2]) -> [Lanes; 3] {
    let [t0, t1, t2, t3] = block;
    let corner = |k: usize| {
        let (p0, p1, p2, p3) = (
            posed[t0[k] as usize],
            posed[t1[k] as usize],
            posed[t2[k] as usize],
            posed[t3[k] as usize],
        );
        (
            Vec4::new(p0.x, p1.x, p2.x, p3.x),
            Vec4::new(p0.y, p1.y, p2.y, p3.y),
        )
    };
    [corner(0), corner(1), corner(2)]
}

/// `edges` reordered along a Z-order curve through their rest midpoints, so that runs of
/// consecutive edges are close together (what [`edge_crossings`]' first test needs).
fn nearby_in_sequence(mut edges: Vec<[u32; 2]>, rest: &[DVec2]) -> Vec<[u32; 2]> {
    let (lo, hi) = rest
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let scale = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE)).recip() * f64::from(u16::MAX);
    // Interleaves the bits of two 16-bit cell coordinates.
    let spread = |v: f64| {
        let mut x = u64::from(v as u16);
        x = (x | (x << 8)) & 0x00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333;
        (x | (x << 1)) & 0x5555_5555
    };
    edges.sort_by_cached_key(|&[a, b]| {
        let c = ((rest[a as usize] + rest[b as usize]) * 0.5 - lo) * scale;
        (spread(c.x) | (spread(c.y) << 1), [a, b])
    });
    edges
}

/// The smallest vertex of each connected piece of the graph of `edges` on `vertices`.
fn first_of_each_piece(vertex_count: usize, edges: &[[u32; 2]], vertices: &[u32]) -> Vec<u32> {
    // Union-find with path halving; each root is its piece's smallest vertex.
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    let root = |parent: &mut Vec<u32>, mut v: u32| {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    };
    for &[a, b] in edges {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra.max(rb) as usize] = ra.min(rb);
    }
    let mut pieces: Vec<u32> = vertices.iter().map(|&v| root(&mut parent, v)).collect();
    pieces.sort_unstable();
    pieces.dedup();
    pieces
}

/// The boundary of a mesh: each triangle's directed edges, turned counter-clockwise by its rest
/// orientation, summed per edge; an edge whose sum is not zero is on the boundary. Interior edges
/// cancel even where triangles are wound differently, and a doubled (two-sided or stacked)
/// triangle keeps its edges, since its two copies add rather than cancel.
fn boundary(triangles: &[[u32; 3]], rest_signs: &[f64]) -> Vec<[u32; 2]> {
    let mut directed: Vec<([u32; 2], i32)> = Vec::with_capacity(3 * triangles.len());
    for (t, sign) in triangles.iter().zip(rest_signs) {
        if *sign == 0.0 {
            continue;
        }
        for [a, b] in [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]] {
            let along = if a < b { 1 } else { -1 };
            directed.push(([a.min(b), a.max(b)], along * *sign as i32));
        }
    }
    directed.sort_unstable_by_key(|(edge, _)| *edge);
    directed
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|run| run.iter().map(|(_, d)| d).sum::<i32>() != 0)
        .map(|run| run[0].0)
        .collect()
}

fn signed_area(positions: &[DVec2], t: &[u32; 3]) -> f64 {
    let [a, b, c] = t.map(|v| positions[v as usize]);
    orient(a, b, c)
}
