//! IK chains (in [`CageSystems::Constrain`](crate::CageSystems::Constrain), after the
//! handles): each [`CageIk`] child of a rig bends its chain of groups toward the child's place.
//!
//! A chain's joints are its groups' centroids in the pose so far; its bones keep their rest
//! lengths. Two bones are solved in closed form (the triangle of the two bones and the root's
//! distance to the target, the middle joint on the side `bend` names); a target out of reach is
//! pulled onto the reach along the same line, so the chain straightens toward it and the pose
//! changes continuously as the target crosses the reach (no flip, no jitter). The middle group
//! then moves rigidly with the upper bone and the end group with the lower one; a one-bone chain
//! turns its end group about the root. It works on the constraint stage's buffer (see
//! `rig::constrain`), after the handles.

use bevy::prelude::*;

use super::components::{CageIk, JointLimits};
use super::{
    ConstrainedRigs, StartsAtRest, blend_factor, centroid, for_each_constrained, rest_centroid,
};
use crate::asset::CageAsset;
use crate::messages::{ChildWarnings, WarningKind};
use crate::parts::PartChild;
use harmonic_cage_rig::{Rig, quoted};

/// The two-bone solve with no limit on the bend.
#[cfg(test)]
fn solve_two_bone(root: Vec2, upper: f32, lower: f32, target: Vec2, bend: f32) -> (Vec2, Vec2) {
    solve_two_bone_within(
        root,
        upper,
        lower,
        target,
        bend,
        (0.0, std::f32::consts::PI),
    )
}

/// The root-end distance of a two-bone chain bent by `bend` radians at its middle joint (0: the
/// bones in line).
fn reach_at(upper: f32, lower: f32, bend: f32) -> f32 {
    (upper * upper + lower * lower + 2.0 * upper * lower * bend.cos())
        .max(0.0)
        .sqrt()
}

/// The two-bone chain's middle and end joints for a root at `root`, bones `upper` and `lower`
/// long, reaching for `target`, the middle joint bending to the left of the root-target line for
/// `bend >= 0` and to the right otherwise, by an angle within `(least, most)` (radians, within
/// `0..=pi`; 0 is straight). A target nearer than the most bend reaches, or farther than the least
/// bend reaches (with no limit: `|upper - lower|` and `upper + lower`), is moved onto that range
/// along the root-target line (on the root itself, the chain points along +x). (A [`CageIk`]
/// with no side named finds its side in its rest pose first.)
fn solve_two_bone_within(
    root: Vec2,
    upper: f32,
    lower: f32,
    target: Vec2,
    bend: f32,
    (least, most): (f32, f32),
) -> (Vec2, Vec2) {
    let offset = target - root;
    let toward = offset.normalize_or(Vec2::X);
    let (near, far) = (reach_at(upper, lower, most), reach_at(upper, lower, least));
    let distance = offset
        .length()
        .clamp(near.min(far), far.max(near))
        .max(f32::MIN_POSITIVE);
    // The law of cosines at the root: the upper bone's angle from the root-target line.
    let cos = ((upper * upper + distance * distance - lower * lower) / (2.0 * upper * distance))
        .clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).max(0.0).sqrt() * if bend >= 0.0 { 1.0 } else { -1.0 };
    let middle = root + Vec2::new(cos, sin).rotate(toward) * upper;
    let end = root + toward * distance;
    (middle, end)
}

/// The rotation taking direction `from` to direction `to` (as a unit complex number).
fn turn(from: Vec2, to: Vec2) -> Vec2 {
    let (from, to) = (from.normalize_or(Vec2::X), to.normalize_or(Vec2::X));
    Vec2::new(from.dot(to), from.perp_dot(to))
}

/// The groups of `chain` in the file, or why not.
fn groups<'a>(
    asset: &'a CageAsset,
    chain: &[String],
) -> Result<Vec<&'a [usize]>, (WarningKind, String)> {
    if !(2..=3).contains(&chain.len()) {
        return Err((
            WarningKind::ChainLength {
                groups: chain.len(),
            },
            format!("has {} groups (two or three)", chain.len()),
        ));
    }
    chain
        .iter()
        .map(|name| {
            asset
                .rigging
                .groups
                .get(name)
                .map(Vec::as_slice)
                .ok_or_else(|| {
                    (
                        WarningKind::UnknownGroup {
                            group: name.clone(),
                        },
                        format!("names group {}, which the file does not have", quoted(name)),
                    )
                })
        })
        .collect()
}

/// The direction (an angle) an aim takes for `wanted` when its rest direction is `rest` and it
/// may turn from it by `(least, most)`: `wanted` when within, else the nearer end of the range
/// (by the smaller turn).
pub(crate) fn aim_within(rest: f32, wanted: f32, (least, most): (f32, f32)) -> f32 {
    use std::f32::consts::{PI, TAU};
    let turn = (wanted - rest + PI).rem_euclid(TAU) - PI;
    if most - least >= TAU || (least..=most).contains(&turn) {
        return wanted;
    }
    // Outside: the end of the range nearer around the circle.
    let apart = |end: f32| {
        let d = (turn - end).rem_euclid(TAU);
        d.min(TAU - d)
    };
    rest + if apart(least) <= apart(most) {
        least
    } else {
        most
    }
}

/// Moves `pose` by one chain reaching for `target`, `weight` of the way.
fn reach(asset: &CageAsset, groups: &[&[usize]], target: Vec2, chain: &CageIk, pose: &mut [Vec2]) {
    let (bend, weight) = (chain.bend, chain.weight);
    let joints: Vec<Vec2> = groups.iter().map(|g| centroid(pose, g)).collect();
    let rest_joints: Vec<Vec2> = groups.iter().map(|g| rest_centroid(asset, g)).collect();
    let root = joints[0];
    // Each moved group's new joint, and the rotation of the bone leading to it.
    let mut moves: Vec<(usize, Vec2, Vec2)> = Vec::with_capacity(2);
    if let [_, _, _] = groups {
        let upper = rest_joints[0].distance(rest_joints[1]);
        let lower = rest_joints[1].distance(rest_joints[2]);
        // No side named: the side the rest pose bends to (a straight rest chain: the left).
        let bend = if bend == 0.0 || !bend.is_finite() {
            let rest_side =
                (rest_joints[2] - rest_joints[0]).perp_dot(rest_joints[1] - rest_joints[0]);
            if rest_side >= 0.0 { 1.0 } else { -1.0 }
        } else {
            bend
        };
        let bends = match chain.limits {
            Some(limits @ JointLimits::Bend(..)) => limits.range(),
            _ => (0.0, std::f32::consts::PI),
        };
        let (middle, end) = solve_two_bone_within(root, upper, lower, target, bend, bends);
        moves.push((1, middle, turn(joints[1] - root, middle - root)));
        moves.push((2, end, turn(joints[2] - joints[1], end - middle)));
    } else {
        let length = rest_joints[0].distance(rest_joints[1]);
        let mut toward = (target - root).normalize_or(Vec2::X);
        if let Some(limits @ JointLimits::Aim(..)) = chain.limits {
            let rest = (rest_joints[1] - rest_joints[0]).to_angle();
            toward = Vec2::from_angle(aim_within(rest, toward.to_angle(), limits.range()));
        }
        let end = root + toward * length;
        moves.push((1, end, turn(joints[1] - root, end - root)));
    }
    let weight = blend_factor(weight);
    let before = pose.to_vec();
    for (k, joint, rotation) in moves {
        for &v in groups[k] {
            let moved = joint + rotation.rotate(before[v] - joints[k]);
            pose[v] = before[v].lerp(moved, weight);
        }
    }
}

/// A chain goes to the part of its first group (the others must be that part's too).
impl PartChild for CageIk {
    const WHAT: &'static str = "IK chain";

    fn name(&self) -> Option<&str> {
        self.chain.first().map(String::as_str)
    }

    fn has(rig: &Rig, name: &str) -> bool {
        rig.rigging.groups.contains_key(name)
    }

    fn unknown(name: &str) -> WarningKind {
        WarningKind::UnknownGroup {
            group: name.to_string(),
        }
    }

    fn with_it(&self) -> (&[String], Option<WarningKind>) {
        let others = self.chain.get(1..).unwrap_or_default();
        let kind = WarningKind::ChainSpansParts {
            chain: self.chain.clone(),
        };
        (others, Some(kind))
    }
}

impl StartsAtRest for CageIk {
    fn placed(&self) -> bool {
        self.placed
    }

    fn mark_placed(&mut self) {
        self.placed = true;
    }

    /// The rest centroid of the chain's end group, where the chain reaches without moving.
    fn rest_point(&self, asset: &CageAsset) -> Option<Vec2> {
        let groups = groups(asset, &self.chain).ok()?;
        Some(rest_centroid(asset, groups.last()?))
    }
}

pub(super) fn apply_ik(
    mut rigs: ConstrainedRigs,
    chains: Query<(Entity, &CageIk, &Transform)>,
    assets: Res<Assets<CageAsset>>,
    mut warnings: ChildWarnings,
) {
    for_each_constrained(&mut rigs, &assets, |rig, asset, children, out| {
        for (entity, chain, transform) in chains.iter_many(children) {
            let target = transform.translation.truncate();
            let groups = groups(asset, &chain.chain).and_then(|groups| {
                if target.is_finite() {
                    Ok(groups)
                } else {
                    Err((
                        WarningKind::NotFinite,
                        "has a target at no finite place: not applied".to_string(),
                    ))
                }
            });
            match groups {
                Ok(groups) => reach(asset, &groups, target, chain, out),
                Err((kind, why)) => {
                    let message = format!(
                        "{}: IK chain {:?} (on entity {entity}) {why}",
                        asset.name, chain.chain
                    );
                    warnings.once(rig, entity, kind, message);
                }
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Roots, bone lengths, bends and targets over a grid, reachable ones included.
    fn cases() -> impl Iterator<Item = (Vec2, f32, f32, f32, Vec2)> {
        (0..7).flat_map(|i| {
            (0..40).map(move |j| {
                let root = Vec2::new(3.0 * i as f32 - 9.0, 20.0 - 5.0 * i as f32);
                let (upper, lower) = (40.0 + 9.0 * i as f32, 55.0 - 6.0 * i as f32);
                let angle = 0.37 * j as f32;
                let distance = (upper + lower) * (0.05 + 0.04 * j as f32);
                let bend = if j % 2 == 0 { 1.0 } else { -1.0 };
                (
                    root,
                    upper,
                    lower,
                    bend,
                    root + Vec2::from_angle(angle) * distance,
                )
            })
        })
    }

    #[test]
    fn reachable_targets_are_reached_with_both_bones_at_their_lengths() {
        for (root, upper, lower, bend, target) in cases() {
            let (middle, end) = solve_two_bone(root, upper, lower, target, bend);
            let limb = upper + lower;
            assert!((middle.distance(root) - upper).abs() < 1e-3 * limb);
            assert!((end.distance(middle) - lower).abs() < 1e-3 * limb);
            let distance = target.distance(root);
            if distance >= (upper - lower).abs() && distance <= limb {
                assert!(
                    end.distance(target) < 1e-3 * limb,
                    "{target} reached at {end}"
                );
                // The bend's side: the middle joint left of root -> target for a positive bend.
                let side = (target - root).perp_dot(middle - root);
                assert!(
                    side * bend >= -1e-3 * limb * limb,
                    "bend {bend}: side {side}"
                );
            } else {
                // Out of reach: on the root-target line, as far as the bones allow.
                let toward = (target - root).normalize();
                assert!((end - root).normalize().distance(toward) < 1e-3);
            }
        }
    }

    #[test]
    fn a_bend_range_holds_the_middle_joint_within_it_at_every_distance() {
        for (root, upper, lower, bend, target) in cases() {
            for (least, most) in [(0.0, 3.2), (0.3, 2.0), (0.8, 0.8), (0.0, 1.2), (1.5, 3.0)] {
                let (middle, end) =
                    solve_two_bone_within(root, upper, lower, target, bend, (least, most));
                let limb = upper + lower;
                assert!((middle.distance(root) - upper).abs() < 1e-3 * limb);
                assert!((end.distance(middle) - lower).abs() < 1e-3 * limb);
                // The bend: the angle between the bones' directions.
                let angle = (middle - root).angle_to(end - middle).abs();
                let most = most.min(std::f32::consts::PI);
                assert!(
                    angle >= least - 2e-2 && angle <= most + 2e-2,
                    "bend {angle} outside {least}..{most}"
                );
                // Within the range's reach the target is reached.
                let (near, far) = (reach_at(upper, lower, most), reach_at(upper, lower, least));
                let distance = target.distance(root);
                if distance > near + 1e-3 * limb && distance < far - 1e-3 * limb {
                    assert!(
                        end.distance(target) < 1e-2 * limb,
                        "{target} reached at {end}"
                    );
                }
            }
        }
    }

    #[test]
    fn an_aim_range_keeps_the_direction_within_it_and_passes_what_is_inside() {
        use std::f32::consts::{PI, TAU};
        let turn_of = |rest: f32, got: f32| (got - rest + PI).rem_euclid(TAU) - PI;
        for i in 0..24 {
            let rest = -PI + TAU * i as f32 / 24.0;
            for (least, most) in [(-2.8, 0.25), (-0.5, 0.5), (0.0, 1.0), (-3.5, 3.5)] {
                for j in 0..72 {
                    let wanted = TAU * j as f32 / 72.0 - PI;
                    let got = aim_within(rest, wanted, (least, most));
                    let turn = turn_of(rest, got);
                    let inside = |t: f32| {
                        (least..=most).contains(&t)
                            || (least..=most).contains(&(t + TAU))
                            || (least..=most).contains(&(t - TAU))
                    };
                    assert!(
                        inside(turn) || (turn - least).abs() < 1e-4 || (turn - most).abs() < 1e-4
                    );
                    if inside(turn_of(rest, wanted)) {
                        assert!((Vec2::from_angle(got) - Vec2::from_angle(wanted)).length() < 1e-4);
                    }
                }
            }
        }
    }

    #[test]
    fn the_chain_straightens_continuously_as_the_target_crosses_the_reach() {
        // A target walked out along a line through and past the reach in small steps: the joints
        // move by at most a bounded multiple of the step (no jump, no flip), and past the reach the
        // chain is straight and still.
        let (root, upper, lower) = (Vec2::ZERO, 50.0, 40.0);
        let step = 0.01;
        let mut last = solve_two_bone(root, upper, lower, Vec2::new(60.0, 10.0), 1.0);
        for k in 1..6000 {
            let target = Vec2::new(60.0, 10.0) + Vec2::new(0.9, 0.1).normalize() * step * k as f32;
            let now = solve_two_bone(root, upper, lower, target, 1.0);
            // A joint's move per step is bounded (the root's angle changes smoothly: near full
            // reach it moves like sqrt, so the bound is generous but finite).
            assert!(
                now.0.distance(last.0) < 2.0,
                "k {k}: the middle joint jumped"
            );
            assert!(
                now.1.distance(last.1) < 2.0 * step + 1e-4,
                "k {k}: the end jumped"
            );
            if target.length() > upper + lower {
                assert!(
                    (now.0 - root).perp_dot(now.1 - root).abs() < 1e-2,
                    "straight past the reach"
                );
            }
            last = now;
        }
    }
}
