//! Cancelling a solve: a cancelled progress handle stops every solver and every method at its
//! next check, with a typed error, and `Auto` does not answer a cancelled multigrid solve with a
//! direct one.

use crate::common;

use glam::DVec2;
use harmonic_cage::{
    BindSettings, HarmonicSolver, Method, Progress, Resolution, RigError, SolveError,
    bind_with_progress,
};

fn settings(method: Method, solver: HarmonicSolver, cells: u32) -> BindSettings {
    BindSettings {
        method,
        resolution: Resolution::CellsOnLongerSide(cells),
        solver,
        ..BindSettings::default()
    }
}

/// Mesh points all over the cage (enough for several look-up chunks).
fn rest(cage: &harmonic_cage::Cage) -> Vec<DVec2> {
    let points = common::sample_points(cage, 200, 0.05);
    points.iter().cycle().take(10_000).copied().collect()
}

fn cancelled<T>(result: &Result<T, RigError>) -> bool {
    matches!(result, Err(RigError::Solve(SolveError::Cancelled)))
}

#[test]
fn a_cancelled_handle_stops_every_method_and_solver_before_it_starts() {
    for cage in common::test_cages() {
        let rest = rest(&cage);
        for (method, solver) in [
            (Method::Harmonic, HarmonicSolver::Cholesky),
            (Method::Harmonic, HarmonicSolver::Multigrid),
            (Method::Harmonic, HarmonicSolver::Auto),
            (Method::Harmonic, HarmonicSolver::Graded),
            (Method::MeanValue, HarmonicSolver::Auto),
            (Method::Green, HarmonicSolver::Auto),
        ] {
            for cells in [32, 64, 300] {
                let progress = Progress::new();
                progress.cancel();
                let result =
                    bind_with_progress(&cage, &rest, &settings(method, solver, cells), &progress);
                assert!(
                    cancelled(&result),
                    "{method:?} {solver:?} at {cells} cells on {} vertices: {:?}",
                    cage.len(),
                    result.as_ref().err()
                );
                assert!(
                    progress.get() < 1.0,
                    "a cancelled bind does not report done"
                );
            }
        }
    }
}

#[test]
fn cancelling_a_running_solve_stops_it() {
    // Another thread cancels once the solve is past a stage (labels; the multigrid hierarchy, so
    // that only the checks between V-cycles are left); the solve (hundreds of milliseconds at
    // this size) must stop with the typed error instead of running to its end.
    let cage = common::humanoid();
    let rest = rest(&cage);
    for (solver, past) in [
        (HarmonicSolver::Multigrid, 0.0),
        (HarmonicSolver::Multigrid, 0.1),
        (HarmonicSolver::Auto, 0.0),
        (HarmonicSolver::Cholesky, 0.0),
        (HarmonicSolver::Graded, 0.0),
    ] {
        let progress = Progress::new();
        let watcher = {
            let progress = progress.clone();
            std::thread::spawn(move || {
                while progress.get() <= past {
                    std::thread::yield_now();
                }
                progress.cancel();
            })
        };
        let result = bind_with_progress(
            &cage,
            &rest,
            &settings(Method::Harmonic, solver, 400),
            &progress,
        );
        watcher.join().unwrap();
        assert!(
            cancelled(&result),
            "{solver:?} past {past}: {:?}",
            result.as_ref().err()
        );
    }
}

#[test]
fn an_untouched_handle_does_not_cancel() {
    let cage = common::u_shape();
    let progress = Progress::new();
    let result = bind_with_progress(
        &cage,
        &rest(&cage),
        &settings(Method::Harmonic, HarmonicSolver::Multigrid, 64),
        &progress,
    );
    assert!(result.is_ok(), "{:?}", result.as_ref().err());
    assert!(!progress.is_cancelled());
    assert_eq!(progress.get(), 1.0);
}
