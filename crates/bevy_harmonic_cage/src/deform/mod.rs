//! The deform stage ([`CageSystems::Deform`](crate::CageSystems::Deform)): first [`carry`]
//! places every rig's [`PosedCage`] (a layered character's parts carried by their parents),
//! then each rig's mesh positions are written from its binding and that cage, only when the
//! cage or the binding changed, so a still rig costs nothing and its mesh is not announced as modified. The sockets'
//! frame points are deformed with the mesh, for the socket stage. A deformation is a pure
//! function of the rest mesh, the weights and the pose. Rigs share nothing, so they are deformed
//! in parallel, each into its own buffer ([`Deformed`], which the socket and validate stages
//! read); the copy into the meshes is sequential (the mesh assets are one resource) and
//! allocates nothing per frame.
//!
//! The stage is its own plugin ([`CageDeformPlugin`]) so that another deformation (the GPU path
//! the crowds need) can take its place inside the crate, writing the same `Deformed` points for
//! the sockets and the checks.

mod carry;

use std::sync::Arc;

use bevy::mesh::VertexAttributeValues;
use bevy::prelude::*;
use harmonic_cage::DeformError;

use crate::error::CageRigError;
use crate::messages::RigFailed;
use crate::pose::PosedCage;
use crate::prepare::Prepared;
use crate::rig::CageRig;
use crate::schedule::{self, CageSystems};
use crate::solve::Bound;

/// The deform stage, in [`CageSystems::Deform`].
pub struct CageDeformPlugin;

impl Plugin for CageDeformPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_required_components::<CageRig, Deformed>()
            .add_systems(
                PostUpdate,
                (carry::carry_parts, deform_rigs)
                    .chain()
                    .in_set(CageSystems::Deform),
            );
    }
}

/// A rig's deformed points as of the last pose deformed: changed exactly when they are written,
/// so later stages check and place only what moved.
#[derive(Component, Debug, Default)]
pub(crate) struct Deformed {
    /// The mesh positions last written (empty when this pose has none: refused, or sized for
    /// another cage).
    pub posed: Vec<Vec2>,
    /// The sockets' frame points, three per socket (empty when there is no deformed pose).
    pub socket_points: Vec<Vec2>,
    /// What the parallel pass left for the sequential one.
    outcome: Outcome,
}

/// The outcome of deforming one rig this frame, handed from the parallel pass to the one that
/// writes meshes and messages.
#[derive(Debug, Default)]
enum Outcome {
    /// Nothing to write.
    #[default]
    Unchanged,
    /// `posed` holds new positions for the mesh.
    Written,
    /// The binding refused the pose.
    Failed(DeformError),
}

fn deform_rigs(
    mut rigs: Query<(Entity, Ref<PosedCage>, Ref<Bound>, &Prepared, &mut Deformed)>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
) {
    // Deform every changed rig into its own buffer, in parallel (the rigs share nothing) ...
    rigs.par_iter_mut()
        .for_each(|(_, pose, bound, _, mut deformed)| {
            if !(pose.is_changed() || bound.is_changed()) {
                return;
            }
            let deformed = &mut *deformed;
            let binding = &bound.binding;
            if pose.0.len() != binding.cage_vertices() {
                // The prepare stage gives a pose of the wrong length the rest pose of the current
                // cage, so this is a reloaded cage with another vertex count whose binding is on
                // its way (and will be a changed `Bound`). The mesh keeps its last good shape
                // meanwhile, and the validate stage has no positions of this pose to check.
                deformed.posed.clear();
                deformed.socket_points.clear();
                return;
            }
            // The sockets' frame points follow the same pose (a few rows: no buffer worth
            // sharing).
            let points = &mut deformed.socket_points;
            points.clear();
            let sockets = &bound.sockets.binding;
            points.resize(sockets.mesh_vertices(), Vec2::ZERO);
            if sockets.deform_into(&pose.0, points).is_err() {
                points.clear();
            }
            deformed.posed.resize(binding.mesh_vertices(), Vec2::ZERO);
            deformed.outcome = match binding.deform_into(&pose.0, &mut deformed.posed) {
                Ok(()) => Outcome::Written,
                Err(error) => {
                    // No positions for this pose: the validate stage must not check stale ones.
                    deformed.posed.clear();
                    Outcome::Failed(error)
                }
            };
        });
    // ... then copy the results into the meshes' position attributes in place (the mesh assets
    // are one resource, so this part is sequential): no allocation per frame.
    for (entity, _, _, prepared, mut deformed) in &mut rigs {
        // Reading first keeps unchanged rigs' state untouched by change detection.
        if matches!(deformed.outcome, Outcome::Unchanged) {
            continue;
        }
        match std::mem::take(&mut deformed.outcome) {
            Outcome::Unchanged => {}
            Outcome::Failed(error) => {
                failed.write(RigFailed {
                    entity,
                    error: Arc::new(CageRigError::Deform(error)),
                });
            }
            Outcome::Written => {
                if let Some(handle) = &prepared.mesh
                    && let Some(mut mesh) = meshes.get_mut(handle)
                    && let Some(VertexAttributeValues::Float32x3(values)) =
                        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
                    && values.len() == deformed.posed.len()
                {
                    for (value, p) in values.iter_mut().zip(&deformed.posed) {
                        *value = [p.x, p.y, 0.0];
                    }
                }
            }
        }
    }
}
