//! Saving a pose as a keyframe of the character's cage file: an [`Edit::SetKey`] of the editor's
//! document, saved to the file's own path. [`write_keyframe`] is the same edit on a file with no
//! Bevy state (a file, a pose, a clip, a time, a path), public so that the integration tests can
//! check what the editor writes without opening a window.

use bevy::prelude::*;
use bevy_harmonic_cage::CageFile;

use super::{Document, Edit};

/// Sets the key at `time` of `clip` to `pose` in `document` and saves it to its path; the path
/// written, or why not (the document is then as it was, or edited but not saved).
pub(super) fn save_keyframe(
    document: &mut Document,
    pose: &[Vec2],
    clip: &str,
    time: f32,
) -> std::result::Result<String, String> {
    let edit = Edit::SetKey {
        clip: clip.to_string(),
        time,
        pose: pose.to_vec(),
    };
    document.apply(&edit).map_err(|e| e.to_string())?;
    document.save().map_err(|e| e.to_string())?;
    Ok(document.path().display().to_string())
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
    if pose.len() != file.cage.len() {
        return Err(format!(
            "a key needs {} vertices (got {})",
            file.cage.len(),
            pose.len()
        ));
    }
    let mut file = file.clone();
    Edit::SetKey {
        clip: clip.to_string(),
        time,
        pose: pose.to_vec(),
    }
    .apply(&mut file)?;
    let text = format!(
        "// Saved by the harmonic_cage rigging editor.\n{}\n",
        file.to_ron()
    );
    let name = path.display().to_string();
    bevy_harmonic_cage::harmonic_cage_rig::parse(&name, &text).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{name}: {e}"))
}
