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
//! (still solving) keeps its last cage, as a mesh keeps its last shape. A character none of whose
//! parts' poses or bindings changed is not carried again: its parts keep their cages.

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
        Option<Ref<'static, Bound>>,
        Has<CagePart>,
    ),
>;

/// The carry's buffers, kept from frame to frame so that carrying allocates nothing once they
/// have grown: per part, its carried cage (and whether it was carried this frame), and the
/// parent's carried points.
#[derive(Default)]
pub(super) struct CarryBuffers {
    cages: Vec<(bool, Vec<Vec2>)>,
    points: Vec<Vec2>,
}

/// Writes every rig's [`PosedCage`] (only where it changes). A character is carried again only
/// when one of its parts' own poses or bindings changed (or its asset did): a still character
/// costs a look at its parts' change ticks.
pub(super) fn carry_parts(
    characters: Query<(Ref<CageRig>, Ref<CageCharacter>)>,
    mut rigs: Carried,
    assets: Res<Assets<CageAsset>>,
    mut asset_events: MessageReader<AssetEvent<CageAsset>>,
    mut buffers: Local<CarryBuffers>,
) {
    for (constrained, mut posed, _, part) in &mut rigs {
        if !part && constrained.is_changed() && posed.0 != constrained.0 {
            posed.0.clone_from(&constrained.0);
        }
    }
    let assets_changed = asset_events.read().count() > 0;
    let CarryBuffers { cages, points } = &mut *buffers;
    for (rig, entities) in &characters {
        let Some(parts) = assets.get(&rig.asset).and_then(|a| a.parts.as_ref()) else {
            continue;
        };
        let character = &parts.character;
        if entities.parts.len() != character.parts.len() {
            continue; // the parts of a reloaded file are being spawned
        }
        let moved = entities.parts.iter().any(|&e| {
            rigs.get(e).is_ok_and(|(own, _, bound, _)| {
                own.is_changed() || bound.is_some_and(|b| b.is_changed())
            })
        });
        if !(moved || rig.is_changed() || entities.is_changed() || assets_changed) {
            continue;
        }
        cages.resize_with(cages.len().max(character.parts.len()), Default::default);
        for (carried, _) in cages.iter_mut() {
            *carried = false;
        }
        for &k in character.carry_order() {
            let entity = entities.parts[k];
            points.clear();
            if let Some(p) = character.parts[k].parent {
                // The parent's carried points, from its binding and its cage as just carried.
                let (carried, parent) = &cages[p];
                if !carried {
                    continue;
                }
                let Some(bound) = rigs.get(entities.parts[p]).ok().and_then(|r| r.2) else {
                    continue;
                };
                let binding = &bound.sockets.binding;
                points.resize(binding.mesh_vertices(), Vec2::ZERO);
                // A binding of another version of the parent (a reload re-solving) waits.
                if binding.deform_into(parent, points).is_err() {
                    continue;
                }
            }
            let Ok((own, mut posed, _, _)) = rigs.get_mut(entity) else {
                continue;
            };
            let (carried, cage) = &mut cages[k];
            // A pose of another length is the prepare stage's to report; rows of another
            // version of the parent wait for its new binding.
            if character.carry_into(k, &own.0, points, cage).is_err() {
                continue;
            }
            *carried = true;
            if posed.0 != *cage {
                posed.0.clone_from(cage);
            }
        }
    }
}
