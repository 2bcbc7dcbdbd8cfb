//! Skipping the per-frame check when it cannot find anything: what a clean full check of one
//! pose proves about the poses near it, for a mesh that moves by a known binding. The argument
//! is on [`Clearance`]; the weights' part of it ([`Motion`]) comes from the binding's
//! [`LinearMap`], the triangles' room from [`fold_room_x4`].
//!
//! [`fold_room_x4`]: crate::geometry::fold_room_x4

use glam::{DVec2, Vec2};
use thiserror::Error;

use crate::bind::binding::{Binding, LinearMap};
use crate::geometry::FOLD_ROOM as FOLD;

/// Why a binding cannot vouch for a mesh's motion: it binds another mesh.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the binding has {binding} mesh vertices, the checked mesh has {mesh}")]
pub struct MeshMismatch {
    /// The binding's mesh vertices.
    pub binding: usize,
    /// The checked mesh's vertices.
    pub mesh: usize,
}

/// What a binding says about how its mesh can move, for [`PoseCheck::check_moving`](crate::PoseCheck::check_moving).
#[derive(Debug, Clone)]
pub(super) struct Motion {
    /// Which check this is, so that a [`Clearance`] filled by another is not trusted.
    id: u64,
    /// Per oriented triangle of the check, `1 / k^2` rounded down, where `k` is the most either
    /// of its edges from its third corner changes per unit of the pose's motion less its
    /// translation (`f32::MAX` where that overflows, `k` being zero or tiny; zero if `k` is not
    /// a number).
    pub(super) inverse_spread: Vec<f32>,
    /// How much a translation of the whole pose can change a triangle's edge, per unit of
    /// translation (the weights sum to one only up to rounding).
    drift: f64,
    /// The most a boundary vertex (or lone vertex) moves per unit of the pose's motion less its
    /// translation.
    boundary_spread: f64,
    /// How far a boundary vertex strays from a translation of the pose, per unit of it.
    boundary_drift: f64,
    /// A bound on a deformed position's rounding error, per unit of the pose's largest
    /// coordinate.
    rounding: f64,
}

impl Motion {
    /// What `binding` says about a checked mesh of `vertex_count` vertices, its triangles
    /// `oriented` and its boundary's vertices (a [`PoseCheck`](super::PoseCheck)'s).
    pub(super) fn new(
        vertex_count: usize,
        oriented: &[[u32; 3]],
        boundary_vertices: &[u32],
        binding: &Binding,
    ) -> Result<Self, MeshMismatch> {
        if binding.mesh_vertices() != vertex_count {
            return Err(MeshMismatch {
                binding: binding.mesh_vertices(),
                mesh: vertex_count,
            });
        }
        let map = binding.linear_map();
        // Sums of `f64` terms, even thousands of them, are within `1e-9` of their exact value,
        // relatively.
        const UP: f64 = 1.0 + 1e-9;
        let size = |(phi, kappa): (f64, f64)| phi.hypot(kappa);
        let spread = |v: usize| map.row(v).iter().map(|&c| size(c)).sum::<f64>() * UP;
        let strays = |v: usize| {
            let (phi, kappa) = map
                .row(v)
                .iter()
                .fold((0.0, 0.0), |(p, k), &(phi, kappa)| (p + phi, k + kappa));
            size((phi - 1.0, kappa)) * UP + 1e-12 * spread(v)
        };
        let difference = |a: u32, c: u32| {
            let (a, c) = (map.row(a as usize), map.row(c as usize));
            a.iter()
                .zip(c)
                .map(|(&(pa, ka), &(pc, kc))| size((pa - pc, ka - kc)))
                .sum::<f64>()
                * UP
        };
        let inverse_spread = oriented
            .iter()
            .map(|&[a, b, c]| {
                let k = difference(a, c).max(difference(b, c));
                let inverse = (1.0 / (k * k)) as f32 * (1.0 - 1.0 / (1 << 20) as f32);
                match inverse {
                    _ if k.is_nan() => 0.0,
                    _ if !inverse.is_finite() => f32::MAX,
                    _ => inverse,
                }
            })
            .collect();
        let most = |values: &mut dyn Iterator<Item = f64>| values.fold(0.0_f64, f64::max);
        let boundary = || boundary_vertices.iter().map(|&v| v as usize);
        let largest = map.magnitude.iter().copied().fold(0.0_f64, f64::max);
        // Checks made from the same data share nothing else: each gets its own number.
        static CHECKS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Ok(Self {
            id: CHECKS.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            inverse_spread,
            drift: 2.0 * most(&mut (0..vertex_count).map(strays)),
            boundary_spread: most(&mut boundary().map(spread)),
            boundary_drift: most(&mut boundary().map(strays)),
            rounding: rounding_per_unit(&map, largest),
        })
    }

    /// How far the mesh's boundary may get from a remembered pose's, relative to the cage,
    /// when the pose moves `x` besides a translation: what the gap must exceed, at most.
    pub(super) fn gap_needed(&self, x: f64) -> f64 {
        (self.boundary_spread + 1.0) * x
    }
}

/// A bound on a deformed position's rounding error per unit of the pose's largest coordinate:
/// each `f32` sum of `terms` products is within `terms` units of round-off of its exact value
/// times the sum of its terms' sizes (the standard bound, `gamma_n`); four times that, with a
/// few more terms for the Green edge normals' own arithmetic, leaves room to spare.
fn rounding_per_unit(map: &LinearMap, largest_magnitude: f64) -> f64 {
    const UNIT: f64 = 1.0 / (1u64 << 24) as f64;
    4.0 * (map.terms + 8) as f64 * UNIT * largest_magnitude
}

/// What a sequence of poses of one rig has learnt from its last clean full check, for
/// [`PoseCheck::check_moving`](crate::PoseCheck::check_moving): keep one per rig, and start a new one with the rig's new binding.
///
/// Why a pose can be skipped: a binding's deformation is linear in the pose, so a change of the
/// cage moves each mesh vertex by a weighted sum of the cage vertices' moves. Split that change
/// into a translation `T` and the rest, each cage vertex's rest at most `x`. The translation
/// moves the whole mesh by `T` (the weights sum to one; the rounding defect is measured and
/// allowed for) and changes no triangle; the rest changes a triangle's edge from corner `c` to
/// corner `a` by at most `x sum_i |w_ai - w_ci|`, a weight *difference* between neighbouring
/// vertices, small for smooth weights. A clean full check
/// records how much each triangle's edges may change before it could flip (relative to its
/// weight difference) and the gap between the mesh's boundary and the cage's; a later pose within
/// both, with an allowance for `f32` rounding, has no flipped triangle, and its mesh boundary
/// cannot have met the cage's on the straight way there, so with the posed cage simple (checked
/// every time) nothing has left the cage. On a smooth clip at 60 Hz most poses are skipped.
///
/// A clearance remembers which check filled it: given to another check (another rig, or the
/// same rig bound anew), it is not trusted, and the next pose is checked in full.
#[derive(Debug, Clone, Default)]
pub struct Clearance {
    /// The pose last checked in full and found clean, with its margins.
    clean: Option<CleanPose>,
    /// Full checks made.
    pub(super) full: u64,
    /// Checks skipped (nothing could be found).
    pub(super) skipped: u64,
}

#[derive(Debug, Clone, Default)]
struct CleanPose {
    /// The check that found it clean (see `Motion::id`).
    check: u64,
    /// The cage pose.
    cage: Vec<Vec2>,
    /// How far any triangle's edges may change before it could flip.
    room: f64,
    /// How far the pose may move besides a translation before a triangle could flip.
    reach: f64,
    /// The least distance between the mesh's boundary and the cage's.
    gap: f64,
}

impl Clearance {
    /// How many poses were checked in full.
    pub fn full_checks(&self) -> u64 {
        self.full
    }

    /// How many poses needed no full check: their problems were known to be none.
    pub fn skipped_checks(&self) -> u64 {
        self.skipped
    }

    /// Forgets the remembered pose (the next check is a full one).
    pub(super) fn forget(&mut self) {
        self.clean = None;
    }

    /// Keeps a clean pose with its margins: `room` and `spread_room` are the least
    /// [`fold_room_x4`] lane over the posed triangles, plain and divided by each triangle's
    /// squared weight difference (`D^2 / q` and `D^2 / (q k^2)`), and `gap` the distance between
    /// the mesh's boundary and the cage's. A triangle's edges may then change by
    /// `FOLD sqrt(room)` before it could flip, and the pose may move by `FOLD sqrt(spread_room)`
    /// besides a translation before its edges change that much.
    ///
    /// [`fold_room_x4`]: crate::geometry::fold_room_x4
    pub(super) fn remember(
        &mut self,
        motion: &Motion,
        cage_pose: &[Vec2],
        room: f32,
        spread_room: f32,
        gap: f64,
    ) {
        let clean = self.clean.get_or_insert_with(CleanPose::default);
        clean.check = motion.id;
        clean.cage.clear();
        clean.cage.extend_from_slice(cage_pose);
        clean.room = fold_distance(room);
        clean.reach = fold_distance(spread_room);
        clean.gap = gap;
    }

    /// Whether the mesh bound by `motion`, deformed by `cage_pose`, is provably as clean as the
    /// pose remembered.
    pub(super) fn covers(&self, motion: &Motion, cage_pose: &[Vec2]) -> bool {
        let Some(clean) = &self.clean else {
            return false;
        };
        if clean.check != motion.id || clean.cage.len() != cage_pose.len() {
            return false;
        }
        // The move of each cage vertex, in `f64` (from `f32`), split into a translation
        // (the middle of their bounding box) and the rest.
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        let mut largest = 0.0_f64;
        for (a, b) in clean.cage.iter().zip(cage_pose) {
            let (a, b) = (a.as_dvec2(), b.as_dvec2());
            if !b.is_finite() {
                return false;
            }
            let d = b - a;
            (lo, hi) = (lo.min(d), hi.max(d));
            largest = largest
                .max(a.abs().max_element())
                .max(b.abs().max_element());
        }
        let translation = (lo + hi) * 0.5;
        let rest = clean
            .cage
            .iter()
            .zip(cage_pose)
            .map(|(a, b)| (b.as_dvec2() - a.as_dvec2() - translation).length())
            .fold(0.0_f64, f64::max)
            * (1.0 + 1e-9);
        let moved = translation.length();
        // Rounding: each position within `error` of its exact value, at both poses.
        let error = motion.rounding * largest * std::f64::consts::SQRT_2;
        // A triangle's edge changes by at most `k rest + drift moved + 4 error`, which stays
        // below its room `r >= room` when `k rest < r (1 - slop / room)`, as below.
        let slop = motion.drift * moved + 4.0 * error;
        let folds_not = slop < clean.room && rest < clean.reach * (1.0 - slop / clean.room);
        // The mesh's boundary moves relative to the cage's by at most this.
        let closer = motion.gap_needed(rest) + motion.boundary_drift * moved + 2.0 * error;
        folds_not && closer * (1.0 + 1e-9) < clean.gap
    }
}

/// A distance from the least of [`fold_room_x4`]'s lanes over the triangles: from `D^2 / q`,
/// how far a triangle's edges may change before it could flip; from `D^2 / (q k^2)`, how far the
/// pose may move besides a translation before they change that much (see
/// [`Clearance::remember`]).
///
/// [`fold_room_x4`]: crate::geometry::fold_room_x4
pub(super) fn fold_distance(least_room: f32) -> f64 {
    FOLD * f64::from(least_room).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BindSettings, Cage, Method, PoseCheck, bind};

    /// A U-shaped cage (legs 1 wide, 0.4 apart) and a grid mesh filling it, no triangle across
    /// the gap between the legs.
    fn u_rig(method: Method) -> (Vec<Vec2>, Binding, PoseCheck) {
        let corners = [
            [0.0, 0.0],
            [2.4, 0.0],
            [2.4, 4.0],
            [1.4, 4.0],
            [1.4, 1.0],
            [1.0, 1.0],
            [1.0, 4.0],
            [0.0, 4.0],
        ];
        let cage = Cage::new(corners.map(DVec2::from)).unwrap();
        let (nx, ny) = (12, 20);
        let at = |i: u32, j: u32| DVec2::new(0.1 + 0.2 * f64::from(i), 0.1 + 0.19 * f64::from(j));
        let inside = |i: u32, j: u32| cage.contains(at(i, j));
        let grid: Vec<DVec2> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| at(i, j)))
            .collect();
        let index = |i: u32, j: u32| j * nx + i;
        let mut triangles = Vec::new();
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
                if corners.iter().all(|&(i, j)| inside(i, j)) {
                    triangles.push([index(i, j), index(i + 1, j), index(i + 1, j + 1)]);
                    triangles.push([index(i, j), index(i + 1, j + 1), index(i, j + 1)]);
                }
            }
        }
        // Vertices of no triangle stay, lone (they are checked on their own), if inside.
        let rest: Vec<DVec2> = grid
            .iter()
            .map(|p| {
                if cage.contains(*p) {
                    *p
                } else {
                    DVec2::new(0.5, 0.5)
                }
            })
            .collect();
        let settings = BindSettings {
            method,
            ..BindSettings::default()
        };
        let binding = bind(&cage, &rest, &settings).unwrap();
        let check = PoseCheck::for_binding(&rest, &triangles, &binding).unwrap();
        let pose = corners.map(|[x, y]| Vec2::new(x as f32, y as f32)).to_vec();
        (pose, binding, check)
    }

    /// For random pose changes, every triangle's edges from its third corner change by at most
    /// `k x + drift |T| + 4 error`, and every boundary vertex strays from the translation `T` by
    /// at most `boundary_spread x + boundary_drift |T| + 2 error`, the bounds the skipping is
    /// built on; and the edge bound is reached by the change that adds up in one edge.
    #[test]
    fn the_motion_bounds_hold_and_the_edge_bound_is_reached() {
        for method in [Method::Harmonic, Method::MeanValue, Method::Green] {
            let (pose, binding, check) = u_rig(method);
            let motion = check.motion.as_ref().unwrap();
            let spread = |t: usize| f64::from(motion.inverse_spread[t]).sqrt().recip();
            let mut rng = 0x2545_f491_4f6c_dd1d_u64;
            let mut random = move || {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f32 / (1u64 << 53) as f32 - 0.5
            };
            let before = binding.deform(&pose).unwrap();
            for trial in 0..40 {
                let shift = Vec2::new(random(), random()) * if trial % 2 == 0 { 10.0 } else { 0.0 };
                let size = 0.4 * (random() + 0.5);
                let moved: Vec<Vec2> = pose
                    .iter()
                    .map(|p| *p + shift + Vec2::new(random(), random()) * size)
                    .collect();
                let after = binding.deform(&moved).unwrap();
                let change: Vec<DVec2> = pose
                    .iter()
                    .zip(&moved)
                    .map(|(a, b)| (*b - *a).as_dvec2())
                    .collect();
                let (lo, hi) = change
                    .iter()
                    .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), d| {
                        (lo.min(*d), hi.max(*d))
                    });
                let translation = (lo + hi) * 0.5;
                let x = change
                    .iter()
                    .map(|d| (*d - translation).length())
                    .fold(0.0, f64::max);
                let largest = pose
                    .iter()
                    .chain(&moved)
                    .fold(0.0_f32, |m, p| m.max(p.abs().max_element()));
                let error = motion.rounding * f64::from(largest) * std::f64::consts::SQRT_2;
                let moves = |v: u32| (after[v as usize] - before[v as usize]).as_dvec2();
                for (t, &[a, b, c]) in check.oriented.iter().enumerate() {
                    let allowed = spread(t) * x + motion.drift * translation.length() + 4.0 * error;
                    for corner in [a, b] {
                        let changed = (moves(corner) - moves(c)).length();
                        assert!(
                            changed <= allowed,
                            "{method:?} triangle {t}: {changed} > {allowed}"
                        );
                    }
                }
                for &v in &check.boundary_vertices {
                    let strays = (moves(v) - translation).length();
                    let allowed = motion.boundary_spread * x
                        + motion.boundary_drift * translation.length()
                        + 2.0 * error;
                    assert!(
                        strays <= allowed,
                        "{method:?} vertex {v}: {strays} > {allowed}"
                    );
                }
            }
            // The triangle whose edges the weights move most, and the change that moves each
            // cage vertex by `x` with the sign its weight difference has: that edge changes by
            // `k x` (plain weights; Green's turned terms need another direction per vertex).
            if method == Method::Harmonic {
                let t = (0..check.oriented.len())
                    .max_by(|&s, &t| spread(s).total_cmp(&spread(t)))
                    .unwrap();
                let [a, b, c] = check.oriented[t];
                let difference = |p: u32| -> f64 {
                    (0..pose.len())
                        .map(|i| {
                            f64::from(
                                (binding.weight(p as usize, i) - binding.weight(c as usize, i))
                                    .abs(),
                            )
                        })
                        .sum()
                };
                let corner = if difference(a) >= difference(b) { a } else { b };
                let x = 1e-2_f32;
                let moved: Vec<Vec2> = (0..pose.len())
                    .map(|i| {
                        let sign = (binding.weight(corner as usize, i)
                            - binding.weight(c as usize, i))
                        .signum();
                        pose[i] + Vec2::X * sign * x
                    })
                    .collect();
                let after = binding.deform(&moved).unwrap();
                let moves = |v: u32| (after[v as usize] - before[v as usize]).as_dvec2();
                let changed = (moves(corner) - moves(c)).length();
                let bound = spread(t) * f64::from(x);
                assert!(changed >= 0.99 * bound, "{changed} of {bound}");
            }
        }
    }
}
