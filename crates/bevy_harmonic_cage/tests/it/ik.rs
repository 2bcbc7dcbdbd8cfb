//! IK chains on the example character: a leg reaches reachable targets to a thousandth of its
//! length and straightens toward unreachable ones without a jump as the target crosses the
//! reach; the pose check sees what the chain makes.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{ProblemStage, RigWarning};
use common::*;

/// The example character, solved, with `chain` on a child.
fn character_with(chain: CageIk) -> (App, CageAsset, Entity, Entity) {
    let (mut app, handle, rig) = ready_character((), |_| {});
    let chain = app.world_mut().spawn((chain, ChildOf(rig))).id();
    app.update();
    let asset = asset(&app, &handle);
    (app, asset, rig, chain)
}

fn aim(app: &mut App, chain: Entity, at: Vec2) {
    app.world_mut()
        .get_mut::<Transform>(chain)
        .unwrap()
        .translation = at.extend(0.0);
    app.update();
}

#[test]
fn a_new_chain_holds_the_rest_pose() {
    let (mut app, asset, rig, _) = character_with(CageIk::two_bone("hip_l", "knee_l", "foot_l"));
    for _ in 0..3 {
        app.update();
    }
    let rest = asset.rest_pose();
    let got = pose(&app, rig);
    assert!(
        got.iter().zip(&rest).all(|(a, b)| a.distance(*b) < 1e-3),
        "{got:?}"
    );
}

#[test]
fn a_leg_reaches_reachable_targets_and_points_at_unreachable_ones() {
    for bend in [1.0, -1.0] {
        let mut chain = CageIk::two_bone("hip_l", "knee_l", "foot_l");
        chain.bend = bend;
        let (mut app, asset, rig, entity) = character_with(chain);
        let groups = &asset.rigging.groups;
        let rest = asset.rest_pose();
        let (hip, knee, foot) = (
            centroid(&rest, &groups["hip_l"]),
            centroid(&rest, &groups["knee_l"]),
            centroid(&rest, &groups["foot_l"]),
        );
        let (upper, lower) = (hip.distance(knee), knee.distance(foot));
        let limb = upper + lower;
        let mut reached = 0;
        // Targets around the hip, from near to past the reach, downward (where a foot goes).
        for i in 0..8 {
            for j in 0..9 {
                let angle = -std::f32::consts::FRAC_PI_2 + 0.12 * (j as f32 - 4.0);
                let distance = limb * (0.75 + 0.05 * i as f32);
                let target = hip + Vec2::from_angle(angle) * distance;
                aim(&mut app, entity, target);
                let got = pose(&app, rig);
                let (h, k, f) = (
                    centroid(&got, &groups["hip_l"]),
                    centroid(&got, &groups["knee_l"]),
                    centroid(&got, &groups["foot_l"]),
                );
                assert!(h.distance(hip) < 1e-4, "the root stays");
                assert!(
                    (h.distance(k) - upper).abs() < 1e-3 * limb,
                    "upper bone's length"
                );
                assert!(
                    (k.distance(f) - lower).abs() < 1e-3 * limb,
                    "lower bone's length"
                );
                if distance <= limb {
                    assert!(
                        f.distance(target) < 1e-3 * limb,
                        "bend {bend}: {target} reached at {f}"
                    );
                    let side = (target - h).perp_dot(k - h) * bend;
                    assert!(side >= -1e-3 * limb * limb, "bends to the side asked for");
                    reached += 1;
                } else {
                    let (toward, foot_dir) = ((target - h).normalize(), (f - h).normalize());
                    assert!(foot_dir.distance(toward) < 1e-3, "points at the target");
                    assert!((f.distance(h) - limb).abs() < 1e-3 * limb, "straight");
                }
                // The rest of the cage is the animated pose's (here the rest's).
                let moved: Vec<usize> = ["knee_l", "foot_l"]
                    .iter()
                    .flat_map(|g| groups[*g].iter().copied())
                    .collect();
                for (v, (a, b)) in got.iter().zip(&rest).enumerate() {
                    if !moved.contains(&v) {
                        assert!(a.distance(*b) < 1e-4, "vertex {v} moved");
                    }
                }
            }
        }
        assert!(reached > 30, "{reached} reachable targets");
    }
}

/// The largest move of any cage vertex between consecutive targets `hip + direction * d` for
/// `d` from `from` in `steps` steps of `step`, each target held for a second frame to check that
/// a still target gives a still pose.
fn largest_move(
    app: &mut App,
    rig: Entity,
    chain: Entity,
    (hip, direction): (Vec2, Vec2),
    from: f32,
    step: f32,
    steps: usize,
) -> f32 {
    let mut last: Option<Vec<Vec2>> = None;
    let mut largest: f32 = 0.0;
    for k in 0..steps {
        aim(app, chain, hip + direction * (from + step * k as f32));
        let got = pose(app, rig);
        if let Some(last) = &last {
            let moved = got
                .iter()
                .zip(last)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f32::max);
            largest = largest.max(moved);
        }
        app.update();
        assert_eq!(
            pose(app, rig),
            got,
            "k {k}: a still target gives a still pose"
        );
        last = Some(got);
    }
    largest
}

#[test]
fn the_pose_changes_continuously_as_the_target_crosses_the_reach() {
    let (mut app, asset, rig, entity) =
        character_with(CageIk::two_bone("hip_l", "knee_l", "foot_l"));
    let groups = &asset.rigging.groups;
    let rest = asset.rest_pose();
    let hip = centroid(&rest, &groups["hip_l"]);
    let knee = centroid(&rest, &groups["knee_l"]);
    let limb = hip.distance(knee) + knee.distance(centroid(&rest, &groups["foot_l"]));
    let line = (hip, Vec2::new(0.3, -1.0).normalize());
    // From well inside the reach to well past it. Near full reach the knee swings like the
    // square root of the target's distance to the reach (the law of cosines), so a step of `s`
    // moves it by about sqrt(limb * s / 2) at most: bounded, and shrinking with the step.
    let step = 0.002 * limb;
    let coarse = largest_move(&mut app, rig, entity, line, 0.8 * limb, step, 200);
    assert!(coarse > 0.0);
    assert!(
        coarse < 2.0 * (limb * step).sqrt(),
        "the pose jumped by {coarse}"
    );
    // Across the reach again in steps 64 times finer: the largest move shrinks with the step
    // (to about an eighth, as the square root has it), which is what continuity means; a jump
    // (a flip of the knee, a snap onto the straight line) would stay as large.
    let fine = largest_move(&mut app, rig, entity, line, 0.995 * limb, step / 64.0, 320);
    assert!(
        fine < 0.4 * coarse,
        "steps 64 times finer moved {fine} (coarse: {coarse})"
    );
}

#[test]
fn a_chain_that_folds_the_cage_is_reported_by_the_pose_check() {
    let (mut app, asset, rig, entity) =
        character_with(CageIk::two_bone("hip_l", "knee_l", "foot_l").bending_right());
    collect::<CageProblem>(&mut app);
    // The left foot pulled up and across the right leg, the knee bent through the body.
    let groups = &asset.rigging.groups;
    let rest = asset.rest_pose();
    let target = centroid(&rest, &groups["hip_l"]) + Vec2::new(70.0, -30.0);
    aim(&mut app, entity, target);
    let problems = seen::<CageProblem>(&app)
        .iter()
        .filter(|p| p.entity == rig && p.stage == ProblemStage::Pose)
        .count();
    assert!(problems > 0, "the folded pose is reported");
}

#[test]
fn a_chain_naming_a_group_the_file_lacks_is_reported_once() {
    let (mut app, _, rig) = ready_character((), collect::<RigWarning>);
    app.world_mut()
        .spawn((CageIk::aim("shoulder_l", "tentacle"), ChildOf(rig)));
    for _ in 0..4 {
        app.update();
    }
    let warned = warnings_about(&app, "`tentacle`");
    assert_eq!(warned.len(), 1, "{warned:?}");
    assert_eq!(warned[0].entity, rig);
}

#[test]
fn an_arm_aims_at_its_target() {
    let (mut app, asset, rig, entity) = character_with(CageIk::aim("shoulder_l", "hand_l"));
    let groups = &asset.rigging.groups;
    let rest = asset.rest_pose();
    let shoulder = centroid(&rest, &groups["shoulder_l"]);
    let length = shoulder.distance(centroid(&rest, &groups["hand_l"]));
    for k in 0..10 {
        let angle = -2.6 + 0.25 * k as f32;
        let target = shoulder + Vec2::from_angle(angle) * (40.0 + 20.0 * k as f32);
        aim(&mut app, entity, target);
        let hand = centroid(&pose(&app, rig), &groups["hand_l"]);
        let toward = (target - shoulder).normalize();
        assert!(
            ((hand - shoulder).normalize() - toward).length() < 1e-3,
            "k {k}: the hand points at the target"
        );
        assert!(
            (hand.distance(shoulder) - length).abs() < 1e-3 * length,
            "the arm's length"
        );
    }
}
