//! The first step of the deform stage: every rig's [`PosedCage`], the cage its mesh follows.
//! A rig that is not a carried part follows its [`ConstrainedPose`]; a part of a character is
//! carried by its parent, parents first, with [`Character::carry`](harmonic_cage_rig::Character::carry)
//! (the function `harmonic-cage render` composes a character with): through the parent's field
//! (each cage vertex where the parent's deformation puts it, the part's own motion turned by
//! the deformation's local frame there) or by the parent's socket (rigidly, or stretched).
//!
//! It runs after the solve stage because carrying reads the parent's binding (the rows of the
//! points it carries: its sockets' frames and the carried parts' frames), a few rows per
//! part, evaluated here rather than taken from the parent's deformation, so the whole tree is
//! carried in one pass before any mesh is deformed. A part whose parent has no binding yet
//! (still solving) keeps its last cage, as a mesh keeps its last shape.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::parts::{CageCharacter, CagePart};
use crate::pose::{ConstrainedPose, PosedCage};
use crate::rig::CageRig;
use crate::solve::Bound;

/// The rigs the carry reads and writes.
type Carried<'w, 's> = Query<
    'w,
    's,
    (
        Ref<'static, ConstrainedPose>,
        &'static mut PosedCage,
        Option<&'static Bound>,
        Has<CagePart>,
    ),
>;

/// Writes every rig's [`PosedCage`] (only where it changes).
pub(super) fn carry_parts(
    characters: Query<(&CageRig, &CageCharacter)>,
    mut rigs: Carried,
    assets: Res<Assets<CageAsset>>,
    mut poses: Local<Vec<Option<Vec<Vec2>>>>,
) {
    for (constrained, mut posed, _, part) in &mut rigs {
        if !part && constrained.is_changed() && posed.0 != constrained.0 {
            posed.0.clone_from(&constrained.0);
        }
    }
    for (rig, entities) in &characters {
        let Some(parts) = assets.get(&rig.asset).and_then(|a| a.parts.as_ref()) else {
            continue;
        };
        let character = &parts.character;
        if entities.parts.len() != character.parts.len() {
            continue; // the parts of a reloaded file are being spawned
        }
        poses.clear();
        poses.resize(character.parts.len(), None);
        for &k in character.carry_order() {
            let entity = entities.parts[k];
            let points = match character.parts[k].parent {
                None => Vec::new(),
                // The parent's carried points, from its binding and its cage as just carried.
                Some(p) => {
                    let Some(parent) = &poses[p] else { continue };
                    let Some(bound) = rigs.get(entities.parts[p]).ok().and_then(|r| r.2) else {
                        continue;
                    };
                    match bound.sockets.binding.deform(parent) {
                        Ok(points) => points,
                        // A binding of another version of the parent (a reload re-solving).
                        Err(_) => continue,
                    }
                }
            };
            let Ok((own, mut posed, _, _)) = rigs.get_mut(entity) else {
                continue;
            };
            // A pose of another length is the prepare stage's to report; rows of another
            // version of the parent wait for its new binding.
            let Ok(cage) = character.carry(k, &own.0, &points) else {
                continue;
            };
            if posed.0 != cage {
                posed.0.clone_from(&cage);
            }
            poses[k] = Some(cage);
        }
    }
}
