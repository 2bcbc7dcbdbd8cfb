//! Cages whose harmonic coordinates are known in closed form.

use crate::common;

use glam::DVec2;
use harmonic_cage::{CholeskySolver, Coordinates, Grid, Outside, Solver};

#[test]
fn rectangle_coordinates_are_bilinear() {
    // Axis-aligned 3 x 2 rectangle on a grid whose lines run along its edges.
    let cage = common::cage(&[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]]);
    let grid = Grid::new(DVec2::new(-0.25, -0.25), 0.125, 28, 20).unwrap();
    let (field, _) = CholeskySolver::with_tolerance(1e-13)
        .solve(&cage, &grid)
        .unwrap();
    let mut rng = common::Lcg(7);
    for _ in 0..2000 {
        let p = DVec2::new(3.0 * rng.next(), 2.0 * rng.next());
        let (x, y) = (p.x / 3.0, p.y / 2.0);
        let expected = [(1.0 - x) * (1.0 - y), x * (1.0 - y), x * y, (1.0 - x) * y];
        let w = field.coordinates(p, Outside::Error).unwrap();
        for (i, (a, b)) in w.iter().zip(expected).enumerate() {
            assert!((a - b).abs() < 1e-12, "vertex {i} at {p}: {a} vs {b}");
        }
    }
}

#[test]
fn triangle_coordinates_are_barycentric() {
    let cage = common::cage(&[[0.1, 0.2], [4.3, 0.7], [1.9, 3.6]]);
    let grid = Grid::fit(
        &cage,
        harmonic_cage::Resolution::CellsOnLongerSide(50),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap();
    let (field, _) = CholeskySolver::with_tolerance(1e-13)
        .solve(&cage, &grid)
        .unwrap();
    let v = cage.vertices();
    let area = (v[1] - v[0]).perp_dot(v[2] - v[0]);
    for p in common::sample_points(&cage, 2000, grid.spacing) {
        let expected = [
            (v[1] - p).perp_dot(v[2] - p) / area,
            (v[2] - p).perp_dot(v[0] - p) / area,
            (v[0] - p).perp_dot(v[1] - p) / area,
        ];
        let w = field.coordinates(p, Outside::Error).unwrap();
        for (i, (a, b)) in w.iter().zip(expected).enumerate() {
            assert!((a - b).abs() < 1e-11, "vertex {i} at {p}: {a} vs {b}");
        }
    }
}
