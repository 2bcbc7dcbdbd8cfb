//! Cage files: a broken file is an error message and the app keeps running; hot reload re-solves.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageAsset as Asset_, CageFileError};
use common::*;

#[test]
fn bad_files_name_the_file_the_position_and_the_vertex() {
    let err = Asset_::from_ron(
        "bad.cage.ron",
        "(cage: [(0.0, 0.0), (1.0, 0.0)], mesh: (positions: [], triangles: [])",
    )
    .unwrap_err();
    assert!(
        matches!(err, CageFileError::Syntax { line: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().starts_with("bad.cage.ron:1:"), "{err}");

    let err = Asset_::from_ron(
        "few.cage.ron",
        "(cage: [(0.0, 0.0), (1.0, 0.0)], mesh: (positions: [], triangles: []))",
    )
    .unwrap_err();
    assert!(
        err.to_string().contains("few.cage.ron") && err.to_string().contains("at least 3"),
        "{err}"
    );

    let bowtie = "(cage: [(0.0, 0.0), (2.0, 2.0), (2.0, 0.0), (0.0, 2.0)], mesh: (positions: [], triangles: []))";
    let err = Asset_::from_ron("bowtie.cage.ron", bowtie).unwrap_err();
    assert!(
        err.to_string().contains("edge 0") && err.to_string().contains("edge 2"),
        "{err}"
    );

    let outside = "(cage: [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)], mesh: (positions: [(0.9, 0.1), (5.0, 5.0), (0.8, 0.1)], triangles: [(0, 1, 2)]))";
    let err = Asset_::from_ron("outside.cage.ron", outside).unwrap_err();
    assert!(err.to_string().contains("vertex 1"), "{err}");
}

#[test]
fn a_broken_file_is_a_message_and_the_app_keeps_running() {
    let dir = asset_dir("broken");
    std::fs::write(
        dir.join("bad.cage.ron"),
        "(cage: [(0.0, 0.0)], mesh: (positions: [], triangles: []))",
    )
    .unwrap();
    let mut app = app(&dir);
    collect::<RigFailed>(&mut app);
    let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("bad.cage.ron");
    let rig = app.world_mut().spawn(CageRig::new(handle)).id();
    let error = failed(&mut app, rig);
    // The load failure as Bevy reports it, holding the cage file's own error.
    assert!(matches!(*error, CageRigError::Load(_)), "{error:?}");
    assert!(
        matches!(error.cage_file_error(), Some(CageFileError::Cage { .. })),
        "{error:?}"
    );
    let text = error.to_string();
    assert!(
        text.contains("bad.cage.ron") && text.contains("at least 3"),
        "{text}"
    );
    for _ in 0..10 {
        app.update();
    }
    let seen = seen::<RigFailed>(&app);
    assert_eq!(seen.len(), 1, "one message, not one a frame: {seen:?}");
    assert_eq!(seen[0].entity, rig);
    // The status and the message share one error value.
    assert!(std::sync::Arc::ptr_eq(&seen[0].error, &error));
}

#[test]
fn hot_reload_resolves_and_keeps_the_last_good_version() {
    let (dir, mut app, handle, rig) = ready_rig("reload", &u_file(32, 8.0), |_| {});
    let path = dir.join("u.cage.ron");
    let cage_top = |app: &App| asset(app, &handle).cage.vertices()[2].y;
    assert_eq!(cage_top(&app), 8.0);

    // A changed file (shorter right leg) re-solves: a new binding arrives. (Bevy announces the
    // reloaded asset after the plugin's stages, so for one frame the new file is loaded and the
    // rig still `Ready` with the old binding; waiting for the status alone would be a race.)
    let binding = |app: &App| app.world().get::<RigBinding>(rig).unwrap().binding.clone();
    let first = binding(&app).expect("solved");
    std::fs::write(&path, u_file(32, 6.0)).unwrap();
    app.world().resource::<AssetServer>().reload("u.cage.ron");
    assert!(run_until(&mut app, |app| {
        status(app, rig) == RigStatus::Ready
            && binding(app).is_some_and(|b| !std::sync::Arc::ptr_eq(&b, &first))
    }));
    assert_eq!(cage_top(&app), 6.0);
    for _ in 0..10 {
        app.update();
        assert_eq!(
            status(&app, rig),
            RigStatus::Ready,
            "no second solve of one reload"
        );
    }
    assert_eq!(
        app.world().get::<CagePose>(rig).unwrap().0[2].y,
        6.0,
        "a rig at rest follows its rest cage"
    );

    // A broken file keeps the last good version in use.
    std::fs::write(&path, "(cage: [").unwrap();
    app.world().resource::<AssetServer>().reload("u.cage.ron");
    assert!(run_until(&mut app, |app| matches!(
        status(app, rig),
        RigStatus::Stale { .. }
    )));
    assert_eq!(cage_top(&app), 6.0);
}

#[test]
fn changing_only_the_solver_settings_resolves() {
    // The same cage and mesh at another resolution: a reload re-solves with the new settings.
    let (dir, mut app, _, rig) = ready_rig("settings", &u_file(32, 8.0), |_| {});
    let solved = |app: &App| app.world().get::<RigBinding>(rig).unwrap().clone();
    let first = solved(&app);
    std::fs::write(dir.join("u.cage.ron"), u_file(16, 8.0)).unwrap();
    app.world().resource::<AssetServer>().reload("u.cage.ron");
    assert!(run_until(&mut app, |app| solved(app).cells != first.cells));
    let second = solved(&app);
    assert_eq!(status(&app, rig), RigStatus::Ready);
    assert!(
        second.cells.0 < first.cells.0,
        "{:?} then {:?}",
        first.cells,
        second.cells
    );
    assert!(second.interior < first.interior);
}

/// How many times each lifecycle event reached the rig's own observers.
#[derive(Resource, Default, Debug, PartialEq)]
struct Observed {
    ready: usize,
    failed: usize,
}

#[test]
fn observers_on_the_rig_see_ready_and_failed() {
    let dir = asset_dir("observers");
    std::fs::write(dir.join("good.cage.ron"), u_file(16, 8.0)).unwrap();
    std::fs::write(
        dir.join("bad.cage.ron"),
        "(cage: [(0.0, 0.0)], mesh: (positions: [], triangles: []))",
    )
    .unwrap();
    let mut app = app(&dir);
    app.init_resource::<Observed>();
    collect::<RigReady>(&mut app);
    let server = app.world().resource::<AssetServer>().clone();
    let spawn = |app: &mut App, file: &str| {
        app.world_mut()
            .spawn(CageRig::new(server.load(file.to_string())))
            .observe(|_: On<RigReady>, mut seen: ResMut<Observed>| seen.ready += 1)
            .observe(|_: On<RigFailed>, mut seen: ResMut<Observed>| seen.failed += 1)
            .id()
    };
    let good = spawn(&mut app, "good.cage.ron");
    assert!(run_until(&mut app, |app| status(app, good) == RigStatus::Ready));
    app.update();
    assert_eq!(
        *app.world().resource::<Observed>(),
        Observed {
            ready: 1,
            failed: 0
        }
    );
    assert_eq!(seen::<RigReady>(&app), &[RigReady { entity: good }]);
    let bad = spawn(&mut app, "bad.cage.ron");
    assert!(run_until(&mut app, |app| matches!(
        status(app, bad),
        RigStatus::Failed { .. }
    )));
    for _ in 0..5 {
        app.update();
    }
    // Each observer saw its own rig's event once; the good rig's observers saw no failure.
    assert_eq!(
        *app.world().resource::<Observed>(),
        Observed {
            ready: 1,
            failed: 1
        }
    );
}
