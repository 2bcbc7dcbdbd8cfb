//! The solve stage ([`CageSystems::Solve`](crate::CageSystems::Solve)): binding a mesh to its
//! cage is the one slow step (a harmonic solve takes from milliseconds to seconds), so it runs
//! on Bevy's async compute pool and never stalls a frame. There is one solve per cage asset
//! version, shared by every rig of that asset, so a hundred rigs of one file solve once and share
//! one weight table. A rig keeps its last good binding while a reloaded file re-solves. A solve
//! made stale by a newer version, or by its asset going unused, is cancelled (through its
//! [`Progress`] handle: it stops within one stage or V-cycle), so a burst of saves ends with one
//! solve of the last; results are kept only while their asset is in use.
//!
//! Three systems, in order: [`start_solves`] starts what rigs are waiting for and reports the
//! running solves' progress, [`collect_solves`] cancels and forgets what is no longer wanted and
//! polls the running ones, and [`apply_solves`] hands a finished result to each rig still waiting
//! for it. [`SolveStats`] counts what they did.
//!
//! What a rig is bound with is its [`Bound`] component (the weights, the sockets' weights, the
//! per-frame check made for them): inserted anew for every binding, so the deform and validate
//! stages see a new binding as a changed component, and removed when the rig's handle is
//! swapped for another file's.

use bevy::platform::collections::HashMap;
use std::sync::Arc;

use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use harmonic_cage::{
    BindReport, Binding, PoseCheck, Progress, RigError, SolveError, bind_with_progress,
};

use crate::asset::CageAsset;
use crate::error::CageRigError;
use crate::messages::{CageProblem, ProblemStage, RigFailed, RigReady, RigWarning};
use crate::prepare::{CageVersions, Prepared, build_mesh};
use crate::rig::{CageRig, RigBinding, RigStatus};
use crate::schedule::{self, CageSystems};
use harmonic_cage_rig::Socket;

/// The solve stage, in [`CageSystems::Solve`]: the background solves, [`SolveStats`], and each
/// rig's binding and [`RigBinding`].
pub struct CageSolvePlugin;

impl Plugin for CageSolvePlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_required_components::<CageRig, Applied>()
            .init_resource::<Solves>()
            .register_type::<SolveStats>()
            .init_resource::<SolveStats>()
            .add_systems(
                PostUpdate,
                (drop_swapped, start_solves, collect_solves, apply_solves)
                    .chain()
                    .in_set(CageSystems::Solve),
            );
    }
}

/// What a rig is bound with: the binding in use (the last good one during a re-solve), the
/// sockets bound with it, and the per-frame check made for it. Read by the deform, socket and
/// validate stages.
#[derive(Component, Debug)]
pub(crate) struct Bound {
    /// The mesh's weights.
    pub binding: Arc<Binding>,
    /// The sockets bound with it.
    pub sockets: Arc<BoundSockets>,
    /// Per-frame containment checks for the bound mesh (made for its binding, so that poses
    /// that cannot have problems are skipped).
    pub check: Arc<PoseCheck>,
}

/// The sockets a rig's binding was made with: their names and definitions (in name order) and
/// the binding of their frame points, three rows per socket.
#[derive(Debug)]
pub(crate) struct BoundSockets {
    /// Names, sorted.
    pub names: Vec<String>,
    /// The sockets, in the same order.
    pub sockets: Vec<Socket>,
    /// The frame points' weights.
    pub binding: Binding,
}

impl BoundSockets {
    /// The index of socket `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.binary_search_by(|n| n.as_str().cmp(name)).ok()
    }
}

/// The asset version last handed to a rig, bound or failed: each is handed once (a failed solve
/// is not retried until the file changes).
#[derive(Component, Debug, Default)]
struct Applied(Option<(AssetId<CageAsset>, u64)>);

/// Drops the binding of a rig whose handle was swapped for another file's (a costume change):
/// nothing of the old one applies. The mesh keeps its last shape until the new file binds.
fn drop_swapped(mut commands: Commands, rigs: Query<(Entity, &CageRig, Has<Bound>, &Applied)>) {
    for (entity, rig, bound, applied) in &rigs {
        if bound && applied.0.is_some_and(|(id, _)| id != rig.asset.id()) {
            commands.entity(entity).remove::<(Bound, RigBinding)>();
        }
    }
}

/// What a finished solve gives every rig of one asset version: rigs sharing a cage file share one
/// solve, one weight table and, if it failed, one error.
#[derive(Clone)]
struct Solved {
    version: u64,
    result: Result<Finished, Arc<CageRigError>>,
}

/// A finished binding as rigs take it.
#[derive(Clone)]
struct Finished {
    /// The mesh's weights.
    binding: Arc<Binding>,
    /// The sockets' frame points' weights.
    sockets: Arc<BoundSockets>,
    /// The per-frame check made for the mesh's binding.
    check: Arc<PoseCheck>,
    /// What made it.
    info: RigBinding,
}

/// What a background solve gives: the mesh's binding, the sockets', what the solve did (none for
/// baked weights), and the per-frame check made for the mesh's binding (which reads every
/// weight, so it is made off the main thread too).
type SolveOutput = (Binding, BoundSockets, Option<BindReport>, PoseCheck);

/// A background solve of one asset version, with the progress it reports.
struct Running {
    version: u64,
    task: Task<Result<SolveOutput, CageRigError>>,
    progress: Progress,
}

/// Solves per cage asset: at most one running (for the newest version seen), and the last result;
/// and the cancelled ones still finishing their current step.
#[derive(Resource, Default)]
pub(crate) struct Solves {
    running: HashMap<AssetId<CageAsset>, Running>,
    done: HashMap<AssetId<CageAsset>, Solved>,
    stopping: Vec<Running>,
}

impl Solves {
    /// Asks a solve to stop and keeps it until it has (to count how it ended).
    fn cancel(&mut self, running: Running, stats: &mut SolveStats) {
        running.progress.cancel();
        stats.cancelled += 1;
        self.stopping.push(running);
    }
}

/// What the solve stage has done since the app started, and what it holds now: for a game's
/// diagnostics, and for tests that a burst of edits or a level's unloading does not pile up
/// work or memory.
#[derive(Resource, Reflect, Debug, Clone, Default, PartialEq, Eq)]
#[reflect(Resource)]
pub struct SolveStats {
    /// Solves started (baked weights handed over count as solves).
    pub started: u64,
    /// Solves that ran to their end, applied or not (a cancelled solve that finished before it
    /// noticed counts here).
    pub completed: u64,
    /// Solves asked to stop: superseded by a newer version of their file, or their file unused.
    pub cancelled: u64,
    /// Solves running now (cancelled ones still stopping included).
    pub running: usize,
    /// Finished results kept now: one per cage asset in use.
    pub kept: usize,
}

/// A background solve of `asset` (or, for baked weights that match the file, a task that only
/// hands them over). The mesh and the sockets' frame points are bound together (one solve) and
/// split after.
fn spawn_solve(asset: &CageAsset, version: u64) -> Running {
    let (cage, settings) = (asset.cage.clone(), asset.settings);
    let (points, triangles) = (asset.bound_points(), asset.triangles.clone());
    let mesh_vertices = asset.positions.len();
    let (names, sockets) = asset
        .rigging
        .sockets
        .iter()
        .map(|(name, socket)| (name.clone(), *socket))
        .unzip();
    let (baked, file) = (asset.baked.clone(), asset.name.clone());
    let progress = Progress::new();
    let shared = progress.clone();
    let task = AsyncComputeTaskPool::get().spawn(async move {
        let (mut binding, report) = match baked {
            Some(binding) => (Arc::unwrap_or_clone(binding), None),
            None => bind_with_progress(&cage, &points, &settings, &shared)
                .map(|(binding, report)| (binding, Some(report)))
                .map_err(|source| CageRigError::Bind {
                    file: file.clone(),
                    source,
                })?,
        };
        let sockets = BoundSockets {
            names,
            sockets,
            binding: binding.split_off(mesh_vertices.min(binding.mesh_vertices())),
        };
        let check = PoseCheck::for_binding(&points[..mesh_vertices], &triangles, &binding)
            .map_err(|source| CageRigError::BindingMismatch { file, source })?;
        Ok((binding, sockets, report, check))
    });
    Running {
        version,
        task,
        progress,
    }
}

/// Marks rigs whose binding is older than their asset as solving, starts the asset's solve when
/// none is done or running for its current version, and shows the running solve's progress.
fn start_solves(
    mut rigs: Query<(&CageRig, &Applied, &mut RigStatus)>,
    assets: Res<Assets<CageAsset>>,
    versions: Res<CageVersions>,
    mut solves: ResMut<Solves>,
    mut stats: ResMut<SolveStats>,
) {
    for (rig, applied, mut status) in &mut rigs {
        let id = rig.asset.id();
        let version = versions.get(id);
        // Version 0: the asset arrived this frame and is counted the next (Bevy announces it
        // after the plugin's stages).
        if version == 0 || applied.0 == Some((id, version)) {
            continue;
        }
        // A character's entity is not bound: its parts are.
        let Some(asset) = assets.get(id).filter(|a| a.parts.is_none()) else {
            continue;
        };
        if !matches!(*status, RigStatus::Solving { .. }) {
            *status = RigStatus::Solving { progress: 0.0 };
        }
        let solved = solves.done.get(&id).is_some_and(|d| d.version == version);
        let running = solves.running.get(&id).map(|r| r.version);
        if !solved && running != Some(version) {
            // A running solve of an older version would be stale: it is asked to stop.
            stats.started += 1;
            if let Some(old) = solves.running.insert(id, spawn_solve(asset, version)) {
                solves.cancel(old, &mut stats);
            }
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

/// Forgets the results and cancels the solves of assets no longer in use (or of versions no
/// longer current), then polls the running solves: a finished one becomes the asset's result if
/// it is still current.
fn collect_solves(
    mut solves: ResMut<Solves>,
    mut stats: ResMut<SolveStats>,
    assets: Res<Assets<CageAsset>>,
    versions: Res<CageVersions>,
) {
    let solves = &mut *solves;
    // The label stage forgets the version of an asset that went unused or was removed.
    solves.done.retain(|id, _| versions.get(*id) != 0);
    let unwanted: Vec<_> = solves
        .running
        .iter()
        .filter(|(id, running)| versions.get(**id) != running.version)
        .map(|(id, _)| *id)
        .collect();
    for id in unwanted {
        if let Some(running) = solves.running.remove(&id) {
            solves.cancel(running, &mut stats);
        }
    }
    solves
        .stopping
        .retain_mut(|stopping| match check_ready(&mut stopping.task) {
            Some(Err(CageRigError::Bind {
                source: RigError::Solve(SolveError::Cancelled),
                ..
            })) => false,
            Some(_) => {
                stats.completed += 1;
                false
            }
            None => true,
        });
    let mut finished = Vec::new();
    for (id, running) in solves.running.iter_mut() {
        if let Some(result) = check_ready(&mut running.task) {
            stats.completed += 1;
            finished.push((*id, running.version, result));
        }
    }
    for (id, version, result) in finished {
        solves.running.remove(&id);
        let Some(asset) = assets.get(id).filter(|_| version == versions.get(id)) else {
            continue; // stale: a newer version is on its way
        };
        let result = result
            .map_err(Arc::new)
            .map(|(binding, sockets, report, check)| {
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
                Finished {
                    binding,
                    sockets: Arc::new(sockets),
                    check: Arc::new(check),
                    info,
                }
            });
        solves.done.insert(id, Solved { version, result });
    }
    let (running, kept) = (
        solves.running.len() + solves.stopping.len(),
        solves.done.len(),
    );
    if stats.running != running || stats.kept != kept {
        stats.running = running;
        stats.kept = kept;
    }
}

/// Gives each rig whose binding is out of date its asset's finished result.
fn apply_solves(
    mut commands: Commands,
    mut rigs: Query<(Entity, &CageRig, &Prepared, &mut Applied, &mut RigStatus)>,
    assets: Res<Assets<CageAsset>>,
    solves: Res<Solves>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
    mut problems: MessageWriter<CageProblem>,
    mut warnings: MessageWriter<RigWarning>,
    mut ready: MessageWriter<RigReady>,
) {
    for (entity, rig, prepared, mut applied, mut status) in &mut rigs {
        let id = rig.asset.id();
        let asset = assets.get(id).filter(|a| a.parts.is_none());
        let (Some(solved), Some(asset)) = (solves.done.get(&id), asset) else {
            continue;
        };
        if applied.0 == Some((id, solved.version)) {
            continue;
        }
        applied.0 = Some((id, solved.version));
        match &solved.result {
            Ok(finished) => {
                commands.entity(entity).insert((
                    finished.info.clone(),
                    Bound {
                        binding: finished.binding.clone(),
                        sockets: finished.sockets.clone(),
                        check: finished.check.clone(),
                    },
                ));
                for problem in &asset.warnings {
                    problems.write(CageProblem {
                        entity,
                        stage: ProblemStage::Bind,
                        kind: problem.clone(),
                    });
                }
                for (kind, message) in asset.warning_messages() {
                    warnings.write(RigWarning {
                        entity,
                        kind,
                        message,
                    });
                }
                // Every new binding is of a new file or version, whose mesh (triangles, UVs, even
                // the vertex count) may differ: the rig's own mesh is rebuilt from it.
                if let Some(handle) = &prepared.mesh {
                    meshes.insert(handle.id(), build_mesh(asset)).ok();
                }
                *status = match &prepared.refused {
                    Some(error) => RigStatus::Stale {
                        error: error.clone(),
                    },
                    None => RigStatus::Ready,
                };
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
