//! The plugin at run time, off the happy path: a rig's file swapped for another, reloads that keep
//! the vertex count, reloads that break the file, bursts of edits, and levels loaded and unloaded.

use crate::common;

use bevy::prelude::*;
use bevy_harmonic_cage::SolveStats;
use bevy_harmonic_cage::prelude::*;
use common::*;

/// A square cage around a 2 x 2 vertex quad, with the quad's triangles split along `diagonal`
/// (0: 0-2, 1: 1-3), UVs scaled by `uv`, and the cage's top-right corner at `corner`.
fn quad_file(diagonal: u32, uv: f32, corner: f32, cells: u32) -> String {
    let triangles = if diagonal == 0 {
        "[(0, 1, 2), (0, 2, 3)]"
    } else {
        "[(0, 1, 3), (1, 2, 3)]"
    };
    format!(
        r#"(
    cage: [(0.0, 0.0), (4.0, 0.0), ({corner}, {corner}), (0.0, 4.0)],
    mesh: (
        positions: [(1.0, 1.0), (3.0, 1.0), (3.0, 3.0), (1.0, 3.0)],
        triangles: {triangles},
        uvs: Some([(0.0, 0.0), ({uv}, 0.0), ({uv}, {uv}), (0.0, {uv})]),
    ),
    solver: (method: Harmonic, cells: {cells}, tolerance: 1e-10),
)"#
    )
}

fn mesh_of(app: &App, rig: Entity) -> Mesh {
    let handle = &app.world().get::<bevy::mesh::Mesh2d>(rig).unwrap().0;
    app.world()
        .resource::<Assets<Mesh>>()
        .get(handle)
        .unwrap()
        .clone()
}

fn indices(mesh: &Mesh) -> Vec<u32> {
    mesh.indices().unwrap().iter().map(|i| i as u32).collect()
}

fn uvs(mesh: &Mesh) -> Vec<[f32; 2]> {
    match mesh.attribute(Mesh::ATTRIBUTE_UV_0) {
        Some(bevy::mesh::VertexAttributeValues::Float32x2(uvs)) => uvs.clone(),
        other => panic!("UVs: {other:?}"),
    }
}

fn binding(app: &App, rig: Entity) -> Option<std::sync::Arc<harmonic_cage::Binding>> {
    app.world().get::<RigBinding>(rig)?.binding.clone()
}

fn reload(app: &mut App, dir: &std::path::Path, text: &str) {
    std::fs::write(dir.join("u.cage.ron"), text).unwrap();
    app.world().resource::<AssetServer>().reload("u.cage.ron");
}

/// Runs until the rig has a binding other than `old`, and is ready.
fn rebound(app: &mut App, rig: Entity, old: &std::sync::Arc<harmonic_cage::Binding>) -> bool {
    run_until(app, |app| {
        status(app, rig) == RigStatus::Ready
            && binding(app, rig).is_some_and(|b| !std::sync::Arc::ptr_eq(&b, old))
    })
}

#[test]
fn swapping_the_file_rebinds_rebuilds_the_mesh_and_resets_the_pose() {
    let (dir, mut app, _, rig) = ready_rig("swap", &u_file(16, 8.0), collect::<RigReady>);
    std::fs::write(dir.join("other.cage.ron"), quad_file(1, 0.5, 4.0, 16)).unwrap();
    let first = binding(&app, rig).unwrap();
    // A user pose of the first file: swapped away with it.
    let mut posed = pose(&app, rig);
    posed[6].x += 0.2;
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = posed;
    app.update();
    let other: Handle<CageAsset> = app.world().resource::<AssetServer>().load("other.cage.ron");
    app.world_mut().get_mut::<CageRig>(rig).unwrap().asset = other.clone();
    assert!(rebound(&mut app, rig, &first));

    let asset = asset(&app, &other);
    let bound = binding(&app, rig).unwrap();
    assert_eq!(bound.cage_vertices(), 4);
    assert_eq!(bound.mesh_vertices(), 4);
    assert_eq!(
        pose(&app, rig),
        asset.rest_pose(),
        "the new file's rest cage"
    );
    let mesh = mesh_of(&app, rig);
    assert_eq!(indices(&mesh), vec![0, 1, 3, 1, 2, 3]);
    assert_eq!(uvs(&mesh)[2], [0.5, 0.5]);
    let positions = mesh_positions(&mut app, rig);
    for (p, q) in positions.iter().zip(&asset.positions) {
        assert!(p.distance(*q) < 1e-5, "{p} vs {q}: the new mesh at rest");
    }
    assert_eq!(
        take_seen::<RigReady>(&mut app).len(),
        2,
        "one ready per binding"
    );
}

#[test]
fn a_reload_keeping_the_vertex_count_brings_new_triangles_uvs_and_rest_pose() {
    let (dir, mut app, handle, rig) = ready_rig("same_count", &quad_file(0, 1.0, 4.0, 16), |_| {});
    let first = binding(&app, rig).unwrap();
    assert_eq!(indices(&mesh_of(&app, rig)), vec![0, 1, 2, 0, 2, 3]);
    // The same four vertices, the other diagonal, other UVs and a moved cage corner.
    reload(&mut app, &dir, &quad_file(1, 0.25, 5.0, 16));
    assert!(rebound(&mut app, rig, &first));
    let mesh = mesh_of(&app, rig);
    assert_eq!(indices(&mesh), vec![0, 1, 3, 1, 2, 3]);
    assert_eq!(uvs(&mesh)[1], [0.25, 0.0]);
    // The rig was at rest: it is at the new rest, not posed as the old rest cage.
    assert_eq!(pose(&app, rig)[2], Vec2::new(5.0, 5.0));
    assert_eq!(pose(&app, rig), asset(&app, &handle).rest_pose());
    let positions = mesh_positions(&mut app, rig);
    for (p, q) in positions.iter().zip(&asset(&app, &handle).positions) {
        assert!(p.distance(*q) < 1e-5, "{p} vs {q}");
    }

    // A posed rig keeps its pose through a reload of the same vertex count.
    let second = binding(&app, rig).unwrap();
    let mut posed = pose(&app, rig);
    posed[2] = Vec2::new(4.5, 4.2);
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = posed.clone();
    reload(&mut app, &dir, &quad_file(0, 1.0, 4.5, 16));
    assert!(rebound(&mut app, rig, &second));
    assert_eq!(pose(&app, rig), posed, "the user's pose is kept");
}

#[test]
fn a_broken_reload_is_reported_and_the_rig_runs_on_the_last_good_version() {
    #[derive(Resource, Default)]
    struct Observed(Vec<String>);
    let (dir, mut app, handle, rig) = ready_rig("stale", &quad_file(0, 1.0, 4.0, 16), |app| {
        collect::<RigFailed>(app);
        app.init_resource::<Observed>();
    });
    app.world_mut()
        .entity_mut(rig)
        .observe(|event: On<RigFailed>, mut seen: ResMut<Observed>| {
            seen.0.push(event.error.to_string())
        });
    let first = binding(&app, rig).unwrap();
    reload(&mut app, &dir, "(\n    cage: [(0.0, 0.0), (1.0,, 0.0)],\n)");
    assert!(run_until(&mut app, |app| matches!(
        status(app, rig),
        RigStatus::Stale { .. }
    )));
    for _ in 0..5 {
        app.update();
    }
    let RigStatus::Stale { error } = status(&app, rig) else {
        unreachable!()
    };
    let file = error.cage_file_error().expect("the cage file's own error");
    assert!(
        matches!(
            file,
            bevy_harmonic_cage::CageFileError::Syntax { line: 2, .. }
        ),
        "{file}"
    );
    assert!(error.to_string().contains("u.cage.ron:2:"), "{error}");
    let seen = take_seen::<RigFailed>(&mut app);
    assert_eq!(seen.len(), 1, "one message per failure: {seen:?}");
    assert!(std::sync::Arc::ptr_eq(&seen[0].error, &error));
    assert_eq!(
        app.world().resource::<Observed>().0,
        vec![error.to_string()]
    );
    // The last good version stays in use: the same binding, still deforming.
    assert!(std::sync::Arc::ptr_eq(&binding(&app, rig).unwrap(), &first));
    assert_eq!(asset(&app, &handle).cage.len(), 4);
    let mut posed = pose(&app, rig);
    posed[2] = Vec2::new(4.4, 4.4);
    app.world_mut().get_mut::<CagePose>(rig).unwrap().0 = posed;
    app.update();
    assert!(
        mesh_positions(&mut app, rig)[2].x > 3.05,
        "the stale rig still deforms"
    );

    // The file mended: bound again, ready.
    reload(&mut app, &dir, &quad_file(1, 1.0, 4.0, 16));
    assert!(rebound(&mut app, rig, &first));
    assert_eq!(status(&app, rig), RigStatus::Ready);
}

#[test]
fn a_burst_of_edits_ends_bound_to_the_last_with_at_most_two_solves_run() {
    // A solve long enough (a few hundred milliseconds) that the edits overtake it.
    let (dir, mut app, handle, rig) = ready_rig("burst", &u_file(64, 8.0), |_| {});
    let before = app.world().resource::<SolveStats>().clone();
    let first = binding(&app, rig).unwrap();
    for edit in 0..10 {
        let top = 7.0 - 0.1 * edit as f32;
        reload(&mut app, &dir, &u_file_on(600, top, "Multigrid"));
        // Each edit lands (is loaded and counted) before the next is written.
        assert!(run_until(&mut app, |app| {
            app.world()
                .resource::<Assets<CageAsset>>()
                .get(&handle)
                .unwrap()
                .cage
                .vertices()[2]
                .y
                == f64::from(top)
        }));
        app.update();
    }
    assert!(rebound(&mut app, rig, &first));
    let after = app.world().resource::<SolveStats>().clone();
    let bound = app.world().get::<RigBinding>(rig).unwrap();
    assert_eq!(
        asset(&app, &handle).cage.vertices()[2].y,
        f64::from(7.0 - 0.1 * 9.0f32)
    );
    assert!(bound.cells.0 > 64, "bound to an edit, at its resolution");
    assert_eq!(
        after.started - before.started,
        10,
        "{before:?} -> {after:?}"
    );
    assert!(
        after.completed - before.completed <= 2,
        "at most two of ten solves ran to their end: {before:?} -> {after:?}"
    );
    assert!(after.cancelled - before.cancelled >= 8);
    for _ in 0..20 {
        app.update();
    }
    let settled = app.world().resource::<SolveStats>();
    assert_eq!((settled.running, settled.kept), (0, 1), "{settled:?}");
}

#[test]
fn unloading_a_file_frees_its_solve_and_cancels_a_running_one() {
    let dir = asset_dir("unload");
    std::fs::write(dir.join("u.cage.ron"), u_file(16, 8.0)).unwrap();
    std::fs::write(dir.join("slow.cage.ron"), u_file_on(800, 8.0, "Multigrid")).unwrap();
    let mut app = app(&dir);
    for round in 0..3 {
        let server = app.world().resource::<AssetServer>().clone();
        let rig = app
            .world_mut()
            .spawn(CageRig::new(server.load("u.cage.ron")))
            .id();
        assert!(run_until(&mut app, |app| status(app, rig) == RigStatus::Ready));
        let slow = app
            .world_mut()
            .spawn(CageRig::new(server.load("slow.cage.ron")))
            .id();
        assert!(run_until(&mut app, |app| matches!(
            status(app, slow),
            RigStatus::Solving { .. }
        )));
        let held = app.world().resource::<SolveStats>().clone();
        assert_eq!((held.kept, held.running), (1, 1), "round {round}: {held:?}");
        app.world_mut().entity_mut(rig).despawn();
        app.world_mut().entity_mut(slow).despawn();
        assert!(
            run_until(&mut app, |app| {
                let stats = app.world().resource::<SolveStats>();
                stats.kept == 0 && stats.running == 0
            }),
            "round {round}: {:?}",
            app.world().resource::<SolveStats>()
        );
        assert_eq!(app.world().resource::<Assets<Mesh>>().len(), 0);
    }
    let stats = app.world().resource::<SolveStats>();
    assert_eq!(
        stats.cancelled, 3,
        "the slow solve, once a round: {stats:?}"
    );
}
