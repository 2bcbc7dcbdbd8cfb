//! The file's springs: the example character's ponytail trails the rig's motion, the same frames
//! give the same poses, it settles when the rig stops, and 30 to 240 frames a second give the
//! same motion.

use crate::common;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::prelude::*;
use common::*;

/// How far the ponytail's tip is from where the pose (the rest) puts it, for each frame of a run
/// at `hz` frames a second: the rig swings left and right for `moving` seconds, then stands still
/// until `total`. Also every frame's pose. `held`: the rig keeps its `SpringsOff` throughout.
fn run_with(hz: f32, moving: f32, total: f32, held: bool) -> (Vec<(f32, f32)>, Vec<Vec<Vec2>>) {
    // Held still while it solves (however many frames that takes), so that the springs start
    // on the run's first frame, when the frames' time is the run's own.
    let (mut app, handle, rig) = ready_character(SpringsOff, |_| {});
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
        1.0 / hz,
    )));
    if !held {
        app.world_mut().entity_mut(rig).remove::<SpringsOff>();
    }
    let asset = asset(&app, &handle);
    let tip = asset.rigging.groups["ponytail"].clone();
    assert!(asset.rigging.springs.contains_key("ponytail"));
    let rest = asset.rest_pose();
    let (mut offsets, mut poses) = (Vec::new(), Vec::new());
    let frames = (total * hz).round() as usize;
    for frame in 0..frames {
        let t = frame as f32 / hz;
        let x = if t < moving {
            40.0 * (std::f32::consts::TAU * 0.8 * t).sin()
        } else {
            0.0
        };
        app.world_mut()
            .get_mut::<Transform>(rig)
            .unwrap()
            .translation
            .x = x;
        app.update();
        let pose = app.world().get::<ConstrainedPose>(rig).unwrap().0.clone();
        let offset = tip
            .iter()
            .map(|&v| pose[v].distance(rest[v]))
            .fold(0.0, f32::max);
        offsets.push((t, offset));
        poses.push(pose);
    }
    (offsets, poses)
}

fn run(hz: f32, moving: f32, total: f32) -> (Vec<(f32, f32)>, Vec<Vec<Vec2>>) {
    run_with(hz, moving, total, false)
}

#[test]
fn springs_off_holds_the_ponytail_on_the_pose_and_letting_go_swings_it() {
    let (held, _) = run_with(60.0, 1.0, 1.5, true);
    assert!(held.iter().all(|(_, o)| *o == 0.0), "{held:?}");
    let (free, _) = run_with(60.0, 1.0, 1.5, false);
    assert!(free.iter().any(|(_, o)| *o > 1.0));
}

#[test]
fn the_same_frames_give_the_same_poses() {
    let (_, a) = run(60.0, 1.0, 1.5);
    let (_, b) = run(60.0, 1.0, 1.5);
    assert_eq!(a, b);
}

#[test]
fn the_ponytail_trails_the_motion_then_settles_at_every_frame_rate() {
    let (moving, total) = (1.25, 6.0);
    let (reference, _) = run(240.0, moving, total);
    let swing = reference.iter().map(|(_, o)| *o).fold(0.0, f32::max);
    assert!(swing > 1.0, "the tip trails the motion: {swing}");
    for hz in [30.0, 60.0, 120.0, 240.0] {
        let (offsets, poses) = run(hz, moving, total);
        let largest = offsets.iter().map(|(_, o)| *o).fold(0.0, f32::max);
        // Stable: it swings about as far as at 240 Hz, never more than the motion's amplitude.
        assert!(largest < 40.0, "{hz} Hz: {largest}");
        assert!(
            (largest - swing).abs() < 0.15 * swing,
            "{hz} Hz: {largest} against {swing}"
        );
        // The same motion: at each time both runs have a frame, the offsets agree.
        for (t, o) in &offsets {
            if let Some((_, r)) = reference.iter().find(|(rt, _)| (rt - t).abs() < 1e-4) {
                assert!(
                    (o - r).abs() < 0.1 * swing,
                    "{hz} Hz at {t} s: {o} against {r} at 240 Hz"
                );
            }
        }
        // Settled: the last second still, the tip back where the pose puts it.
        let settled = offsets
            .iter()
            .filter(|(t, _)| *t > total - 1.0)
            .map(|(_, o)| *o)
            .fold(0.0, f32::max);
        assert!(
            settled < 1e-2,
            "{hz} Hz: still {settled} off after the rig stopped"
        );
        assert!(poses.iter().flatten().all(|p| p.is_finite()));
    }
}
