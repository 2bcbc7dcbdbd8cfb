//! Loading and unloading a level must not grow memory: a rig's file, its solve, its weights and
//! its mesh are all freed when the last rig of it goes. A test binary of its own, because it
//! counts every live byte of the process through the global allocator (other tests running
//! beside it would blur the count).

use std::alloc::{GlobalAlloc, Layout, System};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicIsize, Ordering};

use bevy::prelude::*;
use bevy_harmonic_cage::SolveStats;
use bevy_harmonic_cage::prelude::*;

/// The system allocator, counting the bytes it holds.
struct Counting;

static LIVE: AtomicIsize = AtomicIsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: the caller's layout, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        // SAFETY: `ptr` came from `alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(
            new_size as isize - layout.size() as isize,
            Ordering::Relaxed,
        );
        // SAFETY: as for `realloc` itself.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A square cage around a 142 x 142 vertex grid mesh (20 164 vertices).
fn big_file() -> String {
    const N: u32 = 142;
    let mut text = String::from(
        "(cage: [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)],\nmesh: (positions: [",
    );
    for j in 0..N {
        for i in 0..N {
            let at = |k: u32| 0.5 + 9.0 * k as f32 / (N - 1) as f32;
            write!(text, "({}, {}),", at(i), at(j)).unwrap();
        }
    }
    text.push_str("], triangles: [");
    for j in 0..N - 1 {
        for i in 0..N - 1 {
            let v = j * N + i;
            write!(
                text,
                "({}, {}, {}), ({}, {}, {}),",
                v,
                v + 1,
                v + N + 1,
                v,
                v + N + 1,
                v + N
            )
            .unwrap();
        }
    }
    text.push_str("]),\nsolver: (method: Harmonic, cells: 32),\n)");
    text
}

fn live() -> isize {
    LIVE.load(Ordering::Relaxed)
}

#[test]
fn ten_rounds_of_loading_and_unloading_a_big_rig_hold_no_more_than_two() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("big.cage.ron"), big_file()).unwrap();
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.path().to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::mesh::MeshPlugin,
        bevy::animation::AnimationPlugin,
        bevy::transform::TransformPlugin,
        HarmonicCagePlugins,
    ));
    let run_until = |app: &mut App, done: &dyn Fn(&App) -> bool| {
        for _ in 0..5000 {
            app.update();
            if done(app) {
                return true;
            }
            std::thread::yield_now();
        }
        false
    };
    let mut after = Vec::new();
    let mut bound = 0;
    for round in 0..10 {
        let handle: Handle<CageAsset> = app.world().resource::<AssetServer>().load("big.cage.ron");
        let rig = app.world_mut().spawn(CageRig::new(handle)).id();
        assert!(
            run_until(&mut app, &|app| *app.world().get::<RigStatus>(rig).unwrap()
                == RigStatus::Ready),
            "round {round}: {:?}",
            app.world().get::<RigStatus>(rig)
        );
        bound = app
            .world()
            .get::<RigBinding>(rig)
            .unwrap()
            .binding
            .as_ref()
            .unwrap()
            .mesh_vertices();
        app.world_mut().entity_mut(rig).despawn();
        assert!(run_until(&mut app, &|app| {
            let stats = app.world().resource::<SolveStats>();
            app.world().resource::<Assets<CageAsset>>().is_empty()
                && app.world().resource::<Assets<Mesh>>().is_empty()
                && stats.kept == 0
                && stats.running == 0
        }));
        for _ in 0..10 {
            app.update();
        }
        after.push(live());
    }
    assert_eq!(bound, 142 * 142);
    // One round's weights alone are 20 164 rows of 4 weights (645 KB), its mesh as much again: a
    // leak of anything a round made would show eight times over between rounds 2 and 10.
    let growth = after[9] - after[1];
    println!("live bytes after each round: {after:?}; rounds 2 to 10: {growth:+} B");
    assert!(
        growth < 256 * 1024,
        "rounds 2 to 10 grew the heap by {growth} B: {after:?}"
    );
}
