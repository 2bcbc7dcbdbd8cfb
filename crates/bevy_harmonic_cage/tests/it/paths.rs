//! The paths a rig file names obey the game's `AssetPlugin::unapproved_path_mode`, as Bevy's own
//! loads do: an image outside the asset folder (`../`, an absolute path) is refused under
//! `Forbid` (the default) and `Deny`, read under `Allow`, and under `Deny` when the load's
//! settings allow it.

use crate::common;

use bevy::asset::UnapprovedPathMode;
use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageFileError, CageLoaderSettings};
use common::*;

/// An app reading assets from `dir/assets` with `mode`.
fn app_with(dir: &std::path::Path, mode: UnapprovedPathMode) -> App {
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.join("assets").to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            unapproved_path_mode: mode,
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins,
    ));
    app
}

/// A folder with `assets/u.cage.ron`, the example character whose sprite names `image` (its
/// picture copied to `character.png` beside `assets/`, and into it).
fn folder(image: &str) -> AssetDir {
    let dir = asset_dir("paths");
    std::fs::create_dir_all(dir.join("assets")).unwrap();
    let picture = assets().join("character.png");
    std::fs::copy(&picture, dir.join("character.png")).unwrap();
    std::fs::copy(&picture, dir.join("assets/character.png")).unwrap();
    let text = std::fs::read_to_string(assets().join("character.cage.ron"))
        .unwrap()
        .replace("image: \"character.png\"", &format!("image: {image:?}"));
    assert!(text.contains(image), "the file names the image");
    std::fs::write(dir.join("assets/u.cage.ron"), text).unwrap();
    dir
}

/// How a rig of `u.cage.ron` ends: `Ok` when ready, or the file error it failed with.
fn outcome(app: &mut App, allow: Option<bool>) -> Result<(), String> {
    let server = app.world().resource::<AssetServer>().clone();
    let handle: Handle<CageAsset> = match allow {
        None => server.load("u.cage.ron"),
        Some(allow) => server
            .load_builder()
            .with_settings(move |s: &mut CageLoaderSettings| s.allow_unapproved_paths = allow)
            .load("u.cage.ron"),
    };
    let rig = app
        .world_mut()
        .spawn((CageRig::new(handle), SpringsOff))
        .id();
    let ended = run_until(app, |app| {
        matches!(
            status(app, rig),
            RigStatus::Ready | RigStatus::Failed { .. }
        )
    });
    assert!(ended, "{:?}", status(app, rig));
    match status(app, rig) {
        RigStatus::Ready => Ok(()),
        RigStatus::Failed { error } => Err(match error.cage_file_error() {
            Some(e @ CageFileError::UnapprovedPath { .. }) => e.to_string(),
            _ => format!("not for its path: {error}"),
        }),
        other => panic!("{other:?}"),
    }
}

fn mode(name: &str) -> UnapprovedPathMode {
    match name {
        "allow" => UnapprovedPathMode::Allow,
        "deny" => UnapprovedPathMode::Deny,
        _ => UnapprovedPathMode::Forbid,
    }
}

#[test]
fn an_image_outside_the_asset_folder_is_refused_unless_the_game_allows_it() {
    for (mode_name, allow, read) in [
        ("forbid", None, false),
        ("forbid", Some(true), false),
        ("deny", None, false),
        ("deny", Some(false), false),
        ("deny", Some(true), true),
        ("allow", None, true),
    ] {
        let dir = folder("../character.png");
        let mut app = app_with(&dir, mode(mode_name));
        let got = outcome(&mut app, allow);
        assert_eq!(got.is_ok(), read, "{mode_name} {allow:?}: {got:?}");
        if let Err(message) = got {
            assert!(
                message.contains("u.cage.ron") && message.contains("`../character.png`"),
                "names the file and the path: {message}"
            );
        }
    }
}

#[test]
fn an_absolute_image_path_is_refused_and_one_inside_is_read() {
    let dir = folder("character.png");
    let mut app = app_with(&dir, UnapprovedPathMode::Forbid);
    assert_eq!(outcome(&mut app, None), Ok(()), "inside the folder");
    let absolute = dir.join("character.png").to_string_lossy().into_owned();
    let dir = folder(&absolute);
    let mut app = app_with(&dir, UnapprovedPathMode::Forbid);
    let refused = outcome(&mut app, None).unwrap_err();
    assert!(refused.contains(&absolute), "{refused}");
    // `sub/../character.png` stays inside: read.
    let dir = folder("sub/../character.png");
    let mut app = app_with(&dir, UnapprovedPathMode::Forbid);
    assert_eq!(outcome(&mut app, None), Ok(()));
}
