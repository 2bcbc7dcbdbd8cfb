//! Baked weights: a binding written to a small versioned binary file, so a game can skip the solve
//! at load time.
//!
//! # Format (version 1, little-endian)
//! | bytes | field |
//! |---|---|
//! | 8 | magic `HCBAKED\0` |
//! | 4 | format version (`1`) |
//! | 4 | cage vertices `n` |
//! | 4 | mesh vertices `m` |
//! | 8 | key: XXH3-64 of what the weights depend on (cage, rest mesh, solver settings) |
//! | 8 | XXH3-64 of the weight bytes that follow |
//! | 4 m n | weights, `f32`, one row of `n` per mesh vertex |
//!
//! Reading checks every field: a short file, a wrong magic or version, corrupted weights and weights
//! made for another cage, mesh or setting are each a typed error, never a panic and never silently
//! wrong weights.

use glam::DVec2;
use thiserror::Error;
use xxhash_rust::xxh3::{Xxh3, xxh3_64};

use crate::bind::binding::Binding;
use crate::cage::Cage;

const MAGIC: &[u8; 8] = b"HCBAKED\0";
/// The format version this crate writes and reads.
pub const BAKED_VERSION: u32 = 1;
const HEADER: usize = 8 + 4 + 4 + 4 + 8 + 8;

/// Why a baked file was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BakeError {
    /// The file ends before its header or its weights do.
    #[error("baked weights truncated: {got} bytes, expected {expected}")]
    Truncated {
        /// Bytes needed.
        expected: usize,
        /// Bytes present.
        got: usize,
    },
    /// Not a baked-weights file.
    #[error("not a baked-weights file (bad magic bytes)")]
    BadMagic,
    /// Written by another version of the format.
    #[error("baked weights of format version {found}, this build reads version {supported}")]
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version supported.
        supported: u32,
    },
    /// The file is longer than its header says.
    #[error("baked weights file is {got} bytes, its header says {expected}: re-bake")]
    TrailingBytes {
        /// Bytes the header gives.
        expected: usize,
        /// Bytes present.
        got: usize,
    },
    /// A weight is not a finite number.
    #[error("baked weight of mesh vertex {vertex}, cage vertex {cage_vertex} is {value}")]
    NotFinite {
        /// The mesh vertex (row).
        vertex: usize,
        /// The cage vertex (column).
        cage_vertex: usize,
        /// The value.
        value: f32,
    },
    /// A row of weights does not sum to one.
    #[error("baked weights of mesh vertex {vertex} sum to {sum}, not 1")]
    RowSum {
        /// The mesh vertex (row).
        vertex: usize,
        /// The row's sum.
        sum: f64,
    },
    /// The weights do not match their checksum.
    #[error("baked weights are corrupted (checksum mismatch)")]
    Corrupted,
    /// The file was baked for another cage, mesh or solver setting.
    #[error(
        "baked weights were made for other inputs (key {found:016x}, expected {expected:016x}): re-bake"
    )]
    Mismatch {
        /// Key the inputs give now.
        expected: u64,
        /// Key in the file.
        found: u64,
    },
    /// Green bindings are not baked (see [`write_baked`]).
    #[error("Green-coordinate bindings are closed-form and are not baked")]
    NotBakeable,
    /// The sizes in the header disagree with the expected cage or mesh.
    #[error(
        "baked weights are for {found_cage} cage and {found_mesh} mesh vertices, expected {cage} and {mesh}"
    )]
    WrongShape {
        /// Cage vertices expected.
        cage: usize,
        /// Mesh vertices expected.
        mesh: usize,
        /// Cage vertices in the file.
        found_cage: usize,
        /// Mesh vertices in the file.
        found_mesh: usize,
    },
}

/// The key of a binding's inputs: the cage, the rest mesh and a description of the solver settings
/// (any string that changes when a setting that affects the weights does).
pub fn bake_key(cage: &Cage, rest: &[DVec2], settings: &str) -> u64 {
    let mut hasher = Xxh3::new();
    let mut put = |p: &DVec2| {
        hasher.update(&p.x.to_le_bytes());
        hasher.update(&p.y.to_le_bytes());
    };
    cage.vertices().iter().for_each(&mut put);
    // Separate the two point lists, so moving a point from one to the other changes the key.
    put(&DVec2::splat(f64::NAN));
    rest.iter().for_each(&mut put);
    hasher.update(settings.as_bytes());
    hasher.digest()
}

/// Writes `binding` with the key of its inputs. Green bindings are refused: they are closed-form,
/// so there is no solve to skip, and their normal terms are not part of this format.
pub fn write_baked(binding: &Binding, key: u64) -> Result<Vec<u8>, BakeError> {
    if binding.is_green() {
        return Err(BakeError::NotBakeable);
    }
    let weights: Vec<u8> = binding
        .weights()
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let mut out = Vec::with_capacity(HEADER + weights.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&BAKED_VERSION.to_le_bytes());
    out.extend_from_slice(&(binding.cage_vertices() as u32).to_le_bytes());
    out.extend_from_slice(&(binding.mesh_vertices() as u32).to_le_bytes());
    out.extend_from_slice(&key.to_le_bytes());
    out.extend_from_slice(&xxh3_64(&weights).to_le_bytes());
    out.extend_from_slice(&weights);
    Ok(out)
}

/// Reads a baked binding, checking it against the key and sizes its inputs give now.
pub fn read_baked(
    bytes: &[u8],
    key: u64,
    cage_vertices: usize,
    mesh_vertices: usize,
) -> Result<Binding, BakeError> {
    if bytes.len() < HEADER {
        return Err(BakeError::Truncated {
            expected: HEADER,
            got: bytes.len(),
        });
    }
    if &bytes[..8] != MAGIC {
        return Err(BakeError::BadMagic);
    }
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
    let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
    let version = u32_at(8);
    if version != BAKED_VERSION {
        return Err(BakeError::UnsupportedVersion {
            found: version,
            supported: BAKED_VERSION,
        });
    }
    let (found_cage, found_mesh) = (u32_at(12) as usize, u32_at(16) as usize);
    let (found_key, checksum) = (u64_at(20), u64_at(28));
    let expected = HEADER as u128 + 4 * found_cage as u128 * found_mesh as u128;
    if (bytes.len() as u128) < expected {
        return Err(BakeError::Truncated {
            expected: usize::try_from(expected).unwrap_or(usize::MAX),
            got: bytes.len(),
        });
    }
    if bytes.len() as u128 != expected {
        return Err(BakeError::TrailingBytes {
            expected: expected as usize,
            got: bytes.len(),
        });
    }
    let weights = &bytes[HEADER..];
    if xxh3_64(weights) != checksum {
        return Err(BakeError::Corrupted);
    }
    if found_key != key {
        return Err(BakeError::Mismatch {
            expected: key,
            found: found_key,
        });
    }
    if (found_cage, found_mesh) != (cage_vertices, mesh_vertices) || found_cage == 0 {
        return Err(BakeError::WrongShape {
            cage: cage_vertices,
            mesh: mesh_vertices,
            found_cage,
            found_mesh,
        });
    }
    let weights: Vec<f32> = weights
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")))
        .collect();
    check_rows(&weights, found_cage)?;
    Binding::from_weights(found_cage, weights).ok_or(BakeError::Corrupted)
}

/// How far a baked row's sum may be from one: the weights are `f32`, summed here in `f64`, and a
/// row of a truncated binding is renormalised in `f32` (a few ulps per weight).
const ROW_SUM_TOLERANCE: f64 = 1e-4;

/// Every weight finite and every row summing to one. A checksum proves the bytes are the ones
/// written, not that what was written is weights: a file made by other code (or edited, its
/// checksum recomputed) could hold a NaN that would put a mesh vertex nowhere. Only partition-
/// of-unity bindings are baked (Green bindings are not), so every row must sum to one.
fn check_rows(weights: &[f32], cage_vertices: usize) -> Result<(), BakeError> {
    for (vertex, row) in weights.chunks_exact(cage_vertices).enumerate() {
        if let Some(cage_vertex) = row.iter().position(|w| !w.is_finite()) {
            return Err(BakeError::NotFinite {
                vertex,
                cage_vertex,
                value: row[cage_vertex],
            });
        }
        let sum: f64 = row.iter().map(|&w| w as f64).sum();
        if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            return Err(BakeError::RowSum { vertex, sum });
        }
    }
    Ok(())
}
