//! Range checks of every number a file gives, before any of them is used: the loader and
//! `harmonic-cage validate` both run them (through [`crate::Rig::from_file`]), so they refuse
//! the same files with the same words.

use crate::file::{CageFile, FORMAT_VERSION};

/// Most grid cells along the cage's longer side: a grid of 65536 x 65536 cells is four billion
/// nodes, past any memory budget; a larger value is a typo (or `u32::MAX`), not a resolution.
pub const MAX_CELLS: u32 = 1 << 16;

/// The smallest `solver.tolerance` a file may ask for: every solver reaches it (the core's tests
/// solve to it with the direct and the multigrid solver), where a tolerance near double
/// precision's round-off (about 1e-15 relative) would fail the solve after it ran.
pub const MIN_TOLERANCE: f64 = 1e-13;

/// The first setting out of range, as `(field, problem)`.
pub(crate) fn check_settings(file: &CageFile) -> Result<(), (String, String)> {
    if !(1..=FORMAT_VERSION).contains(&file.version) {
        return Err((
            "version".into(),
            format!(
                "this reader knows format version{} {}, the file is version {}{}",
                if FORMAT_VERSION > 1 { "s 1 to" } else { "" },
                FORMAT_VERSION,
                file.version,
                if file.version > FORMAT_VERSION {
                    " (written by a newer harmonic_cage: update it to read this file)"
                } else {
                    ""
                }
            ),
        ));
    }
    let solver = &file.solver;
    if !(4..=MAX_CELLS).contains(&solver.cells) {
        return Err((
            "solver.cells".into(),
            format!("must be between 4 and {MAX_CELLS}, got {}", solver.cells),
        ));
    }
    let tolerance = solver.tolerance;
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
        return Err((
            "solver.tolerance".into(),
            format!("must be a number between 0 and 1 (exclusive), got {tolerance}"),
        ));
    }
    if tolerance < MIN_TOLERANCE {
        return Err((
            "solver.tolerance".into(),
            format!(
                "must be at least {MIN_TOLERANCE:e}, got {tolerance:e}: the solve's residual does \
                 not fall below about 1e-15 in double precision, so a smaller tolerance fails \
                 the solve"
            ),
        ));
    }
    points("cage", &file.cage)?;
    if let Some(mesh) = &file.mesh {
        points("mesh.positions", &mesh.positions)?;
        if let Some(uvs) = &mesh.uvs {
            points("mesh.uvs", uvs)?;
        }
    }
    if let Some(sprite) = &file.sprite {
        for (field, value) in [
            ("sprite.size.0", sprite.size.0),
            ("sprite.size.1", sprite.size.1),
            ("sprite.spacing", sprite.spacing),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err((
                    field.into(),
                    format!("must be a positive number, {}", got(value)),
                ));
            }
        }
        points("sprite.center", &[sprite.center])?;
        let threshold = sprite.threshold;
        if !(0.0..=1.0).contains(&threshold) {
            return Err((
                "sprite.threshold".into(),
                format!("must be between 0 and 1, {}", got(threshold)),
            ));
        }
    }
    for (name, clip) in &file.clips {
        for (k, key) in clip.keys.iter().enumerate() {
            if !key.time.is_finite() {
                return Err((
                    format!("clips.{name}.keys[{k}].time"),
                    format!("must be a finite number, {}", got(key.time)),
                ));
            }
            points(&format!("clips.{name}.keys[{k}].pose"), &key.pose)?;
        }
    }
    Ok(())
}

/// Every point of a list finite, or the first that is not, by index.
fn points(field: &str, points: &[(f32, f32)]) -> Result<(), (String, String)> {
    for (i, &(x, y)) in points.iter().enumerate() {
        if let Some(bad) = [x, y].into_iter().find(|v| !v.is_finite()) {
            return Err((
                format!("{field}[{i}]"),
                format!("({x}, {y}) is not a finite point: {}", got(bad)),
            ));
        }
    }
    Ok(())
}

/// How to say a value: an infinity in a file of `f32`s is almost always a number too large for
/// `f32` (about 3.4e38), which the parser rounds to infinity.
pub(crate) fn got(value: f32) -> String {
    if value.is_infinite() {
        format!("got {value} (a number beyond f32's range, about 3.4e38, reads as infinity)")
    } else {
        format!("got {value}")
    }
}
