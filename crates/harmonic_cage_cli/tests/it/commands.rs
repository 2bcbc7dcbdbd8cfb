//! End to end: `weights`, `bake` and `validate`, run as a user runs them (`render` in `render.rs`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

pub(crate) fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harmonic-cage"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("the binary runs")
}

/// A scratch folder for one test, removed when the test ends (it reads as a [`Path`]).
pub(crate) struct Scratch(tempfile::TempDir);

impl std::ops::Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

pub(crate) fn scratch(name: &str) -> Scratch {
    let prefix = format!("harmonic-cage-cli-{name}-");
    Scratch(tempfile::Builder::new().prefix(&prefix).tempdir().unwrap())
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub(crate) fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The seed case's cage, read back from its JSON.
fn seed_cage(file: &str) -> Vec<[f64; 2]> {
    let text = std::fs::read_to_string(root().join("assets/seed-cases").join(file)).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::from_value(value["cage"].clone()).unwrap()
}

fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(|w| w.parse().expect("a number")).collect())
        .collect()
}

/// Points strictly inside a cage: a lattice over its bounding box, kept by a parity test.
fn points_inside(cage: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let inside = |p: [f64; 2]| {
        let mut odd = false;
        for k in 0..cage.len() {
            let (a, b) = (cage[k], cage[(k + 1) % cage.len()]);
            if (a[1] > p[1]) != (b[1] > p[1])
                && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
            {
                odd = !odd;
            }
        }
        odd
    };
    let (lo, hi) = cage
        .iter()
        .fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        });
    let mut points = Vec::new();
    for i in 1..40 {
        for j in 1..40 {
            let p = [
                lo[0] + (hi[0] - lo[0]) * i as f64 / 40.0 + 1e-3,
                lo[1] + (hi[1] - lo[1]) * j as f64 / 40.0 + 1e-3,
            ];
            if inside(p) {
                points.push(p);
            }
        }
    }
    points
}

/// Writes `points` as a `weights --at` file, one `x,y` per line, after `header` if there is one.
fn write_points(path: &Path, header: Option<&str>, points: &[[f64; 2]]) {
    let lines: Vec<String> = header
        .map(str::to_string)
        .into_iter()
        .chain(points.iter().map(|p| format!("{},{}", p[0], p[1])))
        .collect();
    std::fs::write(path, lines.join("\n")).unwrap();
}

#[test]
fn weights_on_the_seed_cases_are_coordinates() {
    let dir = scratch("weights");
    for case in ["seed_human_s6.json", "seed_square_s10.json"] {
        let cage = seed_cage(case);
        let points = points_inside(&cage);
        assert!(points.len() > 200, "{case}: {} points", points.len());
        let at = dir.join(format!("{case}.points.csv"));
        write_points(&at, Some("x,y"), &points);
        let diag = {
            let xs = cage.iter().map(|p| p[0]);
            let ys = cage.iter().map(|p| p[1]);
            let w = xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min);
            let h = ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min);
            w.hypot(h)
        };
        for method in ["harmonic", "mvc"] {
            let out_file = dir.join(format!("{case}.{method}.csv"));
            let out = run(&[
                "weights",
                &format!("assets/seed-cases/{case}"),
                "--at",
                at.to_str().unwrap(),
                "--method",
                method,
                "--cells",
                "96",
                "--out",
                out_file.to_str().unwrap(),
            ]);
            assert!(out.status.success(), "{case} {method}: {}", stderr(&out));
            let rows = read_rows(&out_file);
            assert_eq!(rows.len(), points.len(), "one row per point");
            for (row, p) in rows.iter().zip(&points) {
                assert_eq!(row.len(), cage.len(), "one column per cage vertex");
                let sum: f64 = row.iter().sum();
                assert!(
                    (sum - 1.0).abs() < 1e-12,
                    "{case} {method}: sum {sum} at {p:?}"
                );
                let (x, y) = row
                    .iter()
                    .zip(&cage)
                    .fold((0.0, 0.0), |(x, y), (w, c)| (x + w * c[0], y + w * c[1]));
                let error = (x - p[0]).hypot(y - p[1]);
                assert!(
                    error < 1e-9 * diag,
                    "{case} {method}: reproduces {p:?} to {error}"
                );
                if method == "harmonic" {
                    let min = row.iter().copied().fold(f64::MAX, f64::min);
                    assert!(min >= -1e-12, "{case}: negative weight {min} at {p:?}");
                }
            }
        }
    }
}

#[test]
fn weights_solvers_agree() {
    let dir = scratch("weights-solvers");
    let case = "seed_human_s6.json";
    let points = points_inside(&seed_cage(case));
    let at = dir.join("points.csv");
    write_points(&at, None, &points);
    let solve = |solver: &str, threads: &str| {
        let out_file = dir.join(format!("{solver}-{threads}.csv"));
        let out = run(&[
            "weights",
            &format!("assets/seed-cases/{case}"),
            "--at",
            at.to_str().unwrap(),
            "--cells",
            "128",
            "--tolerance",
            "1e-11",
            "--solver",
            solver,
            "--threads",
            threads,
            "--out",
            out_file.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{solver}: {}", stderr(&out));
        assert!(
            stderr(&out).contains(&format!("harmonic ({solver})")),
            "{}",
            stderr(&out)
        );
        read_rows(&out_file)
    };
    let direct = solve("cholesky", "1");
    for threads in ["1", "2"] {
        let iterative = solve("multigrid", threads);
        assert_eq!(direct.len(), iterative.len());
        let worst = direct
            .iter()
            .flatten()
            .zip(iterative.iter().flatten())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-8,
            "multigrid on {threads} threads differs by {worst}"
        );
    }
    // The graded mesh is another discretisation: its weights are the same functions to the
    // discretisation's error (the uniform grid's, at 128 cells, a few 1e-2 next to the corners),
    // rows of non-negative weights summing to one.
    let graded = solve("graded", "1");
    assert_eq!(direct.len(), graded.len());
    for (a, b) in direct.iter().zip(&graded) {
        assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{b:?}");
        assert!(b.iter().all(|w| *w >= 0.0), "{b:?}");
        let apart = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(apart < 0.1, "graded and direct {apart} apart");
    }
    let bad = run(&[
        "weights", "x.json", "--at", "y.csv", "--solver", "lu", "--out", "z",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(stderr(&bad).contains("lu"), "{}", stderr(&bad));
}

#[test]
fn weights_outside_policy_is_the_callers() {
    let dir = scratch("outside");
    let at = dir.join("points.csv");
    std::fs::write(&at, "0,0\n100,100\n").unwrap();
    let out_file = dir.join("w.csv");
    let args = |policy: &'static str| {
        vec![
            "weights".to_string(),
            "assets/seed-cases/seed_human_s6.json".into(),
            "--at".into(),
            at.to_str().unwrap().into(),
            "--method".into(),
            "mvc".into(),
            "--outside".into(),
            policy.into(),
            "--out".into(),
            out_file.to_str().unwrap().into(),
        ]
    };
    let refused = run(&args("error").iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        stderr(&refused).contains("point 2 (100, 100)"),
        "{}",
        stderr(&refused)
    );
    let clamped = run(&args("clamp").iter().map(String::as_str).collect::<Vec<_>>());
    assert!(clamped.status.success(), "{}", stderr(&clamped));
    let rows = read_rows(&out_file);
    // The clamped point gets the coordinates of a boundary point: at most two non-zero weights.
    let nonzero = rows[1].iter().filter(|w| **w != 0.0).count();
    assert!((1..=2).contains(&nonzero), "{:?}", rows[1]);
}

#[test]
fn a_mistyped_first_point_is_an_error_not_a_header() {
    let dir = scratch("typo");
    let at = dir.join("points.csv");
    let out_file = dir.join("w.csv");
    let weights = |csv: &str| {
        std::fs::write(&at, csv).unwrap();
        run(&[
            "weights",
            "assets/seed-cases/seed_human_s6.json",
            "--at",
            at.to_str().unwrap(),
            "--method",
            "mvc",
            "--out",
            out_file.to_str().unwrap(),
        ])
    };
    let out = weights("0.5,O.5\n0,0\n");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("points.csv:1: expected two finite numbers"),
        "{}",
        stderr(&out)
    );
    let out = weights("x,y\n0,0\n\n0.5,x\n");
    assert!(
        stderr(&out).contains("points.csv:4:"),
        "line numbers count file lines: {}",
        stderr(&out)
    );
    assert!(weights("x,y\n0,0\n").status.success());
    // Green coordinates have no outside policy to offer.
    let out = run(&[
        "weights",
        "assets/seed-cases/seed_human_s6.json",
        "--at",
        at.to_str().unwrap(),
        "--method",
        "green",
        "--outside",
        "clamp",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("not available with --method green"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_corrupt_sprite_image_is_unreadable() {
    let dir = scratch("corrupt");
    std::fs::write(dir.join("bad.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let file = dir.join("s.cage.ron");
    std::fs::write(
        &file,
        "(cage: [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], sprite: (image: \"bad.png\", size: (1.0, 1.0), spacing: 0.1))",
    )
    .unwrap();
    let out = run(&["validate", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{}", stdout(&out));
    assert!(
        stdout(&out).contains("sprite `bad.png`: cannot decode"),
        "{}",
        stdout(&out)
    );
}

#[test]
fn green_weights_have_a_column_per_vertex_and_per_edge() {
    let dir = scratch("green");
    let at = dir.join("points.csv");
    std::fs::write(&at, "0,0\n0.5,3\n").unwrap();
    let out_file = dir.join("w.csv");
    let out = run(&[
        "weights",
        "assets/seed-cases/seed_human_s6.json",
        "--at",
        at.to_str().unwrap(),
        "--method",
        "green",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let n = seed_cage("seed_human_s6.json").len();
    let rows = read_rows(&out_file);
    assert!(rows.iter().all(|r| r.len() == 2 * n));
    // The phi part sums to one (Green coordinates reproduce constants).
    let sum: f64 = rows[0][..n].iter().sum();
    assert!((sum - 1.0).abs() < 1e-9, "{sum}");
}

#[test]
fn validate_names_what_is_wrong_in_each_broken_file() {
    let expected = [
        (
            "self_intersecting",
            1,
            "cage: the cage intersects itself: edge 0 (0-1) meets edge 2 (2-3)",
        ),
        (
            "too_few_vertices",
            1,
            "cage: a cage needs at least 3 vertices, got 2",
        ),
        ("vertex_outside", 1, "mesh: vertex 1 is outside the cage"),
        ("edge_crosses_cage", 1, "mesh: edge 0-1 crosses cage edge 1"),
        (
            "missing_vertex",
            1,
            "mesh: triangle 1 names missing vertex 7",
        ),
        ("mixed_orientation", 1, "mesh: triangle 1 is clockwise"),
        (
            "clip_folds_cage",
            1,
            "clip `fold` key 1 (t = 1): posed cage: the cage intersects itself",
        ),
        (
            "syntax_error",
            2,
            "syntax_error.cage.ron:4:36: Expected comma",
        ),
        (
            "huge_image",
            2,
            "sprite `huge_image.png`: the image claims 32 x 2147483647 pixels, more than the limit",
        ),
        (
            "misspelt_field",
            2,
            "unknown field `cell` in `solver`, did you mean `cells`?",
        ),
        ("byte_order_mark", 2, "starts with a UTF-8 byte-order mark"),
        (
            "over_budget",
            1,
            "solver: a grid of 7700 x 7700 cells for 4 cage vertices needs at least",
        ),
        (
            "tolerance_nan",
            1,
            "`solver.tolerance`: must be a number between 0 and 1 (exclusive), got NaN",
        ),
        (
            "nan_vertex",
            1,
            "`mesh.positions[2]`: (NaN, 0.5) is not a finite point",
        ),
    ];
    for (name, code, message) in expected {
        let file = format!("tests/broken/{name}.cage.ron");
        let out = run(&["validate", &file]);
        assert_eq!(out.status.code(), Some(code), "{name}: {}", stdout(&out));
        let text = stdout(&out);
        assert!(
            text.lines()
                .any(|l| l.starts_with(&file) && l.contains(message)),
            "{name}: expected `{message}` in\n{text}"
        );
    }
    // Vertex 3 is outside too: every one is listed, not only the first.
    let out = run(&["validate", "tests/broken/vertex_outside.cage.ron"]);
    assert!(
        stdout(&out).contains("vertex 3 is outside"),
        "{}",
        stdout(&out)
    );
    // A missing file cannot be read: 2, and the worst code wins over clean files.
    let out = run(&[
        "validate",
        "assets/flag.cage.ron",
        "tests/broken/no_such_file.cage.ron",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stdout(&out).contains("no_such_file.cage.ron: cannot read"));
}

#[test]
fn validate_passes_the_shipped_assets() {
    let out = run(&[
        "validate",
        "assets/flag.cage.ron",
        "assets/character.cage.ron",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", stdout(&out));
    assert_eq!(
        stdout(&out)
            .lines()
            .filter(|l| l.contains(": ok: "))
            .count(),
        2
    );
}

#[test]
fn validate_survives_garbage() {
    let dir = scratch("garbage");
    let garbage: [&[u8]; 5] = [
        b"",
        b"\xff\xfe\x00garbage",
        b"(cage: [(1e40, 0.0), (0.0, 1.0), (1.0, 1.0)], mesh: (positions: [], triangles: []))",
        b"(cage: [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], mesh: (positions: [(0.5, 0.2)], triangles: [(0, 0, 4294967295)]))",
        b"(cage: [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], sprite: (image: \"missing.png\", size: (1.0, 1.0), spacing: 0.1))",
    ];
    for (k, bytes) in garbage.iter().enumerate() {
        let file = dir.join(format!("g{k}.cage.ron"));
        std::fs::write(&file, bytes).unwrap();
        let out = run(&["validate", file.to_str().unwrap()]);
        let code = out.status.code();
        assert!(
            matches!(code, Some(1) | Some(2)),
            "file {k}: {code:?} {}",
            stderr(&out)
        );
        assert!(
            !stderr(&out).contains("panicked"),
            "file {k}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn bake_writes_weights_the_rig_accepts() {
    let dir = scratch("bake");
    let rig = dir.join("flag.cage.ron");
    std::fs::copy(root().join("assets/flag.cage.ron"), &rig).unwrap();
    let out = run(&["bake", rig.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    // Not a terminal: plain progress lines, ending at 100 %.
    assert!(
        stderr(&out).lines().any(|l| l == "progress 100%"),
        "{}",
        stderr(&out)
    );
    let baked = std::fs::read(dir.join("flag.cage.weights")).expect("written next to the rig");
    let loaded = harmonic_cage_rig::Rig::load(&rig, &Default::default()).expect("a valid rig");
    let binding = loaded.read_baked(&baked).expect("the key matches");
    let solved = loaded.bind().unwrap();
    assert_eq!(binding.weights(), solved.weights());
}

#[test]
fn every_command_that_solves_takes_the_memory_budget_and_the_refusal_names_it() {
    // The flag's file: about 6.1 MiB of solve. Under a 4 MiB budget validate and render refuse
    // it in the loader's words, naming the flag; at the default budget both accept it.
    let flag = "assets/flag.cage.ron";
    let out = run(&["validate", "--memory-budget", "4", flag]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(
        text.contains("over the memory budget of 4.0 MiB") && text.contains("`--memory-budget`"),
        "{text}"
    );
    assert_eq!(run(&["validate", flag]).status.code(), Some(0));
    let dir = scratch("budget");
    let png = dir.join("flag.png");
    let png = png.to_str().unwrap();
    let out = run(&["render", flag, "--memory-budget", "4", "--out", png]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{said}");
    assert!(said.contains("over the memory budget of 4.0 MiB"), "{said}");
    assert!(!dir.join("flag.png").exists());
    let out = run(&["render", flag, "--memory-budget", "64", "--out", png]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The over-budget file of tests/broken reads under a budget that fits it.
    let broken = "tests/broken/over_budget.cage.ron";
    assert_eq!(run(&["validate", broken]).status.code(), Some(1));
    assert_eq!(
        run(&["validate", "--memory-budget", "200000", broken])
            .status
            .code(),
        Some(0)
    );
}
