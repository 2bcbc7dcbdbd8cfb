//! The handle stage (in [`CageSystems::Constrain`](super::CageSystems::Constrain)): moves the
//! groups that [`CageHandle`] children of a rig hold, after animation and game code have written
//! the frame's pose and before it is deformed.
//!
//! A handle places its group rigidly: vertex `v` of the group goes to `t + R (rest_v - c)`, `c`
//! the group's rest centroid and `t`, `R` the handle's translation and rotation in the rig's space,
//! and the pose moves `weight` of the way from the animated position to there. It works on the
//! constraint stage's buffer (see `rig::constrain`), so the result is a function of the animated
//! pose and the handles.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CageRig, RigState};
use crate::messages::PartWarnings;
use crate::parts::CageHandle;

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
    mut rigs: Query<(Entity, &CageRig, &Children, &mut RigState)>,
    handles: Query<(Entity, &CageHandle, &Transform)>,
    assets: Res<Assets<CageAsset>>,
    mut warnings: PartWarnings,
) {
    for (rig, cage_rig, children, mut state) in &mut rigs {
        if !state.constraining {
            continue;
        }
        let Some(asset) = assets.get(&cage_rig.asset) else {
            continue;
        };
        let out = &mut state.working;
        for (entity, handle, transform) in handles.iter_many(children) {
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
                warnings.once(rig, entity, message);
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
    }
}
