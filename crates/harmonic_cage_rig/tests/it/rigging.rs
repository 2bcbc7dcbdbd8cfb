//! Named parts: groups of cage vertices and sockets are read by name, checked against the rest
//! cage (an index past it, a vertex twice, a socket outside or on the boundary, a name given
//! twice are errors that name the part), and written back the same.

use crate::common::load;
use glam::{DVec2, Vec2};
use harmonic_cage::{BOUNDARY_TOLERANCE, Location};
use harmonic_cage_rig::{CageFileError, Limits, Rig, parse};
use proptest::prelude::*;

/// A U-shaped cage (the legs 1 wide, a gap of 0.4) and a mesh inside its left leg.
const U: &str = "cage: [(0.0, 0.0), (2.4, 0.0), (2.4, 8.0), (1.4, 8.0), (1.4, 1.0), (1.0, 1.0), (1.0, 8.0), (0.0, 8.0)]";
const MESH: &str =
    "mesh: (positions: [(0.2, 0.2), (0.8, 0.2), (0.5, 7.0)], triangles: [(0, 1, 2)])";

fn with(parts: &str) -> Result<Rig, CageFileError> {
    load(&format!("({U}, {MESH}, {parts})"))
}

#[test]
fn the_characters_groups_and_sockets_are_read_by_name() {
    // The sprite needs its image decoded, which the plugin does; the parts do not depend on the
    // mesh, so the file's sprite is swapped for a small explicit mesh.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/character.cage.ron"
    );
    let file = parse("character", &std::fs::read_to_string(path).unwrap()).unwrap();
    assert_eq!(file.groups["leg_l"], [8, 9, 10]);
    let mut explicit = file.clone();
    explicit.sprite = None;
    explicit.mesh = Some(harmonic_cage_rig::MeshSpec {
        positions: vec![(0.0, 0.0), (10.0, 0.0), (0.0, 10.0)],
        triangles: vec![(0, 1, 2)],
        uvs: None,
    });
    let rig = Rig::from_file("character", explicit, None, &Limits::default()).unwrap();
    let names: Vec<&str> = rig.rigging.groups.keys().map(String::as_str).collect();
    assert_eq!(
        names,
        [
            "arm_l",
            "arm_r",
            "foot_l",
            "foot_r",
            "hand_l",
            "hand_r",
            "head",
            "hip_l",
            "hip_r",
            "knee_l",
            "knee_r",
            "leg_l",
            "leg_r",
            "ponytail",
            "shoulder_l",
            "shoulder_r"
        ]
    );
    assert_eq!(rig.rigging.groups["hand_r"], [17, 18]);
    // The IK chains' joints and the sprung ponytail.
    assert_eq!(rig.rigging.groups["hip_l"], [7, 11]);
    assert_eq!(rig.rigging.groups["knee_l"], [8]);
    assert_eq!(rig.rigging.groups["ponytail"], [23, 24]);
    assert!(rig.rigging.springs.contains_key("ponytail"));
    let grip = rig.rigging.sockets["grip_r"];
    assert_eq!(grip.at, Vec2::new(68.0, -3.0));
    assert!((grip.direction - Vec2::new(1.0, -1.0).normalize()).length() < 1e-6);
    assert_eq!(rig.rigging.sockets["head_top"].direction, Vec2::Y);
}

#[test]
fn malformed_parts_are_refused_naming_the_part() {
    let cases = [
        (
            "groups: { \"leg\": [6, 7, 8] }",
            "t.cage.ron: group `leg`: vertex 8 is not a cage vertex (the cage has 8)",
        ),
        (
            "groups: { \"leg\": [6, 7, 6] }",
            "t.cage.ron: group `leg`: names vertex 6 twice",
        ),
        (
            "groups: { \"leg\": [] }",
            "t.cage.ron: group `leg`: names no vertices",
        ),
        (
            "groups: { \"\": [1] }",
            "t.cage.ron: group ``: a name needs 1 to 64 bytes",
        ),
        (
            "sockets: { \"gap\": (at: (1.2, 5.0)) }",
            "t.cage.ron: socket `gap`: (1.2, 5) is outside the rest cage by 2.000e-1",
        ),
        (
            "sockets: { \"edge\": (at: (0.0, 5.0)) }",
            "t.cage.ron: socket `edge`: (0, 5) is on the rest cage's boundary: a socket needs room inside the cage for its frame",
        ),
        (
            "sockets: { \"flat\": (at: (0.5, 5.0), direction: (0.0, 0.0)) }",
            "t.cage.ron: socket `flat`: `direction` must not be zero, got (0, 0)",
        ),
        (
            "springs: { \"tail\": (stiffness: 10.0, damping: 1.0) }",
            "t.cage.ron: spring `tail`: moves group `tail`, which the file does not have",
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: 0.0, damping: 1.0) }",
            "t.cage.ron: spring `leg`: `stiffness` must be above 0",
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: 2e6, damping: 1.0) }",
            "t.cage.ron: spring `leg`: `stiffness` must be above 0 and at most 1e6, got 2000000",
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: 10.0, damping: -1.0) }",
            "t.cage.ron: spring `leg`: `damping` must be from 0 to 1e4, got -1",
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: NaN, damping: 1.0) }",
            "t.cage.ron: spring `leg`: `stiffness` must be above 0",
        ),
    ];
    for (parts, said) in cases {
        let err = with(parts).unwrap_err();
        assert!(
            matches!(err, CageFileError::Rigging { .. }) && err.to_string().starts_with(said),
            "{parts}: {err}"
        );
    }
    let long = "x".repeat(65);
    let err = with(&format!("groups: {{ \"{long}\": [1] }}")).unwrap_err();
    assert!(
        err.to_string().contains("a name needs 1 to 64 bytes"),
        "{err}"
    );
}

#[test]
fn a_name_given_twice_is_a_syntax_error_at_its_line() {
    for (field, entry) in [
        ("groups", "\"leg\": [1]"),
        ("sockets", "\"grip\": (at: (0.5, 0.5))"),
        ("springs", "\"leg\": (stiffness: 1.0, damping: 1.0)"),
        (
            "clips",
            "\"sway\": (keys: [(time: 0.0, pose: [(0.0, 0.0), (2.4, 0.0), (2.4, 8.0), (1.4, 8.0), (1.4, 1.0), (1.0, 1.0), (1.0, 8.0), (0.0, 8.0)])])",
        ),
    ] {
        let text = format!("({U},\n{MESH},\n{field}: {{\n{entry},\n{entry},\n}})");
        match load(&text).unwrap_err() {
            CageFileError::Syntax { line, message, .. } => {
                assert!(message.contains("is named twice"), "{field}: {message}");
                assert!((4..=6).contains(&line), "{field}: line {line}");
            }
            other => panic!("{field}: {other}"),
        }
    }
}

#[test]
fn parts_survive_a_write_and_a_read() {
    let rig = with(
        "groups: { \"left\": [5, 6, 7], \"right\": [1, 2] }, sockets: { \"tip\": (at: (0.5, 7.5), direction: (0.0, 2.0)), \"base\": (at: (1.2, 0.5)) }, springs: { \"left\": (stiffness: 80.0, damping: 4.5) }",
    )
    .unwrap();
    assert_eq!(rig.rigging.springs["left"].stiffness, 80.0);
    assert_eq!(rig.rigging.springs["left"].damping, 4.5);
    let again = parse("again", &rig.file.to_ron()).unwrap();
    assert_eq!(again, rig.file);
    assert_eq!(rig.rigging.groups["left"], [5, 6, 7]);
    assert_eq!(rig.rigging.sockets["tip"].direction, Vec2::Y);
    assert_eq!(rig.rigging.sockets["base"].direction, Vec2::X);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// A socket anywhere around the U, the gap between its legs included: accepted exactly when
    /// the core puts the point inside the rest cage (off its boundary), and then its two frame
    /// points are inside too, at its reach along and across its direction.
    #[test]
    fn a_socket_is_accepted_exactly_when_it_is_in_the_rest_cage(
        x in -0.5f32..2.9,
        y in -0.5f32..8.5,
        angle in -3.2f32..3.2,
    ) {
        let (dx, dy) = (angle.cos(), angle.sin());
        let result = with(&format!(
            "sockets: {{ \"s\": (at: ({x:?}, {y:?}), direction: ({dx:?}, {dy:?})) }}"
        ));
        let cage = harmonic_cage::Cage::new(
            [[0.0, 0.0], [2.4, 0.0], [2.4, 8.0], [1.4, 8.0], [1.4, 1.0], [1.0, 1.0], [1.0, 8.0], [0.0, 8.0]]
                .map(DVec2::from),
        )
        .unwrap();
        let p = Vec2::new(x, y).as_dvec2();
        let inside = cage.locate(p, BOUNDARY_TOLERANCE * cage.diagonal()) == Location::Inside;
        prop_assert_eq!(result.is_ok(), inside, "({}, {}): {:?}", x, y, result.as_ref().err().map(|e| e.to_string()));
        if let Ok(rig) = result {
            let socket = rig.rigging.sockets["s"];
            prop_assert!(socket.reach > 0.0);
            prop_assert!(f64::from(socket.reach) <= harmonic_cage_rig::SOCKET_REACH * cage.diagonal() + 1e-9);
            let [at, along, across] = socket.frame_points();
            prop_assert!((along - at).dot(across - at).abs() < 1e-4 * socket.reach);
            for q in [along, across] {
                prop_assert!((q.distance(at) - socket.reach).abs() < 1e-4 * socket.reach.max(1.0));
                prop_assert!(cage.contains(q.as_dvec2()), "frame point {} outside", q);
            }
        }
    }
}

#[test]
fn numbers_beyond_f32_and_fractions_where_whole_numbers_go_are_named_as_such() {
    let beyond = "a number beyond f32's range, about 3.4e38, reads as infinity";
    let cases = [
        (
            "groups: { \"leg\": [6, 1.5] }",
            "expected a whole number, got 1.5",
        ),
        ("sockets: { \"far\": (at: (1e39, 5.0)) }", beyond),
        (
            "sockets: { \"far\": (at: (0.5, 5.0), direction: (1e39, 0.0)) }",
            beyond,
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: 1e39, damping: 1.0) }",
            beyond,
        ),
        (
            "groups: { \"leg\": [6, 7] }, springs: { \"leg\": (stiffness: 1.0, damping: 1e39) }",
            beyond,
        ),
    ];
    for (parts, said) in cases {
        let err = with(parts).unwrap_err().to_string();
        assert!(err.contains(said), "{parts}: {err}");
    }
    // A sheet's rect in pixels, as whole numbers.
    let file = format!(
        "({U}, sprite: (image: \"t.png\", size: (1.0, 1.0), spacing: 0.1, rect: (0, 0.5, 4, 4)))"
    );
    let err = parse("t.cage.ron", &file).unwrap_err().to_string();
    assert!(err.contains("expected a whole number, got 0.5"), "{err}");
}

#[test]
fn any_finite_non_zero_vector_is_a_direction() {
    // Normalised in f64: lengths that underflow or overflow in f32 still give a unit direction.
    for (x, y) in [
        (1e-30f32, 0.0f32),
        (0.0, -1e-38),
        (3e38, 3e38),
        (-3.4e38, 1.0),
        (1e-45, 1e-45),
        (2.0, 0.0),
    ] {
        let rig = with(&format!(
            "sockets: {{ \"s\": (at: (0.5, 5.0), direction: ({x:e}, {y:e})) }}"
        ))
        .unwrap_or_else(|e| panic!("({x}, {y}): {e}"));
        let direction = rig.rigging.sockets["s"].direction;
        let expected = DVec2::new(f64::from(x), f64::from(y)).normalize().as_vec2();
        assert!(
            (direction.length() - 1.0).abs() < 1e-6,
            "({x}, {y}): {direction}"
        );
        assert!(
            direction.distance(expected) < 1e-6,
            "({x}, {y}): {direction}"
        );
    }
}

#[test]
fn names_are_escaped_and_shortened_in_messages() {
    // An escape sequence (it would clear a terminal) and a name ten thousand bytes long.
    let cases = [
        ("a\u{1b}[2Jb".to_string(), "`a\\u{1b}[2Jb`"),
        ("tab\there".to_string(), "`tab\\there`"),
        ("back`tick".to_string(), "`back\\`tick`"),
    ];
    for (name, shown) in cases {
        let err = with(&format!("groups: {{ {name:?}: [9] }}"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(shown), "{err}");
        assert!(!err.chars().any(|c| c.is_control()), "{err:?}");
    }
    let long = "y".repeat(10_000);
    let err = with(&format!("groups: {{ {long:?}: [1] }}"))
        .unwrap_err()
        .to_string();
    assert!(err.len() < 300, "{} bytes", err.len());
    assert!(err.contains("... (10000 bytes)"), "{err}");
    let twice = format!("({U}, {MESH}, groups: {{ \"a\\u{{1b}}\": [1], \"a\\u{{1b}}\": [2] }})");
    let err = parse("t.cage.ron", &twice).unwrap_err().to_string();
    assert!(
        err.contains("is named twice") && !err.chars().any(|c| c.is_control()),
        "{err:?}"
    );
}
