//! End to end: `harmonic-cage bench --quick --json` prints the fields the issue names, and its
//! prototype rows reproduce the prototype's table.

use std::process::Command;

#[test]
fn quick_json_bench_prints_the_tables() {
    let out = Command::new(env!("CARGO_BIN_EXE_harmonic-cage"))
        .args(["bench", "--quick", "--json"])
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    let solver_rows: Vec<&serde_json::Value> = rows
        .iter()
        .filter(|r| r.get("interior").is_some() && r.get("case").is_some())
        .collect();
    for row in &solver_rows {
        for key in [
            "case",
            "solver",
            "cells_per_side",
            "tolerance",
            "interior",
            "rounds",
            "seconds",
            "residual",
            "max_error",
        ] {
            assert!(row.get(key).is_some(), "{key} missing in {row}");
        }
    }
    let prototype: Vec<(String, u64, u64)> = solver_rows
        .iter()
        .filter(|r| r["solver"] == "prototype")
        .map(|r| {
            (
                r["case"].as_str().unwrap().to_string(),
                r["interior"].as_u64().unwrap(),
                r["rounds"].as_u64().unwrap(),
            )
        })
        .collect();
    let expected = [
        ("seed_human_s6", 8, 12),
        ("seed_human_s6", 8, 26),
        ("seed_square_s10", 627, 388),
        ("seed_square_s10", 627, 1170),
        ("seed_square_s12", 2867, 1267),
        ("seed_square_s12", 2867, 4726),
    ];
    let expected: Vec<(String, u64, u64)> = expected
        .iter()
        .map(|(c, i, r)| (c.to_string(), *i, *r))
        .collect();
    assert_eq!(prototype, expected);
    // The real solver reaches its tolerance on every row.
    for row in solver_rows.iter().filter(|r| r["solver"] == "cholesky") {
        assert!(
            row["residual"].as_f64().unwrap() <= row["tolerance"].as_f64().unwrap(),
            "{row}"
        );
    }
    assert!(rows.iter().any(|r| r["case"] == "deform_100k"));
    // Cage validation: the 200 000-vertex cages accepted, the comb with a crossing refused.
    let validation: Vec<&serde_json::Value> = rows
        .iter()
        .filter(|r| r["case"] == "cage_validation")
        .collect();
    for (cage, accepted) in [
        ("circle", true),
        ("comb", true),
        ("comb, one tip moved across the next tooth", false),
    ] {
        assert!(
            validation.iter().any(|r| r["cage"] == cage
                && r["vertices"] == 200_000
                && r["test"] == "sweep"
                && r["accepted"] == accepted
                && r["seconds"].as_f64().is_some()),
            "{cage}: {validation:?}"
        );
    }
}
