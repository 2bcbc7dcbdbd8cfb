//! `Cage::new`'s self-intersection test on both of its paths: the all-pairs search (up to 64
//! vertices) and the sweep line (above), on each degeneracy a polygon has, and on cages of
//! 200 000 vertices. A refusal must name two edges that really meet, checked here with the exact
//! predicate itself.

use glam::DVec2;
use harmonic_cage::{Cage, CageError};

fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    let coord = |p: DVec2| robust::Coord { x: p.x, y: p.y };
    robust::orient2d(coord(a), coord(b), coord(c))
}

fn within_box(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.cmpge(a.min(b)).all() && p.cmple(a.max(b)).all()
}

/// Whether the closed segments share a point, exactly.
fn touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    (o1 * o2 < 0.0 && o3 * o4 < 0.0)
        || (o1 == 0.0 && within_box(a, b, c))
        || (o2 == 0.0 && within_box(a, b, d))
        || (o3 == 0.0 && within_box(c, d, a))
        || (o4 == 0.0 && within_box(c, d, b))
}

/// The edges `Cage::new` names for `points`, after checking that they really meet where they
/// should not: not consecutive and touching, or consecutive and folding back.
fn refused(points: &[DVec2]) -> (usize, usize) {
    let n = points.len();
    let err = Cage::new(points.iter().copied()).expect_err("a self-intersecting polygon");
    let CageError::SelfIntersection {
        first,
        first_end,
        second,
        second_end,
        x,
        y,
    } = err
    else {
        panic!("{err}");
    };
    assert!(first < second && second < n, "{err}");
    assert_eq!((first_end, second_end), ((first + 1) % n, (second + 1) % n));
    assert!(x.is_finite() && y.is_finite(), "{err}");
    let (a, b) = (points[first], points[first_end]);
    let (c, d) = (points[second], points[second_end]);
    if first_end == second || second_end == first {
        // Consecutive: the second folds back along the first.
        let (p, q, r) = if first_end == second {
            (a, b, d)
        } else {
            (c, d, b)
        };
        assert!(
            orient(p, q, r) == 0.0 && (q - p).dot(r - q) < 0.0,
            "{err}: consecutive edges that do not fold back"
        );
    } else {
        assert!(touch(a, b, c, d), "{err}: the edges do not meet");
    }
    (first, second)
}

fn points(list: &[(i32, i32)]) -> Vec<DVec2> {
    list.iter()
        .map(|&(x, y)| DVec2::new(x.into(), y.into()))
        .collect()
}

/// The same polygon with every edge cut into `pieces` equal parts (the coordinates scaled by
/// `pieces` first, so the new vertices are integers, exactly on their edges): the same shape,
/// past the size where `Cage::new` switches to the sweep.
fn subdivided(polygon: &[DVec2], pieces: u32) -> Vec<DVec2> {
    let scale = f64::from(pieces);
    let n = polygon.len();
    (0..n)
        .flat_map(|i| {
            let (a, b) = (polygon[i] * scale, polygon[(i + 1) % n] * scale);
            (0..pieces).map(move |k| a + (b - a) / scale * f64::from(k))
        })
        .collect()
}

/// Each degeneracy, accepted or refused alike by both paths.
#[test]
fn both_paths_decide_each_degeneracy_alike() {
    let cases: [(&str, bool, &[(i32, i32)]); 11] = [
        ("square", true, &[(0, 0), (4, 0), (4, 4), (0, 4)]),
        (
            "C with two vertical edges on one line, apart",
            true,
            &[
                (0, 0),
                (4, 0),
                (4, 4),
                (0, 4),
                (0, 3),
                (2, 3),
                (2, 1),
                (0, 1),
            ],
        ),
        (
            "comb with collinear horizontal edges",
            true,
            &[
                (0, 0),
                (5, 0),
                (5, 1),
                (1, 1),
                (1, 2),
                (5, 2),
                (5, 3),
                (0, 3),
            ],
        ),
        ("bow tie", false, &[(0, 0), (2, 2), (2, 0), (0, 2)]),
        (
            "vertex on a non-adjacent edge",
            false,
            &[(0, 0), (4, 0), (4, 4), (2, 0), (0, 4)],
        ),
        (
            "vertex on a vertical edge",
            false,
            &[
                (0, 0),
                (3, 0),
                (3, 4),
                (0, 4),
                (0, 3),
                (2, 3),
                (3, 2),
                (1, 1),
                (0, 1),
            ],
        ),
        ("fold-back", false, &[(0, 0), (4, 0), (2, 0), (2, 3)]),
        (
            "horizontal edges overlapping",
            false,
            &[
                (0, 0),
                (4, 0),
                (4, 1),
                (3, 1),
                (3, 0),
                (1, 0),
                (1, 2),
                (0, 2),
            ],
        ),
        (
            "vertical edges overlapping",
            false,
            &[
                (0, 0),
                (4, 0),
                (4, 4),
                (0, 4),
                (0, 1),
                (1, 1),
                (1, 3),
                (0, 3),
            ],
        ),
        (
            "figure-eight pinch (vertices 1 and 4 the same point)",
            false,
            &[(0, 0), (2, 2), (4, 0), (4, 4), (2, 2), (0, 4)],
        ),
        (
            "two squares touching at a corner",
            false,
            &[
                (0, 0),
                (2, 0),
                (2, 2),
                (4, 2),
                (4, 4),
                (2, 4),
                (2, 2),
                (0, 2),
            ],
        ),
    ];
    for (name, simple, list) in cases {
        let small = points(list);
        let large = subdivided(&small, 20);
        assert!(small.len() <= 64 && large.len() > 64);
        for polygon in [small, large] {
            let mut reversed = polygon.clone();
            reversed.reverse();
            let transposed: Vec<DVec2> = polygon.iter().map(|p| DVec2::new(p.y, p.x)).collect();
            for polygon in [polygon, reversed, transposed] {
                if simple {
                    let cage = Cage::new(polygon.iter().copied());
                    assert!(cage.is_ok(), "{name}, {} vertices: {cage:?}", polygon.len());
                } else {
                    refused(&polygon);
                }
            }
        }
    }
}

/// `n` vertices on the unit circle.
fn circle(n: usize) -> Vec<DVec2> {
    (0..n)
        .map(|k| DVec2::from_angle(std::f64::consts::TAU * k as f64 / n as f64))
        .collect()
}

/// A comb of `teeth` horizontal teeth, each `length` long and 1 wide, 1 apart, on a spine from
/// `x = -1` to `0`: `4 teeth` vertices, and half its edges (long and parallel) crossed by one
/// vertical line, so the sweep's ordered set holds them all at once.
fn comb(teeth: usize, length: f64) -> Vec<DVec2> {
    let mut points = vec![DVec2::new(-1.0, 0.0)];
    for k in 0..teeth {
        let y = 2.0 * k as f64;
        if k > 0 {
            points.push(DVec2::new(0.0, y));
        }
        points.push(DVec2::new(length, y));
        points.push(DVec2::new(length, y + 1.0));
        if k + 1 < teeth {
            points.push(DVec2::new(0.0, y + 1.0));
        }
    }
    points.push(DVec2::new(-1.0, 2.0 * teeth as f64 - 1.0));
    points
}

/// The comb's vertex at the top end of tooth `k`.
fn tooth_tip(k: usize) -> usize {
    4 * k + 2
}

const LARGE: usize = 200_000;

#[test]
fn a_200k_vertex_circle_is_accepted_and_refused_with_one_vertex_moved() {
    let mut points = circle(LARGE);
    let cage = Cage::new(points.iter().copied()).expect("the circle is simple");
    assert_eq!(cage.len(), LARGE);
    // Vertex k moved out and a quarter turn on: both its edges cut across the circle, leaving it
    // near 53 degrees on.
    let k = 1234;
    points[k] = 2.0 * points[k].perp();
    let (first, second) = refused(&points);
    let moved = [(k + LARGE - 1) % LARGE, k];
    assert!(
        moved.contains(&first) || moved.contains(&second),
        "edges {first} and {second} do not include an edge of vertex {k}"
    );
}

#[test]
fn a_200k_vertex_comb_is_accepted_and_refused_with_one_vertex_moved() {
    let teeth = LARGE / 4;
    let points = comb(teeth, 1000.0);
    assert_eq!(points.len(), LARGE);
    Cage::new(points.iter().copied()).expect("the comb is simple");
    // Sheared, so that its long edges are not horizontal (every coordinate still exact).
    let shear = |p: DVec2| DVec2::new(p.x, p.y + p.x / 1024.0);
    let sheared: Vec<DVec2> = points.iter().copied().map(shear).collect();
    Cage::new(sheared.iter().copied()).expect("the sheared comb is simple");

    // A tooth's tip moved up across the next tooth, a crossing in the middle of the ordered set;
    // then onto the next tooth's lower edge, a touch.
    let k = teeth / 2 + 17;
    let tip = tooth_tip(k);
    let y = 2.0 * k as f64;
    for at in [DVec2::new(999.5, y + 2.5), DVec2::new(500.0, y + 2.0)] {
        for (polygon, at) in [(&points, at), (&sheared, shear(at))] {
            let mut changed = polygon.clone();
            changed[tip] = at;
            let (first, second) = refused(&changed);
            let moved = [tip - 1, tip];
            assert!(
                moved.contains(&first) || moved.contains(&second),
                "edges {first} and {second} do not include an edge of vertex {tip}"
            );
        }
    }
    // The first tooth's tip pinned on the last tooth's: a repeated vertex as far apart in the
    // polygon as it goes.
    let mut pinched = points.clone();
    pinched[tooth_tip(0)] = pinched[tooth_tip(teeth - 1) - 1];
    refused(&pinched);
}
