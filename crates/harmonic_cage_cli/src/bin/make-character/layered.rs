//! The layered example character (`assets/character_layered.cage.ron`): the same figure as six
//! parts, back to front the right arm, the legs, the torso, the head and the left arm, each with
//! its own picture and cage. The torso is the root; the arms and the head hang from its sockets
//! (`arm_l_root`, `arm_r_root`, `head_root`) and move with it as it bobs; the legs stand on
//! their own, so the feet stay planted while the body bobs above them. The left arm, in front,
//! can swing across the chest (the one-part character's single cage would fold there) while no
//! other part's mesh moves at all.
//!
//! Three attachments: each arm's `open` hand (fingers spread, keyed by the jump from take-off
//! to landing) and the head's `cap` (a skin: `HARMONIC_CAGE_SKIN=cap` in the game,
//! `render --skin cap`).

use std::collections::BTreeMap;

use glam::Vec2;
use harmonic_cage_rig::{
    Attach, AttachmentKey, AttachmentSpec, CageFile, PartSpec, SocketSpec, SolverSpec,
};

use super::draw::Pieces;
use super::{
    Joints, LEFT_HIP, LEFT_SHOULDER, RIGHT_HIP, RIGHT_SHOULDER, clips, rotate, socket, springs,
    sprite,
};

/// The torso's cage, counter-clockwise from the waist: the shirt, out to the shoulders (where
/// the arms' sockets are) and up the neck (where the head's is).
const TORSO_CAGE: [(f32, f32); 8] = [
    (-30.0, -16.0), // 0 waist, left
    (30.0, -16.0),  // 1 waist, right
    (38.0, 76.0),   // 2 right shoulder
    (11.0, 78.0),   // 3 neck, right
    (11.0, 86.0),   // 4 under the chin, right
    (-11.0, 86.0),  // 5 under the chin, left
    (-11.0, 78.0),  // 6 neck, left
    (-38.0, 76.0),  // 7 left shoulder
];

/// The head's cage: the one-part cage's head and ponytail, closed under the chin.
const HEAD_CAGE: [(f32, f32); 11] = [
    (0.0, 140.0),   // 0 top of the head
    (-34.0, 126.0), // 1 head, left
    (-32.0, 80.0),  // 2 jaw, left
    (-12.0, 70.0),  // 3 chin, left
    (12.0, 70.0),   // 4 chin, right
    (32.0, 80.0),   // 5 jaw, right
    (34.0, 126.0),  // 6 head, right
    (50.0, 112.0),  // 7 ponytail, below its root
    (86.0, 114.0),  // 8 ponytail's tip, below
    (88.0, 136.0),  // 9 ponytail's tip, above
    (46.0, 142.0),  // 10 ponytail, above its root
];

/// The left arm's cage, counter-clockwise: inside the chest at the top, over the shoulder,
/// around the hand, back up by the armpit. The right arm's is its mirror image.
const ARM_CAGE: [(f32, f32); 5] = [
    (-18.0, 74.0),  // 0 the shoulder's top, over the chest
    (-52.0, 78.0),  // 1 the shoulder's outside
    (-88.0, 4.0),   // 2 the hand's outside (room for the open hand's fingers)
    (-62.0, -22.0), // 3 under the hand
    (-31.0, 40.0),  // 4 the armpit
];

/// The left leg's cage, counter-clockwise: from under the belt (hidden by the torso) down the
/// outside, around the shoe, up the inside. The right leg's is its mirror image.
const LEG_CAGE: [(f32, f32); 7] = [
    (-2.0, 6.0),     // 0 under the belt, inside
    (-30.0, 6.0),    // 1 under the belt, outside
    (-34.0, -14.0),  // 2 hip
    (-34.0, -110.0), // 3 shin
    (-44.0, -148.0), // 4 foot, outside
    (-4.0, -148.0),  // 5 foot, inside
    (-2.0, -26.0),   // 6 between the legs
];

/// The left leg's vertices a leg's joints move (shin and foot); the top stays under the belt.
const LEG_MOVES: [u32; 3] = [3, 4, 5];

/// A left-side cage mirrored to the right, still counter-clockwise (so reversed): vertex `i`
/// becomes `n - 1 - i` ([`mirrored_index`]).
fn mirrored(cage: &[(f32, f32)]) -> Vec<(f32, f32)> {
    cage.iter().rev().map(|&(x, y)| (-x, y)).collect()
}

fn mirrored_index(n: usize, i: u32) -> u32 {
    n as u32 - 1 - i
}

/// A side's cage: the left one's, or its mirror.
fn sided(cage: &[(f32, f32)], right: bool) -> Vec<(f32, f32)> {
    if right { mirrored(cage) } else { cage.to_vec() }
}

/// A side's group of a left-side cage's vertices.
fn sided_group(n: usize, group: &[u32], right: bool) -> Vec<u32> {
    group
        .iter()
        .map(|&i| if right { mirrored_index(n, i) } else { i })
        .collect()
}

fn rounded(p: Vec2) -> (f32, f32) {
    ((p.x * 100.0).round() / 100.0, (p.y * 100.0).round() / 100.0)
}

/// The torso in a pose: lifted with the upper body (breathing, the walk's bob, the crouch).
fn torso_pose(j: Joints) -> Vec<(f32, f32)> {
    TORSO_CAGE
        .iter()
        .map(|&(x, y)| rounded(Vec2::new(x, y + j.lift)))
        .collect()
}

/// An arm's own pose: its rest cage turned about the shoulder by the arm's joint angle, in the
/// socket's frame (the torso's motion reaches it through the socket).
fn arm_pose(right: bool, j: Joints) -> Vec<(f32, f32)> {
    let (shoulder, angle) = match right {
        false => (LEFT_SHOULDER, j.left_arm),
        true => (RIGHT_SHOULDER, j.right_arm),
    };
    sided(&ARM_CAGE, right)
        .into_iter()
        .map(|(x, y)| rounded(rotate(Vec2::new(x, y), shoulder, angle)))
        .collect()
}

/// A leg's pose, as the one-part character's: shin and foot squashed toward the hip (a crouch,
/// a lifted foot) and turned about it.
fn leg_pose(right: bool, j: Joints) -> Vec<(f32, f32)> {
    let (hip, angle, lifted) = match right {
        false => (LEFT_HIP, j.left_leg, j.left_lift),
        true => (RIGHT_HIP, j.right_leg, j.right_lift),
    };
    let scale = if j.leg_scale == 0.0 { 1.0 } else { j.leg_scale };
    let moves = sided_group(LEG_CAGE.len(), &LEG_MOVES, right);
    sided(&LEG_CAGE, right)
        .into_iter()
        .enumerate()
        .map(|(i, (x, y))| {
            let mut p = Vec2::new(x, y);
            if moves.contains(&(i as u32)) {
                let squashed = Vec2::new(p.x, hip.y + (p.y - hip.y) * scale * (1.0 - lifted));
                p = rotate(squashed, hip, angle);
            }
            rounded(p)
        })
        .collect()
}

/// The pictures of the parts and their attachments: each the whole canvas with its piece.
pub(super) fn pictures() -> Vec<(&'static str, Pieces)> {
    let none = Pieces::default();
    let arm = |k: usize, open_hands: bool| {
        let mut arms = [false; 2];
        arms[k] = true;
        Pieces {
            arms,
            open_hands,
            ..none
        }
    };
    let leg = |k: usize| {
        let mut legs = [false; 2];
        legs[k] = true;
        Pieces { legs, ..none }
    };
    vec![
        (
            "character_torso.png",
            Pieces {
                torso: true,
                ..none
            },
        ),
        ("character_head.png", Pieces { head: true, ..none }),
        (
            "character_head_cap.png",
            Pieces {
                head: true,
                cap: true,
                ..none
            },
        ),
        ("character_arm_l.png", arm(0, false)),
        ("character_arm_l_open.png", arm(0, true)),
        ("character_arm_r.png", arm(1, false)),
        ("character_arm_r_open.png", arm(1, true)),
        ("character_leg_l.png", leg(0)),
        ("character_leg_r.png", leg(1)),
    ]
}

/// A part with the defaults every part here shares: a sprite of its picture, a harmonic solve
/// on 64 cells, `outside: Error`.
fn part(name: &str, cage: Vec<(f32, f32)>, image: &str) -> PartSpec {
    PartSpec {
        name: name.into(),
        parent: None,
        attach: Attach::Field,
        cage,
        mesh: None,
        sprite: sprite(image),
        texture: None,
        solver: SolverSpec {
            cells: 64,
            ..SolverSpec::default()
        },
        outside: harmonic_cage::Outside::Error,
        clips: BTreeMap::new(),
        groups: BTreeMap::new(),
        sockets: BTreeMap::new(),
        springs: BTreeMap::new(),
        attachments: BTreeMap::new(),
    }
}

fn named<V>(entries: impl IntoIterator<Item = (&'static str, V)>) -> BTreeMap<String, V> {
    entries
        .into_iter()
        .map(|(name, v)| (name.to_string(), v))
        .collect()
}

/// An arm: its cage, groups and grip, hanging from the torso's socket, and its open hand,
/// keyed by the jump from take-off (0.3 s) to landing (0.8 s).
fn arm(right: bool) -> PartSpec {
    let (side, pose): (&str, fn(Joints) -> Vec<(f32, f32)>) = match right {
        false => ("l", |j| arm_pose(false, j)),
        true => ("r", |j| arm_pose(true, j)),
    };
    let n = ARM_CAGE.len();
    let mut arm = part(
        &format!("arm_{side}"),
        sided(&ARM_CAGE, right),
        &format!("character_arm_{side}.png"),
    );
    arm.parent = Some("torso".into());
    arm.attach = Attach::Socket(format!("arm_{side}_root"));
    arm.groups = BTreeMap::from([
        (format!("arm_{side}"), sided_group(n, &[1, 2, 3], right)),
        (format!("hand_{side}"), sided_group(n, &[2, 3], right)),
        // Its middle is the shoulder joint, what the game turns the arm about.
        (
            format!("shoulder_{side}"),
            sided_group(n, &[0, 1, 4], right),
        ),
    ]);
    let sign = if right { 1.0 } else { -1.0 };
    arm.sockets = BTreeMap::from([(
        format!("grip_{side}"),
        socket((68.0 * sign, -3.0), (sign, -1.0)),
    )]);
    arm.attachments = BTreeMap::from([(
        "open".to_string(),
        AttachmentSpec {
            image: Some(format!("character_arm_{side}_open.png")),
            rect: None,
        },
    )]);
    arm.clips = clips(pose);
    if let Some(jump) = arm.clips.get_mut("jump") {
        jump.attachment = vec![
            AttachmentKey {
                time: 0.3,
                name: Some("open".into()),
            },
            AttachmentKey {
                time: 0.8,
                name: None,
            },
        ];
    }
    arm
}

/// A leg, standing on its own: its groups are the IK chain's joints (hip, knee, foot).
fn leg(right: bool) -> PartSpec {
    let (side, pose): (&str, fn(Joints) -> Vec<(f32, f32)>) = match right {
        false => ("l", |j| leg_pose(false, j)),
        true => ("r", |j| leg_pose(true, j)),
    };
    let n = LEG_CAGE.len();
    let mut leg = part(
        &format!("leg_{side}"),
        sided(&LEG_CAGE, right),
        &format!("character_leg_{side}.png"),
    );
    leg.groups = BTreeMap::from([
        (format!("leg_{side}"), sided_group(n, &LEG_MOVES, right)),
        (format!("foot_{side}"), sided_group(n, &[4, 5], right)),
        (format!("hip_{side}"), sided_group(n, &[2, 6], right)),
        (format!("knee_{side}"), sided_group(n, &[3], right)),
    ]);
    leg.clips = clips(pose);
    leg
}

/// The layered file, back to front.
pub(super) fn rig_file() -> CageFile {
    let mut torso = part("torso", TORSO_CAGE.to_vec(), "character_torso.png");
    torso.groups = named([
        ("waist", vec![0, 1]),
        ("shoulders", vec![2, 7]),
        ("collar", vec![3, 4, 5, 6]),
    ]);
    let at = |p: Vec2| SocketSpec {
        at: (p.x, p.y),
        direction: None,
    };
    torso.sockets = named([
        ("arm_l_root", at(LEFT_SHOULDER)),
        ("arm_r_root", at(RIGHT_SHOULDER)),
        ("head_root", at(Vec2::new(0.0, 80.0))),
    ]);
    torso.clips = clips(torso_pose);
    let mut head = part("head", HEAD_CAGE.to_vec(), "character_head.png");
    head.parent = Some("torso".into());
    head.attach = Attach::Socket("head_root".into());
    head.groups = named([("head", vec![0, 1, 6]), ("ponytail", vec![8, 9])]);
    head.sockets = named([("head_top", socket((0.0, 125.0), (0.0, 1.0)))]);
    head.springs = springs();
    head.attachments = named([(
        "cap",
        AttachmentSpec {
            image: Some("character_head_cap.png".into()),
            rect: None,
        },
    )]);
    CageFile::parted(vec![
        arm(true),
        leg(false),
        leg(true),
        torso,
        head,
        arm(false),
    ])
}
