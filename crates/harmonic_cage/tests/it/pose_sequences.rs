//! Sequences of poses: [`PoseCheck::check_moving`] skips the poses a clean full check vouches
//! for, and still reports exactly what the full check reports, on the frame it happens.

use crate::common;

use glam::{DVec2, Vec2};
use harmonic_cage::{
    BindSettings, Binding, Cage, Clearance, Location, MeshMismatch, Method, PoseCheck, Problem,
    bind, check_rest,
};

/// A triangle mesh filling `cage` on a grid of `cells` squares across its bounds: the squares'
/// triangles with every corner well inside and no edge leaving the cage, their vertices
/// renumbered.
fn mesh_inside(cage: &Cage, cells: u32) -> (Vec<DVec2>, Vec<[u32; 3]>) {
    let (lo, hi) = cage.bounds();
    let h = (hi - lo).max_element() / f64::from(cells);
    let cell = DVec2::splat(h);
    let (nx, ny) = (
        ((hi.x - lo.x) / cell.x) as u32 + 1,
        ((hi.y - lo.y) / cell.y) as u32 + 1,
    );
    let grid: Vec<DVec2> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| lo + DVec2::new(f64::from(i), f64::from(j)) * cell))
        .collect();
    let at = |i: u32, j: u32| j * (nx + 1) + i;
    let inside = |v: u32| cage.locate(grid[v as usize], 0.05 * h) == Location::Inside;
    let mut triangles: Vec<[u32; 3]> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .flat_map(|(i, j)| {
            [
                [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
            ]
        })
        .filter(|t| t.iter().all(|&v| inside(v)))
        .collect();
    // Drop the triangles with an edge that leaves a concave cage between two inside corners.
    let crossing: Vec<[u32; 2]> = check_rest(cage, &grid, &triangles)
        .into_iter()
        .filter_map(|p| match p {
            Problem::EdgeCrossesCage { edge, .. } => Some(edge),
            _ => None,
        })
        .collect();
    triangles.retain(|t| {
        !crossing
            .iter()
            .any(|e| t.contains(&e[0]) && t.contains(&e[1]))
    });
    let mut number = vec![u32::MAX; grid.len()];
    let mut positions = Vec::new();
    for v in triangles.iter_mut().flatten() {
        if number[*v as usize] == u32::MAX {
            number[*v as usize] = positions.len() as u32;
            positions.push(grid[*v as usize]);
        }
        *v = number[*v as usize];
    }
    assert!(check_rest(cage, &positions, &triangles).is_empty());
    (positions, triangles)
}

struct Rig {
    cage: Vec<Vec2>,
    rest: Vec<DVec2>,
    triangles: Vec<[u32; 3]>,
    binding: Binding,
    check: PoseCheck,
}

fn rig(cage: &Cage, method: Method) -> Rig {
    let (rest, triangles) = mesh_inside(cage, 24);
    let settings = BindSettings {
        method,
        ..BindSettings::default()
    };
    let binding = bind(cage, &rest, &settings).expect("the mesh binds");
    let check = PoseCheck::for_binding(&rest, &triangles, &binding).expect("same mesh");
    let cage = cage.vertices().iter().map(|v| v.as_vec2()).collect();
    Rig {
        cage,
        rest,
        triangles,
        binding,
        check,
    }
}

/// Checks every pose of `poses` both ways, asserting the same problems; returns the clearance
/// and how many poses had problems.
fn check_all(rig: &Rig, poses: impl IntoIterator<Item = Vec<Vec2>>) -> (Clearance, usize) {
    let mut clearance = Clearance::default();
    let mut troubled = 0;
    for (frame, pose) in poses.into_iter().enumerate() {
        let posed = rig
            .binding
            .deform(&pose)
            .expect("pose of the cage's length");
        let full = rig.check.check(&pose, &posed);
        let moving = rig.check.check_moving(&mut clearance, &pose, &posed);
        assert_eq!(moving, full, "frame {frame}");
        troubled += usize::from(!full.is_empty());
    }
    (clearance, troubled)
}

/// A walk of `frames` poses from the rest cage: every vertex drifts with a slowly changing
/// velocity (a smooth random motion, about `speed` of the cage's size per frame), and vertex
/// `pushed` also moves steadily towards the cage's centre and beyond, so that sooner or later
/// the cage folds over the mesh.
fn walk(rig: &Rig, seed: u64, frames: usize, speed: f32, pushed: usize) -> Vec<Vec<Vec2>> {
    let mut rng = common::Lcg(seed);
    let (lo, hi) = rig
        .cage
        .iter()
        .fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let (size, centre) = ((hi - lo).max_element(), (lo + hi) * 0.5);
    let mut pose = rig.cage.clone();
    let mut velocity = vec![Vec2::ZERO; pose.len()];
    let push = (centre - pose[pushed]) / (hi - lo).length() * 2.0 * speed * size;
    (0..frames)
        .map(|_| {
            for (p, v) in pose.iter_mut().zip(&mut velocity) {
                let kick = Vec2::new(rng.next() as f32 - 0.5, rng.next() as f32 - 0.5);
                *v = *v * 0.9 + kick * 0.2 * speed * size;
                *p += *v;
            }
            pose[pushed] += push;
            pose.clone()
        })
        .collect()
}

#[test]
fn every_pose_gets_the_problems_of_a_full_check() {
    let mut troubled_in_all = 0;
    for (c, cage) in common::test_cages().iter().enumerate() {
        for method in [Method::Harmonic, Method::MeanValue, Method::Green] {
            let rig = rig(cage, method);
            let (mut skipped, mut full, mut troubled) = (0, 0, 0);
            for seed in 0..3 {
                let pushed = (seed as usize * 3 + c) % rig.cage.len();
                let poses = walk(&rig, seed + 10 * c as u64, 400, 1e-3, pushed);
                let (clearance, bad) = check_all(&rig, poses);
                skipped += clearance.skipped_checks();
                full += clearance.full_checks();
                troubled += bad as u64;
            }
            // For every cage and method the walks are slow enough for many clean poses to be
            // skipped (a pose with problems is always checked in full: Green coordinates, which
            // do not keep a mesh inside its cage, have few clean ones).
            let clean = skipped + full - troubled;
            assert!(
                4 * skipped > clean,
                "cage {c}, {method:?}: {skipped} skipped of {clean} clean poses"
            );
            troubled_in_all += troubled;
        }
    }
    // And they go far enough for problems.
    assert!(
        troubled_in_all > 1000,
        "{troubled_in_all} poses with problems"
    );
}

#[test]
fn lone_vertices_flat_and_stacked_triangles_and_longer_position_lists_get_the_same_problems() {
    // The humanoid's mesh with extras the check treats apart: a vertex in no triangle, a
    // triangle of no area, a triangle stacked on another (three triangles on one edge, so the
    // whole mesh's edges are checked), and positions past the mesh's vertices.
    let cage = common::humanoid();
    let (mut rest, mut triangles) = mesh_inside(&cage, 24);
    let n = rest.len() as u32;
    let (a, b) = (rest[0], rest[1]);
    rest.extend([(a + b) * 0.5, a + (b - a) * 0.25, a + (b - a) * 0.75]);
    triangles.push([0, n + 1, n + 2]);
    triangles.push(triangles[triangles.len() / 2]);
    let binding = bind(&cage, &rest, &BindSettings::default()).unwrap();
    let rig = Rig {
        cage: cage.vertices().iter().map(|v| v.as_vec2()).collect(),
        check: PoseCheck::for_binding(&rest, &triangles, &binding).unwrap(),
        rest,
        triangles,
        binding,
    };
    let poses = walk(&rig, 5, 400, 1e-3, 3);
    let mut clearance = Clearance::default();
    for (frame, pose) in poses.into_iter().enumerate() {
        let mut posed = rig.binding.deform(&pose).unwrap();
        posed.extend([Vec2::splat(f32::NAN), Vec2::splat(1e30)]);
        let full = rig.check.check(&pose, &posed);
        assert_eq!(
            rig.check.check_moving(&mut clearance, &pose, &posed),
            full,
            "frame {frame}"
        );
    }
    assert!(clearance.skipped_checks() > 0 && clearance.full_checks() > 1);
    // A pose for a cage of another length (and positions too few for the mesh): the cage's
    // problems only, both ways, and the next pose is checked in full.
    let short = &rig.cage[..rig.cage.len() - 1];
    let full = rig.check.check(short, &[]);
    assert_eq!(rig.check.check_moving(&mut clearance, short, &[]), full);
    let posed = rig.binding.deform(&rig.cage).unwrap();
    let before = clearance.full_checks();
    rig.check.check_moving(&mut clearance, &rig.cage, &posed);
    assert_eq!(clearance.full_checks(), before + 1);
}

#[test]
fn a_clearance_filled_by_another_check_is_not_trusted() {
    // Two checks of the same mesh and binding: the second does not take the first one's word.
    let rig = rig(&common::star(), Method::Harmonic);
    let again = PoseCheck::for_binding(&rig.rest, &rig.triangles, &rig.binding).unwrap();
    let posed = rig.binding.deform(&rig.cage).unwrap();
    let mut clearance = Clearance::default();
    rig.check.check_moving(&mut clearance, &rig.cage, &posed);
    rig.check.check_moving(&mut clearance, &rig.cage, &posed);
    assert_eq!(
        (clearance.full_checks(), clearance.skipped_checks()),
        (1, 1)
    );
    again.check_moving(&mut clearance, &rig.cage, &posed);
    assert_eq!(
        (clearance.full_checks(), clearance.skipped_checks()),
        (2, 1)
    );
}

#[test]
fn a_slowly_pushed_cage_vertex_is_reported_the_frame_it_pokes_into_the_mesh() {
    // The U's inner corner pushed down into its base, a hundredth of a cell per frame: the
    // first problem must come on the same frame both ways, after a long run of skipped poses.
    let cage = common::u_shape();
    let rig = rig(&cage, Method::Harmonic);
    let mut clearance = Clearance::default();
    let mut first = None;
    for frame in 0..4000 {
        let mut pose = rig.cage.clone();
        pose[4].y -= frame as f32 * 1e-3;
        pose[5].y -= frame as f32 * 1e-3;
        let posed = rig.binding.deform(&pose).unwrap();
        let full = rig.check.check(&pose, &posed);
        assert_eq!(rig.check.check_moving(&mut clearance, &pose, &posed), full);
        if !full.is_empty() {
            first = Some(frame);
            break;
        }
    }
    let first = first.expect("the pushed edge reaches the mesh");
    assert!(
        clearance.skipped_checks() > 10 * clearance.full_checks(),
        "{} skipped, {} full before frame {first}",
        clearance.skipped_checks(),
        clearance.full_checks()
    );
}

#[test]
fn a_still_pose_or_a_moving_rigid_one_is_checked_in_full_once() {
    let rig = rig(&common::humanoid(), Method::Harmonic);
    let still = vec![rig.cage.clone(); 50];
    let (clearance, _) = check_all(&rig, still);
    assert_eq!(
        (clearance.full_checks(), clearance.skipped_checks()),
        (1, 49)
    );
    // Translations change no triangle and move the mesh with the cage: nothing to check,
    // however far the rig walks (up to the rounding allowance of larger coordinates).
    let walking = (0..50).map(|k| {
        let offset = Vec2::new(3.7, -2.1) * k as f32;
        rig.cage.iter().map(|p| *p + offset).collect()
    });
    let (clearance, _) = check_all(&rig, walking);
    assert_eq!(
        (clearance.full_checks(), clearance.skipped_checks()),
        (1, 49)
    );
}

#[test]
fn a_check_without_a_binding_checks_every_pose() {
    let cage = common::star();
    let (rest, triangles) = mesh_inside(&cage, 16);
    let binding = bind(&cage, &rest, &BindSettings::default()).unwrap();
    let unbound = Rig {
        cage: cage.vertices().iter().map(|v| v.as_vec2()).collect(),
        check: PoseCheck::new(&rest, &triangles),
        rest,
        triangles,
        binding,
    };
    let (clearance, _) = check_all(&unbound, vec![unbound.cage.clone(); 5]);
    assert_eq!(
        (clearance.full_checks(), clearance.skipped_checks()),
        (5, 0)
    );
}

#[test]
fn a_binding_of_another_mesh_is_refused() {
    let cage = common::convex();
    let (rest, triangles) = mesh_inside(&cage, 10);
    let binding = bind(&cage, &rest[1..], &BindSettings::default()).unwrap();
    let error = PoseCheck::for_binding(&rest, &triangles, &binding).unwrap_err();
    assert_eq!(
        error,
        MeshMismatch {
            binding: rest.len() - 1,
            mesh: rest.len()
        }
    );
    assert!(error.to_string().contains(&rest.len().to_string()));
}

/// Checks the poses `rest + x change` for `x` in `steps` even steps up to `last`, both ways, until
/// a few frames after the first problem; returns whether there was one.
fn attack(rig: &Rig, change: &[Vec2], last: f32, steps: usize) -> bool {
    let mut clearance = Clearance::default();
    let mut since_problem = None;
    for step in 0..=steps {
        let x = last * step as f32 / steps as f32;
        let pose: Vec<Vec2> = rig
            .cage
            .iter()
            .zip(change)
            .map(|(p, d)| *p + *d * x)
            .collect();
        let posed = rig.binding.deform(&pose).unwrap();
        let full = rig.check.check(&pose, &posed);
        assert_eq!(
            rig.check.check_moving(&mut clearance, &pose, &posed),
            full,
            "x {x}"
        );
        if !full.is_empty() {
            since_problem = Some(since_problem.map_or(0, |n| n + 1));
        }
        if since_problem > Some(5) {
            break;
        }
    }
    since_problem.is_some()
}

#[test]
fn a_pose_change_that_closes_the_gap_to_the_cage_fastest_is_caught() {
    // The mesh vertex nearest a cage edge, and the change that moves that edge towards it and
    // every other cage vertex away (so the vertex, held by all the weights, moves outwards).
    // The vertex's weights are mostly that edge's, so it follows the edge and the gap closes
    // slowly: the poses go on until the mesh leaves the cage.
    for cage in [common::u_shape(), common::humanoid(), common::star()] {
        let rig = rig(&cage, Method::Harmonic);
        let n = rig.cage.len();
        let (mut nearest, mut edge) = (f64::INFINITY, 0);
        for p in &rig.rest {
            for (j, a, b) in cage.edges() {
                let d = (*p - a).perp_dot(b - a).abs() / (b - a).length();
                let along = (*p - a).dot(b - a) / (b - a).length_squared();
                if (0.0..=1.0).contains(&along) && d < nearest {
                    (nearest, edge) = (d, j);
                }
            }
        }
        let (a, b) = (rig.cage[edge], rig.cage[(edge + 1) % n]);
        let outward = (b - a).normalize().perp()
            * if cage.is_counter_clockwise() {
                -1.0
            } else {
                1.0
            };
        let change: Vec<Vec2> = (0..n)
            .map(|i| {
                if i == edge || i == (edge + 1) % n {
                    -outward
                } else {
                    outward
                }
            })
            .collect();
        assert!(
            attack(&rig, &change, 50.0 * nearest as f32, 2000),
            "the attack pushes the mesh out of the cage"
        );
    }
}
