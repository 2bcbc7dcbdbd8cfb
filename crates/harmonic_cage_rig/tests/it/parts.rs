//! Layered characters: parts carried through a parent's field or by its socket, the draw order
//! a clip keys, names unique across parts, and every structural mistake refused by name.

use glam::{DVec2, Vec2};
use harmonic_cage::bind;
use harmonic_cage_rig::{Character, Limits, MAIN_PART, Masks, PartRows, Rig, parse};
use proptest::prelude::*;

fn character(text: &str) -> Result<Character, harmonic_cage_rig::CageFileError> {
    let parsed = parse("c.cage.ron", text)?;
    let masks = vec![Masks::default(); parsed.parts.len().max(1)];
    Character::from_file_with_masks("c.cage.ron", parsed, &masks, &Limits::default())
}

/// A small triangle fan mesh inside the box `[x0, x1] x [y0, y1]` (shrunk a little).
fn mesh(x0: f32, y0: f32, x1: f32, y1: f32) -> String {
    let (dx, dy) = ((x1 - x0) * 0.1, (y1 - y0) * 0.1);
    let (a, b, c, d) = (x0 + dx, y0 + dy, x1 - dx, y1 - dy);
    let (mx, my) = ((a + c) / 2.0, (b + d) / 2.0);
    format!(
        "(positions: [({a}, {b}), ({c}, {b}), ({c}, {d}), ({a}, {d}), ({mx}, {my})], \
         triangles: [(0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)])"
    )
}

fn quad(x0: f32, y0: f32, x1: f32, y1: f32) -> String {
    format!("[({x0}, {y0}), ({x1}, {y0}), ({x1}, {y1}), ({x0}, {y1})]")
}

/// A torso (root) with a wave clip and a shoulder socket; a face carried through its field; an
/// arm on the socket, drawn behind the torso until its clip's order key brings it to the front.
fn layered(method: &str, attach_arm: &str, torso_pose: &str) -> String {
    format!(
        r#"(parts: [
            (name: "arm", parent: "torso", attach: {attach_arm},
             cage: {arm}, mesh: {arm_mesh}, solver: (method: {method}, cells: 48),
             clips: {{ "wave": (keys: [(time: 0.0, pose: {arm}), (time: 1.0, pose: {arm})],
                                order: [(time: 0.5, order: 5.0)]) }},
             groups: {{ "hand": [1, 2] }}),
            (name: "torso", cage: {torso}, mesh: {torso_mesh},
             solver: (method: {method}, cells: 48),
             clips: {{ "wave": (keys: [(time: 0.0, pose: {torso}), (time: 1.0, pose: {torso_pose})]) }},
             groups: {{ "top": [2, 3] }},
             sockets: {{ "shoulder": (at: (0.8, 1.0), direction: (1.0, 0.2)) }}),
            (name: "face", parent: "torso", cage: {face}, mesh: {face_mesh},
             solver: (method: {method}, cells: 48)),
        ])"#,
        arm = quad(0.6, 0.6, 2.6, 1.4),
        arm_mesh = mesh(0.6, 0.6, 2.6, 1.4),
        torso = quad(-1.0, -2.0, 1.0, 2.0),
        torso_mesh = mesh(-1.0, -2.0, 1.0, 2.0),
        face = quad(-0.5, 1.0, 0.5, 1.8),
        face_mesh = mesh(-0.5, 1.0, 0.5, 1.8),
    )
}

const WAVED: &str = "[(-1.0, -2.0), (1.0, -2.0), (1.6, 1.7), (-0.4, 2.4)]";

fn close(a: &[Vec2], b: &[Vec2], tolerance: f32) -> Result<(), String> {
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        if p.distance(*q) > tolerance {
            return Err(format!("point {i}: {p} against {q}"));
        }
    }
    (a.len() == b.len())
        .then_some(())
        .ok_or(format!("{} points against {}", a.len(), b.len()))
}

#[test]
fn a_field_carried_cage_is_the_parents_binding_of_its_rest_cage_at_every_time() {
    for method in ["Harmonic", "MeanValue"] {
        let c = character(&layered(method, "Socket(\"shoulder\")", WAVED)).unwrap();
        let rows = c.bind().unwrap();
        let (torso, face) = (c.part("torso").unwrap(), c.part("face").unwrap());
        let parent = &c.parts[torso].rig;
        // The parent's binding of the face's rest cage, solved on its own.
        let face_rest: Vec<DVec2> = c.parts[face].rig.cage.vertices().to_vec();
        let expected_binding = bind(&parent.cage, &face_rest, &parent.settings).unwrap();
        for step in 0..=10 {
            let t = step as f32 / 10.0;
            let own = c.own_poses(Some("wave"), t);
            let world = c.compose(&own, &rows).unwrap();
            assert_eq!(world[torso], own[torso], "a root part is its own pose");
            let expected = expected_binding.deform(&world[torso]).unwrap();
            close(&world[face], &expected, 2e-6).unwrap_or_else(|e| panic!("{method} t {t}: {e}"));
        }
    }
}

#[test]
fn a_socket_carried_cage_is_the_sockets_frame_applied_to_its_rest_cage() {
    for (attach, scaled) in [
        ("Socket(\"shoulder\")", false),
        ("ScaledSocket(\"shoulder\")", true),
    ] {
        let c = character(&layered("Harmonic", attach, WAVED)).unwrap();
        let rows = c.bind().unwrap();
        let (torso, arm) = (c.part("torso").unwrap(), c.part("arm").unwrap());
        let socket = c.parts[torso].rig.rigging.sockets["shoulder"];
        for step in 0..=10 {
            let t = step as f32 / 10.0;
            let own = c.own_poses(Some("wave"), t);
            let world = c.compose(&own, &rows).unwrap();
            let points = rows[torso].sockets.deform(&world[torso]).unwrap();
            let frame = socket.frame([points[0], points[1], points[2]]);
            let rest_angle = socket.direction.to_angle();
            let turn = Vec2::from_angle(frame.rotation - rest_angle);
            let expected: Vec<Vec2> = c.parts[arm]
                .rig
                .rest_pose()
                .iter()
                .map(|&q| {
                    // In the socket's rest axes, stretched, then turned and placed.
                    let d = q - socket.at;
                    let (along, across) = (d.dot(socket.direction), d.dot(socket.direction.perp()));
                    let s = if scaled { frame.scale } else { Vec2::ONE };
                    let local =
                        socket.direction * along * s.x + socket.direction.perp() * across * s.y;
                    frame.position + turn.rotate(local)
                })
                .collect();
            close(&world[arm], &expected, 1e-5).unwrap_or_else(|e| panic!("{attach} t {t}: {e}"));
        }
        // At rest the socket's frame is the identity: the arm is where the file draws it.
        let rest = c.compose(&c.own_poses(None, 0.0), &rows).unwrap();
        close(&rest[arm], &c.parts[arm].rig.rest_pose(), 1e-4).unwrap();
    }
}

#[test]
fn a_parts_own_pose_moves_it_and_nothing_it_does_not_carry() {
    let c = character(&layered("Harmonic", "Socket(\"shoulder\")", WAVED)).unwrap();
    let rows = c.bind().unwrap();
    let (arm, torso, face) = (
        c.part("arm").unwrap(),
        c.part("torso").unwrap(),
        c.part("face").unwrap(),
    );
    let base = c.own_poses(Some("wave"), 0.7);
    let world = c.compose(&base, &rows).unwrap();
    let meshes = |world: &[Vec<Vec2>]| -> Vec<Vec<Vec2>> {
        rows.iter()
            .zip(world)
            .map(|(r, cage)| r.mesh.deform(cage).unwrap())
            .collect()
    };
    let before = meshes(&world);
    // The arm lies over the torso; lift its hand.
    let mut lifted = base.clone();
    lifted[arm][1] += Vec2::new(0.1, 0.5);
    lifted[arm][2] += Vec2::new(0.1, 0.5);
    let after = meshes(&c.compose(&lifted, &rows).unwrap());
    close(&after[torso], &before[torso], 1e-6).unwrap();
    close(&after[face], &before[face], 1e-6).unwrap();
    assert!(
        close(&after[arm], &before[arm], 1e-3).is_err(),
        "the arm moved"
    );
    // The face's own pose acts through the torso's field: at the torso's rest, as given.
    let mut nodding = c.own_poses(None, 0.0);
    nodding[face][2] += Vec2::new(0.05, 0.1);
    let at_rest = c.compose(&nodding, &rows).unwrap();
    close(&at_rest[face], &nodding[face], 1e-4).unwrap();
}

#[test]
fn a_clip_keys_the_draw_order() {
    let c = character(&layered("MeanValue", "Socket(\"shoulder\")", WAVED)).unwrap();
    let names = |order: Vec<usize>| -> Vec<&str> {
        order.iter().map(|&k| c.parts[k].name.as_str()).collect()
    };
    assert_eq!(names(c.draw_order(None, 0.0)), ["arm", "torso", "face"]);
    assert_eq!(
        names(c.draw_order(Some("wave"), 0.2)),
        ["arm", "torso", "face"]
    );
    assert_eq!(
        names(c.draw_order(Some("wave"), 0.5)),
        ["torso", "face", "arm"]
    );
    assert_eq!(
        names(c.draw_order(Some("nothing"), 0.9)),
        ["arm", "torso", "face"]
    );
    assert_eq!(c.clip_names(), ["wave"]);
    assert_eq!(c.carry_order()[0], c.part("torso").unwrap());
}

#[test]
fn a_one_part_file_is_a_character_of_one_part() {
    let text = format!(
        "(cage: {}, mesh: {}, solver: (method: MeanValue))",
        quad(0.0, 0.0, 2.0, 2.0),
        mesh(0.0, 0.0, 2.0, 2.0)
    );
    let c = character(&text).unwrap();
    assert_eq!(c.parts.len(), 1);
    assert_eq!(c.parts[0].name, MAIN_PART);
    let rig = Rig::from_file(
        "c.cage.ron",
        parse("c.cage.ron", &text).unwrap(),
        None,
        &Limits::default(),
    )
    .unwrap();
    assert_eq!(rig.bake_key(), c.parts[0].rig.bake_key(), "bound as before");
    let rows = c.bind().unwrap();
    let PartRows { mesh, .. } = &rows[0];
    assert_eq!(mesh.mesh_vertices(), rig.positions.len());
}

#[test]
fn structural_mistakes_are_refused_naming_the_part() {
    let base = layered("MeanValue", "Socket(\"shoulder\")", WAVED);
    let cases: Vec<(String, &str)> = vec![
        (
            base.replace("parent: \"torso\", attach", "parent: \"chest\", attach"),
            "c.cage.ron: part `arm`: `parent` `chest` is not a part of the file (its parts: `arm`, `torso`, `face`)",
        ),
        (
            base.replace("Socket(\"shoulder\")", "Socket(\"hip\")"),
            "c.cage.ron: part `arm`: attaches to socket `hip` of part `torso`, which has no such socket (its sockets: `shoulder`)",
        ),
        (
            base.replace("attach: Socket(\"shoulder\")", "attach: Field"),
            "c.cage.ron: part `arm`: cage vertex 1 at (2.6, 0.6) is outside part `torso`'s rest cage by 1.600e0",
        ),
        (
            base.replace("(name: \"face\"", "(name: \"arm\""),
            "c.cage.ron: part `arm`: is the name of two parts",
        ),
        (
            base.replace("\"top\": [2, 3]", "\"hand\": [2, 3]"),
            "c.cage.ron: part `torso`: group `hand` is also a group of part `arm`",
        ),
        (
            base.replace("(name: \"torso\",", "(name: \"torso\", parent: \"face\","),
            "is its own ancestor",
        ),
        (
            base.replace(
                "(parts: [",
                "(cage: [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], parts: [",
            ),
            "c.cage.ron: `cage`: a file with `parts` gives this in each part",
        ),
        (
            base.replace(
                "(name: \"face\", parent: \"torso\",",
                "(name: \"face\", attach: Socket(\"shoulder\"),",
            ),
            "c.cage.ron: part `face`: attaches to a socket but names no `parent`",
        ),
        (
            base.replace(
                &format!("(time: 0.0, pose: {})", quad(0.6, 0.6, 2.6, 1.4)),
                "(time: 0.0, pose: [(0.0, 0.0)])",
            ),
            "c.cage.ron: part `arm`: clip `wave`: key 0 has 1 vertices, the cage has 4",
        ),
        (
            base.replace("order: 5.0", "order: 1e39"),
            "c.cage.ron: part `arm`: clip `wave`: order key 0: `order` must be finite, got inf (a number beyond f32's range",
        ),
        (
            base.replace(
                "parts: [",
                "parts: [ (name: \"x\", cage: [], mesh: (positions: [], triangles: [])),",
            ),
            "c.cage.ron: part `x`: `cage`: missing",
        ),
    ];
    for (text, expected) in cases {
        let err = character(&text).expect_err(expected).to_string();
        assert!(
            err.starts_with(expected) || err.contains(expected),
            "{err}\n  expected {expected}"
        );
    }
    let one_part_with_order = format!(
        "(cage: {}, mesh: {}, clips: {{ \"a\": (keys: [(time: 0.0, pose: {})], order: [(time: 0.0, order: 1.0)]) }})",
        quad(0.0, 0.0, 2.0, 2.0),
        mesh(0.0, 0.0, 2.0, 2.0),
        quad(0.0, 0.0, 2.0, 2.0)
    );
    let err = character(&one_part_with_order).unwrap_err().to_string();
    assert!(
        err.contains("clip `a`: `order` keys set a part's place"),
        "{err}"
    );
    let err = Rig::from_file(
        "c.cage.ron",
        parse("c.cage.ron", &base).unwrap(),
        None,
        &Limits::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("`harmonic_cage_rig::Character` reads it"),
        "{err}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Any pose of the torso and any own pose of the face: the face's cage is the torso's
    /// field applied to the face's own displacement, which at a zero displacement is the
    /// torso's binding of the face's rest cage, and the composition is a pure function.
    #[test]
    fn composition_is_a_pure_function_of_the_poses(
        moves in proptest::collection::vec((-0.3f32..0.3, -0.3f32..0.3), 4),
        face_moves in proptest::collection::vec((-0.05f32..0.05, -0.05f32..0.05), 4),
    ) {
        let c = character(&layered("MeanValue", "Socket(\"shoulder\")", WAVED)).unwrap();
        let rows = c.bind().unwrap();
        let (torso, face) = (c.part("torso").unwrap(), c.part("face").unwrap());
        let mut own = c.own_poses(None, 0.0);
        for (v, (dx, dy)) in moves.iter().enumerate() {
            own[torso][v] += Vec2::new(*dx, *dy);
        }
        let still = c.compose(&own, &rows).unwrap();
        for (v, (dx, dy)) in face_moves.iter().enumerate() {
            own[face][v] += Vec2::new(*dx, *dy);
        }
        let moved = c.compose(&own, &rows).unwrap();
        prop_assert_eq!(&moved, &c.compose(&own, &rows).unwrap());
        prop_assert_eq!(&moved[torso], &still[torso]);
        // A small own displacement moves the carried vertex by about the field's stretch of it.
        for (v, (dx, dy)) in face_moves.iter().enumerate() {
            let shift = moved[face][v].distance(still[face][v]);
            let asked = Vec2::new(*dx, *dy).length();
            prop_assert!(shift <= asked * 3.0 + 1e-5 && shift >= asked / 3.0 - 1e-5,
                "vertex {}: moved {} for {}", v, shift, asked);
        }
    }
}

#[test]
fn more_parts_than_the_limit_are_refused_before_any_is_read() {
    let part = |k: usize| {
        format!(
            "(name: \"p{k}\", cage: {}, mesh: {}, solver: (method: MeanValue))",
            quad(0.0, 0.0, 1.0, 1.0),
            mesh(0.0, 0.0, 1.0, 1.0)
        )
    };
    let text = |n: usize| {
        let parts: Vec<String> = (0..n).map(part).collect();
        format!("(parts: [{}])", parts.join(", "))
    };
    let limits = Limits {
        max_parts: 3,
        ..Limits::default()
    };
    let load = |n: usize| {
        let parsed = parse("c.cage.ron", &text(n)).unwrap();
        Character::from_file_with_masks("c.cage.ron", parsed, &vec![Masks::default(); n], &limits)
    };
    assert_eq!(load(3).unwrap().parts.len(), 3);
    assert_eq!(
        load(4).unwrap_err().to_string(),
        "c.cage.ron: `parts`: 4 parts, more than the limit of 3 (`Limits::max_parts`)"
    );
}

/// Every shipped file and every broken one reads through `Character` in the words `Rig` uses.
#[test]
fn one_part_files_read_as_characters_in_the_same_words() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files = Vec::new();
    for dir in ["assets", "tests/broken"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.to_string_lossy().ends_with(".cage.ron") {
                files.push(path);
            }
        }
    }
    assert!(files.len() > 10, "{files:?}");
    for path in files {
        let limits = Limits::default();
        match (Rig::load(&path, &limits), Character::load(&path, &limits)) {
            (Ok(rig), Ok(character)) => {
                assert_eq!(character.parts.len(), 1);
                assert_eq!(character.parts[0].rig.bake_key(), rig.bake_key());
                assert_eq!(
                    character.baked_path(0),
                    harmonic_cage_rig::baked_path(&rig.name)
                );
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            // A layered file (the layered example character) is a character, and no `Rig`.
            (Err(e), Ok(character))
                if character.parts.len() > 1
                    && e.to_string().contains("is a layered character") => {}
            (a, b) => panic!("{}: {:?} against {:?}", path.display(), a.err(), b.err()),
        }
    }
}
