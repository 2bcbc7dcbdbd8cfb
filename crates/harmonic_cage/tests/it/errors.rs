//! Bad input gets a typed error naming what is wrong and where; nothing panics.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    Cage, CageError, CholeskySolver, Grid, PrototypeSolver, Resolution, SettingsError, SolveError,
    Solver,
};
use proptest::prelude::*;

fn cage(points: &[[f64; 2]]) -> Result<Cage, CageError> {
    Cage::new(points.iter().map(|p| DVec2::from(*p)))
}

#[test]
fn too_few_vertices() {
    assert_eq!(
        cage(&[[0.0, 0.0], [1.0, 0.0]]),
        Err(CageError::TooFewVertices { count: 2 })
    );
    assert_eq!(cage(&[]), Err(CageError::TooFewVertices { count: 0 }));
}

#[test]
fn non_finite_coordinate_names_the_vertex() {
    let err = cage(&[[0.0, 0.0], [1.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]).unwrap_err();
    assert!(
        matches!(err, CageError::NonFinite { vertex: 2, .. }),
        "{err}"
    );
    let err = cage(&[[0.0, 0.0], [f64::INFINITY, 0.0], [0.0, 1.0]]).unwrap_err();
    assert!(
        matches!(err, CageError::NonFinite { vertex: 1, .. }),
        "{err}"
    );
}

#[test]
fn repeated_vertex_names_the_zero_length_edge() {
    let err = cage(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]).unwrap_err();
    assert!(
        matches!(
            err,
            CageError::RepeatedVertex {
                vertex: 1,
                next: 2,
                ..
            }
        ),
        "{err}"
    );
    // The closing edge too.
    let err = cage(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]).unwrap_err();
    assert!(
        matches!(
            err,
            CageError::RepeatedVertex {
                vertex: 3,
                next: 0,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn zero_area() {
    let err = cage(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).unwrap_err();
    assert!(matches!(err, CageError::ZeroArea { .. }), "{err}");
}

#[test]
fn self_intersection_names_both_edges() {
    // A bow tie: edge 0 (0-1) crosses edge 2 (2-3).
    let err = cage(&[[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]]).unwrap_err();
    assert!(
        matches!(
            err,
            CageError::SelfIntersection {
                first: 0,
                second: 2,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string().contains("edge 0") && err.to_string().contains("edge 2"),
        "{err}"
    );
    // A vertex touching another edge.
    let err = cage(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [2.0, 0.0], [0.0, 4.0]]).unwrap_err();
    assert!(matches!(err, CageError::SelfIntersection { .. }), "{err}");
    // An edge folding back on the previous one.
    let err = cage(&[[0.0, 0.0], [4.0, 0.0], [2.0, 0.0], [2.0, 3.0]]).unwrap_err();
    assert!(
        matches!(
            err,
            CageError::SelfIntersection {
                first: 0,
                second: 1,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn huge_grid_is_refused_with_the_memory_it_would_need() {
    let err = Grid::fit(
        &common::humanoid(),
        Resolution::Exponent(40),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap_err();
    match &err {
        SettingsError::OverMemoryBudget {
            needed_bytes,
            needed_human,
            ..
        } => {
            assert!(*needed_bytes > 1u128 << 40, "{err}");
            assert!(needed_human.ends_with("TiB"), "{err}");
        }
        other => panic!("unexpected {other}"),
    }
    assert!(
        Grid::fit(
            &common::humanoid(),
            Resolution::Exponent(u32::MAX),
            u64::MAX
        )
        .is_err()
    );
}

#[test]
fn bad_settings_are_refused() {
    let cage = common::convex();
    let grid = Grid::fit(
        &cage,
        Resolution::CellsOnLongerSide(16),
        harmonic_cage::DEFAULT_MEMORY_BUDGET,
    )
    .unwrap();
    for tolerance in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = CholeskySolver::with_tolerance(tolerance)
            .solve(&cage, &grid)
            .unwrap_err();
        assert!(
            matches!(
                err,
                SolveError::Settings(SettingsError::NotPositiveFinite {
                    name: "tolerance",
                    ..
                })
            ),
            "{err}"
        );
        assert!(PrototypeSolver::new(tolerance).solve(&cage, &grid).is_err());
    }
    for spacing in [0.0, -1.0, f64::NAN] {
        let err = Grid::new(DVec2::ZERO, spacing, 8, 8).unwrap_err();
        assert!(
            matches!(
                err,
                SettingsError::NotPositiveFinite {
                    name: "spacing",
                    ..
                }
            ),
            "{err}"
        );
    }
    assert!(matches!(
        Grid::new(DVec2::ZERO, 1.0, 1, 8),
        Err(SettingsError::TooSmall {
            name: "cells_x",
            ..
        })
    ));
    assert!(matches!(
        Grid::fit(&cage, Resolution::CellsOnLongerSide(2), u64::MAX),
        Err(SettingsError::TooSmall { .. })
    ));
}

#[test]
fn grid_that_does_not_cover_the_cage_is_refused() {
    let cage = common::convex();
    let grid = Grid::new(DVec2::ZERO, 0.5, 8, 8).unwrap();
    let err = CholeskySolver::default().solve(&cage, &grid).unwrap_err();
    assert!(
        matches!(
            err,
            SolveError::Settings(SettingsError::CageOutsideGrid { .. })
        ),
        "{err}"
    );
}

#[test]
fn too_coarse_grid_is_an_error_not_a_panic() {
    // A thin sliver between grid lines: no node inside.
    let cage = common::cage(&[[0.1, 0.1], [0.9, 0.1], [0.9, 0.2]]);
    let grid = Grid::new(DVec2::new(-1.0, -1.0), 1.0, 3, 3).unwrap();
    let err = CholeskySolver::default().solve(&cage, &grid).unwrap_err();
    assert!(matches!(err, SolveError::NoInteriorNodes { .. }), "{err}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Any list of points either is refused with an error or makes a cage that solves.
    #[test]
    fn arbitrary_polygons_never_panic(points in proptest::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 0..9)) {
        let points: Vec<DVec2> = points.into_iter().map(|(x, y)| DVec2::new(x, y)).collect();
        if let Ok(cage) = Cage::new(points) {
            let grid = Grid::fit(&cage, Resolution::CellsOnLongerSide(24), u64::MAX).unwrap();
            match CholeskySolver::default().solve(&cage, &grid) {
                Ok(_) | Err(SolveError::NoInteriorNodes { .. }) => {}
                Err(e) => prop_assert!(false, "{e}"),
            }
        }
    }
}
