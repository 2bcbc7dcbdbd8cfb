//! The constraint stage ([`CageSystems::Constrain`](super::CageSystems::Constrain)): the
//! [`CageHandle`] and [`CageIk`] children of a rig and its file's springs move its pose after
//! animation and game code, before it is deformed. In order: [`begin`] takes the pose animation
//! and game code left into a working buffer, `rig::handles`, `rig::ik` and `rig::springs` move
//! the buffer, and [`end`] writes it as the frame's pose.
//!
//! The result is a function of the animated pose and the constraints: a frame in which nothing
//! wrote the pose anew (a still rig, a paused clip) starts again from the same animated pose
//! rather than from the constraints' own last result (which would creep toward a handle at any
//! weight below one). A pose other than the one this stage wrote last is a new animated pose.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig, RigState};
use crate::parts::{CageHandle, CageIk, SpringsOff};

/// Takes this frame's animated pose into the working buffer of every rig with a constraint child
/// or a spring (not held by [`SpringsOff`]).
pub(super) fn begin(
    mut rigs: Query<(
        &CageRig,
        Option<&Children>,
        &CagePose,
        &mut RigState,
        Has<SpringsOff>,
    )>,
    constraints: Query<(), Or<(With<CageHandle>, With<CageIk>)>>,
    assets: Res<Assets<CageAsset>>,
) {
    for (rig, children, pose, mut state, springs_off) in &mut rigs {
        let state = &mut *state;
        let Some(asset) = assets.get(&rig.asset) else {
            state.constraining = false;
            continue;
        };
        let constrained = (!asset.parts.springs.is_empty() && !springs_off)
            || children
                .into_iter()
                .flatten()
                .any(|child| constraints.contains(*child));
        // The label stage reports and replaces a pose of the wrong length.
        state.constraining = constrained && asset.cage.len() == pose.0.len();
        if !state.constraining {
            continue;
        }
        if pose.0 != state.constrained {
            state.animated.clone_from(&pose.0);
        }
        state.working.clone_from(&state.animated);
    }
}

/// Writes the working buffer as the pose (only if it changed) and remembers it.
pub(super) fn end(mut rigs: Query<(&mut CagePose, &mut RigState)>) {
    for (mut pose, mut state) in &mut rigs {
        if !state.constraining {
            continue;
        }
        let state = &mut *state;
        state.constraining = false;
        state.constrained.clone_from(&state.working);
        if pose.0 != state.working {
            pose.0.clone_from(&state.working);
        }
    }
}
