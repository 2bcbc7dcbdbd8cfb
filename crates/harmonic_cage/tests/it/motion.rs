//! Straight-line motions between two poses: [`first_cage_fault`] and [`first_triangle_fold`]
//! find the first time the cage stops being simple or a triangle folds, exactly where a fixed
//! set of samples misses it (the mirrored key that collapses the cage half way), in agreement with
//! dense sampling on random motions, and confirmed geometrically at the time they report.

use glam::{DVec2, Vec2};
use harmonic_cage::{
    Cage, FirstFault, MotionError, MotionFault, first_cage_fault, first_triangle_fold,
};
use proptest::prelude::*;

fn points(p: &[[f32; 2]]) -> Vec<Vec2> {
    p.iter().map(|&p| Vec2::from(p)).collect()
}

/// The pose at `t` of the straight-line motion, in `f64` (the motion the checks reason about).
fn pose_at(start: &[Vec2], end: &[Vec2], t: f64) -> Vec<DVec2> {
    start
        .iter()
        .zip(end)
        .map(|(a, b)| a.as_dvec2() + (b.as_dvec2() - a.as_dvec2()) * t)
        .collect()
}

fn fault(start: &[Vec2], end: &[Vec2]) -> Option<FirstFault> {
    first_cage_fault(start, end).expect("the start pose is a cage")
}

const SQUARE: [[f32; 2]; 4] = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];

/// The time and the triangle of the first fold of a motion that has one.
fn first_fold(start: &[Vec2], end: &[Vec2], triangles: &[[u32; 3]]) -> (f64, u32) {
    let first = first_triangle_fold(start, end, triangles)
        .unwrap()
        .expect("a fold");
    match first.fault {
        MotionFault::TriangleFolds { triangle, .. } => (first.t, triangle),
        other => panic!("not a fold: {other}"),
    }
}

#[test]
fn a_mirrored_key_collapses_the_cage_half_way() {
    // The square mirrored about x = 1: both poses are cages, and every vertex reaches x = 1 at
    // t = 1/2, which 8 evenly spaced samples (k / 9) never land on.
    let start = points(&SQUARE);
    let end = points(&[[2.0, 0.0], [0.0, 0.0], [0.0, 2.0], [2.0, 2.0]]);
    assert!(Cage::from_vec2(&end).is_ok());
    for k in 1..=8 {
        let pose = pose_at(&start, &end, f64::from(k) / 9.0);
        assert!(Cage::new(pose).is_ok(), "sample {k} is a cage");
    }
    let first = fault(&start, &end).expect("the motion collapses the cage");
    assert!((first.t - 0.5).abs() < 1e-6, "{first}");
    assert!(
        matches!(first.fault, MotionFault::VerticesMeet { .. }),
        "{first}"
    );
    assert!(Cage::new(pose_at(&start, &end, first.t)).is_err());
}

#[test]
fn a_vertex_that_touches_an_edge_and_backs_off_is_reported() {
    // Edge 0 turns about (0, 0) while vertex 3 moves in a straight line: their orientation is
    // 4 (1 - 2t)^2, zero only at t = 1/2 (a double root), where the vertex touches the edge at
    // (2, 0) and then backs off the way it came.
    let start = points(&[
        [0.0, 0.0],
        [4.0, 4.0],
        [6.0, 10.0],
        [1.0, 2.0],
        [-2.0, 10.0],
    ]);
    let end = points(&[
        [0.0, 0.0],
        [4.0, -4.0],
        [6.0, 10.0],
        [3.0, -2.0],
        [-2.0, 10.0],
    ]);
    for t in [0.0, 0.25, 0.45, 0.499] {
        assert!(Cage::new(pose_at(&start, &end, t)).is_ok(), "t = {t}");
    }
    assert!(Cage::new(pose_at(&start, &end, 0.5)).is_err());
    let first = fault(&start, &end).expect("the touch is found");
    assert!((first.t - 0.5).abs() < 1e-6, "{first}");
    match first.fault {
        MotionFault::VertexTouchesEdge {
            vertex: 3,
            edge: 0,
            x,
            y,
            ..
        } => assert!(DVec2::new(x, y).distance(DVec2::new(2.0, 0.0)) < 1e-6),
        other => panic!("expected vertex 3 on edge 0, got {other}"),
    }
}

#[test]
fn a_vertex_sliding_along_an_edge_line_is_caught_where_it_reaches_the_edge() {
    // A comb: vertices 1, 4 and 5 on y = 0. Vertex 4 slides left along that line (collinear
    // with edge 0 all the time) and reaches vertex 1, the end of edge 0, at t = 1/2.
    let start = points(&[
        [0.0, 0.0],
        [1.0, 0.0],
        [1.0, 1.0],
        [2.0, 1.0],
        [2.0, 0.0],
        [3.0, 0.0],
        [3.0, 2.0],
        [0.0, 2.0],
    ]);
    let mut end = start.clone();
    end[4] = Vec2::new(0.0, 0.0);
    let first = fault(&start, &end).expect("the slide is caught");
    assert!((first.t - 0.5).abs() < 1e-9, "{first}");
}

#[test]
fn a_vertex_crossing_an_edge_and_edges_folding_are_named() {
    // The apex of a house goes straight down through the floor (edge 0), reaching y = 0 at
    // t = 5/7.
    let start = points(&[[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 2.5], [0.0, 2.0]]);
    let mut end = start.clone();
    end[3] = Vec2::new(1.0, -1.0);
    let first = fault(&start, &end).unwrap();
    assert!((first.t - 5.0 / 7.0).abs() < 1e-9, "{first}");
    assert!(
        matches!(
            first.fault,
            MotionFault::VertexTouchesEdge {
                vertex: 3,
                edge: 0,
                ..
            }
        ),
        "{first}"
    );
    // Vertex 2 of the square coming down next to its own edge: at t = 2/3 it lies on edge 0
    // and edge 1 lies along edge 0, back the way it came; the first found is named.
    let first = fault(
        &points(&SQUARE),
        &points(&[[0.0, 0.0], [2.0, 0.0], [1.0, -1.0], [0.0, 2.0]]),
    )
    .unwrap();
    assert!((first.t - 2.0 / 3.0).abs() < 1e-9, "{first}");
    assert!(
        matches!(
            first.fault,
            MotionFault::EdgesFold { vertex: 1, .. }
                | MotionFault::VertexTouchesEdge {
                    vertex: 2,
                    edge: 0,
                    ..
                }
        ),
        "{first}"
    );
    // A triangle whose apex comes down onto the middle of its base: at t = 1/2 the apex is on
    // the base, the angles at both base vertices close to zero.
    let start = points(&[[0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]);
    let end = points(&[[0.0, 0.0], [2.0, 0.0], [1.0, -1.0]]);
    let first = fault(&start, &end).unwrap();
    assert!((first.t - 0.5).abs() < 1e-9, "{first}");
    // The angle at vertex 1 of a thin spike closes: vertex 0 swings onto edge 1's line, the
    // same side as vertex 2.
    let start = points(&[[0.0, 1.0], [0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [-1.0, 3.0]]);
    let end = points(&[[2.0, -1.0], [0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [-1.0, 3.0]]);
    let first = fault(&start, &end).unwrap();
    let pose = pose_at(&start, &end, first.t);
    assert!(
        (pose[0] - pose[1]).perp_dot(pose[2] - pose[1]).abs() < 1e-9,
        "{first}"
    );
    assert!(Cage::new(pose_at(&start, &end, first.t + 1e-6)).is_err());
    assert!(Cage::new(pose_at(&start, &end, first.t - 1e-6)).is_ok());
}

#[test]
fn a_motion_that_stays_simple_reports_nothing_and_bad_input_is_refused() {
    let start = points(&SQUARE);
    let end: Vec<Vec2> = start
        .iter()
        .map(|p| *p * 3.0 + Vec2::new(5.0, -1.0))
        .collect();
    assert_eq!(fault(&start, &end), None);
    // The start itself touching is refused (nothing to find), not reported at t = 0.
    let bad = points(&[[0.0, 0.0], [2.0, 0.0], [0.0, 0.0], [0.0, 2.0]]);
    assert!(matches!(
        first_cage_fault(&bad, &end),
        Err(MotionError::StartNotACage(_))
    ));
    assert!(matches!(
        first_cage_fault(&start, &end[..3]),
        Err(MotionError::LengthMismatch { start: 4, end: 3 })
    ));
    let mut nan = end.clone();
    nan[1].x = f32::NAN;
    assert!(matches!(
        first_cage_fault(&start, &nan),
        Err(MotionError::NonFinite {
            vertex: 1,
            pose: "end"
        })
    ));
    // The end pose touching is the last moment, t = 1.
    let touching = points(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 2.0]]);
    let first = fault(&start, &touching).unwrap();
    assert!((first.t - 1.0).abs() < 1e-12, "{first}");
}

#[test]
fn triangles_fold_when_their_area_reaches_zero() {
    let start = points(&[[0.0, 0.0], [4.0, 4.0], [1.0, 2.0], [9.0, 9.0], [0.0, 0.0]]);
    let end = points(&[[0.0, 0.0], [4.0, -4.0], [3.0, -2.0], [9.0, 9.0], [0.0, 0.0]]);
    // Triangle 0: area 4 (1 - 2t)^2 touches zero at t = 1/2. Triangle 1 is flat at the start
    // (two corners at the origin) and skipped; triangle 2 names a missing vertex.
    let triangles = [[0, 1, 2], [0, 4, 1], [0, 1, 7]];
    let (t, triangle) = first_fold(&start, &end, &triangles);
    assert!((t - 0.5).abs() < 1e-6 && triangle == 0, "{t} {triangle}");
    // The earliest of several: triangle 1's apex crosses its base at t = 1/4.
    let start = points(&[[0.0, 0.0], [2.0, 0.0], [1.0, 1.0], [1.0, 1.0]]);
    let end = points(&[[0.0, 0.0], [2.0, 0.0], [1.0, -1.0], [1.0, -3.0]]);
    let (t, triangle) = first_fold(&start, &end, &[[0, 1, 2], [0, 1, 3]]);
    assert!((t - 0.25).abs() < 1e-12 && triangle == 1, "{t} {triangle}");
    assert_eq!(
        first_triangle_fold(&start, &start, &[[0, 1, 2]]).unwrap(),
        None
    );
}

#[test]
fn a_large_cage_moving_a_little_is_checked_quickly() {
    // 2000 vertices on a wobbly circle, four keys: the bounding boxes leave a few pairs each.
    let n = 2000;
    let key = |phase: f32, amplitude: f32| -> Vec<Vec2> {
        (0..n)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / n as f32;
                let r = 100.0 + amplitude * (7.0 * a + phase).sin();
                Vec2::new(r * a.cos(), r * a.sin())
            })
            .collect()
    };
    let keys = [key(0.0, 2.0), key(1.0, 3.0), key(2.0, 2.0), key(3.0, 1.0)];
    let clock = std::time::Instant::now();
    for pair in keys.windows(2) {
        assert_eq!(fault(&pair[0], &pair[1]), None);
    }
    // One vertex pushed far inward crosses the edges across the circle.
    let mut pushed = keys[1].clone();
    pushed[0] = Vec2::new(-150.0, 0.0);
    let first = fault(&keys[0], &pushed).unwrap();
    assert!(first.t < 1.0, "{first}");
    assert!(
        clock.elapsed().as_secs_f64() < 10.0,
        "took {:?}",
        clock.elapsed()
    );
}

/// A random simple polygon: star-shaped about its centre (sorted, separated angles, positive
/// radii), then scaled and moved, in `f32`.
fn star_polygon() -> impl Strategy<Value = Vec<Vec2>> {
    (
        3usize..10,
        proptest::collection::vec((0.2f64..1.0, 0.2f64..1.0), 10),
        -3i32..4,
        (-1e3f64..1e3, -1e3f64..1e3),
        0.0f64..1.0,
    )
        .prop_map(|(n, radii, exponent, (ox, oy), turn)| {
            let scale = 10f64.powi(exponent);
            let gaps: f64 = radii[..n].iter().map(|r| r.1).sum();
            let mut angle = turn * std::f64::consts::TAU;
            radii[..n]
                .iter()
                .map(|&(r, gap)| {
                    angle += gap / gaps * std::f64::consts::TAU;
                    let p = DVec2::new(ox, oy) + DVec2::from_angle(angle) * r * scale;
                    p.as_vec2()
                })
                .collect()
        })
}

/// The extent of both poses together: the length tolerances scale with it.
fn extent(start: &[Vec2], end: &[Vec2]) -> f64 {
    let (lo, hi) = start
        .iter()
        .chain(end)
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.as_dvec2()), hi.max(p.as_dvec2()))
        });
    (hi - lo).max_element()
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let s = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    p.distance(a + d * s)
}

/// Checks at the reported time that the pose is what the fault says (within round-off): the
/// vertex on the edge, the two vertices together, the two edges along each other.
fn confirm(start: &[Vec2], end: &[Vec2], first: &FirstFault) -> Result<(), TestCaseError> {
    let pose = pose_at(start, end, first.t);
    let n = pose.len();
    let tolerance = 1e-6 * extent(start, end);
    let gap = match first.fault {
        MotionFault::VertexTouchesEdge {
            vertex,
            edge,
            edge_end,
            ..
        } => segment_distance(pose[vertex], pose[edge], pose[edge_end]),
        MotionFault::VerticesMeet { vertex, next, .. } => pose[vertex].distance(pose[next]),
        MotionFault::EdgesFold { vertex, .. } => {
            let (a, b, c) = (
                pose[(vertex + n - 1) % n],
                pose[vertex],
                pose[(vertex + 1) % n],
            );
            // Along each other from the vertex: the nearer far end lies on the other edge (had
            // they pointed apart, its distance would be its edge's whole length).
            segment_distance(a, b, c).min(segment_distance(c, b, a))
        }
        _ => unreachable!("{first}"),
    };
    prop_assert!(gap <= tolerance, "{first}: off by {gap}");
    Ok(())
}

/// The first of `samples + 1` evenly spaced times in `[0, 1]` at which `bad` holds.
fn first_sampled(samples: u32, bad: impl Fn(f64) -> bool) -> Option<f64> {
    (0..=samples)
        .map(|k| f64::from(k) / f64::from(samples))
        .find(|&s| bad(s))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Random simple polygons moved to random ends (a displaced copy, a new random polygon
    /// about the same place, or the mirror image, each at random sizes and offsets): the exact
    /// answer is no later than the first of 10 000 samples that is not a cage, and at the time it
    /// gives, the pose is non-simple as it says (up to round-off).
    #[test]
    fn the_exact_first_fault_agrees_with_dense_sampling(
        start in star_polygon(),
        other in star_polygon(),
        kind in 0u8..3,
        shift in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 10),
        reach in 0.0f64..2.0,
    ) {
        prop_assume!(Cage::from_vec2(&start).is_ok());
        let n = start.len();
        let size = extent(&start, &start);
        let centre = start.iter().map(|p| p.as_dvec2()).sum::<DVec2>() / n as f64;
        let end: Vec<Vec2> = match kind {
            0 => start
                .iter()
                .zip(&shift)
                .map(|(p, &(dx, dy))| (p.as_dvec2() + DVec2::new(dx, dy) * reach * size).as_vec2())
                .collect(),
            1 => (0..n)
                .map(|i| {
                    let q = other[i % other.len()].as_dvec2();
                    (centre + (q - other[0].as_dvec2()) * size / extent(&other, &other)
                        + DVec2::new(shift[0].0, shift[0].1) * reach * size * 0.3)
                        .as_vec2()
                })
                .collect(),
            _ => start
                .iter()
                .map(|p| DVec2::new(2.0 * centre.x - f64::from(p.x), f64::from(p.y)).as_vec2())
                .collect(),
        };
        let exact = first_cage_fault(&start, &end).unwrap();
        let sampled = first_sampled(10_000, |s| Cage::new(pose_at(&start, &end, s)).is_err());
        if let Some(s) = sampled {
            let first = exact.as_ref();
            prop_assert!(first.is_some_and(|f| f.t <= s + 1e-4), "sampled {s}, exact {first:?}");
        }
        if let Some(first) = &exact {
            prop_assert!(first.t > 0.0 && first.t <= 1.0);
            confirm(&start, &end, first)?;
        }
    }

    /// The same for triangles: random corners moving to random ends. The exact first fold is
    /// no later than the first of 10 000 samples where a triangle's area has lost its start
    /// sign, and at its time that triangle's area is zero up to round-off.
    #[test]
    fn the_exact_first_fold_agrees_with_dense_sampling(
        corners in proptest::collection::vec(((-1.0f64..1.0, -1.0f64..1.0), (-1.0f64..1.0, -1.0f64..1.0)), 3..7),
        triangles in proptest::collection::vec((0u32..7, 0u32..7, 0u32..7), 1..6),
        exponent in -3i32..4,
        (ox, oy) in (-1e3f64..1e3, -1e3f64..1e3),
    ) {
        let scale = 10f64.powi(exponent);
        let place = |(x, y): (f64, f64)| (DVec2::new(ox, oy) + DVec2::new(x, y) * scale).as_vec2();
        let start: Vec<Vec2> = corners.iter().map(|c| place(c.0)).collect();
        let end: Vec<Vec2> = corners.iter().map(|c| place(c.1)).collect();
        let triangles: Vec<[u32; 3]> = triangles.iter().map(|&(a, b, c)| [a, b, c]).collect();
        let area = |pose: &[DVec2], t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| pose[v as usize]);
            (b - a).perp_dot(c - a)
        };
        let valid = |t: &[u32; 3]| t.iter().all(|&v| (v as usize) < start.len());
        let start_pose = pose_at(&start, &end, 0.0);
        let signs: Vec<f64> = triangles
            .iter()
            .map(|t| if valid(t) { area(&start_pose, t).signum() * f64::from(area(&start_pose, t) != 0.0) } else { 0.0 })
            .collect();
        let exact = first_triangle_fold(&start, &end, &triangles).unwrap();
        let sampled = first_sampled(10_000, |s| {
            let pose = pose_at(&start, &end, s);
            triangles.iter().zip(&signs).any(|(t, &sign)| sign != 0.0 && area(&pose, t) * sign <= 0.0)
        });
        if let Some(s) = sampled {
            let first = exact.as_ref();
            prop_assert!(first.is_some_and(|f| f.t <= s + 1e-4), "sampled {s}, exact {first:?}");
        }
        if let Some(first) = &exact {
            let MotionFault::TriangleFolds { triangle, .. } = first.fault else {
                unreachable!("{first}");
            };
            let t = &triangles[triangle as usize];
            prop_assert!(signs[triangle as usize] != 0.0);
            let pose = pose_at(&start, &end, first.t);
            let [a, b, c] = t.map(|v| pose[v as usize]);
            // Zero area, relative to the triangle's edges then.
            let size = (b - a).length() * (c - a).length() + (extent(&start, &end)).powi(2) * 1e-9;
            prop_assert!(area(&pose, t).abs() <= 1e-6 * size, "{first}: area {}", area(&pose, t));
        }
    }
}
