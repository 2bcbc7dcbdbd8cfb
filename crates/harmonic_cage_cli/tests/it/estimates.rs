//! The solve's estimate against the solve: the peak memory it predicts against what the tool's
//! counting allocator measures, and the files it refuses against those the solve refuses.

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::TAU;

use harmonic_cage::{BindSettings, Cage, HarmonicSolver, Resolution};
use serde_json::Value;

use super::hostile::{run, scratch, text};

/// The bench's sweep (every solver on convex, star, comb and human cages, from 16 cells to the
/// budget's edge) under a 24 MiB budget: every estimate within 1.5 times the measured peak.
#[test]
fn the_estimates_are_within_one_and_a_half_times_the_measured_peaks() {
    let dir = scratch("estimates");
    let args = [
        "bench",
        "--estimates-only",
        "--quick",
        "--json",
        "--memory-budget",
        "24",
    ];
    let out = run(dir.path(), &args);
    assert!(out.status.success(), "{}", text(&out));
    let rows: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (mut solvers, mut cages) = (BTreeSet::new(), BTreeSet::new());
    let mut largest: BTreeMap<(String, String), f64> = BTreeMap::new();
    for row in &rows {
        let ratio = row["memory_ratio"].as_f64().unwrap();
        assert!((1.0 / 1.5..=1.5).contains(&ratio), "{row}");
        solvers.insert(row["solver"].as_str().unwrap().to_string());
        let cage = row["cage"].as_str().unwrap().to_string();
        cages.insert(cage.split(' ').next().unwrap().to_string());
        let key = (cage, row["asked"].as_str().unwrap().to_string());
        let bytes = row["estimated_bytes"].as_f64().unwrap();
        let most = largest.entry(key).or_default();
        *most = most.max(bytes);
    }
    assert_eq!(solvers.len(), 3, "{solvers:?}");
    assert_eq!(cages.len(), 4, "{cages:?}");
    // Each cage and solver went to the budget's edge: its last grid's estimate is within the
    // budget and no more than one step of cells below it.
    let budget = 24.0 * 1024.0 * 1024.0;
    for (key, bytes) in &largest {
        assert!(
            bytes <= &budget && bytes > &(0.8 * budget),
            "{key:?}: {bytes}"
        );
    }
    assert!(rows.len() >= 60, "{} rows", rows.len());
}

/// A rig file of `cage` (a small triangle of mesh at its middle) solved with `solver` at
/// `cells`.
fn rig_file(cage: &[[f64; 2]], solver: HarmonicSolver, cells: u32) -> String {
    let points: Vec<String> = cage
        .iter()
        .map(|p| format!("({}, {})", p[0], p[1]))
        .collect();
    let solver = match solver {
        HarmonicSolver::Auto => "Auto",
        HarmonicSolver::Cholesky => "Cholesky",
        HarmonicSolver::Multigrid => "Multigrid",
        _ => "Graded",
    };
    format!(
        "(cage: [{}], mesh: (positions: [(-0.1, -0.1), (0.1, -0.1), (0.0, 0.1)], triangles: [(0, 1, 2)]), solver: (cells: {cells}, harmonic_solver: {solver}))",
        points.join(", ")
    )
}

/// The most cells the estimate accepts under `budget` (by bisection).
fn edge(cage: &Cage, solver: HarmonicSolver, budget: u64) -> u32 {
    let fits = |cells| {
        let settings = BindSettings {
            solver,
            resolution: Resolution::CellsOnLongerSide(cells),
            memory_budget: budget,
            ..BindSettings::default()
        };
        !settings.estimate(cage).unwrap().unwrap().over_budget
    };
    let (mut lo, mut hi) = (8, 4096);
    assert!(fits(lo) && !fits(hi));
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if fits(mid) { lo = mid } else { hi = mid }
    }
    lo
}

/// At the budget's edge and one cell past it, for every solver on a square and a star:
/// `validate` accepts exactly the files `bake` and `weights` solve, and refuses the others in
/// the same words as they do.
#[test]
fn validate_refuses_exactly_the_files_the_solve_refuses() {
    let dir = scratch("edge");
    std::fs::write(dir.path().join("p.csv"), "0,0\n").unwrap();
    let square = vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let star: Vec<[f64; 2]> = (0..10)
        .map(|i| {
            let r = if i % 2 == 0 { 1.0 } else { 0.45 };
            let a = TAU * i as f64 / 10.0;
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    let budget_mib = 4;
    let budget = budget_mib << 20;
    let flag = budget_mib.to_string();
    for points in [square, star] {
        let cage = Cage::new(points.iter().map(|p| glam::DVec2::from(*p))).unwrap();
        for solver in [
            HarmonicSolver::Auto,
            HarmonicSolver::Cholesky,
            HarmonicSolver::Multigrid,
            HarmonicSolver::Graded,
        ] {
            let at = edge(&cage, solver, budget);
            for (cells, fits) in [(at, true), (at + 1, false)] {
                let file = rig_file(&points, solver, cells);
                std::fs::write(dir.path().join("t.cage.ron"), &file).unwrap();
                let budget = ["--memory-budget", &flag];
                let validate = run(
                    dir.path(),
                    &[&["validate", "t.cage.ron"][..], &budget].concat(),
                );
                // (Written aside: weights next to the file would be validated with it.)
                let bake = run(
                    dir.path(),
                    &[&["bake", "t.cage.ron", "--out", "t.baked"][..], &budget].concat(),
                );
                let weights = run(
                    dir.path(),
                    &[
                        &["weights", "t.cage.ron", "--at", "p.csv", "--out", "w.csv"][..],
                        &budget,
                    ]
                    .concat(),
                );
                let case = format!("{solver:?} at {cells} cells on {} vertices", points.len());
                let said = text(&validate);
                assert_eq!(validate.status.success(), fits, "{case}: {said}");
                for out in [&bake, &weights] {
                    let solved = text(out);
                    assert_eq!(out.status.success(), fits, "{case}: {solved}");
                    if !fits {
                        // The same refusal: the bytes and the budget in the same words.
                        let needs = |t: &str| {
                            t.split(" needs ")
                                .nth(1)
                                .map(|r| r.split(')').next().unwrap().to_string())
                        };
                        assert!(needs(&said).is_some(), "{case}: {said}");
                        assert_eq!(needs(&said), needs(&solved), "{case}:\n{said}\n{solved}");
                    }
                }
            }
        }
    }
}

/// A cage so thin no grid node lies inside it: `validate` refuses it in the words the solve
/// uses, with every solver.
#[test]
fn a_cage_with_no_grid_node_inside_is_refused_by_validate_as_by_the_solve() {
    let dir = scratch("thin");
    for solver in ["Auto", "Cholesky", "Multigrid", "Graded"] {
        let file = format!(
            "(cage: [(0.0, 0.0), (10.0, 0.0), (10.0, 0.01)], mesh: (positions: [(9.0, 0.002), (9.5, 0.002), (9.5, 0.004)], triangles: [(0, 1, 2)]), solver: (cells: 16, harmonic_solver: {solver}))"
        );
        std::fs::write(dir.path().join("t.cage.ron"), &file).unwrap();
        let validate = run(dir.path(), &["validate", "t.cage.ron"]);
        let bake = run(dir.path(), &["bake", "t.cage.ron"]);
        let (said, solved) = (text(&validate), text(&bake));
        assert_eq!(validate.status.code(), Some(1), "{solver}: {said}");
        assert_eq!(bake.status.code(), Some(2), "{solver}: {solved}");
        for t in [&said, &solved] {
            assert!(
                t.contains("no grid node lies inside the cage: use a finer grid"),
                "{solver}: {t}"
            );
        }
    }
}
