//! The validate stage ([`CageSystems::Validate`](super::CageSystems::Validate)): checks each
//! changed pose for flipped triangles, mesh edges leaving the cage and a tangled cage, and sends
//! what it finds as [`CageProblem`] messages. It runs every frame (unless
//! [`CageSettings::validate_poses`](super::CageSettings::validate_poses) is off), so most poses
//! are not checked triangle by triangle: a pose close enough to the last one checked clean is
//! vouched for by the binding's weights
//! ([`PoseCheck::check_moving`](harmonic_cage::PoseCheck::check_moving)), and the messages are
//! still exactly those a full check would send. Rigs are checked in parallel, and their problems
//! reported in entity order.

use bevy::prelude::*;

use crate::components::{CagePose, RigState};
use crate::messages::{CageProblem, ProblemStage};

pub(super) fn validate_rigs(
    mut rigs: Query<(Entity, Ref<CagePose>, &mut RigState)>,
    mut problems: MessageWriter<CageProblem>,
) {
    // Check every changed pose in parallel, keeping what each found on its rig ...
    rigs.par_iter_mut().for_each(|(_, pose, mut state)| {
        let state = &mut *state;
        // A new binding deforms the same pose differently: check it again.
        let revalidate = std::mem::take(&mut state.revalidate);
        let Some(check) = &state.pose_check else {
            return;
        };
        if !(pose.is_changed() || revalidate) || state.posed.is_empty() {
            return;
        }
        // A pose the last clean full check vouches for is skipped (see `check_moving`).
        state.found = check.check_moving(&mut state.clearance, &pose.0, &state.posed);
    });
    // ... then report them in entity order.
    for (entity, _, mut state) in &mut rigs {
        if state.found.is_empty() {
            continue;
        }
        for kind in std::mem::take(&mut state.found) {
            problems.write(CageProblem {
                entity,
                stage: ProblemStage::Pose,
                kind,
            });
        }
    }
}
