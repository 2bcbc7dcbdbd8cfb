//! The deform stage ([`CageSystems::Deform`](super::CageSystems::Deform)): writes each rig's mesh
//! positions from its binding and its [`CagePose`], only when the pose or the binding changed, so
//! a still rig costs nothing and its mesh is not announced as modified. The sockets' frame points
//! are deformed with the mesh, for the socket stage. A deformation is a pure
//! function of the rest mesh, the weights and the pose. Rigs share nothing, so they are deformed
//! in parallel, each into its own buffer; the copy into the meshes is sequential (the mesh assets
//! are one resource) and allocates nothing per frame.

use std::sync::Arc;

use bevy::mesh::VertexAttributeValues;
use bevy::prelude::*;

use crate::components::{CagePose, Deformed, RigState};
use crate::error::CageRigError;
use crate::messages::RigFailed;

pub(super) fn deform_rigs(
    mut rigs: Query<(Entity, Ref<CagePose>, &mut RigState)>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
) {
    // Deform every changed rig into its own buffer, in parallel (the rigs share nothing) ...
    rigs.par_iter_mut().for_each(|(_, pose, mut state)| {
        if !(pose.is_changed() || state.dirty) {
            return;
        }
        let Some(binding) = state.binding.clone() else {
            return;
        };
        if pose.0.len() != binding.cage_vertices() {
            // The label stage gives a pose of the wrong length the rest pose of the current
            // cage, so this is a reloaded cage with another vertex count whose binding is on
            // its way (and will mark the rig dirty). The mesh keeps its last good shape
            // meanwhile, and the validate stage has no positions of this pose to check.
            state.posed.clear();
            state.socket_points.clear();
            return;
        }
        state.dirty = false;
        // The sockets' frame points follow the same pose (a few rows: no buffer worth sharing).
        let mut points = std::mem::take(&mut state.socket_points);
        points.clear();
        if let Some(sockets) = &state.sockets {
            points.resize(sockets.binding.mesh_vertices(), Vec2::ZERO);
            if sockets.binding.deform_into(&pose.0, &mut points).is_err() {
                points.clear();
            }
        }
        state.socket_points = points;
        let mut posed = std::mem::take(&mut state.posed);
        posed.resize(binding.mesh_vertices(), Vec2::ZERO);
        state.deformed = match binding.deform_into(&pose.0, &mut posed) {
            Ok(()) => Deformed::Written,
            Err(error) => {
                // No positions for this pose: the validate stage must not check stale ones.
                posed.clear();
                Deformed::Failed(error)
            }
        };
        state.posed = posed;
    });
    // ... then copy the results into the meshes' position attributes in place (the mesh assets
    // are one resource, so this part is sequential): no allocation per frame.
    for (entity, _, mut state) in &mut rigs {
        // Reading first keeps unchanged rigs' state untouched by change detection.
        if matches!(state.deformed, Deformed::Unchanged) {
            continue;
        }
        match std::mem::take(&mut state.deformed) {
            Deformed::Unchanged => {}
            Deformed::Failed(error) => {
                failed.write(RigFailed {
                    entity,
                    error: Arc::new(CageRigError::Deform(error)),
                });
            }
            Deformed::Written => {
                if let Some(handle) = &state.mesh
                    && let Some(mut mesh) = meshes.get_mut(handle)
                    && let Some(VertexAttributeValues::Float32x3(values)) =
                        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
                    && values.len() == state.posed.len()
                {
                    for (value, p) in values.iter_mut().zip(&state.posed) {
                        *value = [p.x, p.y, 0.0];
                    }
                }
            }
        }
    }
}
