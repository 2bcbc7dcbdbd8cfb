//! The sweep against the all-pairs search: the same verdict on every polygon, and a reported pair
//! that really meets. Coordinates are mostly small integers, so that vertices land on other
//! edges, edges overlap, run vertically and repeat vertices far more often than at random.

use glam::DVec2;
use proptest::prelude::*;

use super::super::contact::{Contact, all_pairs, consecutive, edge, fold_back};
use super::first_contact;
use crate::geometry::segments_touch;

/// Drops repeated consecutive vertices (which `Cage::new` refuses before either search runs);
/// `None` if fewer than three are left.
fn cleaned(mut points: Vec<DVec2>) -> Option<Vec<DVec2>> {
    points.dedup();
    while points.len() > 1 && points.first() == points.last() {
        points.pop();
    }
    (points.len() >= 3).then_some(points)
}

/// Whether the contact names two edges that really meet where they should not.
fn real(vertices: &[DVec2], contact: &Contact) -> bool {
    let n = vertices.len();
    let Contact { first, second, .. } = *contact;
    if first >= second || second >= n {
        return false;
    }
    if consecutive(n, first, second) {
        // Consecutive edges are at fault only by folding back.
        let i = if (first + 1) % n == second {
            first
        } else {
            second
        };
        return fold_back(vertices, i).is_some();
    }
    let (a, b) = edge(vertices, first);
    let (c, d) = edge(vertices, second);
    segments_touch(a, b, c, d)
}

/// Both searches on `vertices`: the same verdict, and the sweep's pair real.
fn agree(vertices: &[DVec2]) -> Result<(), TestCaseError> {
    let expected = all_pairs(vertices);
    let found = first_contact(vertices);
    prop_assert_eq!(
        expected.is_some(),
        found.is_some(),
        "all pairs {:?}, sweep {:?} on {:?}",
        expected,
        found,
        vertices
    );
    if let Some(contact) = found {
        prop_assert!(real(vertices, &contact), "{contact:?} on {vertices:?}");
    }
    Ok(())
}

fn at(p: (i32, i32)) -> DVec2 {
    DVec2::new(p.0.into(), p.1.into())
}

/// A star polygon: vertices at increasing angles round the origin (`steps` the angle steps, in
/// parts of their sum) at the given radii.
fn star(steps: &[u32], radii: impl IntoIterator<Item = f64>) -> Vec<DVec2> {
    let total: u32 = steps.iter().sum();
    let mut angle = 0u32;
    steps
        .iter()
        .zip(radii)
        .map(|(step, r)| {
            angle += step;
            DVec2::from_angle(std::f64::consts::TAU * f64::from(angle) / f64::from(total)) * r
        })
        .collect()
}

/// A star polygon at integer radii with its vertices rounded to integers (rounding folds some
/// of them over their neighbours).
fn grid_star(steps: &[u32], radii: &[u32]) -> Vec<DVec2> {
    star(steps, radii.iter().map(|&r| f64::from(r)))
        .into_iter()
        .map(DVec2::round)
        .collect()
}

/// A comb of `teeth.len()` horizontal teeth 1 wide and 1 apart, tooth `k` `teeth[k]` long,
/// on a spine from `x = -1` to `0`: many long parallel edges active at once.
fn comb(teeth: &[u32]) -> Vec<DVec2> {
    let mut points = vec![DVec2::new(-1.0, 0.0)];
    for (k, &length) in teeth.iter().enumerate() {
        let (y, x) = (2.0 * k as f64, f64::from(length));
        if k > 0 {
            points.push(DVec2::new(0.0, y));
        }
        points.push(DVec2::new(x, y));
        points.push(DVec2::new(x, y + 1.0));
        if k + 1 < teeth.len() {
            points.push(DVec2::new(0.0, y + 1.0));
        }
    }
    points.push(DVec2::new(-1.0, 2.0 * teeth.len() as f64 - 1.0));
    points
}

/// One change that makes degeneracies: the vertex `k` (indices taken modulo the length) put on
/// the edge `m` (its middle, an end, or the line through it beyond an end), made equal to vertex
/// `m`, moved by a small integer step, or the edge `m` split at its middle (a collinear run).
#[derive(Debug, Clone)]
enum Change {
    OntoEdge { k: usize, m: usize, t: i8 },
    Repeat { k: usize, m: usize },
    Nudge { k: usize, dx: i8, dy: i8 },
    Split { m: usize, t: i8 },
}

fn change() -> impl Strategy<Value = Change> {
    let index = 0..10_000usize;
    prop_oneof![
        (index.clone(), index.clone(), -2..=6i8).prop_map(|(k, m, t)| Change::OntoEdge { k, m, t }),
        (index.clone(), index.clone()).prop_map(|(k, m)| Change::Repeat { k, m }),
        (index.clone(), -2..=2i8, -2..=2i8).prop_map(|(k, dx, dy)| Change::Nudge { k, dx, dy }),
        (index, -2..=6i8).prop_map(|(m, t)| Change::Split { m, t }),
    ]
}

/// The point at parameter `t / 4` along edge `m` (exact: quarter steps of integers).
fn along(points: &[DVec2], m: usize, t: i8) -> DVec2 {
    let (a, b) = edge(points, m);
    a + (b - a) * (f64::from(t) / 4.0)
}

fn apply(mut points: Vec<DVec2>, changes: &[Change]) -> Vec<DVec2> {
    for change in changes {
        let n = points.len();
        match *change {
            Change::OntoEdge { k, m, t } => points[k % n] = along(&points, m % n, t),
            Change::Repeat { k, m } => points[k % n] = points[m % n],
            Change::Nudge { k, dx, dy } => points[k % n] += DVec2::new(dx.into(), dy.into()),
            Change::Split { m, t } => {
                let p = along(&points, m % n, t);
                points.insert(m % n + 1, p);
            }
        }
    }
    points
}

/// Swaps `x` and `y` (and so the orientation): vertical edges become horizontal and back, and the
/// sweep meets the same polygon from another side.
fn transposed(points: &[DVec2]) -> Vec<DVec2> {
    points.iter().map(|p| DVec2::new(p.y, p.x)).collect()
}

/// Both searches on the polygon, its transpose and its reverse.
fn agree_all_ways(points: Vec<DVec2>) -> Result<(), TestCaseError> {
    let Some(points) = cleaned(points) else {
        return Ok(());
    };
    agree(&points)?;
    agree(&transposed(&points))?;
    let mut reversed = points;
    reversed.reverse();
    agree(&reversed)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    /// Random points on a grid of 3 x 3 to 40 x 40 points: almost always self-intersecting, on
    /// the small grids in every degenerate way, on the large ones mostly by crossings.
    #[test]
    fn random_grid_polygons(
        side in 3..40i32,
        points in prop::collection::vec((0..40i32, 0..40i32), 3..100),
    ) {
        agree_all_ways(points.into_iter().map(|(x, y)| at((x % side, y % side))).collect())?;
    }

    /// Star polygons (simple until rounding or a change folds them), below and above the
    /// threshold where `Cage::new` switches to the sweep.
    #[test]
    fn changed_star_polygons(
        shape in prop::collection::vec((1..4u32, 2..40u32), 3..160),
        changes in prop::collection::vec(change(), 0..3),
    ) {
        let (steps, radii): (Vec<u32>, Vec<u32>) = shape.into_iter().unzip();
        agree_all_ways(apply(grid_star(&steps, &radii), &changes))?;
    }

    /// Combs with teeth of random lengths: a large active set of long parallel edges, and with
    /// the changes, teeth touching, overlapping and crossing each other.
    #[test]
    fn changed_combs(
        teeth in prop::collection::vec(1..8u32, 2..45),
        changes in prop::collection::vec(change(), 0..3),
    ) {
        agree_all_ways(apply(comb(&teeth), &changes))?;
    }

    /// Star polygons with one or two vertices moved anywhere: simple, or crossed by a spike
    /// whose first crossing may come long after its edges entered the sweep.
    #[test]
    fn star_polygons_with_a_spike(
        shape in prop::collection::vec((1..4u32, 5.0..10.0f64), 3..160),
        moves in prop::collection::vec((0..10_000usize, -12.0..12.0f64, -12.0..12.0f64), 1..3),
    ) {
        let (steps, radii): (Vec<u32>, Vec<f64>) = shape.into_iter().unzip();
        let mut points = star(&steps, radii);
        for (k, x, y) in moves {
            let n = points.len();
            points[k % n] = DVec2::new(x, y);
        }
        agree_all_ways(points)?;
    }

    /// Points anywhere, a few of them put exactly or nearly on an edge (at a parameter that is
    /// not a round number): the exact predicates decide, and the searches must decide alike.
    #[test]
    fn nearly_degenerate_polygons(
        shape in prop::collection::vec((1..4u32, 1..1000u32), 3..120),
        snaps in prop::collection::vec((0..10_000usize, 0..10_000usize, 0.0..1.0f64, -2..=2i32), 0..4),
    ) {
        let (steps, radii): (Vec<u32>, Vec<u32>) = shape.into_iter().unzip();
        let mut points: Vec<DVec2> = grid_star(&steps, &radii).into_iter().map(|p| p / 7.0).collect();
        for (k, m, t, ulps) in snaps {
            let n = points.len();
            let (a, b) = edge(&points, m % n);
            let p = a + (b - a) * t;
            // Zero to two units in the last place off the rounded point.
            let nudge = |v: f64| {
                (0..ulps.abs()).fold(v, |v, _| if ulps > 0 { v.next_up() } else { v.next_down() })
            };
            points[k % n] = DVec2::new(nudge(p.x), p.y);
        }
        agree_all_ways(points)?;
    }
}
