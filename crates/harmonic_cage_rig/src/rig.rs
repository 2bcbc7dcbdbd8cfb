//! A validated rig: the cage file checked and resolved into the data a binding needs.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, Vec2};
use harmonic_cage::{
    BakeError, BindSettings, Binding, Cage, CageError, GridSolver, Outside, Problem, Resolution,
    RigError, bake_key, bind, check_rest, read_baked,
};
use thiserror::Error;

use crate::clip::Clip;
use crate::file::CageFile;
use crate::sprite::{AlphaMask, SpriteError, tessellate};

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

/// A problem in a clip's poses, found by [`Rig::clip_problems`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClipProblem {
    /// The clip.
    pub clip: String,
    /// The time at which the pose is bad (a key's time, or a time between two keys).
    pub time: f32,
    /// The key at that time, if it is one.
    pub key: Option<usize>,
    /// What is wrong with the posed cage.
    pub problem: CageError,
}

/// A loaded, validated cage file.
#[derive(Debug, Clone)]
pub struct Rig {
    /// The file's name, as errors print it.
    pub name: String,
    /// The validated rest cage.
    pub cage: Cage,
    /// Rest mesh positions.
    pub positions: Vec<Vec2>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates, if the mesh has them.
    pub uvs: Option<Vec<[f32; 2]>>,
    /// Settings of the binding.
    pub settings: BindSettings,
    /// Clips by name.
    pub clips: BTreeMap<String, Clip>,
    /// Rest-mesh edges that leave the cage (reported, not refused).
    pub warnings: Vec<Problem>,
    /// The file as parsed (for tools that write it back).
    pub file: CageFile,
}

/// Parses a cage file's text; `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<CageFile, CageFileError> {
    // `implicit_some` lets a file write `mesh: (...)` rather than `mesh: Some((...))`.
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    options.from_str(text).map_err(|e| CageFileError::Syntax {
        file: file.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })
}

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

impl Rig {
    /// Reads, parses and validates a cage file from disk, with the image it names.
    pub fn load(path: &Path) -> Result<Self, CageFileError> {
        let name = path.to_string_lossy().to_string();
        let read = |file: &str| {
            std::fs::read(file).map_err(|source| CageFileError::Io {
                file: file.to_string(),
                source,
            })
        };
        let text = String::from_utf8_lossy(&read(&name)?).into_owned();
        let parsed = parse(&name, &text)?;
        let image = match &parsed.sprite {
            Some(sprite) => Some(read(&sibling(&name, &sprite.image))?),
            None => None,
        };
        Self::from_file(&name, parsed, image.as_deref())
    }

    /// Validates a parsed file. `sprite_png` holds the bytes of the sprite image when the file
    /// has a `sprite` mesh (the caller reads them, so a game's asset system can).
    pub fn from_file(
        file: &str,
        parsed: CageFile,
        sprite_png: Option<&[u8]>,
    ) -> Result<Self, CageFileError> {
        let name = || file.to_string();
        let shape = |problem: String| CageFileError::MeshShape {
            file: name(),
            problem,
        };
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
        let (positions, triangles, uvs) = match (&parsed.mesh, &parsed.sprite) {
            (Some(mesh), None) => {
                let positions: Vec<Vec2> = mesh
                    .positions
                    .iter()
                    .map(|&(x, y)| Vec2::new(x, y))
                    .collect();
                if let Some(uvs) = &mesh.uvs
                    && uvs.len() != positions.len()
                {
                    return Err(shape(format!(
                        "{} uvs for {} vertices",
                        uvs.len(),
                        positions.len()
                    )));
                }
                (
                    positions,
                    mesh.triangles.iter().map(|&(a, b, c)| [a, b, c]).collect(),
                    mesh.uvs
                        .as_ref()
                        .map(|uvs| uvs.iter().map(|&(u, v)| [u, v]).collect()),
                )
            }
            (None, Some(sprite)) => {
                let sprite_error = |source| CageFileError::Sprite {
                    file: name(),
                    image: sprite.image.clone(),
                    source,
                };
                let bytes = sprite_png.ok_or_else(|| {
                    sprite_error(SpriteError::Decode("the image was not read".into()))
                })?;
                let mask = AlphaMask::from_png(bytes).map_err(sprite_error)?;
                let mesh = tessellate(&cage, &mask, sprite).map_err(sprite_error)?;
                (mesh.positions, mesh.triangles, Some(mesh.uvs))
            }
            (None, None) => return Err(shape("the file has neither `mesh` nor `sprite`".into())),
            (Some(_), Some(_)) => {
                return Err(shape(
                    "the file has both `mesh` and `sprite`; keep one".into(),
                ));
            }
        };
        let rest: Vec<DVec2> = positions.iter().map(|p| p.as_dvec2()).collect();
        let mut warnings = Vec::new();
        for problem in check_rest(&cage, &rest, &triangles) {
            let fatal = match problem {
                Problem::BadTriangle { .. } => true,
                Problem::VertexOutside { .. } => parsed.outside == Outside::Error,
                _ => false,
            };
            if fatal {
                return Err(CageFileError::Mesh {
                    file: name(),
                    problem,
                });
            }
            warnings.push(problem);
        }
        let clips = parsed
            .clips
            .iter()
            .map(|(clip, spec)| {
                let fail = |problem: String| CageFileError::Clip {
                    file: name(),
                    clip: clip.clone(),
                    problem,
                };
                if spec.keys.is_empty() {
                    return Err(fail("no keys".into()));
                }
                let mut keys: Vec<(f32, Vec<Vec2>)> = Vec::with_capacity(spec.keys.len());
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
                    if let Some(v) = key
                        .pose
                        .iter()
                        .position(|p| !(p.0.is_finite() && p.1.is_finite()))
                    {
                        return Err(fail(format!("key {k} vertex {v} is not finite")));
                    }
                    keys.push((
                        key.time,
                        key.pose.iter().map(|&(x, y)| Vec2::new(x, y)).collect(),
                    ));
                }
                Ok((
                    clip.clone(),
                    Clip {
                        looping: spec.looping,
                        keys,
                    },
                ))
            })
            .collect::<Result<BTreeMap<_, _>, _>>()?;
        let settings = BindSettings {
            method: parsed.solver.method,
            resolution: Resolution::CellsOnLongerSide(parsed.solver.cells),
            tolerance: parsed.solver.tolerance,
            outside: parsed.outside,
            solver: parsed.solver.grid_solver,
            ..BindSettings::default()
        };
        Ok(Self {
            name: name(),
            cage,
            positions,
            triangles,
            uvs,
            settings,
            clips,
            warnings,
            file: parsed,
        })
    }

    /// The rest cage as single-precision points (a pose).
    pub fn rest_pose(&self) -> Vec<Vec2> {
        self.cage.vertices().iter().map(|v| v.as_vec2()).collect()
    }

    /// The rest mesh in double precision, as the binding takes it.
    pub fn rest_mesh(&self) -> Vec<DVec2> {
        self.positions.iter().map(|p| p.as_dvec2()).collect()
    }

    /// Solves (or evaluates) the binding the file asks for.
    pub fn bind(&self) -> Result<Binding, RigError> {
        bind(&self.cage, &self.rest_mesh(), &self.settings)
    }

    /// The key of what the weights depend on: cage, rest mesh, method, resolution, tolerance and
    /// outside policy (not the memory budget, which only refuses).
    pub fn bake_key(&self) -> u64 {
        let s = &self.settings;
        let mut settings = format!(
            "{:?}|{:?}|{:e}|{:?}",
            s.method, s.resolution, s.tolerance, s.outside
        );
        // A chosen solver is part of the key; `Auto` is left out, so keys from before the
        // choice existed stay valid.
        if s.solver != GridSolver::Auto {
            settings.push_str(&format!("|{:?}", s.solver));
        }
        bake_key(&self.cage, &self.rest_mesh(), &settings)
    }

    /// Reads baked weights made for this rig; any mismatch is an error, never wrong weights.
    pub fn read_baked(&self, bytes: &[u8]) -> Result<Binding, BakeError> {
        read_baked(
            bytes,
            self.bake_key(),
            self.cage.len(),
            self.positions.len(),
        )
    }

    /// The poses of every clip that are not simple polygons: each key, and `samples` evenly spaced
    /// times between consecutive keys (interpolation can fold a cage whose keys are fine).
    pub fn clip_problems(&self, samples: usize) -> Vec<ClipProblem> {
        let mut problems = Vec::new();
        let mut pose = Vec::new();
        for (name, clip) in &self.clips {
            for (k, (time, _)) in clip.keys.iter().enumerate() {
                let mut times = vec![(*time, Some(k))];
                if let Some((next, _)) = clip.keys.get(k + 1) {
                    times.extend(
                        (1..=samples)
                            .map(|s| time + (next - time) * s as f32 / (samples + 1) as f32)
                            .map(|t| (t, None)),
                    );
                }
                for (t, key) in times {
                    // Keys are checked as written: sampling a looping clip at its last key's
                    // time would wrap to the first key.
                    match key {
                        Some(k) => pose.clone_from(&clip.keys[k].1),
                        None => clip.sample(t, &mut pose),
                    }
                    if let Err(problem) = Cage::from_vec2(&pose) {
                        problems.push(ClipProblem {
                            clip: name.clone(),
                            time: t,
                            key,
                            problem,
                        });
                        // One report per stretch between keys is enough.
                        if key.is_none() {
                            break;
                        }
                    }
                }
            }
        }
        problems
    }
}
