//! The `.cage.ron` asset: a rest cage, the mesh it deforms, solver settings, the policy for mesh
//! vertices outside the cage, and named animation clips of cage poses.
//!
//! ```ron
//! (
//!     cage: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)],
//!     mesh: (
//!         positions: [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)],
//!         triangles: [(0, 1, 2), (0, 2, 3)],
//!         uvs: Some([(0.0, 1.0), (1.0, 1.0), (1.0, 0.0), (0.0, 0.0)]),
//!     ),
//!     solver: (method: Harmonic, cells: 128, tolerance: 1e-10),
//!     outside: Error,
//!     clips: {
//!         "wave": (looping: true, keys: [
//!             (time: 0.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]),
//!             (time: 1.0, pose: [(-1.0, -1.0), (1.0, -1.0), (1.3, 1.2), (-1.0, 1.0)]),
//!         ]),
//!     },
//! )
//! ```
//!
//! Every field but `cage` and `mesh` has a default. A bad file loads as a [`CageFileError`] that
//! names the file, the line and column where RON reports one, and the vertex, triangle, clip or key
//! at fault.

use std::collections::BTreeMap;

use bevy::asset::io::Reader;
use bevy::asset::{Asset, AssetLoader, LoadContext};
use bevy::math::{DVec2, Vec2};
use bevy::reflect::TypePath;
use harmonic_cage::{
    BindSettings, Cage, CageError, Method, Outside, Problem, Resolution, check_rest,
};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A cage file, as written on disk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CageFile {
    /// Rest cage vertices, in order (either orientation).
    pub cage: Vec<(f32, f32)>,
    /// The mesh the cage deforms.
    pub mesh: MeshSpec,
    /// How to compute the coordinates.
    #[serde(default)]
    pub solver: SolverSpec,
    /// What to do with mesh vertices outside the rest cage.
    #[serde(default)]
    pub outside: Outside,
    /// Named animation clips.
    #[serde(default)]
    pub clips: BTreeMap<String, ClipSpec>,
}

/// An explicit triangle mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeshSpec {
    /// Vertex positions in the rest pose.
    pub positions: Vec<(f32, f32)>,
    /// Triangles, as vertex indices.
    pub triangles: Vec<(u32, u32, u32)>,
    /// Texture coordinates, one per vertex (optional).
    #[serde(default)]
    pub uvs: Option<Vec<(f32, f32)>>,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolverSpec {
    /// Harmonic (default), MeanValue or Green.
    pub method: Method,
    /// Grid cells along the cage's longer side (harmonic only).
    pub cells: u32,
    /// Relative residual of the solve (harmonic only).
    pub tolerance: f64,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            method: Method::Harmonic,
            cells: 128,
            tolerance: 1e-10,
        }
    }
}

/// A keyframed cage animation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipSpec {
    /// Whether the clip repeats.
    #[serde(default)]
    pub looping: bool,
    /// Keyframes, in increasing time.
    pub keys: Vec<KeySpec>,
}

/// One keyframe: a full cage pose at a time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeySpec {
    /// Seconds from the clip's start.
    pub time: f32,
    /// The cage's vertices at that time.
    pub pose: Vec<(f32, f32)>,
}

/// Why a cage file was refused. Every variant names the file.
#[derive(Debug, Error)]
pub enum CageFileError {
    /// The file could not be read.
    #[error("{file}: {source}")]
    Io {
        /// The asset path.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid RON for a cage file.
    #[error("{file}:{line}:{column}: {message}")]
    Syntax {
        /// The asset path.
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
        /// The asset path.
        file: String,
        /// What is wrong, with the vertex or edges at fault.
        source: CageError,
    },
    /// The mesh does not fit the cage or names missing vertices.
    #[error("{file}: mesh: {problem}")]
    Mesh {
        /// The asset path.
        file: String,
        /// What is wrong, with its index.
        problem: String,
    },
    /// A clip is malformed.
    #[error("{file}: clip `{clip}`: {problem}")]
    Clip {
        /// The asset path.
        file: String,
        /// The clip's name.
        clip: String,
        /// What is wrong.
        problem: String,
    },
}

/// A loaded, validated cage file.
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CageAsset {
    /// The validated rest cage.
    pub cage: Cage,
    /// Rest mesh positions.
    pub positions: Vec<Vec2>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, if the file has them.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Settings of the binding.
    pub settings: BindSettings,
    /// Clips by name.
    pub clips: BTreeMap<String, Clip>,
    /// The file as parsed (for tools that write it back).
    pub file: CageFile,
}

/// A validated clip: keys sorted by time, each pose as long as the cage.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Whether the clip repeats.
    pub looping: bool,
    /// `(time, pose)` keys in increasing time.
    pub keys: Vec<(f32, Vec<Vec2>)>,
}

impl Clip {
    /// Length in seconds (time of the last key).
    pub fn duration(&self) -> f32 {
        self.keys.last().map_or(0.0, |k| k.0)
    }

    /// The pose at time `t`: linear interpolation between the keys around `t`, wrapped for looping
    /// clips and held at the ends otherwise. A pure function of `t`.
    pub fn sample(&self, t: f32, out: &mut Vec<Vec2>) {
        let Some(first) = self.keys.first() else {
            return;
        };
        let duration = self.duration();
        let t = if self.looping && duration > 0.0 {
            t.rem_euclid(duration)
        } else {
            t.clamp(first.0, duration)
        };
        let next = self.keys.partition_point(|k| k.0 <= t);
        out.clear();
        if next == 0 || next >= self.keys.len() {
            let key = &self.keys[next.min(self.keys.len() - 1)];
            out.extend_from_slice(&key.1);
            return;
        }
        let (a, b) = (&self.keys[next - 1], &self.keys[next]);
        let f = if b.0 > a.0 {
            (t - a.0) / (b.0 - a.0)
        } else {
            0.0
        };
        out.extend(a.1.iter().zip(&b.1).map(|(p, q)| p.lerp(*q, f)));
    }
}

impl CageAsset {
    /// Parses and validates a cage file's text. `file` names it in errors.
    pub fn from_ron(file: &str, text: &str) -> Result<Self, CageFileError> {
        let parsed: CageFile = ron::from_str(text).map_err(|e| CageFileError::Syntax {
            file: file.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        Self::from_file(file, parsed)
    }

    /// Validates a parsed cage file.
    pub fn from_file(file: &str, parsed: CageFile) -> Result<Self, CageFileError> {
        let name = || file.to_string();
        let cage = Cage::new(
            parsed
                .cage
                .iter()
                .map(|&(x, y)| DVec2::new(x as f64, y as f64)),
        )
        .map_err(|source| CageFileError::Cage {
            file: name(),
            source,
        })?;
        let mesh = &parsed.mesh;
        let positions: Vec<Vec2> = mesh
            .positions
            .iter()
            .map(|&(x, y)| Vec2::new(x, y))
            .collect();
        let triangles: Vec<[u32; 3]> = mesh.triangles.iter().map(|&(a, b, c)| [a, b, c]).collect();
        if let Some(uvs) = &mesh.uvs
            && uvs.len() != positions.len()
        {
            return Err(CageFileError::Mesh {
                file: name(),
                problem: format!("{} uvs for {} vertices", uvs.len(), positions.len()),
            });
        }
        let rest: Vec<DVec2> = positions.iter().map(|p| p.as_dvec2()).collect();
        for problem in check_rest(&cage, &rest, &triangles) {
            let fatal = match problem {
                Problem::BadTriangle { .. } => true,
                Problem::VertexOutside { .. } => parsed.outside == Outside::Error,
                // Edges leaving the cage are reported as messages at bind time, not refused.
                _ => false,
            };
            if fatal {
                return Err(CageFileError::Mesh {
                    file: name(),
                    problem: describe(&problem),
                });
            }
        }
        let mut clips = BTreeMap::new();
        for (clip_name, spec) in &parsed.clips {
            let fail = |problem: String| CageFileError::Clip {
                file: name(),
                clip: clip_name.clone(),
                problem,
            };
            if spec.keys.is_empty() {
                return Err(fail("no keys".into()));
            }
            let mut keys = Vec::with_capacity(spec.keys.len());
            for (k, key) in spec.keys.iter().enumerate() {
                if key.pose.len() != cage.len() {
                    return Err(fail(format!(
                        "key {k} has {} vertices, the cage has {}",
                        key.pose.len(),
                        cage.len()
                    )));
                }
                if !key.time.is_finite() || keys.last().is_some_and(|(t, _)| key.time < *t) {
                    return Err(fail(format!(
                        "key {k} time {} is not finite and increasing",
                        key.time
                    )));
                }
                keys.push((
                    key.time,
                    key.pose.iter().map(|&(x, y)| Vec2::new(x, y)).collect(),
                ));
            }
            clips.insert(
                clip_name.clone(),
                Clip {
                    looping: spec.looping,
                    keys,
                },
            );
        }
        let settings = BindSettings {
            method: parsed.solver.method,
            resolution: Resolution::CellsOnLongerSide(parsed.solver.cells),
            tolerance: parsed.solver.tolerance,
            outside: parsed.outside,
            ..BindSettings::default()
        };
        Ok(Self {
            cage,
            positions,
            triangles,
            uvs: mesh
                .uvs
                .as_ref()
                .map(|uvs| uvs.iter().map(|&(u, v)| [u, v]).collect()),
            settings,
            clips,
            file: parsed,
        })
    }

    /// The rest cage as single-precision points (a pose).
    pub fn rest_pose(&self) -> Vec<Vec2> {
        self.cage.vertices().iter().map(|v| v.as_vec2()).collect()
    }
}

/// One line describing a containment problem, with its indices.
pub fn describe(problem: &Problem) -> String {
    match problem {
        Problem::VertexOutside { vertex, distance } => {
            format!("vertex {vertex} is outside the cage by {distance}")
        }
        Problem::EdgeCrossesCage { edge, cage_edge } => {
            format!("edge {}-{} crosses cage edge {cage_edge}", edge[0], edge[1])
        }
        Problem::FlippedTriangle { triangle } => format!("triangle {triangle} is flipped"),
        Problem::CageSelfIntersection { first, second } => {
            format!("the cage intersects itself: edges {first} and {second}")
        }
        Problem::CageDegenerate { reason } => format!("the cage is degenerate: {reason}"),
        Problem::BadTriangle { triangle, vertex } => {
            format!("triangle {triangle} names missing vertex {vertex}")
        }
    }
}

/// Loads `.cage.ron` files.
#[derive(Debug, Default, TypePath)]
pub struct CageAssetLoader;

impl AssetLoader for CageAssetLoader {
    type Asset = CageAsset;
    type Settings = ();
    type Error = CageFileError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<CageAsset, CageFileError> {
        let file = load_context.path().to_string();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|source| CageFileError::Io {
                file: file.clone(),
                source,
            })?;
        let text = String::from_utf8_lossy(&bytes);
        CageAsset::from_ron(&file, &text)
    }

    fn extensions(&self) -> &[&str] {
        &["cage.ron"]
    }
}
