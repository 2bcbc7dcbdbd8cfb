//! The paths a cage file implies: where its baked weights live, and where a path it names lies.

use std::path::Path;

/// The path of the baked weights next to a cage file: `hero.cage.ron` -> `hero.cage.weights`.
pub fn baked_path(cage_file: &str) -> String {
    let stem = cage_file.strip_suffix(".ron").unwrap_or(cage_file);
    format!("{stem}.weights")
}

/// A path named inside a cage file, resolved against the file's folder.
pub fn sibling(cage_file: &str, relative: &str) -> String {
    match Path::new(cage_file).parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(relative).to_string_lossy().into(),
        _ => relative.to_string(),
    }
}
