//! Hostile and careless files through the tool: what `validate` says is what the game's loader
//! would say, a lying image header costs nothing, and baked weights are read as the game reads
//! them.

use std::path::Path;
use std::process::{Command, Output};

pub(crate) fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harmonic-cage"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

pub(crate) fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

pub(crate) fn scratch(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("harmonic-cage-cli-{name}-"))
        .tempdir()
        .unwrap()
}

/// `text` written as `t.cage.ron` in `dir` and validated: the exit code and what was printed.
fn validate(dir: &Path, file_text: &str) -> (Option<i32>, String) {
    std::fs::write(dir.join("t.cage.ron"), file_text).unwrap();
    let out = run(dir, &["validate", "t.cage.ron"]);
    (out.status.code(), text(&out))
}

const SQUARE: &str = "cage: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]";
const MESH: &str =
    "mesh: (positions: [(-0.5, -0.5), (0.5, -0.5), (0.0, 0.5)], triangles: [(0, 1, 2)])";

/// The reproducer: a 69-byte PNG whose header claims 32 x (2^31 - 1) RGBA pixels.
fn lying_png() -> Vec<u8> {
    std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/broken/huge_image.png"))
        .unwrap()
}

#[test]
fn a_lying_image_header_is_refused_by_every_command_naming_the_image_and_its_size() {
    let dir = scratch("lying");
    std::fs::write(dir.path().join("t.png"), lying_png()).unwrap();
    std::fs::write(
        dir.path().join("t.cage.ron"),
        format!("({SQUARE}, sprite: (image: \"t.png\", size: (1.6, 1.6), spacing: 0.1))"),
    )
    .unwrap();
    // The same image as an explicit mesh's texture, which `validate` opens too.
    std::fs::write(
        dir.path().join("m.cage.ron"),
        format!("({SQUARE}, {MESH}, texture: \"t.png\")"),
    )
    .unwrap();
    for file in ["t.cage.ron", "m.cage.ron"] {
        for command in [
            &["validate", file][..],
            &["render", file, "--out", "x.png"],
            &["bake", file],
        ] {
            if file == "m.cage.ron" && command[0] == "bake" {
                continue; // a texture plays no part in baking
            }
            let out = run(dir.path(), command);
            let said = text(&out);
            assert_eq!(out.status.code(), Some(2), "{command:?}: {said}");
            assert!(
                said.contains("t.png") && said.contains("32 x 2147483647"),
                "{command:?}: {said}"
            );
        }
    }
}

#[test]
fn vertices_outside_that_the_file_allows_are_notes_not_problems() {
    let dir = scratch("clamp");
    // Vertex 3 is outside and in no triangle, so no mesh edge leaves the cage.
    let outside = "mesh: (positions: [(-0.5, -0.5), (0.5, -0.5), (0.0, 0.5), (1.5, 0.0)], \
                   triangles: [(0, 1, 2)])";
    for (policy, code) in [("Clamp", 0), ("Extrapolate", 0), ("Error", 1)] {
        let (status, said) = validate(
            dir.path(),
            &format!("({SQUARE}, {outside}, outside: {policy})"),
        );
        assert_eq!(status, Some(code), "{policy}: {said}");
        assert!(said.contains("vertex 3 is outside"), "{policy}: {said}");
        assert_eq!(said.contains("(allowed by `outside`)"), code == 0, "{said}");
    }
}

#[test]
fn validate_reports_the_solve_estimate_and_reads_baked_weights_as_the_game_does() {
    let dir = scratch("baked");
    let (status, said) = validate(
        dir.path(),
        &format!("({SQUARE}, {MESH}, solver: (cells: 64))"),
    );
    assert_eq!(status, Some(0), "{said}");
    assert!(
        said.contains("solve: 64 x 64 cells, Graded, about "),
        "{said}"
    );

    let out = run(dir.path(), &["bake", "t.cage.ron"]);
    assert!(out.status.success(), "{}", text(&out));
    let out = run(dir.path(), &["validate", "t.cage.ron"]);
    assert!(
        text(&out).contains("baked weights `t.cage.weights` match"),
        "{}",
        text(&out)
    );

    // One byte too long: the game refuses it, and `validate` says why (not "checksum").
    let baked = dir.path().join("t.cage.weights");
    let mut bytes = std::fs::read(&baked).unwrap();
    bytes.push(0);
    std::fs::write(&baked, &bytes).unwrap();
    let out = run(dir.path(), &["validate", "t.cage.ron"]);
    let said = text(&out);
    assert_eq!(out.status.code(), Some(1), "{said}");
    assert!(
        said.contains("baked weights `t.cage.weights`: baked weights file is")
            && said.contains("(the game solves instead)"),
        "{said}"
    );
    // `render` uses the file the way the game does: it warns and solves.
    let out = run(dir.path(), &["render", "t.cage.ron", "--out", "r.png"]);
    let said = text(&out);
    assert!(
        out.status.success() && said.contains("not used, solving instead"),
        "{said}"
    );
}

#[test]
fn validate_says_what_the_game_would_for_every_broken_file() {
    // The rig crate's verdict (the load error, or the findings of a file that loads) is what
    // the game's loader and the plugin report (the plugin's tests walk the same folder); every
    // line of it is a line `validate` prints, and `validate` flags every file.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut checked = 0;
    for entry in std::fs::read_dir(root.join("tests/broken")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !name.ends_with(".cage.ron") {
            continue;
        }
        let expected: Vec<String> =
            match harmonic_cage_rig::Rig::load(&path, &harmonic_cage_rig::Limits::default()) {
                Err(e) => vec![e.to_string()[e.file().len()..].to_string()],
                Ok(rig) => rig.findings().iter().map(|f| format!(": {f}")).collect(),
            };
        let file = format!("tests/broken/{name}");
        let out = run(&root, &["validate", &file]);
        let said = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(matches!(out.status.code(), Some(1 | 2)), "{name}: {said}");
        let lines: Vec<&str> = said.lines().filter_map(|l| l.strip_prefix(&file)).collect();
        for line in &expected {
            assert!(
                lines.contains(&line.as_str()),
                "{name}: `{line}` not in\n{said}"
            );
        }
        checked += 1;
    }
    assert!(checked >= 14, "{checked} files");
}

#[test]
fn the_memory_budget_is_the_games_unless_the_command_is_given_one() {
    let dir = scratch("budget");
    // 128 cells on 4 vertices: a few MiB, within the game's 1 GiB, over a 1 MiB budget.
    std::fs::write(
        dir.path().join("t.cage.ron"),
        format!("({SQUARE}, {MESH}, solver: (cells: 128))"),
    )
    .unwrap();
    let at = dir.path().join("p.csv");
    std::fs::write(&at, "0,0\n").unwrap();
    let weights = |budget: Option<&str>| {
        let mut args = vec!["weights", "t.cage.ron", "--at", "p.csv", "--out", "w.csv"];
        args.extend(budget.map(|b| ["--memory-budget", b]).into_iter().flatten());
        run(dir.path(), &args)
    };
    let bake = |budget: Option<&str>| {
        let mut args = vec!["bake", "t.cage.ron"];
        args.extend(budget.map(|b| ["--memory-budget", b]).into_iter().flatten());
        run(dir.path(), &args)
    };
    for out in [
        weights(None),
        bake(None),
        weights(Some("64")),
        bake(Some("64")),
    ] {
        assert!(out.status.success(), "{}", text(&out));
    }
    for out in [weights(Some("1")), bake(Some("1"))] {
        let said = text(&out);
        assert_eq!(out.status.code(), Some(2), "{said}");
        assert!(said.contains("over the memory budget of 1.0 MiB"), "{said}");
    }
}
