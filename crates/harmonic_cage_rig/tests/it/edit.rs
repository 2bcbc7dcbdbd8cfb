//! Cage edits that keep the rig in place, swept over random files (star-shaped cages of 5 to 16
//! vertices, random groups with springs, clips of random keys): inserting a vertex changes no
//! pose's shape and moves every group and key with the renumbering, deleting it again gives the
//! file back exactly, and deleting any vertex leaves every group on the same points.

use std::collections::BTreeMap;

use harmonic_cage_rig::{
    CageFile, ClipSpec, EditError, KeySpec, Limits, MeshSpec, Rig, SolverSpec, SpringSpec,
};
use proptest::prelude::*;

fn file(star: &[(f32, f32)], groups: &[Vec<usize>], clips: &[Vec<Vec<(f32, f32)>>]) -> CageFile {
    let n = star.len();
    let cage: Vec<(f32, f32)> = star
        .iter()
        .enumerate()
        .map(|(k, &(jitter, radius))| {
            let a = (k as f32 + 0.6 * jitter) / n as f32 * std::f32::consts::TAU;
            (radius * a.cos(), radius * a.sin())
        })
        .collect();
    let mut parsed = CageFile::parted(Vec::new());
    parsed.cage = cage.clone();
    parsed.mesh = Some(MeshSpec {
        positions: vec![(-0.1, -0.1), (0.1, -0.1), (0.0, 0.1)],
        triangles: vec![(0, 1, 2)],
        uvs: None,
    });
    parsed.solver = SolverSpec {
        method: harmonic_cage::Method::MeanValue,
        ..SolverSpec::default()
    };
    for (g, members) in groups.iter().enumerate() {
        let mut vertices: Vec<u32> = members.iter().map(|&v| (v % n) as u32).collect();
        vertices.sort_unstable();
        vertices.dedup();
        parsed.groups.insert(format!("g{g}"), vertices);
        parsed.springs.insert(
            format!("g{g}"),
            SpringSpec {
                stiffness: 50.0,
                damping: 3.0,
            },
        );
    }
    for (c, keys) in clips.iter().enumerate() {
        let keys = keys
            .iter()
            .enumerate()
            .map(|(k, offsets)| KeySpec {
                time: k as f32 * 0.25,
                pose: cage
                    .iter()
                    .zip(offsets.iter().cycle())
                    .map(|(p, d)| (p.0 + d.0, p.1 + d.1))
                    .collect(),
            })
            .collect();
        parsed.clips.insert(
            format!("c{c}"),
            ClipSpec {
                looping: c % 2 == 0,
                keys,
                order: Vec::new(),
                attachment: Vec::new(),
            },
        );
    }
    parsed
}

fn files() -> impl Strategy<Value = CageFile> {
    (
        proptest::collection::vec((0.0f32..1.0, 0.5f32..1.0), 5..17),
        proptest::collection::vec(proptest::collection::vec(0usize..32, 1..5), 0..4),
        proptest::collection::vec(
            proptest::collection::vec(
                proptest::collection::vec((-0.05f32..0.05, -0.05f32..0.05), 1..6),
                1..4,
            ),
            0..4,
        ),
    )
        .prop_map(|(star, groups, clips)| file(&star, &groups, &clips))
}

/// Every group's points (rest, then each key of each clip), by name: what must not move.
fn group_points(file: &CageFile) -> BTreeMap<String, Vec<Vec<(f32, f32)>>> {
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn inserting_a_vertex_moves_nothing_and_deleting_it_gives_the_file_back(
        original in files(),
        edge in 0usize..64,
        t in 0.01f32..0.99,
    ) {
        let n = original.cage.len();
        let edge = edge % n;
        let mut edited = original.clone();
        let at = edited.fields().insert_vertex(edge, t).unwrap();
        prop_assert_eq!(at, edge + 1);
        let old = |i: usize| if i < at { i } else { i + 1 };
        let poses = |f: &CageFile| -> Vec<Vec<(f32, f32)>> {
            std::iter::once(f.cage.clone())
                .chain(f.clips.values().flat_map(|c| c.keys.iter().map(|k| k.pose.clone())))
                .collect()
        };
        for (before, after) in poses(&original).iter().zip(poses(&edited)) {
            prop_assert_eq!(after.len(), n + 1);
            for i in 0..n {
                prop_assert_eq!(after[old(i)], before[i]);
            }
            // The new point lies on its edge, `t` of the way: the pose keeps its shape.
            let (a, b) = (before[edge], before[(edge + 1) % n]);
            let p = after[at];
            let expected = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            prop_assert!((p.0 - expected.0).abs() < 1e-5 && (p.1 - expected.1).abs() < 1e-5);
        }
        // Every group holds the same points, and the new one where it holds both ends.
        for (name, vertices) in &original.groups {
            let now = &edited.groups[name];
            let moved: Vec<u32> = vertices.iter().map(|&v| old(v as usize) as u32).collect();
            prop_assert!(moved.iter().all(|v| now.contains(v)));
            let both = vertices.contains(&(edge as u32))
                && vertices.contains(&(((edge + 1) % n) as u32));
            prop_assert_eq!(now.contains(&(at as u32)), both, "group {}", name);
            prop_assert_eq!(now.len(), vertices.len() + both as usize);
        }
        // The edited file is still a rig.
        Rig::from_file("t.cage.ron", edited.clone(), None, &Limits::default()).unwrap();
        // And deleting the new vertex gives the original back, byte for byte.
        let gone = edited.fields().delete_vertex(at).unwrap();
        prop_assert!(gone.groups.is_empty());
        prop_assert_eq!(edited.to_ron(), original.to_ron());
    }

    #[test]
    fn deleting_a_vertex_leaves_every_group_on_its_points(
        original in files(),
        vertex in 0usize..64,
    ) {
        let n = original.cage.len();
        let vertex = vertex % n;
        let mut edited = original.clone();
        let deleted = edited.fields().delete_vertex(vertex).unwrap();
        prop_assert_eq!(edited.cage.len(), n - 1);
        let before = group_points(&original);
        let after = group_points(&edited);
        for (name, vertices) in &original.groups {
            if vertices == &[vertex as u32] {
                // Its only vertex gone: the group and its spring are gone too, and said so.
                prop_assert!(deleted.groups.contains(name));
                prop_assert!(!edited.groups.contains_key(name));
                prop_assert!(!edited.springs.contains_key(name));
                continue;
            }
            let kept: Vec<usize> = (0..vertices.len())
                .filter(|&k| vertices[k] as usize != vertex)
                .collect();
            for (old, new) in before[name].iter().zip(&after[name]) {
                let expected: Vec<(f32, f32)> = kept.iter().map(|&k| old[k]).collect();
                prop_assert_eq!(new, &expected, "group {}", name);
            }
        }
        for clip in edited.clips.values() {
            prop_assert!(clip.keys.iter().all(|k| k.pose.len() == n - 1));
        }
    }
}

#[test]
fn an_edit_that_cannot_be_made_says_why() {
    let mut parsed = file(&[(0.0, 1.0); 4], &[], &[]);
    let mut fields = parsed.fields();
    assert_eq!(
        fields.insert_vertex(4, 0.5),
        Err(EditError::NoSuch {
            what: "edge",
            index: 4,
            len: 4
        })
    );
    for t in [0.0, 1.0, f32::NAN, -0.5] {
        assert!(matches!(
            fields.insert_vertex(0, t),
            Err(EditError::NotBetween { .. })
        ));
    }
    assert!(
        fields
            .delete_vertex(9)
            .unwrap_err()
            .to_string()
            .contains("no vertex 9")
    );
    fields.delete_vertex(0).unwrap();
    assert_eq!(fields.delete_vertex(0), Err(EditError::TooFew));
}

#[test]
fn groups_are_made_renamed_and_deleted_with_their_springs() {
    let mut parsed = file(&[(0.0, 1.0); 6], &[vec![1, 2]], &[]);
    let mut fields = parsed.fields();
    fields.set_group("hand", &[4, 3, 4]).unwrap();
    assert_eq!(fields.groups["hand"], [3, 4]);
    assert_eq!(
        fields.set_group("foot", &[6]),
        Err(EditError::NoSuch {
            what: "vertex",
            index: 6,
            len: 6
        })
    );
    assert_eq!(fields.set_group(" ", &[1]), Err(EditError::Unnamed));
    assert_eq!(fields.set_group("foot", &[]), Err(EditError::Unnamed));
    assert_eq!(
        fields.rename_group("g0", "hand"),
        Err(EditError::Taken("hand".into()))
    );
    fields.rename_group("g0", "tail").unwrap();
    assert!(fields.springs.contains_key("tail") && !fields.springs.contains_key("g0"));
    assert_eq!(fields.groups["tail"], [1, 2]);
    assert_eq!(
        fields.delete_group("g0"),
        Err(EditError::NoGroup("g0".into()))
    );
    fields.delete_group("tail").unwrap();
    assert!(fields.springs.is_empty() && !fields.groups.contains_key("tail"));
    Rig::from_file("t.cage.ron", parsed, None, &Limits::default()).unwrap();
}
