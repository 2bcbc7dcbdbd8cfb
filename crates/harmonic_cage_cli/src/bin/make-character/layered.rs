//! The layered example character (`assets/character_layered.cage.ron`): the same figure as two
//! parts, the body (all but the left arm, in one cage with its legs, right arm and ponytail) and
//! the left arm in front of it, hanging from the body's `arm_l_root` socket at the shoulder. The arm
//! has its own cage, so it can swing across the chest (the one-part character's single cage would
//! fold there) while the body's mesh does not move at all; the body carries it as it bobs.

use std::collections::BTreeMap;

use glam::Vec2;
use harmonic_cage_rig::{Attach, CageFile, PartSpec, SocketSpec, SolverSpec};

use super::{Joints, LEFT_SHOULDER, clips, groups, pose, rotate, socket, springs, sprite};

/// The body's shoulder corner, where the arm's lobe was: its place in the body's cage (after the
/// neck, vertex 2) keeps the side straight down to the hip.
const BODY_SHOULDER: Vec2 = Vec2::new(-44.0, 74.0);

/// The arm's cage, counter-clockwise: inside the chest at the top, over the shoulder, around the
/// hand, back up by the armpit.
const ARM_CAGE: [(f32, f32); 5] = [
    (-18.0, 74.0),  // 0 the shoulder's top, over the chest
    (-52.0, 78.0),  // 1 the shoulder's outside
    (-82.0, 2.0),   // 2 the hand's outside
    (-60.0, -16.0), // 3 under the hand
    (-31.0, 40.0),  // 4 the armpit
];

/// A one-part vertex's index in the body's cage, or `None` for the arm's lobe (3 to 6: the
/// shoulder, the hand, the armpit).
fn body_index(v: usize) -> Option<usize> {
    match v {
        0..=2 => Some(v),
        3..=6 => None,
        _ => Some(v - 3),
    }
}

/// The body's cage in a pose of the one-part character: the lobe dropped, the shoulder corner
/// moving with the upper body.
fn body_pose(j: Joints) -> Vec<(f32, f32)> {
    let whole = pose(j);
    let mut cage: Vec<(f32, f32)> = whole[..3].to_vec();
    let lift = j.lift;
    cage.push((BODY_SHOULDER.x, BODY_SHOULDER.y + lift));
    cage.extend_from_slice(&whole[7..]);
    cage
}

/// The arm's own pose: its rest cage turned about the shoulder by the arm's joint angle, in the
/// socket's frame (the body's motion there, the bob included, reaches it through the socket).
fn arm_pose(j: Joints) -> Vec<(f32, f32)> {
    ARM_CAGE
        .iter()
        .map(|&(x, y)| {
            let p = rotate(Vec2::new(x, y), LEFT_SHOULDER, j.left_arm);
            ((p.x * 100.0).round() / 100.0, (p.y * 100.0).round() / 100.0)
        })
        .collect()
}

/// The layered file: the body, then the arm in front of it.
pub(super) fn rig_file() -> CageFile {
    // The one-part groups, split: the left arm's go to the arm, the others to the body.
    let mut body_groups = BTreeMap::new();
    for (name, vertices) in groups() {
        if ["arm_l", "hand_l", "shoulder_l"].contains(&name.as_str()) {
            continue;
        }
        let vertices: Vec<u32> = vertices
            .iter()
            .filter_map(|&v| body_index(v as usize).map(|v| v as u32))
            .collect();
        body_groups.insert(name, vertices);
    }
    let arm_groups = BTreeMap::from([
        ("arm_l".to_string(), vec![1, 2, 3]),
        ("hand_l".to_string(), vec![2, 3]),
        // Its middle is the shoulder joint, what the game turns the arm about.
        ("shoulder_l".to_string(), vec![0, 1, 4]),
    ]);
    let body = PartSpec {
        name: "body".into(),
        parent: None,
        attach: Attach::Field,
        cage: body_pose(Joints::default()),
        mesh: None,
        sprite: sprite("character_body.png"),
        texture: None,
        solver: SolverSpec {
            cells: 128,
            ..SolverSpec::default()
        },
        outside: harmonic_cage::Outside::Error,
        clips: clips(body_pose),
        groups: body_groups,
        sockets: BTreeMap::from([
            (
                "arm_l_root".to_string(),
                SocketSpec {
                    at: (LEFT_SHOULDER.x, LEFT_SHOULDER.y),
                    direction: None,
                },
            ),
            ("grip_r".to_string(), socket((68.0, -3.0), (1.0, -1.0))),
            ("head_top".to_string(), socket((0.0, 125.0), (0.0, 1.0))),
        ]),
        springs: springs(),
        attachments: BTreeMap::new(),
    };
    let arm = PartSpec {
        name: "arm_l".into(),
        parent: Some("body".into()),
        attach: Attach::Socket("arm_l_root".into()),
        cage: ARM_CAGE.to_vec(),
        mesh: None,
        sprite: sprite("character_arm_l.png"),
        texture: None,
        solver: SolverSpec {
            cells: 64,
            ..SolverSpec::default()
        },
        outside: harmonic_cage::Outside::Error,
        clips: clips(arm_pose),
        groups: arm_groups,
        sockets: BTreeMap::from([("grip_l".to_string(), socket((-68.0, -3.0), (-1.0, -1.0)))]),
        springs: BTreeMap::new(),
        attachments: BTreeMap::new(),
    };
    CageFile::parted(vec![body, arm])
}
