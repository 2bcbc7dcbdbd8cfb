//! Grid labels: consistent with the cage, and iterative (no stack overflow on big grids).

use crate::common;

use harmonic_cage::{Grid, Label, Labels, Resolution};

/// The first node whose label disagrees with the point-in-polygon test (interior and exterior
/// nodes off the boundary, boundary nodes within the snap distance of it), with its label.
fn wrong_node(cage: &harmonic_cage::Cage, labels: &Labels) -> Option<(usize, usize, Label)> {
    let grid = labels.grid();
    (0..grid.nodes_y())
        .flat_map(|j| (0..grid.nodes_x()).map(move |i| (i, j)))
        .find_map(|(i, j)| {
            let p = grid.node_position(i, j);
            let d = cage.closest_boundary_point(p).distance;
            let label = labels.node(i, j);
            let right = match label {
                Label::Interior => cage.parity_inside(p) && d > 0.0,
                Label::Exterior => !cage.parity_inside(p) && d > 0.0,
                Label::Boundary => d <= 1e-9 * grid.spacing,
            };
            (!right).then_some((i, j, label))
        })
}

#[test]
fn node_labels_agree_with_point_in_polygon() {
    for cage in common::test_cages() {
        let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(64), u64::MAX).unwrap();
        let labels = Labels::new(&cage, &grid);
        assert_eq!(wrong_node(&cage, &labels), None);
        // Cells touched by an edge are boundary cells; every other cell is all-in or all-out.
        for j in 0..grid.cells_y as usize {
            for i in 0..grid.cells_x as usize {
                let corners = [
                    labels.node(i, j),
                    labels.node(i + 1, j),
                    labels.node(i, j + 1),
                    labels.node(i + 1, j + 1),
                ];
                match labels.cell(i, j) {
                    Label::Interior => assert!(corners.iter().all(|l| *l == Label::Interior)),
                    Label::Exterior => assert!(corners.iter().all(|l| *l == Label::Exterior)),
                    Label::Boundary => {}
                }
            }
        }
    }
}

#[test]
fn grid_nodes_on_edges_are_boundary() {
    let cage = common::cage(&[[0.0, 0.0], [3.0, 0.0], [3.0, 2.0], [0.0, 2.0]]);
    let grid = Grid::new(glam::DVec2::new(-1.0, -1.0), 0.5, 10, 8).unwrap();
    let labels = Labels::new(&cage, &grid);
    assert_eq!(labels.node(2, 2), Label::Boundary); // (0, 0), a vertex
    assert_eq!(labels.node(5, 2), Label::Boundary); // (1.5, 0), on an edge
    assert_eq!(labels.node(5, 4), Label::Interior);
    assert_eq!(labels.node(0, 0), Label::Exterior);
    assert_eq!(labels.interior_nodes(), 5 * 3);
}

#[test]
fn a_4096_grid_labels_without_recursion() {
    let cage = common::humanoid();
    let grid = Grid::fit(&cage, Resolution::Exponent(24), u64::MAX).unwrap();
    assert_eq!((grid.cells_x, grid.cells_y), (4096, 4096));
    let labels = Labels::new(&cage, &grid);
    let inside = labels.interior_nodes() as f64 * grid.spacing * grid.spacing;
    let area = cage.signed_area().abs();
    assert!((inside - area).abs() < 0.01 * area, "{inside} vs {area}");
}

mod on_grid_lines {
    use glam::DVec2;
    use harmonic_cage::{Cage, Grid, Labels};
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        /// Star cages whose vertices sit exactly on grid rows or columns (computed as the labels
        /// compute a line, `origin + k * spacing`), or an ulp off them: tips, pass-throughs and
        /// every rounding of `vertex / spacing` either side of a whole number. Every node's
        /// label agrees with the point-in-polygon test; a vertex on a line must not flip the
        /// parity of its row (once, a left tip on a row whose `y / spacing` rounded up to the
        /// next line made a border node interior).
        #[test]
        fn vertices_on_grid_lines_keep_every_row_consistent(
            radii in proptest::collection::vec(0.3..1.0f64, 5..14),
            snap in proptest::collection::vec(0u8..6, 14),
            spacing in 0.01..0.2f64,
            origin in (-1.0..1.0f64, -1.0..1.0f64),
        ) {
            let n = radii.len();
            let origin = DVec2::new(origin.0, origin.1) - DVec2::splat(3.0);
            let line = |o: f64, v: f64| o + (((v - o) / spacing).round()) * spacing;
            let points: Vec<DVec2> = radii
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let a = k as f64 / n as f64 * std::f64::consts::TAU;
                    let p = DVec2::new(a.cos(), a.sin()) * r * 2.0;
                    let (x, y) = (line(origin.x, p.x), line(origin.y, p.y));
                    match snap[k] {
                        0 => DVec2::new(p.x, y),
                        1 => DVec2::new(x, p.y),
                        2 => DVec2::new(x, y),
                        3 => DVec2::new(p.x, y.next_up()),
                        4 => DVec2::new(x.next_down(), p.y),
                        _ => p,
                    }
                })
                .collect();
            let Ok(cage) = Cage::new(points) else { return Ok(()) };
            let cells = (6.0 / spacing).ceil() as u32 + 1;
            let grid = Grid::new(origin, spacing, cells, cells).unwrap();
            prop_assume!(grid.check_covers(&cage).is_ok());
            let labels = Labels::new(&cage, &grid);
            prop_assert_eq!(super::wrong_node(&cage, &labels), None);
        }
    }
}
