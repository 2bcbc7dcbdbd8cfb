//! The solve stage ([`CageSystems::Solve`](super::CageSystems::Solve)): binding a mesh to its
//! cage is the one slow step (a harmonic solve takes from milliseconds to seconds), so it runs
//! on Bevy's async compute pool and never stalls a frame. There is one solve per cage asset
//! version, shared by every rig of that asset, so a hundred rigs of one file solve once and share
//! one weight table. A rig keeps its last good binding while a reloaded file re-solves, and a
//! result for a version that is no longer current is dropped rather than applied.
//!
//! Three systems, in order: [`start_solves`] starts what rigs are waiting for and reports the
//! running solves' progress, [`collect_solves`] polls the running ones, and [`apply_solves`]
//! hands a finished result to each rig still waiting for it.

use std::collections::HashMap;
use std::sync::Arc;

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use harmonic_cage::{BindReport, Binding, Clearance, PoseCheck, Progress, bind_with_progress};

use super::label::{CageVersions, build_mesh};
use crate::asset::CageAsset;
use crate::components::{CageRig, RigBinding, RigState, RigStatus};
use crate::error::CageRigError;
use crate::messages::{CageProblem, ProblemStage, RigFailed, RigReady, RigWarning};

/// What a finished solve gives every rig of one asset version: rigs sharing a cage file share one
/// solve, one weight table and, if it failed, one error.
#[derive(Clone)]
struct Solved {
    version: u64,
    result: Result<(Arc<Binding>, Arc<PoseCheck>, RigBinding), Arc<CageRigError>>,
}

/// A background solve of one asset version, with the progress it reports. Its result is the
/// binding, what the solve did (none for baked weights), and the per-frame check made for that
/// binding (which reads every weight, so it is made off the main thread too).
struct Running {
    version: u64,
    task: Task<Result<(Binding, Option<BindReport>, PoseCheck), CageRigError>>,
    progress: Progress,
}

/// Solves per cage asset: at most one running (for the newest version seen), and the last result.
#[derive(Resource, Default)]
pub(super) struct Solves {
    running: HashMap<AssetId<CageAsset>, Running>,
    done: HashMap<AssetId<CageAsset>, Solved>,
}

/// A background solve of `asset` (or, for baked weights that match the file, a task that only
/// hands them over).
fn spawn_solve(asset: &CageAsset, version: u64) -> Running {
    let (cage, settings) = (asset.cage.clone(), asset.settings);
    let (rest, triangles) = (asset.rest_mesh(), asset.triangles.clone());
    let (baked, file) = (asset.baked.clone(), asset.name.clone());
    let progress = Progress::new();
    let shared = progress.clone();
    let task = AsyncComputeTaskPool::get().spawn(async move {
        let (binding, report) = match baked {
            Some(binding) => (Arc::unwrap_or_clone(binding), None),
            None => bind_with_progress(&cage, &rest, &settings, &shared)
                .map(|(binding, report)| (binding, Some(report)))
                .map_err(|source| CageRigError::Bind {
                    file: file.clone(),
                    source,
                })?,
        };
        let check = PoseCheck::for_binding(&rest, &triangles, &binding)
            .map_err(|source| CageRigError::BindingMismatch { file, source })?;
        Ok((binding, report, check))
    });
    Running {
        version,
        task,
        progress,
    }
}

/// Marks rigs whose binding is older than their asset as solving, starts the asset's solve when
/// none is done or running for its current version, and shows the running solve's progress.
pub(super) fn start_solves(
    mut rigs: Query<(&CageRig, &RigState, &mut RigStatus)>,
    assets: Res<Assets<CageAsset>>,
    versions: Res<CageVersions>,
    mut solves: ResMut<Solves>,
) {
    for (rig, state, mut status) in &mut rigs {
        let id = rig.asset.id();
        let version = versions.get(id);
        if version == state.generation {
            continue;
        }
        let Some(asset) = assets.get(id) else {
            continue;
        };
        if !matches!(*status, RigStatus::Solving { .. }) {
            *status = RigStatus::Solving { progress: 0.0 };
        }
        let solved = solves.done.get(&id).is_some_and(|d| d.version == version);
        let running = solves.running.get(&id).map(|r| r.version);
        if !solved && running != Some(version) {
            // Replacing a running task drops it: its result would be stale.
            solves.running.insert(id, spawn_solve(asset, version));
        }
        if let Some(running) = solves.running.get(&id)
            && running.version == version
        {
            let progress = running.progress.get();
            if !matches!(*status, RigStatus::Solving { progress: p } if p == progress) {
                *status = RigStatus::Solving { progress };
            }
        }
    }
}

/// Polls running solves; a finished one becomes the asset's result if it is still current.
pub(super) fn collect_solves(
    mut solves: ResMut<Solves>,
    assets: Res<Assets<CageAsset>>,
    versions: Res<CageVersions>,
) {
    let solves = &mut *solves;
    let mut finished = Vec::new();
    for (id, running) in solves.running.iter_mut() {
        if let Some(result) = check_ready(&mut running.task) {
            finished.push((*id, running.version, result));
        }
    }
    for (id, version, result) in finished {
        solves.running.remove(&id);
        let Some(asset) = assets.get(id).filter(|_| version == versions.get(id)) else {
            continue; // stale: a newer version is on its way
        };
        let result = result.map_err(Arc::new).map(|(binding, report, check)| {
            let binding = Arc::new(binding);
            let solve = report.as_ref().and_then(|r| r.solve.as_ref());
            let info = RigBinding {
                binding: Some(binding.clone()),
                method: asset.settings.method,
                baked: report.is_none(),
                solver: solve.map(|s| s.solver),
                fallback: report.as_ref().and_then(|r| r.fallback.clone()),
                cells: solve.map_or((0, 0), |s| s.cells),
                interior: solve.map_or(0, |s| s.interior),
                residual: solve.map_or(0.0, |s| s.residual),
                solve_seconds: solve.map_or(0.0, |s| s.seconds),
                bind_seconds: report.map_or(0.0, |r| r.seconds),
            };
            (binding, Arc::new(check), info)
        });
        solves.done.insert(id, Solved { version, result });
    }
}

/// Gives each rig whose binding is out of date its asset's finished result.
pub(super) fn apply_solves(
    mut commands: Commands,
    mut rigs: Query<(Entity, &CageRig, &mut RigState, &mut RigStatus)>,
    assets: Res<Assets<CageAsset>>,
    solves: Res<Solves>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
    mut problems: MessageWriter<CageProblem>,
    mut warnings: MessageWriter<RigWarning>,
    mut ready: MessageWriter<RigReady>,
) {
    for (entity, rig, mut state, mut status) in &mut rigs {
        let id = rig.asset.id();
        let (Some(solved), Some(asset)) = (solves.done.get(&id), assets.get(id)) else {
            continue;
        };
        if solved.version == state.generation {
            continue;
        }
        state.generation = solved.version;
        match &solved.result {
            Ok((binding, check, info)) => {
                commands.entity(entity).insert(info.clone());
                for problem in &asset.warnings {
                    problems.write(CageProblem {
                        entity,
                        stage: ProblemStage::Bind,
                        kind: problem.clone(),
                    });
                }
                for message in asset.warning_messages() {
                    warnings.write(RigWarning { entity, message });
                }
                // A hot reload may change the mesh itself: rebuild the rig's own mesh then.
                if let Some(handle) = &state.mesh
                    && meshes
                        .get(handle)
                        .is_some_and(|m| m.count_vertices() != asset.positions.len())
                {
                    meshes.insert(handle.id(), build_mesh(asset)).ok();
                }
                state.pose_check = Some(check.clone());
                state.clearance = Clearance::default();
                state.binding = Some(binding.clone());
                state.dirty = true;
                state.revalidate = true;
                *status = RigStatus::Ready;
                ready.write(RigReady { entity });
            }
            Err(error) => {
                warn!("cage rig {entity}: {error}");
                failed.write(RigFailed {
                    entity,
                    error: error.clone(),
                });
                *status = RigStatus::Failed {
                    error: error.clone(),
                };
            }
        }
    }
}
