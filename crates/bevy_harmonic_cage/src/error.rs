//! Why a rig failed, as a typed value rather than a sentence: game code and editors can match on
//! what went wrong (a refused cage file, a failed solve, a pose of the wrong length) and still log
//! it with `{}`. One failure is one value, shared by [`Arc`]: the rig's
//! [`RigStatus::Failed`](crate::RigStatus::Failed) and the [`RigFailed`](crate::RigFailed) message
//! it sends hold the same error, and so do all the rigs of one cage file whose solve failed.

use std::sync::Arc;

use bevy::asset::AssetLoadError;
use bevy::reflect::TypePath;
use harmonic_cage::{DeformError, MeshMismatch, RigError};
use harmonic_cage_rig::CageFileError;
use thiserror::Error;

/// Why a rig has no binding (or no new one), or why a pose was not used.
///
/// Reflected as an opaque value (inspectors show it, they do not edit it): its variants hold
/// errors of Bevy and of the core crate that are not reflected themselves.
///
/// Equality compares variant by variant and field by field, except for [`Self::Load`]: Bevy's
/// [`AssetLoadError`] has no `PartialEq`, so two load failures are equal when they are the same
/// value (the asset server shares one per failed load) or print the same message (the cage
/// file's own error, naming the file, line and column; or Bevy's words for other failures). A rig's status is thus equal from frame to frame while its
/// file keeps failing the same way.
#[derive(Debug, Clone, Error, TypePath)]
#[non_exhaustive]
pub enum CageRigError {
    /// The cage file failed to load, as Bevy's asset server reports it. When the file was read
    /// and refused, [`CageRigError::cage_file_error`] gives the [`CageFileError`] naming the
    /// file, the line and column, and the vertex at fault; other failures (a missing file, no
    /// loader) are Bevy's own.
    #[error("{}", load_message(.0))]
    Load(Arc<AssetLoadError>),
    /// Binding the mesh to the cage failed: a setting was refused, the harmonic solve failed, or
    /// a rest vertex could not be bound.
    #[error("{file}: {source}")]
    Bind {
        /// The cage file's name.
        file: String,
        /// What the core crate reported.
        source: RigError,
    },
    /// The weights (baked next to the cage file) bind a mesh with another vertex count than the
    /// file's, so the per-frame checks cannot be made for them.
    #[error("{file}: {source}")]
    BindingMismatch {
        /// The cage file's name.
        file: String,
        /// The two vertex counts.
        source: MeshMismatch,
    },
    /// Game code wrote a [`CagePose`](crate::CagePose) with another vertex count than the cage's;
    /// the rest pose took its place.
    #[error("pose has {pose} vertices but the cage has {cage}: the rest pose is used instead")]
    PoseLength {
        /// Vertices in the pose written.
        pose: usize,
        /// Vertices of the cage.
        cage: usize,
    },
    /// The binding refused the pose; the mesh keeps its last shape.
    #[error(transparent)]
    Deform(#[from] DeformError),
}

/// A load failure in words: the cage file's own error when the file was read and refused (it
/// names the file, line and column), else Bevy's. (Bevy's words for a loader's error carry the
/// backtrace of where it was converted, when backtraces are captured: noise in a game's log, and
/// different for every failure.)
fn load_message(error: &AssetLoadError) -> String {
    match cage_file_error(error) {
        Some(file) => file.to_string(),
        None => error.to_string(),
    }
}

fn cage_file_error(error: &AssetLoadError) -> Option<&CageFileError> {
    match error {
        AssetLoadError::AssetLoaderError(error) => error.error().downcast_ref::<CageFileError>(),
        _ => None,
    }
}

impl CageRigError {
    /// The cage file's own error, when the file was read and refused (bad RON, an invalid cage, a
    /// mesh outside it, ...): `None` for other errors, and for load failures of Bevy's (a missing
    /// file, say).
    pub fn cage_file_error(&self) -> Option<&CageFileError> {
        match self {
            Self::Load(error) => cage_file_error(error),
            _ => None,
        }
    }
}

impl PartialEq for CageRigError {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Load(a), Self::Load(b)) => {
                Arc::ptr_eq(a, b) || load_message(a) == load_message(b)
            }
            (
                Self::Bind { file, source },
                Self::Bind {
                    file: other_file,
                    source: other_source,
                },
            ) => file == other_file && source == other_source,
            (
                Self::BindingMismatch { file, source },
                Self::BindingMismatch {
                    file: other_file,
                    source: other_source,
                },
            ) => file == other_file && source == other_source,
            (
                Self::PoseLength { pose, cage },
                Self::PoseLength {
                    pose: other_pose,
                    cage: other_cage,
                },
            ) => pose == other_pose && cage == other_cage,
            (Self::Deform(a), Self::Deform(b)) => a == b,
            _ => false,
        }
    }
}
