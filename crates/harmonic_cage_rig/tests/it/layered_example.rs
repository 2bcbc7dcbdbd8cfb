//! The layered example character (`assets/character_layered.cage.ron`): six parts (torso, head,
//! an arm behind and one in front, two legs); its left arm, hanging from the torso's shoulder
//! socket, swings through a full circle at every sampled time of every clip with no fold and no
//! mesh leaving its cage, and no other part's mesh moves with it (the one-part character's arm,
//! in the body's cage, folds it past its limits: `harmonic_cage_examples`' arm sweep shows that).

use glam::Vec2;
use harmonic_cage::PoseCheck;
use harmonic_cage_rig::{Character, Limits};

#[test]
fn the_layered_characters_arm_swings_a_full_circle_without_a_fold() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/character_layered.cage.ron"
    );
    let character = Character::load(std::path::Path::new(path), &Limits::default()).unwrap();
    let names: Vec<&str> = character.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["arm_r", "leg_l", "leg_r", "torso", "head", "arm_l"]);
    let arm = character.part("arm_l").unwrap();
    let torso = character.part("torso").unwrap();
    // The right arm behind the torso, the left in front of it and the head.
    assert_eq!(character.draw_order(None, 0.0), [0, 1, 2, 3, 4, 5]);
    let rows = character.bind().unwrap();
    let checks: Vec<PoseCheck> = character.parts.iter().map(|p| p.rig.pose_check()).collect();
    // The arm turns about its socket, where the body holds it.
    let pivot = {
        let socket = &character.parts[torso].rig.rigging.sockets["arm_l_root"];
        socket.at
    };
    let mut checked = 0;
    for clip in character.clip_names() {
        let duration = character.parts[torso].rig.clips[clip].duration();
        for i in 0..6 {
            let t = duration * (i as f32 + 0.5) / 6.0;
            let own = character.own_poses(Some(clip), t);
            let still = character.compose(&own, &rows).unwrap();
            let still_meshes: Vec<Vec<Vec2>> = rows
                .iter()
                .zip(&still)
                .map(|(rows, cage)| rows.mesh.deform(cage).unwrap())
                .collect();
            for k in 0..144 {
                let angle = k as f32 * std::f32::consts::TAU / 144.0;
                let mut turned = own.clone();
                for p in &mut turned[arm] {
                    *p = pivot + Vec2::from_angle(angle).rotate(*p - pivot);
                }
                let cages = character.compose(&turned, &rows).unwrap();
                for (part, (cage, check)) in cages.iter().zip(&checks).enumerate() {
                    let posed = rows[part].mesh.deform(cage).unwrap();
                    let problems = check.check(cage, &posed);
                    assert!(
                        problems.is_empty(),
                        "`{clip}` at {t}, the arm turned {angle}: part {}: {problems:?}",
                        character.parts[part].name
                    );
                    if part != arm {
                        let moved = posed
                            .iter()
                            .zip(&still_meshes[part])
                            .map(|(a, b)| a.distance(*b))
                            .fold(0.0f32, f32::max);
                        assert!(
                            moved <= 1e-6,
                            "part {} moved {moved} with the arm",
                            character.parts[part].name
                        );
                    }
                }
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 3 * 6 * 144);
}
