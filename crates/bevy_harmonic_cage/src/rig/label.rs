//! The label stage ([`CageSystems::Label`](super::CageSystems::Label)): counts the versions of
//! each cage asset as Bevy announces them, and gets every rig ready to be posed before anything
//! is solved: its own mesh (rigs sharing a file must not share a mesh, since each is deformed
//! differently), a rest pose, and a word to the game when the file failed to load or a pose of
//! the wrong length was written. Starting the solves is the solve stage's work; this stage only
//! counts the versions it reads.

use std::collections::HashMap;
use std::sync::Arc;

use bevy::asset::{AssetEvent, LoadState, RenderAssetUsages};
use bevy::mesh::{Indices, Mesh2d, PrimitiveTopology};
use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig, RigState, RigStatus};
use crate::error::CageRigError;
use crate::messages::RigFailed;

/// Versions of each cage asset: bumped whenever it is (re)loaded, so rigs know when to re-solve.
#[derive(Resource, Default)]
pub(super) struct CageVersions(HashMap<AssetId<CageAsset>, u64>);

impl CageVersions {
    /// The asset's current version (0: not announced yet).
    pub(super) fn get(&self, id: AssetId<CageAsset>) -> u64 {
        self.0.get(&id).copied().unwrap_or(0)
    }
}

pub(super) fn track_versions(
    mut events: MessageReader<AssetEvent<CageAsset>>,
    mut versions: ResMut<CageVersions>,
) {
    for event in events.read() {
        match event {
            AssetEvent::Added { id } | AssetEvent::Modified { id } => {
                *versions.0.entry(*id).or_insert(0) += 1;
            }
            AssetEvent::Removed { id } | AssetEvent::Unused { id } => {
                versions.0.remove(id);
            }
            _ => {}
        }
    }
}

/// A mesh for the rig's rest shape, kept in the main world so it can be rewritten every frame.
pub(super) fn build_mesh(asset: &CageAsset) -> Mesh {
    let positions: Vec<[f32; 3]> = asset.positions.iter().map(|p| [p.x, p.y, 0.0]).collect();
    let count = positions.len();
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::MAIN_WORLD | RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, vec![[0.0, 0.0, 1.0]; count])
    .with_inserted_indices(Indices::U32(
        asset.triangles.iter().flatten().copied().collect(),
    ));
    if let Some(uvs) = &asset.uvs {
        mesh.insert_attribute(Mesh::ATTRIBUTE_UV_0, uvs.clone());
    }
    mesh
}

pub(super) fn prepare_rigs(
    mut commands: Commands,
    mut rigs: Query<(
        Entity,
        &CageRig,
        &mut RigState,
        &mut RigStatus,
        &mut CagePose,
    )>,
    assets: Res<Assets<CageAsset>>,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
) {
    for (entity, rig, mut state, mut status, mut pose) in &mut rigs {
        let id = rig.asset.id();
        let Some(asset) = assets.get(id) else {
            if let Some(LoadState::Failed(load)) = server.get_load_state(id) {
                // The server hands out the same shared error every frame: one message per
                // failure, not one a frame.
                let error = CageRigError::Load(load);
                if !matches!(&*status, RigStatus::Failed { error: e } if **e == error) {
                    let error = Arc::new(error);
                    warn!("cage rig {entity}: {error}");
                    failed.write(RigFailed {
                        entity,
                        error: error.clone(),
                    });
                    *status = RigStatus::Failed { error };
                }
            }
            continue;
        };
        if state.mesh.is_none() {
            let handle = meshes.add(build_mesh(asset));
            commands.entity(entity).insert(Mesh2d(handle.clone()));
            state.mesh = Some(handle);
        }
        if pose.0.len() != asset.cage.len() {
            // An empty pose (a new rig) or one sized for the cage before a reload is expected;
            // any other length was written by game code, and is reported before it is replaced.
            let expected = pose.0.is_empty() || state.cage_vertices == Some(pose.0.len());
            if !expected {
                let error = Arc::new(CageRigError::PoseLength {
                    pose: pose.0.len(),
                    cage: asset.cage.len(),
                });
                warn!("cage rig {entity}: {error}");
                failed.write(RigFailed { entity, error });
            }
            pose.0 = asset.rest_pose();
        }
        state.cage_vertices = Some(asset.cage.len());
    }
}
