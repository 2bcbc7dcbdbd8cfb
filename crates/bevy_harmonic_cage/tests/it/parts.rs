//! Layered characters in the plugin: a part entity per part, each carried by its parent exactly
//! as `harmonic_cage_rig::Character::compose` carries it, one clip driving every part, parts
//! moving independently, the draw order as z, and the character ready when its parts are.

use crate::common;

use std::time::Duration;

use bevy::mesh::Mesh2d;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::harmonic_cage::Problem;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageParts, CageProblem, PART_Z_STEP, ProblemStage, RigReady, RigWarning};
use common::*;

fn quad(x0: f32, y0: f32, x1: f32, y1: f32) -> String {
    format!("[({x0}, {y0}), ({x1}, {y0}), ({x1}, {y1}), ({x0}, {y1})]")
}

/// A small fan mesh inside the box (shrunk by a tenth).
fn mesh(x0: f32, y0: f32, x1: f32, y1: f32) -> String {
    let (dx, dy) = ((x1 - x0) * 0.1, (y1 - y0) * 0.1);
    let (a, b, c, d) = (x0 + dx, y0 + dy, x1 - dx, y1 - dy);
    let (mx, my) = ((a + c) / 2.0, (b + d) / 2.0);
    format!(
        "(positions: [({a}, {b}), ({c}, {b}), ({c}, {d}), ({a}, {d}), ({mx}, {my})], \
         triangles: [(0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)])"
    )
}

/// An arm on the torso's shoulder socket (drawn first, so behind), the torso (a root part with a
/// "wave" clip that leans its top), and a face carried through the torso's field, with a clip
/// of its own that widens it. The arm's clip raises its far end, and brings it between the
/// torso and the face at 0.3 s, in front of both at 0.7 s (until the loop starts again).
fn layered(attach_arm: &str) -> String {
    let torso = quad(-1.0, -2.0, 1.0, 2.0);
    let waved = "[(-1.0, -2.0), (1.0, -2.0), (1.6, 1.7), (-0.4, 2.4)]";
    let arm = quad(0.6, 0.6, 2.6, 1.4);
    let raised = "[(0.6, 0.6), (2.6, 1.2), (2.6, 2.0), (0.6, 1.4)]";
    let face = quad(-0.5, 1.0, 0.5, 1.8);
    let wide = "[(-0.6, 1.0), (0.6, 1.0), (0.6, 1.8), (-0.6, 1.8)]";
    format!(
        r#"(parts: [
            (name: "arm", parent: "torso", attach: {attach_arm}, cage: {arm},
             mesh: {arm_mesh}, solver: (cells: 48),
             clips: {{ "wave": (looping: true, keys: [(time: 0.0, pose: {arm}),
                                 (time: 0.5, pose: {raised}), (time: 1.0, pose: {arm})],
                                order: [(time: 0.3, order: 1.5), (time: 0.7, order: 5.0)]) }},
             groups: {{ "hand": [1, 2] }}),
            (name: "torso", cage: {torso}, mesh: {torso_mesh}, solver: (cells: 48),
             clips: {{ "wave": (looping: true, keys: [(time: 0.0, pose: {torso}),
                                 (time: 0.5, pose: {waved}), (time: 1.0, pose: {torso})]) }},
             groups: {{ "chest": [0, 1] }},
             sockets: {{ "shoulder": (at: (0.8, 1.0), direction: (1.0, 0.2)) }}),
            (name: "face", parent: "torso", cage: {face}, mesh: {face_mesh},
             solver: (cells: 48),
             clips: {{ "wave": (looping: true, keys: [(time: 0.0, pose: {face}),
                                 (time: 0.5, pose: {wide}), (time: 1.0, pose: {face})]) }}),
        ])"#,
        arm_mesh = mesh(0.6, 0.6, 2.6, 1.4),
        torso_mesh = mesh(-1.0, -2.0, 1.0, 2.0),
        face_mesh = mesh(-0.5, 1.0, 0.5, 1.8),
    )
}

/// A solved character of `file` (collecting `RigReady`), frames of 0.05 s: the folder, the
/// app, the character's entity and its parts' entities in the file's order.
fn ready_character_of(name: &str, file: &str) -> (AssetDir, App, Entity, Vec<Entity>) {
    let dir = asset_dir(name);
    std::fs::write(dir.join("hero.cage.ron"), file).unwrap();
    let mut app = app(&dir);
    collect::<RigReady>(&mut app);
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
        50,
    )));
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
    let root = app.world_mut().spawn(CageRig::new(handle)).id();
    wait_ready(&mut app, root);
    let parts = app
        .world()
        .get::<CageCharacter>(root)
        .unwrap()
        .parts
        .clone();
    (dir, app, root, parts)
}

fn parts_of(app: &App, root: Entity) -> CageParts {
    let handle = app.world().get::<CageRig>(root).unwrap().asset.clone();
    asset(app, &handle)
        .parts
        .expect("a layered file's asset has parts")
}

fn posed(app: &App, entity: Entity) -> Vec<Vec2> {
    app.world().get::<PosedCage>(entity).unwrap().0.clone()
}

fn close(a: &[Vec2], b: &[Vec2], tolerance: f32) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!("{} points against {}", a.len(), b.len()));
    }
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        if p.distance(*q) > tolerance {
            return Err(format!("point {i}: {p} against {q}"));
        }
    }
    Ok(())
}

#[test]
fn a_layered_file_is_a_character_of_part_entities_ready_when_all_are() {
    let (_dir, app, root, parts) =
        ready_character_of("parts_spawn", &layered("Socket(\"shoulder\")"));
    let world = app.world();
    assert!(
        world.get::<Mesh2d>(root).is_none(),
        "the character draws nothing itself"
    );
    let readies: Vec<Entity> = seen::<RigReady>(&app).iter().map(|r| r.entity).collect();
    assert_eq!(
        readies.iter().filter(|&&e| e == root).count(),
        1,
        "{readies:?}"
    );
    for (k, (&entity, name)) in parts.iter().zip(["arm", "torso", "face"]).enumerate() {
        let part = world.get::<CagePart>(entity).unwrap();
        assert_eq!(
            (part.character, part.index, part.name.as_str()),
            (root, k, name)
        );
        assert_eq!(world.get::<RigStatus>(entity), Some(&RigStatus::Ready));
        assert!(
            world.get::<Mesh2d>(entity).is_some(),
            "part {name} has its own mesh"
        );
        assert_eq!(
            world.get::<ChildOf>(entity).map(ChildOf::parent),
            Some(root)
        );
        let z = world.get::<Transform>(entity).unwrap().translation.z;
        assert_eq!(
            z,
            PART_Z_STEP * k as f32,
            "part {name} in the file's draw order"
        );
        assert!(readies.contains(&entity), "part {name} announced ready");
    }
}

#[test]
fn one_clip_drives_every_part_and_each_is_carried_as_the_character_composes_it() {
    // The arm by its socket, rigidly or stretched; the face through the torso's field.
    for attach in ["Socket(\"shoulder\")", "ScaledSocket(\"shoulder\")"] {
        let (_dir, mut app, root, parts) = ready_character_of("parts_carry", &layered(attach));
        let character = parts_of(&app, root).character;
        let rows = character.bind().unwrap();
        app.world_mut()
            .entity_mut(root)
            .insert(ClipPlayer::new("wave"));
        let mut moved = 0.0f32;
        for frame in 0..24 {
            app.update();
            let t = app.world().get::<ClipPlayer>(root).unwrap().time;
            // Each part's own pose is its clip at the character's time ...
            let expected_own = character.own_poses(Some("wave"), t);
            let own: Vec<Vec<Vec2>> = parts.iter().map(|&e| pose(&app, e)).collect();
            for (k, (got, want)) in own.iter().zip(&expected_own).enumerate() {
                close(got, want, 1e-5)
                    .unwrap_or_else(|e| panic!("{attach} frame {frame} part {k} own pose: {e}"));
            }
            // ... and its cage is that pose carried as `Character::compose` carries it.
            let composed = character.compose(&own, &rows).unwrap();
            for (k, want) in composed.iter().enumerate() {
                let got = posed(&app, parts[k]);
                close(&got, want, 1e-5)
                    .unwrap_or_else(|e| panic!("{attach} frame {frame} part {k} cage: {e}"));
                moved = moved.max(got[0].distance(expected_own[k][0]));
            }
        }
        assert!(moved > 0.05, "{attach}: the arm rode its socket ({moved})");
    }
}

#[test]
fn moving_one_part_leaves_the_parts_it_overlaps_where_they_were() {
    let (_dir, mut app, _root, parts) =
        ready_character_of("parts_apart", &layered("Socket(\"shoulder\")"));
    app.update();
    let before: Vec<Vec<Vec2>> = parts.iter().map(|&e| mesh_positions(&mut app, e)).collect();
    // The arm swings down across the torso; the torso and the face stay.
    let arm = parts[0];
    let swung: Vec<Vec2> = pose(&app, arm)
        .iter()
        .map(|&p| Vec2::new(0.8, 1.0) + Vec2::from_angle(-1.2).rotate(p - Vec2::new(0.8, 1.0)))
        .collect();
    app.world_mut().get_mut::<CagePose>(arm).unwrap().0 = swung;
    app.update();
    let after: Vec<Vec<Vec2>> = parts.iter().map(|&e| mesh_positions(&mut app, e)).collect();
    assert!(close(&after[0], &before[0], 0.1).is_err(), "the arm moved");
    for k in [1, 2] {
        close(&after[k], &before[k], 1e-6).unwrap_or_else(|e| panic!("part {k}: {e}"));
    }
}

#[test]
fn sockets_handles_and_chains_on_the_character_act_on_the_part_with_their_name() {
    let dir = asset_dir("parts_names");
    std::fs::write(dir.join("hero.cage.ron"), layered("Socket(\"shoulder\")")).unwrap();
    let mut app = app(&dir);
    collect::<RigWarning>(&mut app);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
    let root = app.world_mut().spawn(CageRig::new(handle)).id();
    let socket = app
        .world_mut()
        .spawn((CageSocket::new("shoulder"), ChildOf(root)))
        .id();
    let grab = app
        .world_mut()
        .spawn((CageHandle::group("hand"), ChildOf(root)))
        .id();
    let stray = app
        .world_mut()
        .spawn((CageSocket::new("nope"), ChildOf(root)))
        .id();
    wait_ready(&mut app, root);
    app.update();
    let parts = app
        .world()
        .get::<CageCharacter>(root)
        .unwrap()
        .parts
        .clone();
    let (arm, torso) = (parts[0], parts[1]);
    let parent = |app: &App, e: Entity| app.world().get::<ChildOf>(e).map(ChildOf::parent);
    assert_eq!(
        parent(&app, socket),
        Some(torso),
        "the socket is the torso's"
    );
    assert_eq!(parent(&app, grab), Some(arm), "the group is the arm's");
    assert_eq!(parent(&app, stray), Some(root), "no part has it: it stays");
    let at = app
        .world()
        .get::<Transform>(socket)
        .unwrap()
        .translation
        .truncate();
    assert!(
        at.distance(Vec2::new(0.8, 1.0)) < 1e-5,
        "the socket at rest: {at}"
    );
    let warned: Vec<&RigWarning> = seen::<RigWarning>(&app)
        .iter()
        .filter(|w| w.entity == root)
        .collect();
    assert!(
        warned.iter().any(|w| w.kind
            == WarningKind::UnknownSocket {
                socket: "nope".into()
            }
            && w.message.contains("`arm`, `torso`, `face`")),
        "{warned:?}"
    );
    // The handle, placed at its group's rest centroid, lifts the hand; the torso stays.
    let placed = app
        .world()
        .get::<Transform>(grab)
        .unwrap()
        .translation
        .truncate();
    assert!(placed.distance(Vec2::new(2.6, 1.0)) < 1e-5, "{placed}");
    app.world_mut()
        .get_mut::<Transform>(grab)
        .unwrap()
        .translation
        .y += 0.3;
    let torso_before = posed(&app, torso);
    app.update();
    let lifted = pose(&app, arm);
    assert!(lifted[1].distance(Vec2::new(2.6, 0.9)) < 1e-5, "{lifted:?}");
    assert!(lifted[2].distance(Vec2::new(2.6, 1.7)) < 1e-5, "{lifted:?}");
    assert_eq!(posed(&app, torso), torso_before);
}

#[test]
fn a_clip_that_keys_the_draw_order_moves_parts_in_z_as_the_character_orders_them() {
    let (_dir, mut app, root, parts) =
        ready_character_of("parts_order", &layered("Socket(\"shoulder\")"));
    let character = parts_of(&app, root).character;
    app.world_mut()
        .entity_mut(root)
        .insert(ClipPlayer::new("wave"));
    let mut orders = std::collections::BTreeSet::new();
    for frame in 0..50 {
        app.update();
        let t = app.world().get::<ClipPlayer>(root).unwrap().time;
        let z = |k: usize| {
            app.world()
                .get::<Transform>(parts[k])
                .unwrap()
                .translation
                .z
        };
        let mut by_z: Vec<usize> = (0..parts.len()).collect();
        by_z.sort_by(|&a, &b| z(a).total_cmp(&z(b)));
        let expected = character.draw_order(Some("wave"), t);
        assert_eq!(by_z, expected, "frame {frame} at {t} s");
        for (rank, &k) in expected.iter().enumerate() {
            assert_eq!(z(k), PART_Z_STEP * rank as f32);
        }
        orders.insert(expected);
    }
    // Behind both, between them, in front of both: the clip's three orders were all seen.
    assert_eq!(orders.len(), 3, "{orders:?}");
}

#[test]
fn a_reload_rebinds_the_parts_in_place_and_respawns_them_when_the_parts_change() {
    let file = layered("Socket(\"shoulder\")");
    let (dir, mut app, root, parts) = ready_character_of("parts_reload", &file);
    // A socket the game spawned on the character, moved onto the torso part.
    let socket = app
        .world_mut()
        .spawn((CageSocket::new("shoulder"), ChildOf(root)))
        .id();
    app.update();
    let parent = |app: &App| app.world().get::<ChildOf>(socket).map(ChildOf::parent);
    assert_eq!(parent(&app), Some(parts[1]));
    let path = dir.join("hero.cage.ron");
    let reload = |app: &mut App| {
        app.world()
            .resource::<AssetServer>()
            .reload("hero.cage.ron")
    };
    let binding = |app: &App, e: Entity| app.world().get::<RigBinding>(e).unwrap().binding.clone();
    let face = parts[2];
    let first = binding(&app, face).expect("solved");
    // A smaller face: the face part rebinds on its entity, the others keep theirs.
    let smaller = file.replace(
        "[(-0.5, 1), (0.5, 1), (0.5, 1.8), (-0.5, 1.8)]",
        "[(-0.45, 1), (0.45, 1), (0.45, 1.8), (-0.45, 1.8)]",
    );
    assert_ne!(smaller, file, "the face's cage is in the file as written");
    std::fs::write(&path, &smaller).unwrap();
    reload(&mut app);
    assert!(run_until(&mut app, |app| binding(app, face)
        .is_some_and(|b| !std::sync::Arc::ptr_eq(&b, &first))
        && status(app, root) == RigStatus::Ready));
    assert_eq!(app.world().get::<CageCharacter>(root).unwrap().parts, parts);
    assert!(posed(&app, face)[0].distance(Vec2::new(-0.45, 1.0)) < 1e-5);
    // A renamed part: the parts are spawned afresh, the old ones gone.
    std::fs::write(&path, smaller.replace("\"face\"", "\"eyes\"")).unwrap();
    reload(&mut app);
    assert!(run_until(&mut app, |app| {
        app.world().get::<CageCharacter>(root).unwrap().parts != parts
            && status(app, root) == RigStatus::Ready
    }));
    let renewed = app
        .world()
        .get::<CageCharacter>(root)
        .unwrap()
        .parts
        .clone();
    let names: Vec<String> = renewed
        .iter()
        .map(|&e| app.world().get::<CagePart>(e).unwrap().name.clone())
        .collect();
    assert_eq!(names, ["arm", "torso", "eyes"]);
    assert!(parts.iter().all(|&e| app.world().get_entity(e).is_err()));
    // The game's socket outlived the old torso, and sits on the new one.
    app.update();
    assert_eq!(
        parent(&app),
        Some(renewed[1]),
        "the socket moved to the new torso"
    );
    // A broken file: the character runs on its last good version, and says so.
    std::fs::write(&path, "(parts: [").unwrap();
    reload(&mut app);
    assert!(run_until(&mut app, |app| matches!(
        status(app, root),
        RigStatus::Stale { .. }
    )));
}

/// Each part's weights baked beside the file (`hero.cage.NAME.weights`, where `harmonic-cage
/// bake` writes them): every part binds from its own baked file, not a solve, and is carried as
/// the character composes it; with one part's file removed, that part solves and the others still
/// read theirs.
#[test]
fn each_part_binds_from_its_own_baked_weights() {
    let dir = asset_dir("parts-baked");
    std::fs::write(dir.join("hero.cage.ron"), layered("Socket(\"shoulder\")")).unwrap();
    let character = bevy_harmonic_cage::harmonic_cage_rig::Character::load(
        &dir.join("hero.cage.ron"),
        &Default::default(),
    )
    .unwrap();
    for (k, part) in character.parts.iter().enumerate() {
        let solved = part.rig.bind_all().unwrap();
        let file = std::path::Path::new(&character.baked_path(k))
            .file_name()
            .unwrap()
            .to_owned();
        std::fs::write(
            dir.join(file),
            bevy_harmonic_cage::harmonic_cage::write_baked(&solved, part.rig.bake_key()).unwrap(),
        )
        .unwrap();
    }
    let baked_of = |app: &App, parts: &[Entity]| -> Vec<bool> {
        parts
            .iter()
            .map(|&e| app.world().get::<RigBinding>(e).is_some_and(|b| b.baked))
            .collect()
    };
    for removed in [None, Some("face")] {
        if let Some(name) = removed {
            std::fs::remove_file(dir.join(format!("hero.cage.{name}.weights"))).unwrap();
        }
        let mut app = app(&dir);
        let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
        let root = app
            .world_mut()
            .spawn((CageRig::new(handle), ClipPlayer::new("wave")))
            .id();
        wait_ready(&mut app, root);
        for _ in 0..5 {
            app.update();
        }
        let parts = app
            .world()
            .get::<CageCharacter>(root)
            .unwrap()
            .parts
            .clone();
        let names: Vec<String> = parts
            .iter()
            .map(|&e| app.world().get::<CagePart>(e).unwrap().name.clone())
            .collect();
        let expected: Vec<bool> = names.iter().map(|n| Some(n.as_str()) != removed).collect();
        assert_eq!(
            baked_of(&app, &parts),
            expected,
            "{names:?}, {removed:?} removed"
        );
        // Carried as the tool composes the character, from the baked rows.
        let rows = character.bind().unwrap();
        let own: Vec<Vec<Vec2>> = parts
            .iter()
            .map(|&e| app.world().get::<ConstrainedPose>(e).unwrap().0.clone())
            .collect();
        let composed = character.compose(&own, &rows).unwrap();
        for (k, &e) in parts.iter().enumerate() {
            close(&posed(&app, e), &composed[k], 1e-5).unwrap();
        }
    }
}

/// An IK chain whose groups lie in two parts (the torso's chest, the arm's hand) is told apart
/// from a misspelt one: a warning on the character saying which part holds which group; the
/// chain bends nothing it cannot, and nothing panics.
#[test]
fn a_chain_spanning_two_parts_is_a_warning_saying_where_each_group_is() {
    let dir = asset_dir("parts_span");
    std::fs::write(dir.join("hero.cage.ron"), layered("Socket(\"shoulder\")")).unwrap();
    let mut app = app(&dir);
    collect::<RigWarning>(&mut app);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
    let root = app.world_mut().spawn(CageRig::new(handle)).id();
    app.world_mut()
        .spawn((CageIk::aim("chest", "hand"), ChildOf(root)));
    wait_ready(&mut app, root);
    let before: Vec<Vec<Vec2>> = {
        let parts = app
            .world()
            .get::<CageCharacter>(root)
            .unwrap()
            .parts
            .clone();
        parts.iter().map(|&e| posed(&app, e)).collect()
    };
    for _ in 0..3 {
        app.update();
    }
    let warned: Vec<&RigWarning> = seen::<RigWarning>(&app)
        .iter()
        .filter(|w| w.entity == root)
        .collect();
    let span = warned
        .iter()
        .find(|w| {
            w.kind
                == WarningKind::ChainSpansParts {
                    chain: vec!["chest".into(), "hand".into()],
                }
        })
        .unwrap_or_else(|| panic!("{warned:?}"));
    assert!(
        span.message
            .contains("`chest` is in `torso`, `hand` is in `arm`"),
        "{}",
        span.message
    );
    let parts = app
        .world()
        .get::<CageCharacter>(root)
        .unwrap()
        .parts
        .clone();
    let after: Vec<Vec<Vec2>> = parts.iter().map(|&e| posed(&app, e)).collect();
    assert_eq!(before, after, "the chain moved nothing");
}

/// A part carried through its parent's field is checked against the parent's posed cage: the
/// face, posed with a corner above the torso's top, is a `CageProblem` of stage `Carried` naming
/// that corner and how far out it is; within the torso (at rest, or a corner moved inside) it is
/// none.
#[test]
fn a_part_leaving_its_parents_cage_is_a_carried_problem() {
    let (_dir, mut app, _root, parts) =
        ready_character_of("parts_escape", &layered("Socket(\"shoulder\")"));
    collect::<CageProblem>(&mut app);
    let face = parts[2];
    let carried = |app: &App| -> Vec<CageProblem> {
        seen::<CageProblem>(app)
            .iter()
            .filter(|p| p.stage == ProblemStage::Carried)
            .cloned()
            .collect()
    };
    for (corner, expected) in [
        ((0.5, 1.9), None),
        ((0.5, 2.6), Some(0.6)),
        ((0.4, 1.95), None),
    ] {
        app.world_mut()
            .resource_mut::<Seen<CageProblem>>()
            .0
            .clear();
        let mut pose = app.world().get::<CagePose>(face).unwrap().0.clone();
        pose[2] = Vec2::new(corner.0, corner.1);
        app.world_mut().get_mut::<CagePose>(face).unwrap().0 = pose;
        app.update();
        let found = carried(&app);
        match expected {
            None => assert!(found.is_empty(), "{corner:?}: {found:?}"),
            Some(out) => {
                assert_eq!(found.len(), 1, "{corner:?}: {found:?}");
                assert_eq!(found[0].entity, face);
                let Problem::VertexOutside { vertex, distance } = found[0].kind else {
                    panic!("{:?}", found[0].kind)
                };
                assert_eq!(vertex, 2);
                assert!((distance - out).abs() < 1e-4, "{distance}");
            }
        }
    }
}
