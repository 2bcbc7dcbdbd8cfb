//! The handle stage (in [`CageSystems::Constrain`](super::CageSystems::Constrain)): moves the
//! groups that [`CageHandle`] children of a rig hold, after animation and game code have written
//! the frame's pose and before it is deformed.
//!
//! A handle places its group rigidly: vertex `v` of the group goes to `t + R (rest_v - c)`, `c`
//! the group's rest centroid and `t`, `R` the handle's translation and rotation in the rig's space,
//! and the pose moves `weight` of the way from the animated position to there. The result is a
//! pure function of the animated pose and the handles: the stage keeps the pose it started from,
//! so a frame in which nothing wrote the pose anew blends from the same animated pose again rather
//! than from its own last result.

use bevy::platform::collections::HashSet;
use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CageHandle, CagePose, CageRig, RigState};
use crate::messages::RigWarning;

/// The rest centroid of `group` (indices checked by the loader).
fn rest_centroid(asset: &CageAsset, group: &[usize]) -> Vec2 {
    let rest = asset.cage.vertices();
    let sum: Vec2 = group.iter().map(|&v| rest[v].as_vec2()).sum();
    sum / group.len().max(1) as f32
}

/// Puts a handle spawned at the identity at its group's rest centroid, once its file is loaded.
pub(super) fn place_new_handles(
    mut handles: Query<(&mut CageHandle, &ChildOf, &mut Transform)>,
    rigs: Query<&CageRig>,
    assets: Res<Assets<CageAsset>>,
) {
    for (mut handle, child_of, mut transform) in &mut handles {
        if handle.placed {
            continue;
        }
        let Some(asset) = rigs
            .get(child_of.parent())
            .ok()
            .and_then(|r| assets.get(&r.asset))
        else {
            continue;
        };
        if let Some(group) = asset.parts.groups.get(&handle.group)
            && *transform == Transform::IDENTITY
        {
            transform.translation = rest_centroid(asset, group).extend(0.0);
        }
        handle.placed = true;
    }
}

pub(super) fn apply_handles(
    mut rigs: Query<(Entity, &CageRig, &Children, &mut CagePose, &mut RigState)>,
    handles: Query<(Entity, &CageHandle, &Transform)>,
    assets: Res<Assets<CageAsset>>,
    mut told: Local<HashSet<(Entity, String)>>,
    mut warnings: MessageWriter<RigWarning>,
) {
    for (rig, cage_rig, children, mut pose, mut state) in &mut rigs {
        let mut held = handles.iter_many(children).peekable();
        if held.peek().is_none() {
            continue;
        }
        let Some(asset) = assets.get(&cage_rig.asset) else {
            continue;
        };
        if pose.0.len() != asset.cage.len() {
            continue; // the label stage reports and replaces a pose of the wrong length
        }
        let state = &mut *state;
        // A pose other than the one written here last is this frame's animated pose.
        if pose.0 != state.handled {
            state.handle_base.clone_from(&pose.0);
        }
        let mut out = state.handle_base.clone();
        for (entity, handle, transform) in held {
            let at = transform.translation.truncate();
            let group = asset.parts.groups.get(&handle.group);
            let Some(group) = group.filter(|_| at.is_finite()) else {
                let message = match group {
                    None => format!(
                        "{}: handle `{}` (on entity {entity}) names a group the file does not have",
                        asset.name, handle.group
                    ),
                    Some(_) => format!(
                        "{}: handle `{}` (on entity {entity}) is not at a finite place: not applied",
                        asset.name, handle.group
                    ),
                };
                if told.insert((entity, message.clone())) {
                    warn!("cage rig {rig}: {message}");
                    warnings.write(RigWarning {
                        entity: rig,
                        message,
                    });
                }
                continue;
            };
            let weight = if handle.weight.is_finite() {
                handle.weight.clamp(0.0, 1.0)
            } else {
                0.0
            };
            let centroid = rest_centroid(asset, group);
            let turn = (transform.rotation * Vec3::X)
                .truncate()
                .normalize_or(Vec2::X);
            let rest = asset.cage.vertices();
            for &v in group {
                let target = at + turn.rotate(rest[v].as_vec2() - centroid);
                out[v] = out[v].lerp(target, weight);
            }
        }
        state.handled.clone_from(&out);
        pose.set_if_neq(CagePose(out));
    }
}
