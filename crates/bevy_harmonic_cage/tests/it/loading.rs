//! How a rig's data arrives: loader settings (in code and in a `.meta` file), baked weights saved
//! while the game runs, and rigs made in code with no file.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage::{self, Method};
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageFileError, CageLoaderSettings, SolverSpec, SpriteSpec};
use common::*;

fn binding(app: &App, rig: Entity) -> RigBinding {
    app.world().get::<RigBinding>(rig).unwrap().clone()
}

fn spawn_ready(app: &mut App, handle: Handle<CageAsset>) -> Entity {
    let rig = app.world_mut().spawn(CageRig::new(handle)).id();
    assert!(
        run_until(app, |app| status(app, rig) == RigStatus::Ready),
        "{:?}",
        status(app, rig)
    );
    rig
}

#[test]
fn loader_settings_override_the_file_in_code_and_in_a_meta_file() {
    let dir = asset_dir("settings");
    for name in ["a", "b", "c"] {
        std::fs::write(dir.join(format!("{name}.cage.ron")), u_file(48, 8.0)).unwrap();
    }
    std::fs::write(
        dir.join("b.cage.ron.meta"),
        r#"(
    meta_format_version: "1.0",
    asset: Load(
        loader: "bevy_harmonic_cage::asset::CageAssetLoader",
        settings: (cells: Some(16), grid_solver: Some(Multigrid)),
    ),
)"#,
    )
    .unwrap();
    let mut app = app(&dir);
    let server = app.world().resource::<AssetServer>().clone();
    let plain = spawn_ready(&mut app, server.load("a.cage.ron"));
    let meta = spawn_ready(&mut app, server.load("b.cage.ron"));
    let in_code = spawn_ready(
        &mut app,
        server
            .load_builder()
            .with_settings(|s: &mut CageLoaderSettings| {
                s.method = Some(Method::MeanValue);
            })
            .load("c.cage.ron"),
    );
    let (plain, meta, in_code) = (
        binding(&app, plain),
        binding(&app, meta),
        binding(&app, in_code),
    );
    assert_eq!(plain.method, Method::Harmonic);
    assert!(
        meta.cells.0 < plain.cells.0,
        "{:?} vs {:?}",
        meta.cells,
        plain.cells
    );
    assert_eq!(meta.solver.map(|s| s.name()), Some("multigrid"));
    assert_eq!(in_code.method, Method::MeanValue);
    assert_eq!(in_code.interior, 0, "no grid solve");

    // Limits in the settings: a budget too small for the file's solve refuses it at load.
    std::fs::write(dir.join("d.cage.ron"), u_file(48, 8.0)).unwrap();
    let handle: Handle<CageAsset> = server
        .load_builder()
        .with_settings(|s: &mut CageLoaderSettings| {
            s.memory_budget = 1024;
        })
        .load("d.cage.ron");
    let rig = app.world_mut().spawn(CageRig::new(handle)).id();
    let error = failed(&mut app, rig);
    assert!(
        matches!(error.cage_file_error(), Some(CageFileError::Solver { .. })),
        "{error}"
    );
    assert!(error.to_string().contains("d.cage.ron"), "{error}");
}

#[test]
fn use_baked_false_solves_although_a_matching_baked_file_is_there() {
    let dir = asset_dir("no_baked");
    std::fs::write(dir.join("u.cage.ron"), u_file(32, 8.0)).unwrap();
    bake_beside(&dir, "u.cage.ron");
    let mut app = app(&dir);
    let server = app.world().resource::<AssetServer>().clone();
    let baked = spawn_ready(&mut app, server.load("u.cage.ron"));
    assert!(binding(&app, baked).baked);
    std::fs::copy(dir.join("u.cage.ron"), dir.join("v.cage.ron")).unwrap();
    std::fs::copy(dir.join("u.cage.weights"), dir.join("v.cage.weights")).unwrap();
    let solving = spawn_ready(
        &mut app,
        server
            .load_builder()
            .with_settings(|s: &mut CageLoaderSettings| {
                s.use_baked = false;
            })
            .load("v.cage.ron"),
    );
    assert!(!binding(&app, solving).baked);
    assert!(binding(&app, solving).interior > 0);
}

#[cfg(feature = "file_watcher")]
#[test]
fn a_baked_file_saved_while_the_game_runs_is_picked_up() {
    let dir = asset_dir("baked_later");
    std::fs::write(dir.join("u.cage.ron"), u_file(32, 8.0)).unwrap();
    let mut app = app_watching(&dir, true);
    app.world_mut()
        .resource_mut::<CageSettings>()
        .baked_poll_seconds = 0.02;
    let server = app.world().resource::<AssetServer>().clone();
    let rig = spawn_ready(&mut app, server.load("u.cage.ron"));
    assert!(!binding(&app, rig).baked, "no baked file yet: solved");
    // `harmonic-cage bake`'s output, written beside the file while the app runs.
    bake_beside(&dir, "u.cage.ron");
    let mut picked = false;
    for _ in 0..2000 {
        app.update();
        if app.world().get::<RigBinding>(rig).is_some_and(|b| b.baked) {
            picked = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(picked, "the baked file was used");
    assert_eq!(status(&app, rig), RigStatus::Ready);
}

/// A square cage of side 4 around the origin.
fn square() -> Vec<Vec2> {
    [(-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0)]
        .map(|(x, y)| Vec2::new(x, y))
        .to_vec()
}

#[test]
fn a_rig_made_in_code_from_a_mesh_deforms_as_the_core_does() {
    let dir = asset_dir("code_mesh");
    let mut app = app(&dir);
    let solver = SolverSpec {
        cells: 32,
        ..SolverSpec::default()
    };
    for mesh in [
        Mesh::from(Circle::new(1.5)),
        Mesh::from(Rectangle::new(3.0, 2.0)),
        Mesh::from(RegularPolygon::new(1.8, 7)),
    ] {
        let asset = CageAsset::from_mesh("code", &square(), &mesh, solver).unwrap();
        assert_eq!(asset.positions.len(), mesh.count_vertices());
        assert!(asset.uvs.is_some(), "the mesh's UVs are kept");
        let handle = app
            .world_mut()
            .resource_mut::<Assets<CageAsset>>()
            .add(asset.clone());
        let rig = spawn_ready(&mut app, handle);
        let mut pose = asset.rest_pose();
        pose[2] += Vec2::new(0.5, 0.7);
        app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = pose.clone();
        app.update();
        let bound = binding(&app, rig).binding.unwrap();
        let expected = bound.deform(&pose).unwrap();
        let positions = mesh_positions(&mut app, rig);
        for (p, q) in positions.iter().zip(&expected) {
            assert!(p.distance(*q) < 1e-5, "{p} vs {q}");
        }
    }
    // What a file would be refused for, a mesh in code is refused for, by name.
    let outside = Mesh::from(Circle::new(3.5));
    let err = CageAsset::from_mesh("big", &square(), &outside, solver).unwrap_err();
    assert!(matches!(err, CageFileError::Mesh { .. }), "{err}");
    assert!(err.to_string().starts_with("big: "), "{err}");
    let lines = Mesh::new(
        bevy::mesh::PrimitiveTopology::LineList,
        bevy::asset::RenderAssetUsages::default(),
    );
    let err = CageAsset::from_mesh("lines", &square(), &lines, solver).unwrap_err();
    assert!(err.to_string().contains("triangle list"), "{err}");
    let err = CageAsset::from_mesh(
        "flat",
        &square()[..2],
        &Mesh::from(Circle::new(1.0)),
        solver,
    )
    .unwrap_err();
    assert!(matches!(err, CageFileError::Cage { .. }), "{err}");
}

#[test]
fn a_rig_made_in_code_from_an_image_tessellates_its_opaque_part() {
    // A 64 x 64 image, opaque inside a disc: the rig's mesh is the rig crate's tessellation of
    // the same alpha, whatever way the image came.
    let n = 64u32;
    let opaque = |x: u32, y: u32| {
        Vec2::new(x as f32 + 0.5, y as f32 + 0.5).distance(Vec2::splat(32.0)) < 20.0
    };
    let pixels = image::RgbaImage::from_fn(n, n, |x, y| {
        image::Rgba([200, 90, 40, if opaque(x, y) { 255 } else { 0 }])
    });
    let alpha: Vec<u8> = pixels.pixels().map(|p| p.0[3]).collect();
    let image = Image::from_dynamic(
        image::DynamicImage::ImageRgba8(pixels),
        true,
        bevy::asset::RenderAssetUsages::default(),
    );
    let dir = asset_dir("code_image");
    let mut app = app(&dir);
    let texture = app
        .world_mut()
        .resource_mut::<Assets<Image>>()
        .add(image.clone());
    let sprite = SpriteSpec {
        image: "disc".into(),
        size: (3.0, 3.0),
        center: (0.0, 0.0),
        spacing: 0.1,
        threshold: 0.5,
        rect: None,
    };
    let solver = SolverSpec {
        cells: 32,
        ..SolverSpec::default()
    };
    let asset = CageAsset::from_image(
        "disc",
        &square(),
        &image,
        Some(texture.clone()),
        sprite.clone(),
        solver,
    )
    .unwrap();
    let cage = harmonic_cage::Cage::new(square().iter().map(|p| p.as_dvec2())).unwrap();
    let mask = bevy_harmonic_cage::harmonic_cage_rig::AlphaMask::new(n, n, alpha).unwrap();
    let expected = bevy_harmonic_cage::harmonic_cage_rig::tessellate(
        &cage,
        &mask,
        &sprite,
        &Default::default(),
    )
    .unwrap();
    assert_eq!(asset.positions, expected.positions);
    assert_eq!(asset.triangles, expected.triangles);
    assert!(asset.positions.len() > 100);
    assert_eq!(asset.texture, Some(texture));
    let handle = app
        .world_mut()
        .resource_mut::<Assets<CageAsset>>()
        .add(asset);
    spawn_ready(&mut app, handle);
}
