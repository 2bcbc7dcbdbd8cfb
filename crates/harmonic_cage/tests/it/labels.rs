//! Grid labels: consistent with the cage, and iterative (no stack overflow on big grids).

use crate::common;

use harmonic_cage::{Grid, Label, Labels, Resolution};

#[test]
fn node_labels_agree_with_point_in_polygon() {
    for cage in common::test_cages() {
        let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(64), u64::MAX).unwrap();
        let labels = Labels::new(&cage, &grid);
        for j in 0..grid.nodes_y() {
            for i in 0..grid.nodes_x() {
                let p = grid.node_position(i, j);
                let d = cage.closest_boundary_point(p).distance;
                match labels.node(i, j) {
                    Label::Interior => assert!(cage.parity_inside(p) && d > 0.0),
                    Label::Exterior => assert!(!cage.parity_inside(p) && d > 0.0),
                    Label::Boundary => assert!(d <= 1e-9 * grid.spacing),
                }
            }
        }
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
