//! Handles (in [`CageSystems::Constrain`](crate::CageSystems::Constrain), first): move the
//! groups that [`CageHandle`] children of a rig hold, after animation and game code have written
//! the frame's pose and before it is deformed.
//!
//! A handle places its group rigidly: vertex `v` of the group goes to `t + R (rest_v - c)`, `c`
//! the group's rest centroid and `t`, `R` the handle's translation and rotation in the rig's space,
//! and the pose moves `weight` of the way from the animated position to there. It works on the
//! constraint stage's buffer (see [`super`]), so the result is a function of the animated
//! pose and the handles.

use bevy::prelude::*;

use super::components::CageHandle;
use super::{ConstrainedRigs, StartsAtRest, blend_factor, for_each_constrained, rest_centroid};
use crate::asset::CageAsset;
use crate::messages::{ChildWarnings, WarningKind};
use crate::parts::PartChild;
use harmonic_cage_rig::{Rig, quoted};

impl StartsAtRest for CageHandle {
    fn placed(&self) -> bool {
        self.placed
    }

    fn mark_placed(&mut self) {
        self.placed = true;
    }

    /// The group's rest centroid, about which the handle turns it.
    fn rest_point(&self, asset: &CageAsset) -> Option<Vec2> {
        let group = asset.rigging.groups.get(&self.group)?;
        Some(rest_centroid(asset, group))
    }
}

impl PartChild for CageHandle {
    const WHAT: &'static str = "handle";

    fn name(&self) -> Option<&str> {
        Some(&self.group)
    }

    fn has(rig: &Rig, name: &str) -> bool {
        rig.rigging.groups.contains_key(name)
    }

    fn unknown(name: &str) -> WarningKind {
        WarningKind::UnknownGroup {
            group: name.to_string(),
        }
    }
}

pub(super) fn apply_handles(
    mut rigs: ConstrainedRigs,
    handles: Query<(Entity, &CageHandle, &Transform)>,
    assets: Res<Assets<CageAsset>>,
    mut warnings: ChildWarnings,
) {
    for_each_constrained(&mut rigs, &assets, |rig, asset, children, out| {
        for (entity, handle, transform) in handles.iter_many(children) {
            let at = transform.translation.truncate();
            let group = asset.rigging.groups.get(&handle.group);
            let Some(group) = group.filter(|_| at.is_finite()) else {
                let (kind, message) = match group {
                    None => (
                        WarningKind::UnknownGroup {
                            group: handle.group.clone(),
                        },
                        format!(
                            "{}: handle {} (on entity {entity}) names a group the file does not \
                             have",
                            asset.name,
                            quoted(&handle.group)
                        ),
                    ),
                    Some(_) => (
                        WarningKind::NotFinite,
                        format!(
                            "{}: handle {} (on entity {entity}) is not at a finite place: not \
                             applied",
                            asset.name,
                            quoted(&handle.group)
                        ),
                    ),
                };
                warnings.once(rig, entity, kind, message);
                continue;
            };
            let weight = blend_factor(handle.weight);
            let middle = rest_centroid(asset, group);
            let turn = (transform.rotation * Vec3::X)
                .truncate()
                .normalize_or(Vec2::X);
            let rest = asset.cage.vertices();
            for &v in group {
                let target = at + turn.rotate(rest[v].as_vec2() - middle);
                out[v] = out[v].lerp(target, weight);
            }
        }
    });
}
