//! Gizmo drawing of rigs, in its own plugin behind the `debug` feature (the library needs no
//! renderer otherwise): the posed cage with its vertices, the mesh wireframe, and the containment
//! problems the validate stage reported, highlighted where they are.
//!
//! Put a [`CageDebug`] on a rig to draw it; its fields are the toggles. The drawing runs in
//! `PostUpdate` after [`CageSystems::Validate`], so it shows this frame's pose and problems.

use bevy::prelude::*;
use harmonic_cage::Problem;

use crate::asset::CageAsset;
use crate::components::{CagePose, CageRig, RigBinding};
use crate::messages::{CageProblem, ProblemStage};
use crate::rig::CageSystems;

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
}

/// Draws rigs that carry a [`CageDebug`].
pub struct CageDebugPlugin;

impl Plugin for CageDebugPlugin {
    fn build(&self, app: &mut App) {
        app.register_type::<CageDebug>()
            .register_type::<RigProblems>()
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
    mut rigs: Query<(Ref<CagePose>, Option<Ref<RigBinding>>, &mut RigProblems)>,
) {
    for (pose, binding, mut problems) in &mut rigs {
        let rebound = binding.is_some_and(|b| b.is_changed());
        // A new pose, or a new binding of the same pose, is validated afresh.
        if (pose.is_changed() || rebound) && !problems.pose.is_empty() {
            problems.pose.clear();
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
            }
        }
    }
}

const CAGE: Color = Color::srgb(0.95, 0.45, 0.1);
const WIRE: Color = Color::srgba(0.1, 0.1, 0.15, 0.5);
const PROBLEM: Color = Color::srgb(1.0, 0.0, 0.1);
const SELECTED: Color = Color::srgb(1.0, 0.9, 0.0);

fn draw_rigs(
    rigs: Query<(
        &CageRig,
        &CageDebug,
        &CagePose,
        &RigProblems,
        &GlobalTransform,
        Option<&Mesh2d>,
    )>,
    assets: Res<Assets<CageAsset>>,
    meshes: Res<Assets<Mesh>>,
    mut gizmos: Gizmos,
) {
    for (rig, debug, pose, problems, transform, mesh) in &rigs {
        let world = |p: Vec2| transform.transform_point(p.extend(0.0)).truncate();
        let n = pose.0.len();
        if debug.cage && n > 1 {
            gizmos.linestrip_2d(pose.0.iter().chain(pose.0.first()).map(|p| world(*p)), CAGE);
            for p in &pose.0 {
                gizmos.circle_2d(world(*p), 3.0, CAGE);
            }
        }
        if let Some(v) = debug.selected.filter(|v| *v < n) {
            gizmos.circle_2d(world(pose.0[v]), 8.0, SELECTED);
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
                    gizmos.line_2d(a, b, WIRE);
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
                        gizmos.circle_2d(p, 5.0, PROBLEM);
                    }
                }
                Problem::EdgeCrossesCage { edge, .. } => {
                    if let (Some(a), Some(b)) = (at(edge[0]), at(edge[1])) {
                        gizmos.line_2d(a, b, PROBLEM);
                    }
                }
                Problem::FlippedTriangle { triangle } => {
                    if let Some(t) = asset.triangles.get(*triangle as usize)
                        && let (Some(a), Some(b), Some(c)) = (at(t[0]), at(t[1]), at(t[2]))
                    {
                        gizmos.linestrip_2d([a, b, c, a], PROBLEM);
                    }
                }
                Problem::CageSelfIntersection { first, second } => {
                    for &e in [first, second] {
                        if e < n {
                            gizmos.line_2d(world(pose.0[e]), world(pose.0[(e + 1) % n]), PROBLEM);
                        }
                    }
                }
                // A degenerate cage or a bad triangle has no place to mark.
                _ => {}
            }
        }
    }
}
