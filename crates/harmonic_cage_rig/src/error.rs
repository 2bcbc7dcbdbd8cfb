//! Why a cage file was refused: [`CageFileError`], one variant per kind of fault, each naming the
//! file and, where there is one, the line, field, vertex, clip or key at fault.

use glam::Vec2;
use harmonic_cage::{CageError, Problem, SettingsError};
use thiserror::Error;

use crate::image::ImageError;
use crate::sprite::SpriteError;

/// Why a cage file was refused. Every variant names the file.
#[derive(Debug, Error)]
pub enum CageFileError {
    /// The file (or the image it names) could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The file that could not be read.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid RON for a cage file.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The cage file.
        file: String,
        /// Line RON reports (1-based).
        line: usize,
        /// Column RON reports (1-based).
        column: usize,
        /// What RON says.
        message: String,
    },
    /// The cage itself is invalid (too few vertices, self-intersection, ...).
    #[error("{file}: cage: {source}")]
    Cage {
        /// The cage file.
        file: String,
        /// What is wrong, with the vertex or edges at fault.
        source: CageError,
    },
    /// Two consecutive cage vertices are equal as `f32`, at a magnitude where `f32` cannot tell
    /// apart numbers much closer than the cage is large: the file's numbers may differ, and
    /// the parser merged them (a cage at 1e7 +/- 0.5, say).
    #[error(
        "{file}: cage: {source}, but f32 (the file's number type) resolves only {spacing:e} \
         there, so the file may give them apart: move the cage nearer the origin"
    )]
    Precision {
        /// The cage file.
        file: String,
        /// The repeated vertices.
        source: CageError,
        /// The distance between neighbouring `f32` values at the vertex.
        spacing: f32,
    },
    /// The mesh does not fit the cage, or names missing vertices.
    #[error("{file}: mesh: {problem}")]
    Mesh {
        /// The cage file.
        file: String,
        /// What is wrong, with its index.
        problem: Problem,
    },
    /// The mesh's arrays disagree, or the file gives no mesh or two.
    #[error("{file}: mesh: {problem}")]
    MeshShape {
        /// The cage file.
        file: String,
        /// What is wrong.
        problem: String,
    },
    /// The sprite could not be tessellated.
    #[error("{file}: sprite `{image}`: {source}")]
    Sprite {
        /// The cage file.
        file: String,
        /// The image it names.
        image: String,
        /// What is wrong.
        source: SpriteError,
    },
    /// The image an explicit mesh's `texture` names could not be used.
    #[error("{file}: texture `{image}`: {source}")]
    Texture {
        /// The cage file.
        file: String,
        /// The image, as the file names it.
        image: String,
        /// What is wrong.
        source: ImageError,
    },
    /// The file is not UTF-8 text.
    #[error("{file}: {message}")]
    Encoding {
        /// The cage file.
        file: String,
        /// What the bytes are instead.
        message: String,
    },
    /// A setting is out of its range, or a number is not finite.
    #[error("{file}: `{field}`: {problem}")]
    Setting {
        /// The cage file.
        file: String,
        /// The field, as the file writes it (`solver.cells`, `mesh.positions[3]`).
        field: String,
        /// What is wrong with its value.
        problem: String,
    },
    /// The harmonic solve the file asks for would exceed the memory budget.
    #[error("{file}: solver: {source}")]
    Solver {
        /// The cage file.
        file: String,
        /// The estimate and the budget.
        source: SettingsError,
    },
    /// A group, socket or spring is malformed (an index past the cage, a socket outside it, ...).
    #[error("{file}: {item}: {problem}")]
    Rigging {
        /// The cage file.
        file: String,
        /// What is malformed, as the file names it (`group `hand_r``, `socket `grip_r``).
        item: String,
        /// What is wrong.
        problem: String,
    },
    /// A path the file names may not be read: it leaves the folder the game reads assets from,
    /// and the game does not allow that (a Bevy game's `AssetPlugin::unapproved_path_mode`).
    #[error("{file}: `{path}` leaves the asset folder, and {why}")]
    UnapprovedPath {
        /// The cage file.
        file: String,
        /// The path as the file names it.
        path: String,
        /// Which setting refuses it.
        why: String,
    },
    /// An attachment (another picture the sprite may show) is malformed: no sprite to show it
    /// in, a picture of another size, a `rect` outside its image.
    #[error("{file}: attachment {}: {problem}", crate::names::quoted(attachment))]
    Attachment {
        /// The cage file.
        file: String,
        /// The attachment's name.
        attachment: String,
        /// What is wrong.
        problem: String,
    },
    /// A layered character's part is malformed as a part: its name, its parent, how it is
    /// attached, a name it shares with another part. (What is wrong inside a part, its cage or
    /// mesh, say, is the usual error, its file named `hero.cage.ron: part `arm``.)
    #[error("{file}: part {}: {problem}", crate::names::quoted(part))]
    Part {
        /// The cage file.
        file: String,
        /// The part's name.
        part: String,
        /// What is wrong.
        problem: String,
    },
    /// A clip is malformed.
    #[error("{file}: clip `{clip}`: {problem}")]
    Clip {
        /// The cage file.
        file: String,
        /// The clip's name.
        clip: String,
        /// What is wrong.
        problem: String,
    },
}

impl CageFileError {
    /// The file the error names (the cage file, or the image or baked file it refers to for
    /// [`CageFileError::Io`]): `to_string()` starts with it.
    pub fn file(&self) -> &str {
        match self {
            CageFileError::Io { file, .. }
            | CageFileError::Syntax { file, .. }
            | CageFileError::Cage { file, .. }
            | CageFileError::Precision { file, .. }
            | CageFileError::Mesh { file, .. }
            | CageFileError::MeshShape { file, .. }
            | CageFileError::Sprite { file, .. }
            | CageFileError::Texture { file, .. }
            | CageFileError::Encoding { file, .. }
            | CageFileError::Setting { file, .. }
            | CageFileError::Solver { file, .. }
            | CageFileError::Rigging { file, .. }
            | CageFileError::UnapprovedPath { file, .. }
            | CageFileError::Attachment { file, .. }
            | CageFileError::Part { file, .. }
            | CageFileError::Clip { file, .. } => file,
        }
    }
}

/// For a repeated-vertex error, the `f32` spacing at the vertex when it is coarse next to the
/// cage's size (over a ten-thousandth of its extent): then the two vertices may well differ in the
/// file, and only the parse into `f32` made them equal.
pub(crate) fn merged_by_f32(cage: &[(f32, f32)], error: &CageError) -> Option<f32> {
    let CageError::RepeatedVertex { x, y, .. } = error else {
        return None;
    };
    let (lo, hi) = cage
        .iter()
        .fold((Vec2::INFINITY, Vec2::NEG_INFINITY), |(lo, hi), &(x, y)| {
            (lo.min(Vec2::new(x, y)), hi.max(Vec2::new(x, y)))
        });
    let extent = (hi - lo).max_element();
    let magnitude = (*x as f32).abs().max((*y as f32).abs());
    let spacing = magnitude.next_up() - magnitude;
    (spacing > extent * 1e-4).then_some(spacing)
}
