//! The validate stage ([`CageSystems::Validate`](crate::CageSystems::Validate)): checks each
//! changed pose for flipped triangles, mesh edges leaving the cage and a tangled cage, and sends
//! what it finds as [`CageProblem`] messages. It runs every frame (unless
//! [`CageSettings::validate_poses`](crate::CageSettings::validate_poses) is off), so most poses
//! are not checked triangle by triangle: a pose close enough to the last one checked clean is
//! vouched for by the binding's weights
//! ([`PoseCheck::check_moving`](harmonic_cage::PoseCheck::check_moving)), and the messages are
//! still exactly those a full check would send. Rigs are checked in parallel, and their problems
//! reported in entity order. Then each part of a layered character carried through its parent's
//! field is checked against the parent's posed cage (its cage vertices inside it).

use bevy::math::DVec2;
use bevy::prelude::*;
use harmonic_cage::{Clearance, Problem, outside_polygon};
use harmonic_cage_rig::Mount;

use crate::asset::CageAsset;
use crate::parts::CageCharacter;

use crate::deform::Deformed;
use crate::messages::{CageProblem, ProblemStage, trigger_rig_events};
use crate::pose::PosedCage;
use crate::rig::CageRig;
use crate::schedule::{self, CageSettings, CageSystems};
use crate::solve::Bound;

/// The validate stage, in [`CageSystems::Validate`], before the frame's lifecycle messages are
/// triggered as entity events.
pub struct CageValidatePlugin;

impl Plugin for CageValidatePlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_required_components::<CageRig, Checked>()
            .add_systems(
                PostUpdate,
                (validate_rigs, check_carried_parts)
                    .chain()
                    .run_if(|settings: Res<CageSettings>| settings.validate_poses)
                    .in_set(CageSystems::Validate)
                    .before(trigger_rig_events),
            );
    }
}

/// What the stage keeps on a rig: what its last clean full check proved about the poses near
/// it, and the problems the parallel pass found for the sequential one to report.
#[derive(Component, Debug, Default)]
struct Checked {
    clearance: Clearance,
    found: Vec<Problem>,
}

fn validate_rigs(
    mut rigs: Query<(Entity, &PosedCage, Ref<Bound>, Ref<Deformed>, &mut Checked)>,
    mut problems: MessageWriter<CageProblem>,
) {
    // Check every newly deformed pose in parallel, keeping what each found on its rig ...
    rigs.par_iter_mut()
        .for_each(|(_, pose, bound, deformed, mut checked)| {
            // A new binding deforms the same pose differently: what the last check proved is
            // void (and the deform stage has deformed the pose anew).
            if bound.is_changed() {
                checked.clearance = Clearance::default();
            }
            if !deformed.is_changed() || deformed.posed.is_empty() {
                return;
            }
            let checked = &mut *checked;
            // A pose the last clean full check vouches for is skipped (see `check_moving`).
            checked.found =
                bound
                    .check
                    .check_moving(&mut checked.clearance, &pose.0, &deformed.posed);
        });
    // ... then report them in entity order.
    for (entity, _, _, _, mut checked) in &mut rigs {
        if checked.found.is_empty() {
            continue;
        }
        for kind in std::mem::take(&mut checked.found) {
            problems.write(CageProblem {
                entity,
                stage: ProblemStage::Pose,
                kind,
            });
        }
    }
}

/// A layered character's parts carried through their parent's field, checked against it: each
/// vertex of the part's posed cage inside the parent's posed cage (the parent's deformation is
/// what carries it, and it is defined only there), whenever either changed. A vertex outside is
/// a [`CageProblem`] of stage [`ProblemStage::Carried`] on the part.
fn check_carried_parts(
    characters: Query<(&CageRig, &CageCharacter)>,
    cages: Query<Ref<PosedCage>>,
    assets: Res<Assets<CageAsset>>,
    mut problems: MessageWriter<CageProblem>,
    mut parent_cage: Local<Vec<DVec2>>,
) {
    for (rig, entities) in &characters {
        let Some(parts) = assets.get(&rig.asset).and_then(|a| a.parts.as_ref()) else {
            continue;
        };
        let character = &parts.character;
        if entities.parts.len() != character.parts.len() {
            continue;
        }
        for (k, part) in character.parts.iter().enumerate() {
            let (Some(p), Mount::Field { .. }) = (part.parent, &part.mount) else {
                continue;
            };
            let (Ok(own), Ok(parent)) =
                (cages.get(entities.parts[k]), cages.get(entities.parts[p]))
            else {
                continue;
            };
            if !(own.is_changed() || parent.is_changed()) || parent.0.is_empty() {
                continue;
            }
            parent_cage.clear();
            parent_cage.extend(parent.0.iter().map(|q| q.as_dvec2()));
            for (vertex, q) in own.0.iter().enumerate() {
                if let Some(distance) = outside_polygon(&parent_cage, q.as_dvec2()) {
                    problems.write(CageProblem {
                        entity: entities.parts[k],
                        stage: ProblemStage::Carried,
                        kind: Problem::VertexOutside {
                            vertex: vertex as u32,
                            distance,
                        },
                    });
                }
            }
        }
    }
}
