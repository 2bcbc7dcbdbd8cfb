//! The editor's "save pose as keyframe": the key lands in the clip, in time order, replacing a key
//! at the same time, and the file written reads back as a valid rig.

use bevy::math::Vec2;
use bevy_harmonic_cage::harmonic_cage_rig::{Rig, parse};
use harmonic_cage_examples::editor::write_keyframe;

#[test]
fn saved_keyframes_read_back_in_order() {
    let source = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/flag.cage.ron");
    let file = parse("flag", &std::fs::read_to_string(source).unwrap()).unwrap();
    let dir = tempfile::Builder::new()
        .prefix("harmonic-cage-keys-")
        .tempdir()
        .unwrap();
    let path = dir.path().join("flag.cage.ron");
    let rest: Vec<Vec2> = file.cage.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    let mut raised = rest.clone();
    raised[5].y += 0.5;

    write_keyframe(&file, &raised, "lift", 1.0, &path).unwrap();
    let saved = parse("saved", &std::fs::read_to_string(&path).unwrap()).unwrap();
    write_keyframe(&saved, &rest, "lift", 0.0, &path).unwrap();
    let saved = parse("saved", &std::fs::read_to_string(&path).unwrap()).unwrap();
    // Replacing the key at 1.0.
    let mut higher = raised.clone();
    higher[5].y += 0.25;
    write_keyframe(&saved, &higher, "lift", 1.0, &path).unwrap();

    let rig = Rig::load(&path, &Default::default()).unwrap();
    let clip = &rig.clips["lift"];
    let times: Vec<f32> = clip.keys.iter().map(|k| k.0).collect();
    assert_eq!(times, [0.0, 1.0]);
    assert!((clip.keys[1].1[5].y - higher[5].y).abs() < 0.01);
    assert_eq!(rig.clips["wave"].keys.len(), 5, "other clips are kept");
    assert_eq!(rig.positions.len(), 187, "the mesh is kept");

    // Refused, and the file left as it was: a wrong pose length, no name.
    let before = std::fs::read_to_string(&path).unwrap();
    assert!(write_keyframe(&saved, &rest[..3], "lift", 2.0, &path).is_err());
    assert!(write_keyframe(&saved, &rest, "  ", 2.0, &path).is_err());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
}
