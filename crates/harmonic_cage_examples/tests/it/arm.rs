//! The game's aiming arm, headless: the pointer anywhere (a full circle around the shoulder, at
//! several distances, the character at rest and through its clips) raises no `CageProblem`:
//! the arm's limits keep it on its own side of the body instead of folding it across the chest
//! and the face. Without the limits the same sweep folds the cage (the sweep can fail). The
//! layered character's arm, a part of its own, swings the full circle with no limit at all.

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{JointLimits, ProblemStage};
use harmonic_cage_examples::CHARACTER;
use harmonic_cage_examples::game::arm_aim;

#[derive(Resource, Default)]
struct Problems(Vec<CageProblem>);

fn count(mut reader: MessageReader<CageProblem>, mut seen: ResMut<Problems>) {
    seen.0.extend(
        reader
            .read()
            .filter(|p| p.stage == ProblemStage::Pose)
            .cloned(),
    );
}

/// A headless app of the plugins the sweeps need, reading the workspace's assets, with an empty
/// [`Problems`].
fn headless_app() -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets").into(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins,
    ))
    .init_resource::<Problems>();
    app
}

/// `file` spawned as a rig with its springs off (and, with `clip`, a paused `ClipPlayer` on it),
/// the app run until it is ready.
fn ready_rig(app: &mut App, file: &'static str, clip: Option<&str>) -> (Handle<CageAsset>, Entity) {
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load(file);
    let rig = app
        .world_mut()
        .spawn((CageRig::new(handle.clone()), SpringsOff))
        .id();
    if let Some(clip) = clip {
        let mut player = ClipPlayer::new(clip);
        player.playing = false;
        app.world_mut().entity_mut(rig).insert(player);
    }
    for _ in 0..3000 {
        app.update();
        if app.world().get::<RigStatus>(rig) == Some(&RigStatus::Ready) {
            break;
        }
        std::thread::yield_now();
    }
    assert_eq!(app.world().get::<RigStatus>(rig), Some(&RigStatus::Ready));
    (handle, rig)
}

/// The pose problems over the sweep (clip time, pointer distance and angle in degrees, the first
/// problem), with the arm set up as `chain`, for the clip `clip` at six times through it (none:
/// the rest pose).
fn sweep(chain: CageIk, clip: Option<&str>) -> Vec<(f32, f32, f32, String)> {
    let mut app = headless_app();
    app.add_systems(Last, count);
    let (handle, rig) = ready_rig(&mut app, CHARACTER, clip);
    let aim = app.world_mut().spawn((chain, ChildOf(rig))).id();
    app.update();
    let shoulder = {
        let assets = app.world().resource::<Assets<CageAsset>>();
        let asset = assets.get(&handle).unwrap();
        let group = &asset.rigging.groups["shoulder_l"];
        let rest = asset.rest_pose();
        group.iter().map(|&v| rest[v]).sum::<Vec2>() / group.len() as f32
    };
    app.world_mut().resource_mut::<Problems>().0.clear();
    let mut found = Vec::new();
    // Six times through the clip (its duration from the file), or the rest pose.
    let duration = clip.map_or(0.0, |name| {
        let assets = app.world().resource::<Assets<CageAsset>>();
        assets.get(&handle).unwrap().clips[name].duration()
    });
    let times: Vec<f32> = if clip.is_some() {
        (0..6).map(|i| duration * (i as f32 + 0.5) / 6.0).collect()
    } else {
        vec![0.0]
    };
    for &t in &times {
        if clip.is_some() {
            app.world_mut().get_mut::<ClipPlayer>(rig).unwrap().time = t;
        }
        for radius in [30.0, 600.0] {
            for k in 0..144 {
                let at =
                    shoulder + Vec2::from_angle(k as f32 * std::f32::consts::TAU / 144.0) * radius;
                app.world_mut()
                    .get_mut::<Transform>(aim)
                    .unwrap()
                    .translation = at.extend(0.0);
                app.update();
                let seen = std::mem::take(&mut app.world_mut().resource_mut::<Problems>().0);
                if let Some(problem) = seen.first() {
                    found.push((t, radius, k as f32 * 2.5, format!("{:?}", problem.kind)));
                }
            }
        }
    }
    found
}

#[test]
fn the_aiming_arm_never_folds_the_cage_wherever_the_pointer_is() {
    let found = sweep(arm_aim(), None);
    assert!(found.is_empty(), "at rest: {found:?}");
    for clip in ["idle", "walk", "jump"] {
        let found = sweep(arm_aim(), Some(clip));
        assert!(found.is_empty(), "through `{clip}`: {found:?}");
    }
}

#[test]
fn without_its_limits_the_same_sweep_folds_the_cage() {
    let mut free = arm_aim();
    free.limits = None;
    assert!(
        !sweep(free, None).is_empty(),
        "the sweep finds the fold the limits prevent"
    );
    let mut wide = arm_aim();
    wide.limits = Some(JointLimits::Aim(-3.1, 3.1));
    assert!(!sweep(wide, None).is_empty());
}

/// Where the layered sweep points the arm, in the player's space.
#[derive(Resource)]
struct Target(Vec2);

/// The game's aim for the layered character, as `drive_limbs` does it: the arm part turned whole
/// about its shoulder toward the target, after the clip's pose is written.
fn aim_layered_arm(
    target: Res<Target>,
    cages: Res<Assets<CageAsset>>,
    mut parts: Query<(&CagePart, &CageRig, &mut CagePose)>,
) {
    for (part, rig, mut pose) in &mut parts {
        if part.name != "arm_l" {
            continue;
        }
        if let Some(asset) = cages.get(&rig.asset) {
            harmonic_cage_examples::game::turn_arm(asset, &mut pose.0, target.0, 1.0);
        }
    }
}

/// The layered character's arm (a part of its own on the shoulder's socket), swung by the game's
/// own aim through a full circle at two distances, at rest and at six times of every clip: no
/// `CageProblem` of any stage on any part (its pose, or a part leaving its parent), and the hand
/// points where it was sent.
#[test]
fn the_layered_characters_arm_swings_a_full_circle_and_folds_nothing() {
    let mut app = headless_app();
    app.insert_resource(Target(Vec2::ZERO))
        .add_systems(
            Last,
            |mut r: MessageReader<CageProblem>, mut seen: ResMut<Problems>| {
                seen.0
                    .extend(r.read().filter(|p| p.stage != ProblemStage::Bind).cloned());
            },
        )
        .add_systems(PostUpdate, aim_layered_arm.in_set(CageSystems::Pose));
    let (handle, rig) = ready_rig(
        &mut app,
        harmonic_cage_examples::LAYERED_CHARACTER,
        Some("idle"),
    );
    let parts = app.world().get::<CageCharacter>(rig).unwrap().parts.clone();
    let arm = *parts
        .iter()
        .find(|&&p| app.world().get::<CagePart>(p).unwrap().name == "arm_l")
        .unwrap();
    let (groups, shoulder) = {
        let own = app.world().get::<CageRig>(arm).unwrap().asset.clone();
        let assets = app.world().resource::<Assets<CageAsset>>();
        let asset = assets.get(&own).unwrap();
        let rest = asset.rest_pose();
        let group = |name: &str| asset.rigging.groups[name].clone();
        let shoulder = group("shoulder_l");
        let at = shoulder.iter().map(|&v| rest[v]).sum::<Vec2>() / shoulder.len() as f32;
        ((group("shoulder_l"), group("hand_l")), at)
    };
    let centroid = |pose: &[Vec2], group: &[usize]| {
        group.iter().map(|&v| pose[v]).sum::<Vec2>() / group.len() as f32
    };
    let mut swept = 0;
    for clip in ["idle", "walk", "jump"] {
        let duration = {
            let assets = app.world().resource::<Assets<CageAsset>>();
            assets.get(&handle).unwrap().clips[clip].duration()
        };
        for i in 0..6 {
            {
                let mut player = app.world_mut().get_mut::<ClipPlayer>(rig).unwrap();
                player.clip = clip.into();
                player.time = duration * (i as f32 + 0.5) / 6.0;
            }
            for radius in [30.0, 600.0] {
                for k in 0..144 {
                    let direction = Vec2::from_angle(k as f32 * std::f32::consts::TAU / 144.0);
                    app.world_mut().resource_mut::<Target>().0 = shoulder + direction * radius;
                    app.update();
                    let problems =
                        std::mem::take(&mut app.world_mut().resource_mut::<Problems>().0);
                    assert!(
                        problems.is_empty(),
                        "`{clip}` #{i}, radius {radius}, {} degrees: {:?}",
                        k as f32 * 2.5,
                        problems[0]
                    );
                    // The hand points the way it was sent (in the arm's own pose).
                    let pose = &app.world().get::<CagePose>(arm).unwrap().0;
                    let pointing = centroid(pose, &groups.1) - centroid(pose, &groups.0);
                    assert!(
                        pointing.normalize().dot(direction) > 0.99,
                        "`{clip}` #{i}, {} degrees: the hand points {pointing}",
                        k as f32 * 2.5
                    );
                    swept += 1;
                }
            }
        }
    }
    assert_eq!(swept, 3 * 6 * 2 * 144);
}
