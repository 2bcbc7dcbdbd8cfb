//! Clip playback: speed, looping or holding at the end, crossfades; the pose is a pure function of
//! the player's clips and times.

use crate::common;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::harmonic_cage;
use bevy_harmonic_cage::prelude::*;
use common::*;

/// The U cage with two clips: "sway" (looping, one second: the left leg's top moves left and
/// back) and "lean" (not looping, two seconds: the right leg's top moves right and stays).
pub(crate) fn clips_file() -> String {
    let cage = |left: f32, right: f32| {
        format!(
            "[(0.0, 0.0), (2.4, 0.0), ({}, 8.0), ({}, 8.0), (1.4, 1.0), (1.0, 1.0), ({}, 8.0), ({}, 8.0)]",
            2.4 + right,
            1.4 + right,
            1.0 + left,
            left
        )
    };
    format!(
        r#"(
    cage: {rest},
    mesh: (
        positions: [(0.2, 0.2), (0.8, 0.2), (0.2, 4.0), (0.8, 4.0), (0.2, 7.5), (0.8, 7.5)],
        triangles: [(0, 1, 3), (0, 3, 2), (2, 3, 5), (2, 5, 4)],
    ),
    solver: (method: Harmonic, cells: 32, tolerance: 1e-10),
    clips: {{
        "sway": (looping: true, keys: [
            (time: 0.0, pose: {rest}), (time: 0.5, pose: {swayed}), (time: 1.0, pose: {rest}),
        ]),
        "lean": (looping: false, keys: [(time: 0.0, pose: {rest}), (time: 2.0, pose: {leaned})]),
    }},
)"#,
        rest = cage(0.0, 0.0),
        swayed = cage(-0.5, 0.0),
        leaned = cage(0.0, 0.4),
    )
}

/// A solved rig of [`clips_file`] playing `player`, in an app whose frames last 0.1 s.
fn playing(name: &str, player: ClipPlayer) -> (AssetDir, App, Handle<CageAsset>, Entity) {
    let (dir, mut app, handle, rig) = ready_rig(name, &clips_file(), |app| {
        app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
            100,
        )));
    });
    app.world_mut().entity_mut(rig).insert(player);
    app.update();
    (dir, app, handle, rig)
}

fn sample(app: &App, handle: &Handle<CageAsset>, clip: &str, time: f32) -> Vec<Vec2> {
    let asset = asset(app, handle);
    let mut pose = Vec::new();
    asset.clips[clip].sample(time, &mut pose);
    pose
}

fn player(app: &App, rig: Entity) -> ClipPlayer {
    app.world().get::<ClipPlayer>(rig).unwrap().clone()
}

#[test]
fn speed_scales_time_and_a_clip_that_does_not_loop_holds_its_last_key() {
    let mut lean = ClipPlayer::new("lean");
    lean.speed = 2.0;
    let (_dir, mut app, handle, rig) = playing("speed", lean);
    let mut last = player(&app, rig).time;
    for _ in 0..15 {
        app.update();
        let now = player(&app, rig).time;
        assert!(
            (now - last - 0.2).abs() < 1e-5,
            "two seconds of clip per second"
        );
        last = now;
        assert_eq!(pose(&app, rig), sample(&app, &handle, "lean", now));
    }
    // Past its two seconds the clip holds its last key.
    assert!(last > 2.5);
    assert_eq!(pose(&app, rig), sample(&app, &handle, "lean", 2.0));
    assert!((pose(&app, rig)[2].x - 2.8).abs() < 1e-6);
}

#[test]
fn a_crossfade_blends_the_two_clips_over_its_length_then_plays_the_new_one() {
    let mut sway = ClipPlayer::new("sway");
    sway.time = 0.3;
    let (_dir, mut app, handle, rig) = playing("crossfade", sway);
    app.world_mut()
        .get_mut::<ClipPlayer>(rig)
        .unwrap()
        .crossfade("lean", 0.5);
    let mut blended = 0;
    for _ in 0..10 {
        app.update();
        let state = player(&app, rig);
        let expected = match &state.fading_from {
            Some((from, time)) => {
                let f = state.fade_elapsed / state.fade_duration;
                let (old, new) = (
                    sample(&app, &handle, from, *time),
                    sample(&app, &handle, &state.clip, state.time),
                );
                blended += 1;
                assert!(f > 0.0 && f < 1.0);
                old.iter().zip(&new).map(|(a, b)| a.lerp(*b, f)).collect()
            }
            None => sample(&app, &handle, "lean", state.time),
        };
        let got = pose(&app, rig);
        assert!(
            got.iter()
                .zip(&expected)
                .all(|(a, b)| a.distance(*b) < 1e-6),
            "{got:?} against {expected:?}"
        );
    }
    // Frames of 0.1 s into a 0.5 s fade: the first four are blends, then the new clip alone.
    assert_eq!(blended, 4);
    let state = player(&app, rig);
    assert_eq!((state.clip.as_str(), state.fading_from), ("lean", None));
}

#[test]
fn the_same_player_state_gives_the_same_pose_whatever_came_before() {
    // Play a while, then seek a paused player to a state seen earlier: the pose is the earlier one.
    let (_dir, mut app, _, rig) = playing("pure", ClipPlayer::new("sway"));
    app.update();
    let (state, seen) = (player(&app, rig), pose(&app, rig));
    for _ in 0..7 {
        app.update();
    }
    assert_ne!(pose(&app, rig), seen);
    let mut paused = state;
    paused.playing = false;
    *app.world_mut().get_mut::<ClipPlayer>(rig).unwrap() = paused;
    app.update();
    assert_eq!(pose(&app, rig), seen);
}

/// The poses the constraint of the next test found, one a frame.
#[derive(Resource, Default)]
struct FoundByConstraint(Vec<Vec<Vec2>>);

/// A constraint after animation: records the pose it finds, and leans the left leg's top right.
fn lean_after_animation(
    mut poses: Query<&mut CagePose, With<ClipPlayer>>,
    mut found: ResMut<FoundByConstraint>,
) {
    for mut pose in &mut poses {
        found.0.push(pose.0.clone());
        pose.0[6].x += 0.15;
        pose.0[7].x += 0.15;
    }
}

#[test]
fn game_code_in_the_pose_set_sees_the_clip_pose_and_is_deformed_the_same_frame() {
    let (_dir, mut app, handle, rig) = playing("pose-set", ClipPlayer::new("sway"));
    app.init_resource::<FoundByConstraint>()
        .add_systems(PostUpdate, lean_after_animation.in_set(CageSystems::Pose));
    let asset = asset(&app, &handle);
    let binding = harmonic_cage::bind(&asset.cage, &asset.rest_mesh(), &asset.settings).unwrap();
    for frame in 0..8 {
        app.update();
        let clip = sample(&app, &handle, "sway", player(&app, rig).time);
        let found = std::mem::take(&mut app.world_mut().resource_mut::<FoundByConstraint>().0);
        assert_eq!(
            found,
            vec![clip.clone()],
            "frame {frame}: it runs after playback"
        );
        let mut leaning = clip;
        leaning[6].x += 0.15;
        leaning[7].x += 0.15;
        assert_eq!(pose(&app, rig), leaning, "frame {frame}");
        // The deform stage ran after it: the mesh is the constrained pose's, this frame.
        let expected = binding.deform(&leaning).unwrap();
        let got = mesh_positions(&mut app, rig);
        assert!(
            got.iter()
                .zip(&expected)
                .all(|(a, b)| a.distance(*b) < 1e-5),
            "frame {frame}: {got:?} against {expected:?}"
        );
    }
}

#[test]
fn a_clip_starts_at_its_beginning_when_its_rig_first_follows_its_pose() {
    // The player is on the rig from the start, while the file loads and solves (however many
    // frames that takes, with frames of 0.1 s): the clip's time stays at 0 until the rig is
    // bound, then runs from there.
    let dir = asset_dir("clip_start");
    std::fs::write(dir.join("u.cage.ron"), clips_file()).unwrap();
    let mut app = app(&dir);
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
        100,
    )));
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("u.cage.ron");
    let rig = app
        .world_mut()
        .spawn((CageRig::new(handle.clone()), ClipPlayer::new("lean")))
        .id();
    let mut waited = 0;
    while status(&app, rig) != RigStatus::Ready {
        app.update();
        waited += 1;
        let time = app.world().get::<ClipPlayer>(rig).unwrap().time;
        if status(&app, rig) != RigStatus::Ready {
            assert_eq!(time, 0.0, "frame {waited}: not bound yet");
        }
        assert!(waited < 3000, "{:?}", status(&app, rig));
        std::thread::yield_now();
    }
    assert!(waited > 1, "the load and the solve took frames");
    assert_eq!(app.world().get::<ClipPlayer>(rig).unwrap().time, 0.0);
    for k in 1..=5 {
        app.update();
        let time = app.world().get::<ClipPlayer>(rig).unwrap().time;
        assert!((time - 0.1 * k as f32).abs() < 1e-5, "{time}");
        assert_eq!(pose(&app, rig), sample(&app, &handle, "lean", time));
    }
}
