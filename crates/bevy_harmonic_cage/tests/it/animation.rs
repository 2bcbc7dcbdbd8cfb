//! Clips as Bevy animation: each clip of a file is an `AnimationClip` sub-asset over the rig's
//! pose and the file's graph holds them all, so `AnimationPlayer` blends, layers and fires events
//! on cage poses as it does on transforms.

use crate::clips::clips_file;
use crate::common;

use std::time::Duration;

use bevy::animation::AnimationEvent;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::cage_pose_target;
use bevy_harmonic_cage::prelude::*;
use common::*;

/// A solved rig of the two-clip file with an `AnimationPlayer` and the file's graph, frames of
/// `frame` seconds.
fn animated(name: &str, frame: f32) -> (AssetDir, App, CageAsset, Entity) {
    let (dir, mut app, handle, rig) = ready_rig(name, &clips_file(), |app| {
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            frame,
        )));
    });
    let asset = asset(&app, &handle);
    let graph = asset
        .animation_graph
        .clone()
        .expect("a loaded file has its graph");
    app.world_mut()
        .entity_mut(rig)
        .insert((AnimationPlayer::default(), AnimationGraphHandle(graph)));
    app.update();
    (dir, app, asset, rig)
}

fn sample(asset: &CageAsset, clip: &str, t: f32) -> Vec<Vec2> {
    let mut pose = Vec::new();
    asset.clips[clip].sample(t, &mut pose);
    pose
}

#[test]
fn each_clip_is_a_labelled_animation_clip_and_the_graph_holds_them_all() {
    let (_dir, app, asset, _) = animated("sub-assets", 0.1);
    let server = app.world().resource::<AssetServer>();
    assert_eq!(
        asset.animation_clips.keys().collect::<Vec<_>>(),
        ["lean", "sway"]
    );
    let clips = app.world().resource::<Assets<AnimationClip>>();
    for (name, handle) in &asset.animation_clips {
        let labelled: Handle<AnimationClip> = server.load(format!("u.cage.ron#Clip/{name}"));
        assert_eq!(labelled.id(), handle.id(), "`#Clip/{name}` is the clip");
        let clip = clips.get(handle).unwrap();
        assert!((clip.duration() - asset.clips[name].duration()).abs() < 1e-6);
        assert!(clip.curves_for_target(cage_pose_target()).is_some());
    }
    let graph: Handle<AnimationGraph> = server.load("u.cage.ron#Graph");
    assert_eq!(
        Some(graph.id()),
        asset.animation_graph.as_ref().map(|g| g.id())
    );
    let graphs = app.world().resource::<Assets<AnimationGraph>>();
    let graph = graphs.get(&graph).unwrap();
    for (name, node) in &asset.clip_nodes {
        let clip = match &graph.get(*node).unwrap().node_type {
            bevy::animation::graph::AnimationNodeType::Clip(clip) => clip.id(),
            other => panic!("`{name}` is a clip node, not {other:?}"),
        };
        assert_eq!(clip, asset.animation_clips[name].id());
    }
}

#[test]
fn a_graph_blend_of_two_clips_is_the_linear_blend_of_their_poses() {
    // Both clips held at times, at weights swept over a grid (including weights that do not sum
    // to one: Bevy normalises them).
    let (_dir, mut app, asset, rig) = animated("blend", 0.1);
    let (sway, lean) = (asset.clip_nodes["sway"], asset.clip_nodes["lean"]);
    let mut checked = 0;
    for (i, (ws, wl)) in [
        (1.0, 0.0),
        (0.75, 0.25),
        (0.5, 0.5),
        (0.1, 0.9),
        (0.3, 0.9),
        (2.0, 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        for k in 0..5 {
            let (ts, tl) = (0.13 * k as f32 + 0.05 * i as f32, 0.37 * k as f32);
            {
                let mut player = app.world_mut().get_mut::<AnimationPlayer>(rig).unwrap();
                player.stop_all();
                for (node, t, w) in [(sway, ts, ws), (lean, tl, wl)] {
                    if w > 0.0 {
                        player.play(node).pause().set_weight(w).seek_to(t);
                    }
                }
            }
            app.update();
            let f = wl / (ws + wl);
            let (a, b) = (sample(&asset, "sway", ts), sample(&asset, "lean", tl));
            let got = pose(&app, rig);
            for (v, ((p, q), g)) in a.iter().zip(&b).zip(&got).enumerate() {
                let expected = p.lerp(*q, f);
                assert!(
                    g.distance(expected) < 1e-5,
                    "weights {ws}/{wl}, times {ts}/{tl}, vertex {v}: {g} against {expected}"
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 30);
}

#[derive(AnimationEvent, Clone)]
struct Step;

#[derive(Resource, Default)]
struct Steps(Vec<f32>);

#[test]
fn an_event_at_a_clip_time_fires_once_per_loop() {
    // Frame lengths that land before, on either side of and far past the event's time.
    for frame in [1.0 / 60.0, 0.07, 0.13, 0.31] {
        let (_dir, mut app, asset, rig) = animated("events", frame);
        let clip = asset.animation_clips["sway"].clone();
        app.world_mut()
            .resource_mut::<Assets<AnimationClip>>()
            .get_mut(&clip)
            .unwrap()
            .add_event(0.255, Step);
        app.init_resource::<Steps>();
        app.add_observer(|_: On<Step>, time: Res<Time>, mut steps: ResMut<Steps>| {
            steps.0.push(time.elapsed_secs());
        });
        let started = app.world().resource::<Time>().elapsed_secs();
        app.world_mut()
            .get_mut::<AnimationPlayer>(rig)
            .unwrap()
            .play(asset.clip_nodes["sway"])
            .repeat();
        let frames = (6.1 / frame) as usize;
        for _ in 0..frames {
            app.update();
        }
        let played = app.world().resource::<Time>().elapsed_secs() - started;
        // The one-second loop passes 0.255 once per loop: in the first frame after each crossing.
        let loops = ((played - 0.255) / 1.0).floor() as usize + 1;
        let steps = &app.world().resource::<Steps>().0;
        assert_eq!(
            steps.len(),
            loops,
            "frames of {frame} s over {played} s: fired at {steps:?}"
        );
        for pair in steps.windows(2) {
            assert!(
                (pair[1] - pair[0] - 1.0).abs() <= frame + 1e-3,
                "once a loop: {steps:?}"
            );
        }
    }
}
