//! Gizmo drawing of rigs, in its own plugin behind the `debug` feature (the library needs no
//! renderer otherwise): the posed cage with its vertices, the mesh wireframe, and the containment
//! problems the validate stage reported, highlighted where they are.
//!
//! Put a [`CageDebug`] on a rig to draw it; its fields are the toggles. Everything is drawn in
//! the [`CageGizmos`] config group: turn all rigs' drawings off with its `GizmoConfig::enabled`,
//! set the line width there (pixels), and the colours and circle sizes (pixels too, whatever the
//! camera's zoom) in [`CageGizmos`] itself. The drawing runs in `PostUpdate` after
//! [`CageSystems::Validate`], so it shows this frame's pose and problems.

use bevy::gizmos::config::GizmoConfigGroup;
use bevy::prelude::*;
use harmonic_cage::Problem;

use crate::asset::CageAsset;
use crate::messages::{CageProblem, ProblemStage};
use crate::pose::PosedCage;
use crate::rig::{CageRig, RigBinding};
use crate::schedule::{self, CageSystems};

/// What to draw for one rig.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(RigProblems)]
pub struct CageDebug {
    /// The posed cage and its vertices.
    pub cage: bool,
    /// The mesh's edges.
    pub wireframe: bool,
    /// Problems of the current pose (and of the bind), in red.
    pub problems: bool,
    /// A cage vertex to ring (the editor's selection).
    pub selected: Option<usize>,
}

impl Default for CageDebug {
    fn default() -> Self {
        Self {
            cage: true,
            wireframe: false,
            problems: true,
            selected: None,
        }
    }
}

/// The problems last reported for a rig: at bind, and for its current pose.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct RigProblems {
    /// Found when the mesh was bound (cleared on a new binding).
    pub bind: Vec<Problem>,
    /// Found for the current pose (cleared when the pose changes).
    pub pose: Vec<Problem>,
    /// A carried part's cage vertices outside its parent's posed cage, for the current pose
    /// (each a `VertexOutside` naming a cage vertex; cleared when the pose changes).
    pub carried: Vec<Problem>,
}

/// The rig drawings' gizmo config group: colours, and circle sizes in pixels. (On/off for all
/// rigs and the line width are its `GizmoConfig`'s, through `GizmoConfigStore`.)
#[derive(Reflect, GizmoConfigGroup, Debug, Clone, PartialEq)]
#[reflect(Default)]
pub struct CageGizmos {
    /// The posed cage and its vertices.
    pub cage: Color,
    /// The mesh's edges.
    pub wireframe: Color,
    /// Problems (vertices outside, edges leaving, flipped triangles, tangled cage edges).
    pub problem: Color,
    /// The ring around the selected cage vertex.
    pub selected: Color,
    /// Radius of a cage vertex's circle, in pixels.
    pub vertex_radius: f32,
    /// Radius of the selected vertex's ring, in pixels.
    pub selected_radius: f32,
    /// Radius of the circle around a mesh vertex outside the cage, in pixels.
    pub problem_radius: f32,
}

impl Default for CageGizmos {
    fn default() -> Self {
        Self {
            cage: Color::srgb(0.95, 0.45, 0.1),
            wireframe: Color::srgba(0.1, 0.1, 0.15, 0.5),
            problem: Color::srgb(1.0, 0.0, 0.1),
            selected: Color::srgb(1.0, 0.9, 0.0),
            vertex_radius: 3.0,
            selected_radius: 8.0,
            problem_radius: 5.0,
        }
    }
}

/// Draws rigs that carry a [`CageDebug`].
pub struct CageDebugPlugin;

impl Plugin for CageDebugPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_type::<CageDebug>()
            .register_type::<RigProblems>()
            .register_type::<CageGizmos>()
            .init_gizmo_group::<CageGizmos>()
            .add_systems(
                PostUpdate,
                (collect_problems, draw_rigs)
                    .chain()
                    .after(CageSystems::Validate),
            );
    }
}

fn collect_problems(
    mut messages: MessageReader<CageProblem>,
    mut rigs: Query<(Ref<PosedCage>, Option<Ref<RigBinding>>, &mut RigProblems)>,
) {
    for (pose, binding, mut problems) in &mut rigs {
        let rebound = binding.is_some_and(|b| b.is_changed());
        // A new pose, or a new binding of the same pose, is validated afresh.
        if (pose.is_changed() || rebound) && !problems.pose.is_empty() {
            problems.pose.clear();
        }
        if pose.is_changed() && !problems.carried.is_empty() {
            problems.carried.clear();
        }
        if rebound && !problems.bind.is_empty() {
            problems.bind.clear();
        }
    }
    for message in messages.read() {
        if let Ok((_, _, mut problems)) = rigs.get_mut(message.entity) {
            match message.stage {
                ProblemStage::Bind => problems.bind.push(message.kind.clone()),
                ProblemStage::Pose => problems.pose.push(message.kind.clone()),
                ProblemStage::Carried => problems.carried.push(message.kind.clone()),
            }
        }
    }
}

/// World units per pixel at the first active camera (1 without one): what turns the sizes in
/// pixels into the world sizes gizmos are drawn in.
fn world_per_pixel(cameras: &Query<(&Camera, &GlobalTransform)>) -> f32 {
    cameras
        .iter()
        .filter(|(camera, _)| camera.is_active)
        .find_map(|(camera, at)| {
            let a = camera.viewport_to_world_2d(at, Vec2::ZERO).ok()?;
            let b = camera.viewport_to_world_2d(at, Vec2::X).ok()?;
            Some(a.distance(b)).filter(|d| d.is_finite() && *d > 0.0)
        })
        .unwrap_or(1.0)
}

fn draw_rigs(
    rigs: Query<(
        &CageRig,
        &CageDebug,
        &PosedCage,
        &RigProblems,
        &GlobalTransform,
        Option<&Mesh2d>,
    )>,
    assets: Res<Assets<CageAsset>>,
    meshes: Res<Assets<Mesh>>,
    cameras: Query<(&Camera, &GlobalTransform)>,
    mut gizmos: Gizmos<CageGizmos>,
) {
    if !gizmos.config.enabled {
        return;
    }
    let style = gizmos.config_ext.clone();
    let pixel = world_per_pixel(&cameras);
    let (cage, wire, flagged, selected) =
        (style.cage, style.wireframe, style.problem, style.selected);
    for (rig, debug, pose, problems, transform, mesh) in &rigs {
        let world = |p: Vec2| transform.transform_point(p.extend(0.0)).truncate();
        let n = pose.0.len();
        if debug.cage && n > 1 {
            gizmos.linestrip_2d(pose.0.iter().chain(pose.0.first()).map(|p| world(*p)), cage);
            for p in &pose.0 {
                gizmos.circle_2d(world(*p), style.vertex_radius * pixel, cage);
            }
        }
        if let Some(v) = debug.selected.filter(|v| *v < n) {
            gizmos.circle_2d(world(pose.0[v]), style.selected_radius * pixel, selected);
        }
        // A carried part's cage vertices that left its parent's cage.
        if debug.problems {
            for problem in &problems.carried {
                if let Problem::VertexOutside { vertex, .. } = problem
                    && let Some(p) = pose.0.get(*vertex as usize)
                {
                    gizmos.circle_2d(world(*p), style.problem_radius * pixel, flagged);
                }
            }
        }
        let positions = mesh
            .and_then(|m| meshes.get(&m.0))
            .and_then(|m| m.attribute(Mesh::ATTRIBUTE_POSITION))
            .and_then(|a| a.as_float3())
            .map(|p| {
                p.iter()
                    .map(|q| world(Vec2::new(q[0], q[1])))
                    .collect::<Vec<_>>()
            });
        let (Some(positions), Some(asset)) = (positions, assets.get(&rig.asset)) else {
            continue;
        };
        let at = |v: u32| positions.get(v as usize).copied();
        if debug.wireframe {
            for [a, b] in harmonic_cage::mesh_edges(&asset.triangles) {
                if let (Some(a), Some(b)) = (at(a), at(b)) {
                    gizmos.line_2d(a, b, wire);
                }
            }
        }
        if !debug.problems {
            continue;
        }
        for problem in problems.bind.iter().chain(&problems.pose) {
            match problem {
                Problem::VertexOutside { vertex, .. } => {
                    if let Some(p) = at(*vertex) {
                        gizmos.circle_2d(p, style.problem_radius * pixel, flagged);
                    }
                }
                Problem::EdgeCrossesCage { edge, .. } => {
                    if let (Some(a), Some(b)) = (at(edge[0]), at(edge[1])) {
                        gizmos.line_2d(a, b, flagged);
                    }
                }
                Problem::FlippedTriangle { triangle } => {
                    if let Some(t) = asset.triangles.get(*triangle as usize)
                        && let (Some(a), Some(b), Some(c)) = (at(t[0]), at(t[1]), at(t[2]))
                    {
                        gizmos.linestrip_2d([a, b, c, a], flagged);
                    }
                }
                Problem::CageSelfIntersection { first, second } => {
                    for &e in [first, second] {
                        if e < n {
                            gizmos.line_2d(world(pose.0[e]), world(pose.0[(e + 1) % n]), flagged);
                        }
                    }
                }
                // A degenerate cage or a bad triangle has no place to mark.
                _ => {}
            }
        }
    }
}
