//! The rig plugin: the four system sets (label, solve, deform, validate) and their systems.

use std::collections::HashMap;
use std::sync::Arc;

use bevy::asset::{AssetEvent, AssetEventSystems, LoadState, RenderAssetUsages};
use bevy::camera::visibility::VisibilitySystems;
use bevy::mesh::{Indices, Mesh2d, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use bevy::tasks::{AsyncComputeTaskPool, Task, futures::check_ready};
use harmonic_cage::{
    BindReport, Binding, Clearance, PoseCheck, Progress, RigError, bind_with_progress,
};

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig, Deformed, RigBinding, RigState, RigStatus};
use crate::messages::{CageProblem, ProblemKind, ProblemStage, RigFailed};

/// The plugin's stages, in `PostUpdate`, in this order, all before Bevy announces the frame's
/// changed assets (`AssetEventSystems`) and so before it computes 2D bounds
/// (`VisibilitySystems::CalculateBounds`): the renderer and culling see a deformed mesh the frame
/// its pose is set. (A hot-reloaded cage file is noticed the frame after Bevy replaces it, when
/// its message has been sent; the rig keeps its last good binding meanwhile.)
///
/// 1. [`CageSystems::Label`]: notices new rigs and new or changed cage assets, gives each rig its
///    own mesh and a rest [`CagePose`], and starts what must be (re)solved.
/// 2. [`CageSystems::Solve`]: polls the background solves (one per cage asset version, shared by
///    every rig of that asset); a finished one replaces the rigs' binding if it is for the asset's
///    current version (stale results are dropped).
/// 3. [`CageSystems::Deform`]: writes the rig's mesh positions, only when its pose or its binding
///    changed.
/// 4. [`CageSystems::Validate`]: checks posed rigs and sends [`CageProblem`] messages (skipping,
///    with a proof, the poses a rig's last clean check vouches for).
///
/// Game code that writes [`CagePose`] should run before `PostUpdate` (in `Update`, say) to be
/// seen the same frame.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CageSystems {
    /// Prepare rigs and start solves.
    Label,
    /// Collect finished solves.
    Solve,
    /// Deform meshes.
    Deform,
    /// Containment checks.
    Validate,
}

/// Plugin-wide settings.
#[derive(Resource, Reflect, Debug, Clone, PartialEq)]
#[reflect(Resource)]
pub struct CageSettings {
    /// Check every posed frame for flipped triangles, mesh edges leaving the cage and a tangled
    /// cage (the [`CageSystems::Validate`] stage). On by default. Poses close to the last one
    /// checked clean are proved clean from the weights rather than checked in full, so the stage
    /// costs about a pass over the cage per rig on most frames of a smooth animation; a game can
    /// still turn it off and keep the bind-time checks.
    pub validate_poses: bool,
}

impl Default for CageSettings {
    fn default() -> Self {
        Self {
            validate_poses: true,
        }
    }
}

/// Versions of each cage asset: bumped whenever it is (re)loaded, so rigs know when to re-solve.
#[derive(Resource, Default)]
struct CageVersions(HashMap<AssetId<CageAsset>, u64>);

/// What a finished solve gives every rig of one asset version: rigs sharing a cage file share one
/// solve and one weight table.
#[derive(Clone)]
struct Solved {
    version: u64,
    result: Result<(Arc<Binding>, Arc<PoseCheck>, RigBinding), String>,
}

/// A background solve of one asset version, with the progress it reports. Its result is the
/// binding, what the solve did (none for baked weights), and the per-frame check made for that
/// binding (which reads every weight, so it is made off the main thread too).
struct Running {
    version: u64,
    task: Task<Result<(Binding, Option<BindReport>, PoseCheck), String>>,
    progress: Progress,
}

/// Solves per cage asset: at most one running (for the newest version seen), and the last result.
#[derive(Resource, Default)]
struct Solves {
    running: HashMap<AssetId<CageAsset>, Running>,
    done: HashMap<AssetId<CageAsset>, Solved>,
}

/// Registers the rig components, messages and the four system sets.
pub struct CageRigPlugin;

impl Plugin for CageRigPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<CageRig>()
            .register_type::<CagePose>()
            .register_type::<RigStatus>()
            .register_type::<RigBinding>()
            .register_type::<CageProblem>()
            .register_type::<RigFailed>()
            .add_message::<CageProblem>()
            .add_message::<RigFailed>()
            .register_type::<CageSettings>()
            .init_resource::<CageSettings>()
            .init_resource::<CageVersions>()
            .init_resource::<Solves>()
            .configure_sets(
                PostUpdate,
                (
                    CageSystems::Label,
                    CageSystems::Solve,
                    CageSystems::Deform,
                    CageSystems::Validate,
                )
                    .chain()
                    // Bevy announces changed assets in `AssetEventSystems`, and the renderer and
                    // the 2D bounds learn of changed meshes from those messages: deforming before
                    // it gets a pose on screen (and into culling) the frame it is set.
                    .before(AssetEventSystems)
                    .before(VisibilitySystems::CalculateBounds),
            )
            .add_systems(
                PostUpdate,
                (
                    (track_versions, prepare_rigs)
                        .chain()
                        .in_set(CageSystems::Label),
                    (collect_solves, apply_solves)
                        .chain()
                        .in_set(CageSystems::Solve),
                    deform_rigs.in_set(CageSystems::Deform),
                    validate_rigs
                        .run_if(|settings: Res<CageSettings>| settings.validate_poses)
                        .in_set(CageSystems::Validate),
                ),
            );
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
fn build_mesh(asset: &CageAsset) -> Mesh {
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

fn prepare_rigs(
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
    versions: Res<CageVersions>,
    mut solves: ResMut<Solves>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
) {
    for (entity, rig, mut state, mut status, mut pose) in &mut rigs {
        let id = rig.asset.id();
        let version = versions.0.get(&id).copied().unwrap_or(0);
        let Some(asset) = assets.get(id) else {
            if let Some(LoadState::Failed(error)) = server.get_load_state(id) {
                let error = error.to_string();
                if !matches!(&*status, RigStatus::Failed { error: e } if *e == error) {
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
                let error = format!(
                    "pose has {} vertices but the cage has {}: the rest pose is used instead",
                    pose.0.len(),
                    asset.cage.len()
                );
                warn!("cage rig {entity}: {error}");
                failed.write(RigFailed { entity, error });
            }
            pose.0 = asset.rest_pose();
        }
        state.cage_vertices = Some(asset.cage.len());
        let solved = solves.done.get(&id).is_some_and(|d| d.version == version);
        let running = solves.running.get(&id).map(|r| r.version);
        if version != state.generation {
            if !matches!(*status, RigStatus::Solving { .. }) {
                *status = RigStatus::Solving { progress: 0.0 };
            }
            if !solved && running != Some(version) {
                let (cage, settings) = (asset.cage.clone(), asset.settings);
                let (rest, triangles) = (asset.rest_mesh(), asset.triangles.clone());
                let baked = asset.baked.clone();
                let progress = Progress::new();
                let shared = progress.clone();
                // Baked weights that match the file skip the solve; the task only hands them over.
                let task = AsyncComputeTaskPool::get().spawn(async move {
                    let (binding, report) = match baked {
                        Some(binding) => (Arc::unwrap_or_clone(binding), None),
                        None => bind_with_progress(&cage, &rest, &settings, &shared)
                            .map(|(binding, report)| (binding, Some(report)))
                            .map_err(|e: RigError| e.to_string())?,
                    };
                    let check = PoseCheck::for_binding(&rest, &triangles, &binding)
                        .map_err(|e| e.to_string())?;
                    Ok((binding, report, check))
                });
                // Replacing a running task drops it: its result would be stale.
                solves.running.insert(
                    id,
                    Running {
                        version,
                        task,
                        progress,
                    },
                );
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
}

/// Polls running solves; a finished one becomes the asset's result if it is still current.
fn collect_solves(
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
        let current = versions.0.get(&id).copied().unwrap_or(0);
        let Some(asset) = assets.get(id).filter(|_| version == current) else {
            continue; // stale: a newer version is on its way
        };
        let result =
            result
                .map_err(|e| format!("{}: {e}", asset.name))
                .map(|(binding, report, check)| {
                    let binding = Arc::new(binding);
                    let solve = report.as_ref().and_then(|r| r.solve.as_ref());
                    let info = RigBinding {
                        binding: Some(binding.clone()),
                        method: format!("{:?}", asset.settings.method),
                        baked: report.is_none(),
                        solver: solve.map_or_else(String::new, |s| s.solver.to_string()),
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
fn apply_solves(
    mut commands: Commands,
    mut rigs: Query<(Entity, &CageRig, &mut RigState, &mut RigStatus)>,
    assets: Res<Assets<CageAsset>>,
    solves: Res<Solves>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut failed: MessageWriter<RigFailed>,
    mut problems: MessageWriter<CageProblem>,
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
                        kind: ProblemKind::from(problem),
                    });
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

fn deform_rigs(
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
            return;
        }
        state.dirty = false;
        let mut posed = std::mem::take(&mut state.posed);
        posed.resize(binding.mesh_vertices(), Vec2::ZERO);
        state.deformed = match binding.deform_into(&pose.0, &mut posed) {
            Ok(()) => Deformed::Written,
            Err(error) => {
                // No positions for this pose: the validate stage must not check stale ones.
                posed.clear();
                Deformed::Failed(error.to_string())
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
                failed.write(RigFailed { entity, error });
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

fn validate_rigs(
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
        for problem in std::mem::take(&mut state.found) {
            problems.write(CageProblem {
                entity,
                stage: ProblemStage::Pose,
                kind: ProblemKind::from(&problem),
            });
        }
    }
}
