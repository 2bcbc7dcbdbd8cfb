//! The prepare stage ([`CageSystems::Prepare`](crate::CageSystems::Prepare)): counts the versions
//! of each cage asset as Bevy announces them, and gets every rig ready to be posed before
//! anything is solved: its own mesh (rigs sharing a file must not share a mesh, since each is
//! deformed differently), a rest pose, and a word to the game when the file failed to load or a
//! pose of the wrong length was written. Starting the solves is the solve stage's work; this
//! stage only counts the versions it reads.
//!
//! What it keeps on a rig is [`Prepared`]; the later stages read it (the version a rig is
//! prepared for, its own mesh, whether the file's newest version was refused), and only this
//! stage writes it.

use bevy::platform::collections::HashMap;
use std::sync::Arc;

use bevy::asset::{AssetEvent, AssetLoadError, LoadState, RenderAssetUsages};
use bevy::mesh::{Indices, Mesh2d, PrimitiveTopology};
use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::error::CageRigError;
use crate::messages::RigFailed;
use crate::pose::CagePose;
use crate::rig::{CageRig, RigStatus};
use crate::schedule::{self, CageSystems};

/// The prepare stage: the versions of each cage asset, and each rig's own mesh and rest pose, in
/// [`CageSystems::Prepare`].
pub struct CagePreparePlugin;

impl Plugin for CagePreparePlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_required_components::<CageRig, Prepared>()
            .init_resource::<CageVersions>()
            .add_systems(
                PostUpdate,
                (track_versions, prepare_rigs)
                    .chain()
                    .in_set(CageSystems::Prepare),
            );
    }
}

/// What the prepare stage keeps on a rig: read by the later stages, written by this one only.
#[derive(Component, Debug, Default)]
pub(crate) struct Prepared {
    /// The mesh this rig owns (its `Mesh2d`, which the deform stage rewrites in place).
    pub mesh: Option<Handle<Mesh>>,
    /// The asset and version the mesh and pose were last prepared for.
    pub version: Option<(AssetId<CageAsset>, u64)>,
    /// The rest pose of the version last prepared: a pose still equal to it follows the rest cage
    /// of the next version.
    rest: Vec<Vec2>,
    /// The failed load of the rig's file last reported (so that it is reported once), while the
    /// file's newest version is refused: a binding of an older version that finishes meanwhile
    /// is [`RigStatus::Stale`].
    pub refused: Option<Arc<CageRigError>>,
}

/// Versions of each cage asset: bumped whenever it is (re)loaded, so rigs know when to re-solve.
#[derive(Resource, Default)]
pub(crate) struct CageVersions(HashMap<AssetId<CageAsset>, u64>);

impl CageVersions {
    /// The asset's current version (0: not announced yet).
    pub(crate) fn get(&self, id: AssetId<CageAsset>) -> u64 {
        self.0.get(&id).copied().unwrap_or(0)
    }
}

fn track_versions(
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
pub(crate) fn build_mesh(asset: &CageAsset) -> Mesh {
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

/// Gets each rig ready for the version of the file its handle points at: its own mesh, a pose
/// for the current cage, and the word to the game when the file failed to load (at first, or
/// on a reload while the last good version stays in use).
fn prepare_rigs(
    mut commands: Commands,
    mut rigs: Query<(
        Entity,
        &CageRig,
        &mut Prepared,
        &mut RigStatus,
        &mut CagePose,
    )>,
    assets: Res<Assets<CageAsset>>,
    versions: Res<CageVersions>,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
    mut refused: Local<HashMap<AssetId<CageAsset>, Option<Arc<AssetLoadError>>>>,
) {
    // Each file's load state once a frame (it takes the asset server's lock), not once per rig.
    refused.clear();
    for (entity, rig, mut state, mut status, mut pose) in &mut rigs {
        let id = rig.asset.id();
        if state.version.is_some_and(|(prepared, _)| prepared != id) {
            // The handle was swapped for another file's (a costume change): nothing of the old
            // binding applies (the solve stage drops it). The mesh keeps its last shape until the
            // new file binds, and the pose starts again from the new rest cage.
            state.version = None;
            state.rest.clear();
            pose.0.clear();
            *status = RigStatus::Pending;
        }
        let load = refused
            .entry(id)
            .or_insert_with(|| match server.get_load_state(id) {
                Some(LoadState::Failed(load)) => Some(load),
                _ => None,
            })
            .clone();
        let Some(asset) = assets.get(id) else {
            if let Some(load) = load {
                // The server hands out the same shared error every frame: one message per
                // failure, not one a frame.
                report_refused(entity, &mut state, &load, &mut failed, |error| {
                    *status = RigStatus::Failed { error }
                });
            }
            continue;
        };
        match load {
            // A reload of this file failed: the last good version stays in use, and says so.
            Some(load) => report_refused(entity, &mut state, &load, &mut failed, |error| {
                if status.is_bound() {
                    *status = RigStatus::Stale { error };
                }
            }),
            // The file loads again: a new version is on its way, or this is the last good one.
            None => {
                if state.refused.take().is_some() && matches!(*status, RigStatus::Stale { .. }) {
                    *status = RigStatus::Ready;
                }
            }
        }
        if asset.parts.is_some() {
            // A character's entity draws nothing itself: its parts are rigs of their own
            // (`crate::parts`). One that was a one-part rig before loses that rig's mesh.
            if state.mesh.take().is_some() {
                commands.entity(entity).remove::<Mesh2d>();
            }
            continue;
        }
        if state.mesh.is_none() {
            let handle = meshes.add(build_mesh(asset));
            commands.entity(entity).insert(Mesh2d(handle.clone()));
            state.mesh = Some(handle);
        }
        let current = (id, versions.get(id));
        let fresh = state.version != Some(current);
        if pose.0.len() != asset.cage.len() {
            // An empty pose (a new rig) or one sized for the cage before a reload is expected;
            // any other length was written by game code, and is reported before it is replaced.
            let expected = pose.0.is_empty() || pose.0.len() == state.rest.len();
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
        if fresh {
            let rest = asset.rest_pose();
            // A rig at rest stays at rest when its rest cage is edited (not posed as the old one).
            if !state.rest.is_empty() && pose.0 == state.rest && pose.0 != rest {
                pose.0 = rest.clone();
            }
            state.rest = rest;
            state.version = Some(current);
        }
    }
}

/// Reports a refused load once: a [`RigFailed`] message (and, through it, an entity event), and
/// `set_status` with the shared error.
fn report_refused(
    entity: Entity,
    state: &mut Prepared,
    load: &Arc<AssetLoadError>,
    failed: &mut MessageWriter<RigFailed>,
    set_status: impl FnOnce(Arc<CageRigError>),
) {
    if let Some(seen) = &state.refused
        && matches!(&**seen, CageRigError::Load(seen) if Arc::ptr_eq(seen, load))
    {
        return;
    }
    let error = Arc::new(CageRigError::Load(load.clone()));
    // Bevy may fail one reload twice (it retries a failed reload untyped), each time with a new
    // shared error: the same words are the same failure, reported once.
    if state.refused.as_ref().is_some_and(|seen| **seen == *error) {
        state.refused = Some(error);
        return;
    }
    state.refused = Some(error.clone());
    warn!("cage rig {entity}: {error}");
    failed.write(RigFailed {
        entity,
        error: error.clone(),
    });
    set_status(error);
}
