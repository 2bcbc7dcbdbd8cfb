//! A cage file's image through Bevy's assets: decoded once, for the sprite's alpha and as the
//! rig's texture sub-asset; parts of a sprite sheet by `rect`; and a rig drawn with its texture
//! by one component.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{Rig, harmonic_cage_rig::Limits};
use common::*;

fn load(app: &mut App, file: &str) -> (Handle<CageAsset>, Entity) {
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load(file.to_string());
    let rig = app.world_mut().spawn(CageRig::new(handle.clone())).id();
    assert!(
        run_until(app, |app| status(app, rig) == RigStatus::Ready),
        "{file}: {:?}",
        status(app, rig)
    );
    (handle, rig)
}

#[test]
fn the_image_is_decoded_once_into_the_texture_and_the_same_mesh_as_the_cli_makes() {
    let dir = character_copy("texture");
    let mut app = app(&dir);
    let (handle, _) = load(&mut app, "character.cage.ron");
    let asset = asset(&app, &handle);
    let texture = asset.texture.clone().expect("a texture sub-asset");
    assert_eq!(
        texture.path().map(|p| p.to_string()).as_deref(),
        Some("character.cage.ron#texture")
    );
    let server = app.world().resource::<AssetServer>();
    assert!(server.is_loaded_with_dependencies(&handle));
    let image = app
        .world()
        .resource::<Assets<Image>>()
        .get(&texture)
        .unwrap();
    assert_eq!((image.width(), image.height()), (200, 300));
    // The alpha Bevy's decoder gave the tessellation is the PNG's own: the command-line tool,
    // decoding with the `png` crate, makes the same mesh.
    let cli = Rig::load(&dir.join("character.cage.ron"), &Limits::default()).unwrap();
    assert_eq!(asset.positions, cli.positions);
    assert_eq!(asset.triangles, cli.triangles);
    assert_eq!(asset.uvs, cli.uvs);
}

/// The character's image pasted into a transparent `width x height` sheet at `at`.
fn sheet(width: u32, height: u32, at: (u32, u32)) -> image::RgbaImage {
    let part = image::open(assets().join("character.png"))
        .unwrap()
        .to_rgba8();
    let mut sheet = image::RgbaImage::new(width, height);
    image::imageops::replace(&mut sheet, &part, at.0.into(), at.1.into());
    sheet
}

#[test]
fn a_rect_of_a_sprite_sheet_binds_that_part_with_uvs_into_the_sheet() {
    let dir = asset_dir("sheet");
    std::fs::copy(
        assets().join("character.cage.ron"),
        dir.join("alone.cage.ron"),
    )
    .unwrap();
    std::fs::copy(assets().join("character.png"), dir.join("character.png")).unwrap();
    let text = std::fs::read_to_string(assets().join("character.cage.ron")).unwrap();
    let mut app = app(&dir);
    let (alone, _) = load(&mut app, "alone.cage.ron");
    let alone = asset(&app, &alone);
    for (k, (width, height, at)) in [
        (512, 400, (250, 37)),
        (201, 300, (1, 0)),
        (300, 900, (0, 600)),
    ]
    .into_iter()
    .enumerate()
    {
        let name = format!("sheet{k}.png");
        sheet(width, height, at).save(dir.join(&name)).unwrap();
        let file = text
            .replace("\"character.png\"", &format!("\"{name}\""))
            .replace(
                "threshold: 0.5,",
                &format!(
                    "threshold: 0.5,\n        rect: Some(({}, {}, 200, 300)),",
                    at.0, at.1
                ),
            );
        assert_ne!(file, text);
        let cage_file = format!("part{k}.cage.ron");
        std::fs::write(dir.join(&cage_file), file).unwrap();
        let (handle, rig) = load(&mut app, &cage_file);
        let part = asset(&app, &handle);
        assert_eq!(
            part.positions, alone.positions,
            "{width} x {height} at {at:?}"
        );
        assert_eq!(part.triangles, alone.triangles);
        for (uv, own) in part
            .uvs
            .as_ref()
            .unwrap()
            .iter()
            .zip(alone.uvs.as_ref().unwrap())
        {
            let pixel = [uv[0] * width as f32, uv[1] * height as f32];
            let expected = [at.0 as f32 + own[0] * 200.0, at.1 as f32 + own[1] * 300.0];
            for c in 0..2 {
                assert!(
                    (pixel[c] - expected[c]).abs() < 1e-2,
                    "{pixel:?} vs {expected:?}"
                );
            }
        }
        let texture = part.texture.clone().unwrap();
        let image = app
            .world()
            .resource::<Assets<Image>>()
            .get(&texture)
            .unwrap();
        assert_eq!(
            (image.width(), image.height()),
            (width, height),
            "the whole sheet"
        );
        assert_eq!(mesh_positions(&mut app, rig).len(), alone.positions.len());
    }
    // A rect past the sheet's edge is the file's error, naming the rect and the image's size.
    let file = text.replace(
        "threshold: 0.5,",
        "threshold: 0.5,\n        rect: Some((100, 0, 200, 300)),",
    );
    let err = CageAsset::from_ron("x.cage.ron", &file).unwrap_err();
    assert!(err.to_string().contains("x.cage.ron"), "{err}");
    std::fs::write(dir.join("past.cage.ron"), file).unwrap();
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("past.cage.ron");
    let rig = app.world_mut().spawn(CageRig::new(handle)).id();
    let error = failed(&mut app, rig);
    let text = error.to_string();
    assert!(
        text.contains("past.cage.ron") && text.contains("200 x 300 pixel image"),
        "{text}"
    );
}

#[cfg(feature = "material")]
#[test]
fn a_rig_texture_puts_the_files_texture_on_the_rig_and_follows_a_swap() {
    use bevy::sprite_render::{ColorMaterial, MeshMaterial2d};
    let dir = character_copy("material");
    std::fs::write(dir.join("plain.cage.ron"), u_file(16, 8.0)).unwrap();
    let mut app = app(&dir);
    app.init_asset::<ColorMaterial>();
    let server = app.world().resource::<AssetServer>().clone();
    let character: Handle<CageAsset> = server.load("character.cage.ron");
    let rigs: Vec<Entity> = (0..3)
        .map(|_| {
            app.world_mut()
                .spawn((CageRig::new(character.clone()), RigTexture::default()))
                .id()
        })
        .collect();
    let material = |app: &App, rig: Entity| {
        app.world()
            .get::<MeshMaterial2d<ColorMaterial>>(rig)
            .map(|m| m.0.clone())
    };
    assert!(run_until(&mut app, |app| rigs
        .iter()
        .all(|r| material(app, *r).is_some())));
    let first = material(&app, rigs[0]).unwrap();
    assert!(
        rigs.iter()
            .all(|r| material(&app, *r) == Some(first.clone())),
        "one material per file"
    );
    let texture = asset(&app, &character).texture.clone();
    let materials = app.world().resource::<Assets<ColorMaterial>>();
    assert_eq!(materials.get(&first).unwrap().texture, texture);
    // Swapped to a file with no image: a material without a texture.
    let plain: Handle<CageAsset> = server.load("plain.cage.ron");
    app.world_mut().get_mut::<CageRig>(rigs[0]).unwrap().asset = plain;
    assert!(run_until(&mut app, |app| material(app, rigs[0])
        != Some(first.clone())));
    let swapped = material(&app, rigs[0]).unwrap();
    let materials = app.world().resource::<Assets<ColorMaterial>>();
    assert_eq!(materials.get(&swapped).unwrap().texture, None);
}

/// A `RigTexture` on a layered character draws each part with its own part's texture (the
/// layered example: the torso's picture on the torso, each arm's on the arm, ...).
#[cfg(feature = "material")]
#[test]
fn a_rig_texture_on_a_character_textures_each_part_with_its_own_picture() {
    use bevy::sprite_render::{ColorMaterial, MeshMaterial2d};
    let dir = character_copy("material-parts");
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    for entry in std::fs::read_dir(&assets).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("character_") {
            std::fs::copy(assets.join(&name), dir.join(&name)).unwrap();
        }
    }
    let mut app = app(&dir);
    app.init_asset::<ColorMaterial>();
    let server = app.world().resource::<AssetServer>().clone();
    let handle: Handle<CageAsset> = server.load("character_layered.cage.ron");
    let root = app
        .world_mut()
        .spawn((CageRig::new(handle), RigTexture::default()))
        .id();
    let parts = |app: &App| {
        app.world()
            .get::<CageCharacter>(root)
            .map(|c| c.parts.clone())
            .unwrap_or_default()
    };
    let material = |app: &App, rig: Entity| {
        app.world()
            .get::<MeshMaterial2d<ColorMaterial>>(rig)
            .map(|m| m.0.clone())
    };
    assert!(run_until(&mut app, |app| {
        let parts = parts(app);
        !parts.is_empty() && parts.iter().all(|&p| material(app, p).is_some())
    }));
    for part in parts(&app) {
        let own = app.world().get::<CageRig>(part).unwrap().asset.clone();
        let texture = asset(&app, &own).texture.clone();
        assert!(texture.is_some(), "the part has a picture");
        let materials = app.world().resource::<Assets<ColorMaterial>>();
        let used = materials.get(&material(&app, part).unwrap()).unwrap();
        assert_eq!(used.texture, texture, "each part its own picture");
    }
}
