//! Attachments in the plugin: a clip's attachment keys reach each part's `KeyedAttachment`
//! through Bevy's animation, and (with `material`) the material shows the picture the clip keys
//! or the skin chooses, with the attachment's uv map, the mesh untouched.

use crate::common;

use std::time::Duration;

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_harmonic_cage::KeyedAttachment;
use bevy_harmonic_cage::prelude::*;
use common::*;

/// A picture of `width x height` pixels: `colour` where `opaque(x, y)`, clear elsewhere.
fn picture(width: u32, height: u32, opaque: impl Fn(u32, u32) -> Option<[u8; 3]>) -> Vec<u8> {
    let image = image::RgbaImage::from_fn(width, height, |x, y| match opaque(x, y) {
        Some([r, g, b]) => image::Rgba([r, g, b, 255]),
        None => image::Rgba([0, 0, 0, 0]),
    });
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .unwrap();
    bytes
}

/// A torso with a `tired` face of its own image, and a hand on its shoulder's socket whose
/// sheet holds it open (left half) and as a `fist` (right half, a smaller blob): the clip `wave`
/// keys the fist from 0.3 s to 0.7 s.
const FILE: &str = r#"(parts: [
    (name: "torso",
     cage: [(-1.2, -2.2), (1.2, -2.2), (1.2, 2.2), (-1.2, 2.2)],
     sprite: (image: "torso.png", size: (2.0, 4.0), spacing: 0.25),
     solver: (method: MeanValue),
     sockets: { "shoulder": (at: (0.8, 1.0)) },
     attachments: { "tired": (image: "tired.png") },
     clips: { "wave": (looping: true, keys: [(time: 0.0, pose: [(-1.2, -2.2), (1.2, -2.2),
         (1.2, 2.2), (-1.2, 2.2)]), (time: 1.0, pose: [(-1.2, -2.2), (1.2, -2.2), (1.2, 2.2),
         (-1.2, 2.2)])]) }),
    (name: "hand", parent: "torso", attach: Socket("shoulder"),
     cage: [(0.6, 0.3), (2.0, 0.3), (2.0, 1.7), (0.6, 1.7)],
     sprite: (image: "hand.png", size: (1.0, 1.0), center: (1.3, 1.0), spacing: 0.2,
              rect: (0, 0, 10, 10)),
     solver: (method: MeanValue),
     attachments: { "fist": (rect: (10, 0, 10, 10)) },
     clips: { "wave": (looping: true, keys: [(time: 0.0, pose: [(0.6, 0.3), (2.0, 0.3),
         (2.0, 1.7), (0.6, 1.7)]), (time: 1.0, pose: [(0.6, 0.3), (2.0, 0.3), (2.0, 1.7),
         (0.6, 1.7)])],
         attachment: [(time: 0.3, name: Some("fist")), (time: 0.7, name: None)]) }),
])"#;

/// The file and its pictures in a fresh folder; the app plays nothing yet, frames of 0.05 s.
fn ready(name: &str, extra: impl Bundle) -> (AssetDir, App, Entity, Vec<Entity>) {
    let dir = asset_dir(name);
    std::fs::write(dir.join("hero.cage.ron"), FILE).unwrap();
    let blob = |x: u32, y: u32, r: f32| {
        let (u, v) = (x as f32 - 4.5, y as f32 - 4.5);
        u.hypot(v) < r
    };
    std::fs::write(
        dir.join("torso.png"),
        picture(8, 16, |x, _| (x > 1).then_some([40, 90, 200])),
    )
    .unwrap();
    // The tired face reaches pixels the torso's own picture leaves clear.
    std::fs::write(
        dir.join("tired.png"),
        picture(8, 16, |_, _| Some([200, 90, 40])),
    )
    .unwrap();
    std::fs::write(
        dir.join("hand.png"),
        picture(20, 10, |x, y| match x < 10 {
            true => blob(x, y, 5.0).then_some([240, 200, 160]),
            false => blob(x - 10, y, 3.0).then_some([180, 120, 90]),
        }),
    )
    .unwrap();
    let mut app = app(&dir);
    #[cfg(feature = "material")]
    app.init_asset::<bevy::sprite_render::ColorMaterial>();
    app.insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_millis(
        50,
    )));
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("hero.cage.ron");
    let root = app.world_mut().spawn((CageRig::new(handle), extra)).id();
    wait_ready(&mut app, root);
    let parts = app
        .world()
        .get::<CageCharacter>(root)
        .unwrap()
        .parts
        .clone();
    (dir, app, root, parts)
}

#[test]
fn a_clips_attachment_keys_reach_each_parts_keyed_attachment() {
    let (_dir, mut app, root, parts) = ready("attachments_keys", ClipPlayer::new("wave"));
    let hand_asset = app.world().get::<CageRig>(parts[1]).unwrap().asset.clone();
    let clip = asset(&app, &hand_asset).rig.clips["wave"].clone();
    let mut seen = std::collections::BTreeSet::new();
    for frame in 0..60 {
        app.update();
        let t = app.world().get::<ClipPlayer>(root).unwrap().time;
        let keyed = |part: Entity| app.world().get::<KeyedAttachment>(part).unwrap().clone();
        let expected = clip.attachment_at(t).map(|a| a.map(str::to_string));
        assert_eq!(keyed(parts[1]).0, expected, "frame {frame}, hand at {t} s");
        // The torso's clip keys nothing: its skin (or its own picture) stands.
        assert_eq!(keyed(parts[0]).0, None, "frame {frame}, torso at {t} s");
        seen.insert(format!("{expected:?}"));
    }
    // Before the first key, the fist, and the own picture keyed back.
    assert_eq!(seen.len(), 3, "{seen:?}");
}

/// The material shows what `Rig::shown` chooses: the hand's fist while the clip keys it (the
/// sheet's texture, its uvs moved half the sheet over), the torso's tired face while the
/// character's skin says so, each part's own picture otherwise; the mesh is the same throughout.
#[cfg(feature = "material")]
#[test]
fn the_material_shows_the_keyed_attachment_and_the_skin() {
    use bevy::math::Affine2;
    use bevy::sprite_render::{ColorMaterial, MeshMaterial2d};
    let (_dir, mut app, root, parts) = ready(
        "attachments_material",
        (
            ClipPlayer::new("wave"),
            RigTexture::default(),
            CageSkin("tired".into()),
        ),
    );
    let own_asset = |app: &App, part: Entity| {
        let handle = app.world().get::<CageRig>(part).unwrap().asset.clone();
        asset(app, &handle)
    };
    let torso = own_asset(&app, parts[0]);
    let hand = own_asset(&app, parts[1]);
    // The tired face's opaque pixels the torso's own picture leaves clear are meshed.
    assert!(
        torso.rig.positions.iter().any(|p| p.x < -0.6),
        "the mesh reaches the tired face's left columns"
    );
    let material = |app: &App, part: Entity| {
        let handle = app
            .world()
            .get::<MeshMaterial2d<ColorMaterial>>(part)
            .map(|m| m.0.clone())?;
        app.world()
            .resource::<Assets<ColorMaterial>>()
            .get(&handle)
            .cloned()
    };
    let mesh = |app: &mut App, part: Entity| mesh_positions(app, part);
    let rest_hand = mesh(&mut app, parts[1]);
    let mut fists = 0;
    for frame in 0..60 {
        app.update();
        let t = app.world().get::<ClipPlayer>(root).unwrap().time;
        let (Some(torso_material), Some(hand_material)) =
            (material(&app, parts[0]), material(&app, parts[1]))
        else {
            continue;
        };
        assert_eq!(
            torso_material.texture,
            torso.attachment_textures.get("tired").cloned(),
            "frame {frame}: the skin's face"
        );
        let fist = hand.rig.clips["wave"].attachment_at(t) == Some(Some("fist"));
        assert_eq!(hand_material.texture, hand.texture, "one sheet for both");
        let uv = hand.rig.attachments["fist"].uv;
        let expected = match fist {
            true => Affine2::from_scale_angle_translation(uv.scale, 0.0, uv.offset),
            false => Affine2::IDENTITY,
        };
        assert_eq!(
            hand_material.uv_transform, expected,
            "frame {frame} at {t} s"
        );
        assert!(
            (uv.offset.x - 0.5).abs() < 1e-6,
            "half the sheet over: {uv:?}"
        );
        fists += fist as usize;
        // The clip holds the hand at rest: its mesh stays there whichever picture it shows
        // (to the socket's round-off).
        let now = mesh(&mut app, parts[1]);
        assert_eq!(now.len(), rest_hand.len());
        assert!(
            now.iter()
                .zip(&rest_hand)
                .all(|(a, b)| a.distance(*b) < 1e-4),
            "frame {frame}: the mesh stays"
        );
    }
    assert!(fists > 0 && fists < 60, "{fists} frames of fist");
    // The skin taken off: the torso's own picture again.
    app.world_mut().entity_mut(root).remove::<CageSkin>();
    app.update();
    app.update();
    assert_eq!(material(&app, parts[0]).unwrap().texture, torso.texture);
}
