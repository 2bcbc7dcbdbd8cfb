//! A rig whose mesh comes from a sprite image, baked weights next to a cage file (used when they
//! match, refused with a reason when stale), and solve progress.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage::{self, MeanValueCoordinates, write_baked};
use bevy_harmonic_cage::prelude::*;
use common::*;

#[test]
fn a_sprite_rig_is_tessellated_from_its_image_and_solved() {
    let dir = character_copy("sprite");
    let mut app = app(&dir);
    let (handle, rig) = spawn_character(&mut app, ());
    let mut seen = Vec::new();
    assert!(
        run_until(&mut app, |app| {
            if let RigStatus::Solving { progress } = status(app, rig) {
                seen.push(progress);
            }
            status(app, rig) == RigStatus::Ready
        }),
        "{:?}",
        status(&app, rig)
    );
    assert!(
        seen.windows(2).all(|w| w[0] <= w[1]),
        "progress only moves forward: {seen:?}"
    );
    assert!(seen.iter().all(|p| (0.0..=1.0).contains(p)));
    let asset = asset(&app, &handle);
    assert!(
        asset.positions.len() > 1000,
        "{} vertices",
        asset.positions.len()
    );
    assert_eq!(mesh_positions(&mut app, rig).len(), asset.positions.len());
    assert!(
        asset.texture.is_some(),
        "the sprite's image is the rig's texture"
    );
    assert!(asset.uvs.is_some());
}

#[test]
fn baked_weights_next_to_the_file_are_used_and_stale_ones_refused() {
    let dir = asset_dir("baked");
    std::fs::write(dir.join("u.cage.ron"), u_file(48, 8.0)).unwrap();
    // Weights that match the file's key but are not what the solve gives (mean value ones): if the
    // rig deforms with them, it used the baked file and did not solve.
    let rig_file =
        bevy_harmonic_cage::Rig::load(&dir.join("u.cage.ron"), &Default::default()).unwrap();
    let mvc = harmonic_cage::Binding::new(
        &MeanValueCoordinates::new(rig_file.cage.clone()),
        &rig_file.rest_mesh(),
        harmonic_cage::Outside::Error,
    )
    .unwrap();
    std::fs::write(
        dir.join("u.cage.weights"),
        write_baked(&mvc, rig_file.bake_key()).unwrap(),
    )
    .unwrap();
    // A second file whose baked weights were made for another resolution: stale.
    std::fs::write(dir.join("v.cage.ron"), u_file(64, 8.0)).unwrap();
    std::fs::write(
        dir.join("v.cage.weights"),
        write_baked(&mvc, rig_file.bake_key()).unwrap(),
    )
    .unwrap();

    let mut app = app(&dir);
    let server = app.world().resource::<AssetServer>().clone();
    let (u, v): (Handle<CageAsset>, Handle<CageAsset>) =
        (server.load("u.cage.ron"), server.load("v.cage.ron"));
    let a = app.world_mut().spawn(CageRig::new(u.clone())).id();
    let b = app.world_mut().spawn(CageRig::new(v.clone())).id();
    assert!(run_until(&mut app, |app| status(app, a)
        == RigStatus::Ready
        && status(app, b) == RigStatus::Ready));
    assert!(asset(&app, &u).baked.is_some());
    let refused = asset(&app, &v)
        .baked_refused
        .expect("the stale file is refused");
    assert!(refused.contains("re-bake"), "{refused}");

    let mut pose = app.world().get::<CagePose>(a).unwrap().0.clone();
    pose[6].x += 0.3;
    pose[7].x += 0.3;
    app.world_mut().get_mut::<CagePose>(a).unwrap().0 = pose.clone();
    app.world_mut().get_mut::<CagePose>(b).unwrap().0 = pose.clone();
    app.update();
    assert_eq!(
        mesh_positions(&mut app, a),
        mvc.deform(&pose).unwrap(),
        "baked weights used"
    );
    let solved = asset(&app, &v).bind().unwrap();
    assert_eq!(
        mesh_positions(&mut app, b),
        solved.deform(&pose).unwrap(),
        "stale file ignored"
    );
}
