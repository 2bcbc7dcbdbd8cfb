//! The plugin as a group of stages: each stage a plugin of `HarmonicCagePlugins` that can be left
//! out while the others run; and animation targets per rig, so one `AnimationPlayer` can drive
//! several rigs' poses with one clip.

use crate::clips::clips_file;
use crate::common;

use std::time::Duration;

use bevy::animation::AnimatedBy;
use bevy::app::PluginGroup;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{
    CagePoseCurve, CageValidatePlugin, ProblemStage, cage_pose_target, cage_pose_target_named,
};
use common::*;

/// An app like `common::app` whose plugin group leaves out `P`.
fn app_without<P: Plugin>(dir: &std::path::Path) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins.build().disable::<P>(),
    ));
    app
}

/// A pose of the example character that folds its cage: one vertex dragged across the body.
fn folded(app: &App, rig: Entity) -> Vec<Vec2> {
    let mut pose = app.world().get::<CagePose>(rig).unwrap().0.clone();
    let far = pose[0] + (pose[pose.len() / 2] - pose[0]) * 3.0;
    pose[0] = far;
    pose
}

#[test]
fn the_validate_stage_can_be_left_out_and_the_others_run() {
    for validating in [true, false] {
        let mut app = if validating {
            app(assets())
        } else {
            app_without::<CageValidatePlugin>(assets())
        };
        collect::<CageProblem>(&mut app);
        let (_, rig) = spawn_character(&mut app, SpringsOff);
        wait_ready(&mut app, rig);
        let rest = mesh_positions(&mut app, rig);
        let pose = folded(&app, rig);
        app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose;
        app.update();
        assert_ne!(mesh_positions(&mut app, rig), rest, "deformed either way");
        let pose_problems = seen::<CageProblem>(&app)
            .iter()
            .filter(|p| p.stage == ProblemStage::Pose)
            .count();
        assert_eq!(pose_problems > 0, validating, "validating: {validating}");
    }
}

#[test]
fn one_player_drives_several_rigs_through_their_own_targets() {
    let (_dir, mut app, handle, first) = ready_rig("targets", &clips_file(), |app| {
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            0.05,
        )));
    });
    let asset = asset(&app, &handle);
    let second = app.world_mut().spawn(CageRig::new(handle.clone())).id();
    wait_ready(&mut app, second);
    // One clip with a curve per rig: the first leans, the second sways.
    let mut clip = AnimationClip::default();
    let (a, b) = (
        cage_pose_target_named("first"),
        cage_pose_target_named("second"),
    );
    assert_ne!(a, b);
    assert_ne!(a, cage_pose_target());
    CagePoseCurve::new(asset.clips["lean"].clone()).add_to(&mut clip, a);
    CagePoseCurve::new(asset.clips["sway"].clone()).add_to(&mut clip, b);
    let clip = app
        .world_mut()
        .resource_mut::<Assets<AnimationClip>>()
        .add(clip);
    let (graph, node) = AnimationGraph::from_clip(clip);
    let graph = app
        .world_mut()
        .resource_mut::<Assets<AnimationGraph>>()
        .add(graph);
    let mut player = AnimationPlayer::default();
    player.play(node).repeat();
    let player = app
        .world_mut()
        .spawn((player, AnimationGraphHandle(graph)))
        .id();
    for (rig, target) in [(first, a), (second, b)] {
        app.world_mut()
            .entity_mut(rig)
            .insert((target, AnimatedBy(player)));
    }
    let sample = |clip: &str, t: f32| {
        let mut pose = Vec::new();
        asset.clips[clip].sample(t, &mut pose);
        pose
    };
    let mut checked = 0;
    for _ in 0..20 {
        app.update();
        let t = app
            .world()
            .get::<AnimationPlayer>(player)
            .unwrap()
            .animation(node)
            .map(|a| a.seek_time());
        let Some(t) = t else { continue };
        let got = |rig| app.world().get::<CagePose>(rig).unwrap().0.clone();
        let close = |a: &[Vec2], b: &[Vec2]| a.iter().zip(b).all(|(p, q)| p.distance(*q) < 1e-5);
        // Bevy prepares a new graph in the frame after its asset message: the first frame of
        // play still shows the rest.
        if t > 0.06 {
            assert!(
                close(&got(first), &sample("lean", t)),
                "t {t}: the first leans"
            );
            assert!(
                close(&got(second), &sample("sway", t)),
                "t {t}: the second sways"
            );
            checked += 1;
        }
    }
    assert!(checked > 10);
}
