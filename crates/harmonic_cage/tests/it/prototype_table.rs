//! The prototype's published table, reproduced exactly from its three benchmark cases.

use crate::common;

use common::SeedCase;
use harmonic_cage::{Label, PrototypeSolver, Solver};

/// `(case, interior cells, rounds at t = 1e-5, rounds at t = 1e-10)`, from the prototype's table.
const TABLE: [(&str, usize, usize, usize); 3] = [
    ("seed_human_s6", 8, 12, 26),
    ("seed_square_s10", 627, 388, 1170),
    ("seed_square_s12", 2867, 1267, 4726),
];

#[test]
fn prototype_reproduces_its_table() {
    for (name, interior, rounds_coarse, rounds_fine) in TABLE {
        let case = SeedCase::load(name);
        let (cage, grid) = (case.cage(), case.grid());
        assert_eq!(
            1u64 << case.grid.s,
            grid.cell_count() as u64,
            "{name}: 2^s cells"
        );
        for (threshold, rounds) in [(1e-5, rounds_coarse), (1e-10, rounds_fine)] {
            let (_, report) = PrototypeSolver::new(threshold).solve(&cage, &grid).unwrap();
            assert_eq!(report.interior, interior, "{name}: interior cells");
            assert_eq!(report.rounds, rounds, "{name}: rounds at t = {threshold:e}");
        }
    }
}

#[test]
fn prototype_stopping_rule_is_not_a_residual() {
    // At t = 1e-5 the prototype stops far from its own solution: the residual it never checked.
    let case = SeedCase::load("seed_square_s12");
    let (_, loose) = PrototypeSolver::new(1e-5)
        .solve(&case.cage(), &case.grid())
        .unwrap();
    let (_, tight) = PrototypeSolver::new(1e-10)
        .solve(&case.cage(), &case.grid())
        .unwrap();
    assert!(
        loose.residual > 1e3 * tight.residual,
        "{} vs {}",
        loose.residual,
        tight.residual
    );
}

#[test]
fn prototype_labels_are_consistent() {
    let case = SeedCase::load("seed_square_s10");
    let (field, report) = PrototypeSolver::new(1e-5)
        .solve(&case.cage(), &case.grid())
        .unwrap();
    let n = case.grid.cells_per_side as usize;
    let interior = (0..n)
        .flat_map(|r| (0..n).map(move |c| (r, c)))
        .filter(|&(r, c)| field.label(r, c) == Label::Interior)
        .count();
    assert_eq!(interior, report.interior);
    assert_eq!(field.label(0, 0), Label::Exterior);
}
