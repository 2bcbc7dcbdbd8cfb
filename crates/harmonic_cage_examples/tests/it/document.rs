//! The editor's document: every edit validated as the loader validates, refused edits leaving
//! the document as it was, undo and redo restoring the file exactly, a drag one undo step, and
//! saving to the file's own path (a load, save, load round trip is equal).

use bevy::math::Vec2;
use bevy_harmonic_cage::harmonic_cage_rig::{CageFileError, Limits, Rig, SolverSpec, parse_bytes};
use harmonic_cage_examples::editor::{Document, DocumentError, Edit};

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");

/// A scratch folder holding copies of `files` from the assets.
fn copies(files: &[&str]) -> tempfile::TempDir {
    let dir = tempfile::Builder::new()
        .prefix("harmonic-cage-document-")
        .tempdir()
        .unwrap();
    for file in files {
        std::fs::copy(format!("{ASSETS}/{file}"), dir.path().join(file)).unwrap();
    }
    dir
}

fn rest(document: &Document) -> Vec<Vec2> {
    document.rig().rest_pose()
}

/// The document's rig is what the loader makes of its file.
fn consistent(document: &Document) {
    let again = Rig::from_file("again", document.file().clone(), None, &Limits::default());
    if document.file().sprite.is_none() {
        let again = again.unwrap();
        assert_eq!(again.rest_pose(), document.rig().rest_pose());
        assert_eq!(again.positions, document.rig().positions);
    }
    assert_eq!(
        document.rig().rest_pose(),
        document
            .file()
            .cage
            .iter()
            .map(|&(x, y)| Vec2::new(x, y))
            .collect::<Vec<_>>()
    );
}

#[test]
fn every_rest_move_is_validated_and_undoes_exactly() {
    // Each vertex of both example files, moved by offsets small and large in several directions:
    // the loader accepts some and refuses others (a cage that crosses itself, a mesh vertex left
    // outside); either way the document is consistent, and undo gives back the file exactly.
    for (name, files) in [
        ("flag.cage.ron", &["flag.cage.ron"][..]),
        (
            "character.cage.ron",
            &["character.cage.ron", "character.png"][..],
        ),
    ] {
        let dir = copies(files);
        let path = dir.path().join(name);
        let mut document = Document::open(&path, Limits::default()).unwrap();
        let original = document.text();
        let (mut accepted, mut refused) = (0, 0);
        let n = rest(&document).len();
        for v in (0..n).step_by(if n > 12 { 3 } else { 1 }) {
            for (k, reach) in [0.02f32, 0.3, 2.5].iter().enumerate() {
                let scale = document
                    .rig()
                    .cage
                    .vertices()
                    .iter()
                    .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()))
                    as f32;
                let mut moved = rest(&document);
                moved[v] += Vec2::from_angle(1.1 * (v + k) as f32) * reach * scale;
                let before = document.text();
                match document.apply(&Edit::SetRest(moved.clone())) {
                    Ok(()) => {
                        accepted += 1;
                        assert_eq!(rest(&document)[v], moved[v]);
                        consistent(&document);
                        assert!(document.undo());
                        assert_eq!(document.text(), before, "{name}: undo of vertex {v}");
                        assert!(document.redo());
                        assert_eq!(rest(&document)[v], moved[v], "{name}: redo");
                        assert!(document.undo());
                    }
                    Err(DocumentError::Refused { source, .. }) => {
                        refused += 1;
                        assert_eq!(
                            document.text(),
                            before,
                            "{name}: a refused edit changes nothing"
                        );
                        // The loader's own words, naming the file.
                        assert!(source.to_string().contains(name), "{source}");
                    }
                    Err(other) => panic!("{name}: {other}"),
                }
            }
        }
        assert!(
            accepted > 0 && refused > 0,
            "{name}: {accepted} accepted, {refused} refused"
        );
        assert_eq!(document.text(), original);
        assert!(!document.is_dirty());
    }
}

#[test]
fn a_drag_is_one_undo_step_and_a_new_edit_clears_redo() {
    let dir = copies(&["flag.cage.ron"]);
    let mut document =
        Document::open(&dir.path().join("flag.cage.ron"), Limits::default()).unwrap();
    let original = document.text();
    let mut moved = rest(&document);
    document.apply(&Edit::SetRest(moved.clone())).unwrap();
    for _ in 0..5 {
        moved[3].y += 0.01;
        document.amend(&Edit::SetRest(moved.clone())).unwrap();
    }
    assert_eq!(document.history().0, Some("move the rest cage"));
    assert!(document.undo());
    assert_eq!(document.text(), original, "the whole drag undone at once");
    assert!(!document.undo(), "nothing more to undo");
    assert!(document.redo());
    assert_eq!(rest(&document)[3], moved[3]);
    document.undo();
    document
        .apply(&Edit::SetSolver(SolverSpec {
            cells: 96,
            ..SolverSpec::default()
        }))
        .unwrap();
    assert!(
        !document.redo(),
        "a new edit after an undo drops what was undone"
    );
}

#[test]
fn edits_the_loader_refuses_are_refused_in_its_words() {
    let dir = copies(&["flag.cage.ron"]);
    let mut document =
        Document::open(&dir.path().join("flag.cage.ron"), Limits::default()).unwrap();
    let before = document.text();
    let n = rest(&document).len();
    let refusals: Vec<(Edit, &str)> = vec![
        (
            Edit::SetSolver(SolverSpec {
                cells: 2,
                ..SolverSpec::default()
            }),
            "solver.cells",
        ),
        (
            Edit::SetSolver(SolverSpec {
                tolerance: 0.0,
                ..SolverSpec::default()
            }),
            "solver.tolerance",
        ),
        (
            Edit::SetKey {
                clip: "short".into(),
                time: 0.0,
                pose: rest(&document)[..n - 1].to_vec(),
            },
            "vertices, the cage has",
        ),
        (
            Edit::SetKey {
                clip: " ".into(),
                time: 0.0,
                pose: rest(&document),
            },
            "name",
        ),
        (Edit::SetRest(rest(&document)[..2].to_vec()), "vertices"),
    ];
    for (edit, said) in refusals {
        let error = document.apply(&edit).unwrap_err();
        assert!(error.to_string().contains(said), "{edit:?}: {error}");
        assert_eq!(document.text(), before, "{edit:?} changed nothing");
    }
    assert_eq!(document.history(), (None, None));
}

#[test]
fn saving_writes_the_files_own_path_and_round_trips() {
    for (name, files) in [
        ("flag.cage.ron", &["flag.cage.ron"][..]),
        (
            "character.cage.ron",
            &["character.cage.ron", "character.png"][..],
        ),
    ] {
        let dir = copies(files);
        let path = dir.path().join(name);
        let mut document = Document::open(&path, Limits::default()).unwrap();
        let pose: Vec<Vec2> = rest(&document).iter().map(|p| *p * 1.01).collect();
        document
            .apply(&Edit::SetKey {
                clip: "grow".into(),
                time: 0.5,
                pose,
            })
            .unwrap();
        assert!(document.is_dirty());
        document.save().unwrap();
        assert!(!document.is_dirty());
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, document.text());
        // Load, save, load: equal files, equal text.
        let reopened = Document::open(&path, Limits::default()).unwrap();
        assert_eq!(reopened.file(), document.file());
        let mut again = reopened.clone();
        again.save().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        let parsed = parse_bytes(name, text.as_bytes()).unwrap();
        assert_eq!(&parsed, document.file());
        assert_eq!(
            Rig::load(&path, &Limits::default()).unwrap().clips["grow"]
                .keys
                .len(),
            1
        );
        // Nothing else was written beside it.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names.len(), files.len(), "{names:?}");
    }
}

#[test]
fn opening_a_broken_file_is_the_loaders_error() {
    let dir = tempfile::Builder::new()
        .prefix("harmonic-cage-document-")
        .tempdir()
        .unwrap();
    let path = dir.path().join("bad.cage.ron");
    std::fs::write(
        &path,
        "(cage: [(0.0, 0.0), (1.0, 0.0)], mesh: (positions: [], triangles: []))",
    )
    .unwrap();
    let error = Document::open(&path, Limits::default()).unwrap_err();
    let expected = Rig::load(&path, &Limits::default()).unwrap_err();
    assert!(matches!(&error, DocumentError::File(e) if e.to_string() == expected.to_string()));
    assert!(matches!(
        Document::open(&dir.path().join("missing.cage.ron"), Limits::default()),
        Err(DocumentError::File(e)) if matches!(*e, CageFileError::Io { .. })
    ));
}

/// Every group's points (rest, then every key of every clip), by name: what a cage edit must
/// leave in place.
pub(crate) fn group_points(
    file: &bevy_harmonic_cage::CageFile,
) -> Vec<(String, Vec<Vec<(f32, f32)>>)> {
    file.groups
        .iter()
        .map(|(name, vertices)| {
            let poses = std::iter::once(&file.cage).chain(
                file.clips
                    .values()
                    .flat_map(|c| c.keys.iter().map(|k| &k.pose)),
            );
            let points = poses
                .map(|pose| vertices.iter().map(|&v| pose[v as usize]).collect())
                .collect();
            (name.clone(), points)
        })
        .collect()
}

/// On the example character (26 vertices, 16 groups, sockets, three clips): a vertex inserted
/// in the middle of any edge, or any vertex deleted, keeps every group on the points it had (in
/// the rest cage and in every key) or, for a deletion the loader refuses (a mesh vertex left
/// outside), leaves the document as it was; undo gives the file back byte for byte.
#[test]
fn inserting_and_deleting_cage_vertices_keep_every_group_and_key_in_place() {
    let dir = copies(&["character.cage.ron", "character.png"]);
    let path = dir.path().join("character.cage.ron");
    let mut document = Document::open(&path, Limits::default()).unwrap();
    let original = document.text();
    let n = document.file().cage.len();
    let before = group_points(document.file());
    let (mut deleted, mut refused) = (0, 0);
    for v in 0..n {
        document
            .apply(&Edit::InsertVertex { edge: v, t: 0.5 })
            .unwrap();
        consistent(&document);
        let file = document.file();
        assert_eq!(file.cage.len(), n + 1);
        assert!(
            file.clips
                .values()
                .all(|c| c.keys.iter().all(|k| k.pose.len() == n + 1))
        );
        for ((name, old), (_, new)) in before.iter().zip(group_points(file)) {
            // The same points, and the new vertex's where the group holds both ends.
            for (old, new) in old.iter().zip(&new) {
                assert!(
                    old.iter().all(|p| new.contains(p)),
                    "insert on {v}: group {name}"
                );
            }
        }
        assert!(document.undo());
        assert_eq!(document.text(), original, "insert on {v} undone");
        match document.apply(&Edit::DeleteVertex(v)) {
            Ok(()) => {
                deleted += 1;
                consistent(&document);
                let after: std::collections::BTreeMap<_, _> =
                    group_points(document.file()).into_iter().collect();
                for (name, old) in &before {
                    let vertices = &parse_bytes("o", original.as_bytes()).unwrap().groups[name];
                    let Some(new) = after.get(name) else {
                        // Its only vertex deleted: the group went with it.
                        assert_eq!(vertices, &[v as u32], "delete {v}: group {name} gone");
                        continue;
                    };
                    let kept: Vec<usize> = (0..vertices.len())
                        .filter(|&k| vertices[k] as usize != v)
                        .collect();
                    for (old, new) in old.iter().zip(new) {
                        let expected: Vec<(f32, f32)> = kept.iter().map(|&k| old[k]).collect();
                        assert_eq!(new, &expected, "delete {v}: group {name}");
                    }
                }
                assert!(document.undo());
                assert_eq!(document.text(), original, "delete {v} undone");
            }
            Err(DocumentError::Refused { .. }) => {
                refused += 1;
                assert_eq!(
                    document.text(),
                    original,
                    "a refused delete changes nothing"
                );
            }
            Err(e) => panic!("delete {v}: {e}"),
        }
    }
    // Some deletions cut the figure's mesh (a hand's corner), others do not.
    assert!(deleted > 0, "{deleted} deleted, {refused} refused");
}
