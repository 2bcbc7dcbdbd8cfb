//! Saving a pose as a keyframe back into the character's cage file. [`write_keyframe`] is the
//! part without Bevy state (a file, a pose, a clip, a time, a path), public so that the
//! integration tests can check what the editor writes without opening a window.

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageFile, ClipSpec, KeySpec};

use crate::CHARACTER;

/// Adds (or replaces) the key at `time` of `clip` with `pose` and writes the file back.
pub(super) fn save_keyframe(
    assets: &mut Assets<CageAsset>,
    rig: &CageRig,
    pose: &[Vec2],
    clip: &str,
    time: f32,
) -> std::result::Result<String, String> {
    let asset = assets
        .get(&rig.asset)
        .ok_or("the cage file is not loaded")?;
    let path = std::path::Path::new(&crate::asset_root()).join(CHARACTER);
    write_keyframe(&asset.rig.file, pose, clip, time, &path)?;
    Ok(path.display().to_string())
}

/// `file` with the key at `time` of `clip` set to `pose` (added, or replacing a key at that time;
/// keys stay sorted), written to `path`. The text is parsed back before the file is replaced, so
/// a failure leaves the file on disk as it was.
pub fn write_keyframe(
    file: &CageFile,
    pose: &[Vec2],
    clip: &str,
    time: f32,
    path: &std::path::Path,
) -> std::result::Result<(), String> {
    if clip.trim().is_empty() {
        return Err("give the clip a name".into());
    }
    if pose.len() != file.cage.len() || !time.is_finite() || time < 0.0 {
        return Err(format!(
            "a key needs {} vertices and a time of at least 0 (got {} and {time})",
            file.cage.len(),
            pose.len()
        ));
    }
    let mut file = file.clone();
    let keys = &mut file
        .clips
        .entry(clip.to_string())
        .or_insert_with(|| ClipSpec {
            looping: false,
            keys: Vec::new(),
        })
        .keys;
    keys.retain(|k| (k.time - time).abs() > 1e-4);
    let at = keys.partition_point(|k| k.time < time);
    let rounded = |x: f32| (x * 100.0).round() / 100.0;
    keys.insert(
        at,
        KeySpec {
            time,
            pose: pose.iter().map(|p| (rounded(p.x), rounded(p.y))).collect(),
        },
    );
    let text = format!(
        "// Saved by the rigging editor (examples/character.rs).\n{}\n",
        file.to_ron()
    );
    let name = path.display().to_string();
    bevy_harmonic_cage::harmonic_cage_rig::parse(&name, &text).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{name}: {e}"))
}
