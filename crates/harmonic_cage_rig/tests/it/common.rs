//! What the test modules share: a rig file's text loaded as the game loads it.

use harmonic_cage_rig::{CageFileError, Limits, Rig, parse};

/// `text` parsed and validated as `t.cage.ron`, with the default limits and no image.
pub fn load(text: &str) -> Result<Rig, CageFileError> {
    load_with_image(text, None)
}

/// The same, with the bytes of the sprite image the file names.
pub fn load_with_image(text: &str, image: Option<&[u8]>) -> Result<Rig, CageFileError> {
    Rig::from_file(
        "t.cage.ron",
        parse("t.cage.ron", text)?,
        image,
        &Limits::default(),
    )
}
