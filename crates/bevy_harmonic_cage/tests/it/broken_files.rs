//! The broken files in `tests/broken/` through the plugin: a game that loads one is told what
//! `harmonic-cage validate` says about it, in the same words. Both sides are compared with the
//! rig crate's own verdict on the file (the load error, or the findings of a file that loads),
//! which `validate` prints (the tool's tests walk the same folder through the tool).

use crate::common;

use std::path::Path;

use bevy::prelude::*;
use bevy_harmonic_cage::harmonic_cage_rig::{Limits, Rig};
use bevy_harmonic_cage::prelude::*;
use common::*;

#[test]
fn the_plugin_reports_what_validate_reports_for_every_broken_file() {
    let broken = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/broken");
    let dir = asset_dir("broken_files");
    let mut files = Vec::new();
    for entry in std::fs::read_dir(&broken).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        std::fs::copy(&path, dir.join(&name)).unwrap();
        if name.ends_with(".cage.ron") {
            files.push(name);
        }
    }
    files.sort();
    assert!(files.len() >= 14, "{files:?}");
    let mut app = app(&dir);
    collect::<RigFailed>(&mut app);
    collect::<RigWarning>(&mut app);
    let server = app.world().resource::<AssetServer>().clone();
    let rigs: Vec<(String, Entity)> = files
        .iter()
        .map(|name| {
            let handle: Handle<CageAsset> = server.load(name.clone());
            (
                name.clone(),
                app.world_mut().spawn(CageRig::new(handle)).id(),
            )
        })
        .collect();
    let settled = |app: &App, rig: Entity| {
        !matches!(
            status(app, rig),
            RigStatus::Pending | RigStatus::Solving { .. }
        )
    };
    let done = run_until(&mut app, |app| {
        rigs.iter().all(|(_, rig)| settled(app, *rig))
    });
    let waiting: Vec<(&String, RigStatus)> = rigs
        .iter()
        .filter(|(_, rig)| !settled(&app, *rig))
        .map(|(name, rig)| (name, status(&app, *rig)))
        .collect();
    assert!(done, "still waiting: {waiting:?}");
    for (name, rig) in &rigs {
        // What the rig crate says, which is what `validate` prints.
        let expected: Vec<String> = match Rig::load(&broken.join(name), &Limits::default()) {
            Err(e) => vec![e.to_string()[e.file().len()..].to_string()],
            Ok(rig) => rig.findings().iter().map(|f| format!(": {f}")).collect(),
        };
        assert!(
            !expected.is_empty(),
            "{name}: a broken file with nothing to say"
        );
        let failed: Vec<String> = seen::<RigFailed>(&app)
            .iter()
            .filter(|m| m.entity == *rig)
            .map(|m| {
                let error = m.error.cage_file_error().expect("a load error");
                error.to_string()[error.file().len()..].to_string()
            })
            .collect();
        let warned: Vec<String> = seen::<RigWarning>(&app)
            .iter()
            .filter(|m| m.entity == *rig)
            .map(|m| m.message[name.len()..].to_string())
            .collect();
        let reported = if failed.is_empty() { warned } else { failed };
        assert_eq!(reported, expected, "{name}");
    }
}
