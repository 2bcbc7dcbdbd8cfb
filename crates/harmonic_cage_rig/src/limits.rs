//! What reading a rig file may cost: limits checked before the work they bound, so a hostile or
//! careless file is refused with an error that names the setting, never with an abort.
//!
//! An image's header claims its size before any pixel is decoded, and a decoder allocates the
//! whole image up front; a 69-byte PNG can claim 32 x (2^31 - 1) pixels. The sprite tessellation
//! visits every grid node it would make, and a solve allocates what its grid needs. Each has a
//! limit here, checked against what the file claims before anything is allocated.

use harmonic_cage::DEFAULT_MEMORY_BUDGET;

/// Most pixels an image may claim by default: 4096 x 4096 (a decoded RGBA image of that size is
/// 64 MiB, about what a game's largest single sprite texture takes on a GPU).
pub const DEFAULT_MAX_IMAGE_PIXELS: u64 = 1 << 24;

/// Most grid nodes a sprite tessellation may have by default: a 1024 x 1024 grid, far finer than
/// any cage resolution that binds it in well under a second.
pub const DEFAULT_MAX_SPRITE_NODES: u64 = 1 << 20;

/// Most parts a layered file may have by default: more than any layered character's slots or
/// art meshes (tens), few enough that a file cannot make a reader validate and solve without
/// end.
pub const DEFAULT_MAX_PARTS: usize = 256;

/// What reading and binding a rig may cost. [`Limits::default`] is chosen for a game: what one
/// rig may take on a player's machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most pixels (width x height) an image the file names may claim.
    pub max_image_pixels: u64,
    /// Most grid nodes a sprite tessellation may have.
    pub max_sprite_nodes: u64,
    /// Largest estimated solve, in bytes ([`harmonic_cage::BindSettings::memory_budget`]), of
    /// each part.
    pub memory_budget: u64,
    /// Most parts a layered file may have.
    pub max_parts: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_image_pixels: DEFAULT_MAX_IMAGE_PIXELS,
            max_sprite_nodes: DEFAULT_MAX_SPRITE_NODES,
            memory_budget: DEFAULT_MEMORY_BUDGET,
            max_parts: DEFAULT_MAX_PARTS,
        }
    }
}
