//! Containment: at bind time and for posed frames, each problem named with its indices.

use crate::common;

use glam::{DVec2, Vec2};
use harmonic_cage::{PoseCheck, Problem, check_rest};

/// A 2 x 1 strip of four triangles over six vertices, inside `u_shape`'s base.
fn strip(x0: f64, y0: f64, w: f64, h: f64) -> (Vec<DVec2>, Vec<[u32; 3]>) {
    let p = |i: f64, j: f64| DVec2::new(x0 + i * w, y0 + j * h);
    let positions = vec![
        p(0.0, 0.0),
        p(1.0, 0.0),
        p(2.0, 0.0),
        p(0.0, 1.0),
        p(1.0, 1.0),
        p(2.0, 1.0),
    ];
    let triangles = vec![[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]];
    (positions, triangles)
}

#[test]
fn a_mesh_inside_the_cage_is_clean() {
    let cage = common::u_shape();
    let (positions, triangles) = strip(0.2, 0.2, 1.0, 0.5);
    assert_eq!(check_rest(&cage, &positions, &triangles), vec![]);
}

#[test]
fn vertices_outside_are_named_with_their_distance() {
    let cage = common::u_shape();
    let (mut positions, triangles) = strip(0.2, 0.2, 1.0, 0.5);
    positions[5] = DVec2::new(3.0, 0.7); // 0.6 right of the U
    let problems = check_rest(&cage, &positions, &triangles);
    assert!(problems.iter().any(|p| matches!(p, Problem::VertexOutside { vertex: 5, distance } if (distance - 0.6).abs() < 1e-12)), "{problems:?}");
}

#[test]
fn an_edge_between_inside_vertices_that_leaves_a_concave_cage_is_found() {
    // Both end points inside the U's legs, the edge across the gap between them.
    let cage = common::u_shape();
    let positions = vec![
        DVec2::new(0.5, 5.0),
        DVec2::new(1.9, 5.0),
        DVec2::new(1.9, 6.0),
    ];
    let triangles = vec![[0, 1, 2]];
    let problems = check_rest(&cage, &positions, &triangles);
    assert!(
        problems
            .iter()
            .all(|p| !matches!(p, Problem::VertexOutside { .. }))
    );
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::EdgeCrossesCage { edge: [0, 1], .. })),
        "{problems:?}"
    );
}

#[test]
fn bad_triangle_indices_are_reported_not_a_panic() {
    let cage = common::u_shape();
    let (positions, _) = strip(0.2, 0.2, 1.0, 0.5);
    let problems = check_rest(&cage, &positions, &[[0, 1, 9]]);
    assert_eq!(
        problems,
        vec![Problem::BadTriangle {
            triangle: 0,
            vertex: 9
        }]
    );
}

#[test]
fn posed_frames_report_flips_crossings_and_a_tangled_cage() {
    let cage = common::convex();
    let rest_cage: Vec<Vec2> = cage.vertices().iter().map(|v| v.as_vec2()).collect();
    let (rest, triangles) = strip(1.0, 1.0, 1.0, 1.0);
    let check = PoseCheck::new(&rest, &triangles);
    let rest_f32: Vec<Vec2> = rest.iter().map(|v| v.as_vec2()).collect();
    assert_eq!(check.check(&rest_cage, &rest_f32), vec![]);

    // Fold vertex 4 over the strip's bottom edge: triangles around it flip.
    let mut folded = rest_f32.clone();
    folded[4] = Vec2::new(2.0, 0.5);
    let problems = check.check(&rest_cage, &folded);
    assert!(
        problems.contains(&Problem::FlippedTriangle { triangle: 0 }),
        "{problems:?}"
    );

    // Pull vertex 2 far outside: its edges cross the cage.
    let mut out = rest_f32.clone();
    out[2] = Vec2::new(20.0, 1.0);
    let problems = check.check(&rest_cage, &out);
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::EdgeCrossesCage { edge: [1, 2], .. })),
        "{problems:?}"
    );

    // Swap two cage vertices: the posed cage crosses itself.
    let mut tangled = rest_cage.clone();
    tangled.swap(1, 2);
    let problems = check.check(&tangled, &rest_f32);
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::CageSelfIntersection { .. })),
        "{problems:?}"
    );
}

/// The square `[0, side]^2` as a posed cage, counter-clockwise.
fn square(side: f32) -> Vec<Vec2> {
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .map(|[x, y]| Vec2::new(x, y) * side)
        .to_vec()
}

/// An `n x n` grid mesh over `[lo, hi]^2`.
fn grid_mesh(n: u32, lo: f64, hi: f64) -> (Vec<DVec2>, Vec<[u32; 3]>) {
    let h = (hi - lo) / n as f64;
    let positions = (0..=n)
        .flat_map(|j| (0..=n).map(move |i| DVec2::new(lo + i as f64 * h, lo + j as f64 * h)))
        .collect();
    let at = |i: u32, j: u32| j * (n + 1) + i;
    let triangles = (0..n)
        .flat_map(|j| (0..n).map(move |i| (i, j)))
        .flat_map(|(i, j)| {
            [
                [at(i, j), at(i + 1, j), at(i + 1, j + 1)],
                [at(i, j), at(i + 1, j + 1), at(i, j + 1)],
            ]
        })
        .collect();
    (positions, triangles)
}

fn uniform(rng: &mut common::Lcg, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.next()
}

#[test]
fn checking_the_boundary_finds_every_mesh_that_leaves_the_cage() {
    let (rest, triangles) = grid_mesh(20, 0.5, 3.5);
    let check = PoseCheck::new(&rest, &triangles);
    let all_edges = harmonic_cage::mesh_edges(&triangles).len();
    assert_eq!(check.checked_edges(), 80, "the boundary of a 20 x 20 grid");
    assert!(check.checked_edges() * 10 < all_edges);
    let mut rng = common::Lcg(7);
    let (mut left, mut agreed) = (0, 0);
    for _ in 0..300 {
        // A smooth, injective warp of the mesh (a shift, a stretch and a gentle wave) and a cage
        // that is the unit square scaled about its centre: sometimes the mesh fits, sometimes not.
        let shift = DVec2::new(uniform(&mut rng, -1.0, 1.0), uniform(&mut rng, -1.0, 1.0));
        let stretch = uniform(&mut rng, 0.8, 1.3);
        let wave = uniform(&mut rng, 0.0, 0.3);
        let posed: Vec<Vec2> = rest
            .iter()
            .map(|p| {
                let q = (*p - 2.0) * stretch + 2.0 + shift;
                (q + DVec2::new(0.0, wave * (q.x * 1.7).sin())).as_vec2()
            })
            .collect();
        let s = uniform(&mut rng, 1.8, 2.4);
        let cage_pose: Vec<Vec2> = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
            .map(|[x, y]| Vec2::new((2.0 + x * s) as f32, (2.0 + y * s) as f32))
            .to_vec();
        let posed_cage = harmonic_cage::Cage::from_vec2(&cage_pose).unwrap();
        let posed_f64: Vec<DVec2> = posed.iter().map(|p| p.as_dvec2()).collect();
        // The full check: every vertex and every edge against the posed cage.
        let outside = !check_rest(&posed_cage, &posed_f64, &triangles).is_empty();
        let found = check.check(&cage_pose, &posed);
        assert!(
            found
                .iter()
                .all(|p| !matches!(p, Problem::FlippedTriangle { .. })),
            "the warp does not fold"
        );
        assert_eq!(
            outside,
            !found.is_empty(),
            "shift {shift}, stretch {stretch}, cage {s}"
        );
        left += outside as usize;
        agreed += 1;
    }
    assert!(
        left > 30 && left < 270,
        "both cases occur: {left} of {agreed}"
    );
}

#[test]
fn pose_checks_see_lone_vertices_two_sided_meshes_and_keep_triangle_indices() {
    let square = square(4.0);
    // Vertices in no triangle are checked on their own.
    let rest = [DVec2::new(1.0, 1.0), DVec2::new(2.0, 2.0)];
    let check = PoseCheck::new(&rest, &[]);
    let problems = check.check(&square, &[Vec2::new(1.0, 1.0), Vec2::new(9.0, 2.0)]);
    assert!(
        matches!(problems[..], [Problem::VertexOutside { vertex: 1, .. }]),
        "{problems:?}"
    );

    // A vertex whose only triangle has no area is on no boundary edge: checked on its own too.
    let rest = [
        DVec2::new(1.0, 1.0),
        DVec2::new(2.0, 1.0),
        DVec2::new(3.0, 1.0),
    ];
    let check = PoseCheck::new(&rest, &[[0, 1, 2]]);
    let problems = check.check(
        &square,
        &[
            Vec2::new(1.0, 1.0),
            Vec2::new(9.0, 1.0),
            Vec2::new(3.0, 1.0),
        ],
    );
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::VertexOutside { vertex: 1, .. })),
        "{problems:?}"
    );

    // A two-sided mesh (every triangle twice, once each way) has no edge of a single triangle,
    // yet a vertex pulled outside is still found.
    let (rest, one_side) = grid_mesh(4, 1.0, 3.0);
    let two_sided: Vec<[u32; 3]> = one_side
        .iter()
        .flat_map(|t| [*t, [t[0], t[2], t[1]]])
        .collect();
    let check = PoseCheck::new(&rest, &two_sided);
    let mut posed: Vec<Vec2> = rest.iter().map(|p| p.as_vec2()).collect();
    posed[4] = Vec2::new(6.0, posed[4].y); // the bottom-right corner, dragged out
    assert!(!check.check(&square, &posed).is_empty());

    // Problems name triangles by their index in the caller's list, even when a bad one is dropped.
    let rest = [
        DVec2::new(1.0, 1.0),
        DVec2::new(3.0, 1.0),
        DVec2::new(2.0, 3.0),
    ];
    let check = PoseCheck::new(&rest, &[[0, 1, 7], [0, 1, 2]]);
    let folded = [
        Vec2::new(1.0, 1.0),
        Vec2::new(3.0, 1.0),
        Vec2::new(2.0, 0.5),
    ];
    assert!(
        check
            .check(&square, &folded)
            .contains(&Problem::FlippedTriangle { triangle: 1 })
    );
}

/// A square cage with a notch cut down from its top edge; the notch's walls have vertices at
/// `(1, 1)` and `(3, 1)`, so the line `y = 1` meets the boundary only at those two vertices while
/// running through the notch between them.
fn notched() -> Vec<Vec2> {
    [
        [0.0, 0.0],
        [4.0, 0.0],
        [4.0, 4.0],
        [3.0, 4.0],
        [3.0, 1.0],
        [3.0, 0.5],
        [1.0, 0.5],
        [1.0, 1.0],
        [1.0, 4.0],
        [0.0, 4.0],
    ]
    .map(|[x, y]| Vec2::new(x, y))
    .to_vec()
}

#[test]
fn an_edge_that_leaves_through_two_cage_vertices_is_found() {
    // Both ends inside the square beside the notch, the edge through the notch's wall vertices:
    // no proper crossing anywhere, yet its middle is outside.
    let cage_pose = notched();
    let cage = harmonic_cage::Cage::from_vec2(&cage_pose).unwrap();
    let rest = vec![
        DVec2::new(0.5, 1.0),
        DVec2::new(3.5, 1.0),
        DVec2::new(3.5, 3.0),
        DVec2::new(0.5, 3.0),
    ];
    let problems = check_rest(&cage, &rest, &[[0, 1, 2]]);
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::EdgeCrossesCage { edge: [0, 1], .. })),
        "{problems:?}"
    );
    // The same edge moved a little down runs below the notch: clean. And an edge along the
    // notch's floor (on the boundary, touching at both ends) is allowed.
    let below = [
        DVec2::new(0.5, 0.25),
        DVec2::new(3.5, 0.25),
        DVec2::new(2.0, 0.1),
    ];
    assert_eq!(check_rest(&cage, &below, &[[0, 1, 2]]), vec![]);
    let along_floor = [
        DVec2::new(1.0, 0.5),
        DVec2::new(3.0, 0.5),
        DVec2::new(2.0, 0.1),
    ];
    assert_eq!(check_rest(&cage, &along_floor, &[[0, 1, 2]]), vec![]);

    // A triangle wholly outside, one edge ending on the line of a cage edge: its vertices are
    // outside, but no edge leaves the cage (none ever was in it).
    let square = harmonic_cage::Cage::from_vec2(&square(10.0)).unwrap();
    let outside = [
        DVec2::new(5.0, -1.0),
        DVec2::new(12.0, 0.0),
        DVec2::new(6.0, -2.0),
    ];
    let problems = check_rest(&square, &outside, &[[0, 1, 2]]);
    assert_eq!(problems.len(), 3, "{problems:?}");
    assert!(
        problems
            .iter()
            .all(|p| matches!(p, Problem::VertexOutside { .. })),
        "{problems:?}"
    );

    // Per frame: a thin strip under the notch, its top edge then raised onto that line.
    let strip = [
        DVec2::new(0.5, 0.35),
        DVec2::new(3.5, 0.35),
        DVec2::new(0.5, 0.3),
        DVec2::new(3.5, 0.3),
    ];
    let check = PoseCheck::new(&strip, &[[2, 1, 0], [2, 3, 1]]);
    let at_rest: Vec<Vec2> = strip.iter().map(|p| p.as_vec2()).collect();
    assert_eq!(check.check(&cage_pose, &at_rest), vec![]);
    let mut raised = at_rest.clone();
    raised[0].y = 1.0;
    raised[1].y = 1.0;
    let problems = check.check(&cage_pose, &raised);
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::EdgeCrossesCage { edge: [0, 1], .. })),
        "{problems:?}"
    );
}

#[test]
fn every_outside_boundary_vertex_is_named_when_a_whole_piece_leaves() {
    // Two separate squares; the second is moved wholly outside the cage without crossing it.
    let square = square(10.0);
    let (first, triangles) = grid_mesh(3, 1.0, 2.0);
    let (second, _) = grid_mesh(3, 5.0, 6.0);
    let offset = first.len() as u32;
    let rest: Vec<DVec2> = first.iter().chain(&second).copied().collect();
    let all: Vec<[u32; 3]> = triangles
        .iter()
        .copied()
        .chain(triangles.iter().map(|t| t.map(|v| v + offset)))
        .collect();
    let check = PoseCheck::new(&rest, &all);
    let mut posed: Vec<Vec2> = rest.iter().map(|p| p.as_vec2()).collect();
    assert_eq!(check.check(&square, &posed), vec![]);
    for p in &mut posed[offset as usize..] {
        p.x += 20.0;
    }
    let outside: Vec<u32> = check
        .check(&square, &posed)
        .iter()
        .filter_map(|p| match p {
            Problem::VertexOutside { vertex, .. } => Some(*vertex),
            _ => None,
        })
        .collect();
    // The second square's 12 boundary vertices of its 16, and none of the first's.
    assert_eq!(outside.len(), 12, "{outside:?}");
    assert!(outside.iter().all(|&v| v >= offset));

    // A mesh that fills the cage exactly (its boundary on the cage's) is inside.
    let (exact, triangles) = grid_mesh(4, 0.0, 10.0);
    let check = PoseCheck::new(&exact, &triangles);
    let posed: Vec<Vec2> = exact.iter().map(|p| p.as_vec2()).collect();
    assert_eq!(check.check(&square, &posed), vec![]);
}

#[test]
fn huge_infinite_and_nan_positions_are_problems_not_panics() {
    // A four-vertex cage leaves four of the box test's eight lanes empty; a point beyond `f32`
    // range makes an infinite box, which must not reach them.
    let square = square(1.0);
    let cage = harmonic_cage::Cage::from_vec2(&square).unwrap();
    let far = [
        DVec2::new(-1e39, -1e39),
        DVec2::new(1e39, -1e39),
        DVec2::new(0.0, 1e39),
    ];
    let problems = check_rest(&cage, &far, &[[0, 1, 2]]);
    assert!(
        problems
            .iter()
            .any(|p| matches!(p, Problem::VertexOutside { .. })),
        "{problems:?}"
    );

    let (rest, triangles) = grid_mesh(3, 0.2, 0.8);
    let check = PoseCheck::new(&rest, &triangles);
    for bad in [f32::INFINITY, f32::NAN] {
        let mut posed: Vec<Vec2> = rest.iter().map(|p| p.as_vec2()).collect();
        posed[0] = Vec2::new(bad, 0.5);
        posed[3] = Vec2::new(3.0, 0.2); // a corner dragged outside, on the same boundary as vertex 0
        let problems = check.check(&square, &posed);
        assert!(
            problems
                .iter()
                .any(|p| matches!(p, Problem::VertexOutside { vertex: 3, .. })),
            "{bad}: {problems:?}"
        );
    }
}
