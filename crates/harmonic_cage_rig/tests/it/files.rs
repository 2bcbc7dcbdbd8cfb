//! Rig files: parsing, the errors that name what is wrong, clips, baked weights next to the file,
//! and a file written back reading the same.

use crate::common::load;
use harmonic_cage_rig::{CageFileError, Limits, Rig, baked_path, parse, sibling};

const SQUARE: &str = "cage: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]";
const MESH: &str =
    "mesh: (positions: [(0.5, 0.5), (1.5, 0.5), (1.0, 1.5)], triangles: [(0, 1, 2)])";

#[test]
fn syntax_errors_name_the_line_and_column() {
    let err = load("(\n  cage: [(0.0, 0.0)\n  mesh: ()\n)").unwrap_err();
    match &err {
        CageFileError::Syntax {
            file, line, column, ..
        } => {
            assert_eq!((file.as_str(), *line), ("t.cage.ron", 3), "{err}");
            assert!(*column >= 1);
        }
        other => panic!("expected a syntax error, got {other}"),
    }
}

#[test]
fn semantic_errors_name_the_index() {
    let cases = [
        (format!("({SQUARE})"), "neither `mesh` nor `sprite`"),
        (
            format!(
                "({SQUARE}, {MESH}, sprite: (image: \"x.png\", size: (1.0, 1.0), spacing: 0.1))"
            ),
            "both `mesh` and `sprite`",
        ),
        (
            format!(
                "({SQUARE}, mesh: (positions: [(0.5, 0.5)], triangles: [], uvs: [(0.0, 0.0), (1.0, 1.0)]))"
            ),
            "2 uvs for 1 vertices",
        ),
        (
            format!("({SQUARE}, {MESH}, clips: {{\"a\": (keys: [])}})"),
            "clip `a`: no keys",
        ),
        (
            format!(
                "({SQUARE}, {MESH}, clips: {{\"b\": (keys: [(time: 0.0, pose: [(0.0, 0.0)])]) }})"
            ),
            "clip `b`: key 0 has 1 vertices, the cage has 4",
        ),
        (
            format!(
                "({SQUARE}, {MESH}, clips: {{\"c\": (keys: [(time: 1.0, pose: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]), (time: 0.5, pose: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)])])}})"
            ),
            "clip `c`: key 1 time 0.5 is not finite and increasing",
        ),
        (
            format!("({SQUARE}, mesh: (positions: [(0.5, 0.5), (3.0, 1.0)], triangles: []))"),
            "mesh: vertex 1 is outside the cage",
        ),
    ];
    for (text, expected) in cases {
        let err = load(&text).unwrap_err().to_string();
        assert!(err.starts_with("t.cage.ron"), "{err}");
        assert!(err.contains(expected), "expected `{expected}` in `{err}`");
    }
}

#[test]
fn outside_vertices_are_allowed_when_the_policy_says_so() {
    let text = format!(
        "({SQUARE}, mesh: (positions: [(0.5, 0.5), (3.0, 1.0)], triangles: []), outside: Clamp)"
    );
    let rig = load(&text).unwrap();
    assert_eq!(rig.warnings.len(), 1, "still reported: {:?}", rig.warnings);
    let binding = rig.bind().unwrap();
    assert_eq!(binding.mesh_vertices(), 2);
}

#[test]
fn a_file_written_back_reads_the_same() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/flag.cage.ron"
    ))
    .unwrap();
    let file = parse("flag", &text).unwrap();
    let again = parse("flag again", &file.to_ron()).unwrap();
    assert_eq!(file, again);
}

#[test]
fn clip_sampling_interpolates_wraps_and_holds() {
    let text = format!(
        "({SQUARE}, {MESH}, clips: {{
            \"loop\": (looping: true, keys: [(time: 0.0, pose: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]), (time: 2.0, pose: [(0.0, 0.0), (2.0, 0.0), (4.0, 2.0), (0.0, 2.0)])]),
            \"once\": (keys: [(time: 0.0, pose: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]), (time: 2.0, pose: [(0.0, 0.0), (2.0, 0.0), (4.0, 2.0), (0.0, 2.0)])]),
        }})"
    );
    let rig = load(&text).unwrap();
    let mut pose = Vec::new();
    rig.clips["loop"].sample(1.0, &mut pose);
    assert_eq!(pose[2].x, 3.0);
    rig.clips["loop"].sample(3.0, &mut pose);
    assert_eq!(pose[2].x, 3.0, "wraps");
    rig.clips["once"].sample(7.0, &mut pose);
    assert_eq!(pose[2].x, 4.0, "holds the last key");
    rig.clips["once"].sample(-1.0, &mut pose);
    assert_eq!(pose[2].x, 2.0, "holds the first key");
    assert!(rig.clip_problems().is_empty());
}

#[test]
fn the_last_key_of_a_looping_clip_is_checked_as_written() {
    // Looping: sampling at the last key's time would wrap to key 0 and hide the folded key.
    let text = format!(
        "({SQUARE}, {MESH}, clips: {{\"fold\": (looping: true, keys: [
            (time: 0.0, pose: [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]),
            (time: 1.0, pose: [(0.0, 0.0), (2.0, 0.0), (1.0, -1.0), (0.0, 2.0)]),
        ])}})"
    );
    let rig = load(&text).unwrap();
    let problems = rig.clip_problems();
    assert!(problems.iter().any(|p| p.key == Some(1)), "{problems:?}");
}

#[test]
fn baked_weights_live_next_to_the_file_and_must_match() {
    assert_eq!(
        baked_path("assets/hero.cage.ron"),
        "assets/hero.cage.weights"
    );
    assert_eq!(
        sibling("assets/hero.cage.ron", "hero.png"),
        "assets/hero.png"
    );
    assert_eq!(sibling("hero.cage.ron", "hero.png"), "hero.png");
    let rig = load(&format!("({SQUARE}, {MESH}, solver: (cells: 32))")).unwrap();
    let binding = rig.bind().unwrap();
    let bytes = harmonic_cage::write_baked(&binding, rig.bake_key()).unwrap();
    assert_eq!(rig.read_baked(&bytes).unwrap(), binding);
    // A finer grid gives other weights: the old file is refused, not used.
    let finer = load(&format!("({SQUARE}, {MESH}, solver: (cells: 64))")).unwrap();
    assert!(matches!(
        finer.read_baked(&bytes),
        Err(harmonic_cage::BakeError::Mismatch { .. })
    ));
}

mod no_panic {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn any_text_is_a_result(text in "\\PC{0,200}") {
            let _ = load(&text);
        }

        #[test]
        fn any_cage_and_mesh_is_a_result(
            cage in proptest::collection::vec((-1e3f32..1e3, -1e3f32..1e3), 0..8),
            mesh in proptest::collection::vec((-1e3f32..1e3, -1e3f32..1e3), 0..8),
            triangles in proptest::collection::vec((0u32..10, 0u32..10, 0u32..10), 0..6),
        ) {
            let file = harmonic_cage_rig::CageFile {
                version: harmonic_cage_rig::FORMAT_VERSION,
                cage,
                mesh: Some(harmonic_cage_rig::MeshSpec { positions: mesh, triangles, uvs: None }),
                sprite: None,
                texture: None,
                solver: Default::default(),
                outside: harmonic_cage::Outside::Clamp,
                clips: Default::default(),
                groups: Default::default(),
                sockets: Default::default(),
                springs: Default::default(),
                attachments: Default::default(),
                parts: Vec::new(),
            };
            if let Ok(rig) = Rig::from_file("p", file, None, &Limits::default()) {
                let _ = rig.clip_problems();
            }
        }
    }
}

#[test]
fn the_grid_solver_is_read_and_keys_the_baked_weights() {
    use harmonic_cage::HarmonicSolver;
    let auto = load(&format!("({SQUARE}, {MESH})")).unwrap();
    assert_eq!(auto.settings.solver, HarmonicSolver::Graded);
    let chosen = load(&format!(
        "({SQUARE}, {MESH}, solver: (method: Harmonic, cells: 64, tolerance: 1e-10, grid_solver: Multigrid))"
    ))
    .unwrap();
    assert_eq!(chosen.settings.solver, HarmonicSolver::Multigrid);
    let same_grid = load(&format!(
        "({SQUARE}, {MESH}, solver: (method: Harmonic, cells: 64, tolerance: 1e-10))"
    ))
    .unwrap();
    // Weights baked by one solver are not taken for the other's.
    assert_ne!(chosen.bake_key(), same_grid.bake_key());
    let (binding, report) = harmonic_cage::bind_with_progress(
        &chosen.cage,
        &chosen.rest_mesh(),
        &chosen.settings,
        &harmonic_cage::Progress::new(),
    )
    .unwrap();
    assert_eq!(report.solve.map(|s| s.solver.name()), Some("multigrid"));
    assert_eq!(binding.mesh_vertices(), 3);
    assert_eq!(chosen.bind().unwrap().mesh_vertices(), 3);
    let graded = load(&format!(
        "({SQUARE}, {MESH}, solver: (method: Harmonic, cells: 64, tolerance: 1e-10, grid_solver: Graded))"
    ))
    .unwrap();
    assert_eq!(graded.settings.solver, HarmonicSolver::Graded);
    assert_ne!(graded.bake_key(), chosen.bake_key());
    let (binding, report) = harmonic_cage::bind_with_progress(
        &graded.cage,
        &graded.rest_mesh(),
        &graded.settings,
        &harmonic_cage::Progress::new(),
    )
    .unwrap();
    assert_eq!(report.solve.map(|s| s.solver.name()), Some("graded"));
    assert_eq!(binding.mesh_vertices(), 3);
    let err = load(&format!(
        "({SQUARE}, {MESH}, solver: (method: Harmonic, cells: 64, tolerance: 1e-10, grid_solver: Lu))"
    ))
    .unwrap_err();
    assert!(err.to_string().contains("Lu"), "{err}");
}

#[test]
fn the_solver_field_reads_under_its_old_name_too() {
    for solver in ["Auto", "Cholesky", "Multigrid", "Graded"] {
        let read = |field: &str| {
            let text = format!("({SQUARE}, {MESH}, solver: ({field}: {solver}))");
            parse("t.cage.ron", &text).unwrap().solver
        };
        assert_eq!(read("harmonic_solver"), read("grid_solver"), "{solver}");
        assert_eq!(
            format!("{:?}", read("harmonic_solver").harmonic_solver),
            solver
        );
    }
    // Both at once is one field given twice.
    let both = format!("({SQUARE}, {MESH}, solver: (harmonic_solver: Auto, grid_solver: Graded))");
    assert!(parse("t.cage.ron", &both).is_err());
}

#[test]
fn a_file_without_a_version_is_version_one_and_a_newer_one_is_refused_by_name() {
    let plain = parse("t.cage.ron", &format!("({SQUARE}, {MESH})")).unwrap();
    assert_eq!(plain.version, 1);
    assert_eq!(harmonic_cage_rig::FORMAT_VERSION, 1);
    // A file written now says its version, and reads back equal.
    assert!(plain.to_ron().contains("version: 1"));
    assert_eq!(parse("t.cage.ron", &plain.to_ron()).unwrap(), plain);
    for (version, said) in [
        (0, "version 0"),
        (2, "newer"),
        (4294967295u32, "version 4294967295"),
    ] {
        let text = format!("(version: {version}, {SQUARE}, {MESH})");
        let file = parse("t.cage.ron", &text).unwrap();
        let error = Rig::from_file("t.cage.ron", file, None, &Limits::default()).unwrap_err();
        let message = error.to_string();
        assert!(
            matches!(&error, CageFileError::Setting { field, .. } if field == "version")
                && message.contains(said),
            "{message}"
        );
    }
}
