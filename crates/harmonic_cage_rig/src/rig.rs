//! A validated rig: the cage file checked and resolved into the data a binding needs.

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, Vec2};
use harmonic_cage::{
    BakeError, BindSettings, Binding, Cage, CageError, GridSolver, Outside, Problem, Resolution,
    RigError, SettingsError, bake_key, bind, check_rest, read_baked,
};
use thiserror::Error;

use crate::check::check_settings;
use crate::clip::Clip;
use crate::file::CageFile;
use crate::image::ImageError;
use crate::limits::Limits;
use crate::parts::{Parts, parts};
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
    /// A group or socket is malformed (an index past the cage, a socket outside it, ...).
    #[error("{file}: {part}: {problem}")]
    Part {
        /// The cage file.
        file: String,
        /// The part, as the file names it (`group `hand_r``).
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
    /// Groups of cage vertices and sockets, by name.
    pub parts: Parts,
    /// Rest-mesh edges that leave the cage (reported, not refused).
    pub warnings: Vec<Problem>,
    /// The file as parsed (for tools that write it back).
    pub file: CageFile,
}

/// Parses a cage file's bytes; `file` names it in errors. The text must be UTF-8 without a
/// byte-order mark: a BOM, UTF-16 and invalid UTF-8 are named as such (RON would report them as
/// a syntax error at the first character).
pub fn parse_bytes(file: &str, bytes: &[u8]) -> Result<CageFile, CageFileError> {
    let encoding = |message: String| CageFileError::Encoding {
        file: file.to_string(),
        message,
    };
    if bytes.starts_with(&[0xef, 0xbb, 0xbf]) {
        return Err(encoding(
            "the file starts with a UTF-8 byte-order mark, which RON does not allow: save it as \
             UTF-8 without BOM"
                .into(),
        ));
    }
    let utf16 = bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]);
    // Without a BOM, UTF-16 text of ASCII characters has every other byte zero.
    let zeros = bytes.iter().take(64).filter(|&&b| b == 0).count();
    if utf16 || (bytes.len() >= 4 && zeros * 3 >= bytes.len().min(64)) {
        return Err(encoding(
            "the file is UTF-16, not UTF-8: save it as UTF-8".into(),
        ));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = bytes[..at].iter().filter(|&&b| b == b'\n').count() + 1;
        encoding(format!(
            "line {line}: byte {at} is not UTF-8 (the file must be UTF-8 text)"
        ))
    })?;
    parse(file, text)
}

/// Parses a cage file's text; `file` names it in errors. Unknown fields are errors naming the
/// nearest known name: a typo (`cell:` for `cells:`) would otherwise leave a setting at its
/// default without a word.
pub fn parse(file: &str, text: &str) -> Result<CageFile, CageFileError> {
    // `implicit_some` lets a file write `mesh: (...)` rather than `mesh: Some((...))`.
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_recursion_limit(RECURSION_LIMIT);
    options.from_str(text).map_err(|e| CageFileError::Syntax {
        file: file.to_string(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: syntax_message(&e.code),
    })
}

/// Deepest nesting a file may have: a cage file nests four levels; a file nested hundreds deep
/// is not a cage file, and the parser's recursion must stay bounded.
const RECURSION_LIMIT: usize = 32;

/// RON's message, in the file's terms where RON speaks of Rust's: the field's place in the file
/// rather than the type's name, the nearest known name for a typo, no advice about parser options.
fn syntax_message(code: &ron::Error) -> String {
    let place = |outer: &Option<String>| match outer.as_deref() {
        Some("MeshSpec") => " in `mesh`",
        Some("SpriteSpec") => " in `sprite`",
        Some("SolverSpec") => " in `solver`",
        Some("ClipSpec") => " in a clip",
        Some("KeySpec") => " in a clip's key",
        _ => "",
    };
    let nearest = |found: &str, known: &[&str]| {
        let best = known
            .iter()
            .map(|k| (strsim::osa_distance(found, k), *k))
            .min()
            .filter(|(distance, k)| *distance <= k.len().max(found.len()) / 2);
        let list = known
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ");
        match best {
            Some((_, k)) => format!(", did you mean `{k}`? (known: {list})"),
            None => format!(" (known: {list})"),
        }
    };
    match code {
        ron::Error::NoSuchStructField {
            expected,
            found,
            outer,
        } => format!(
            "unknown field `{found}`{}{}",
            place(outer),
            nearest(found, expected)
        ),
        ron::Error::NoSuchEnumVariant {
            expected, found, ..
        } => format!("unknown value `{found}`{}", nearest(found, expected)),
        ron::Error::MissingStructField { field, outer } => {
            format!("missing field `{field}`{}", place(outer))
        }
        ron::Error::DuplicateStructField { field, outer } => {
            format!("field `{field}` given twice{}", place(outer))
        }
        ron::Error::ExceededRecursionLimit => {
            format!("nested more than {RECURSION_LIMIT} levels deep: not a cage file")
        }
        other => other.to_string(),
    }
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
            | CageFileError::Encoding { file, .. }
            | CageFileError::Setting { file, .. }
            | CageFileError::Solver { file, .. }
            | CageFileError::Part { file, .. }
            | CageFileError::Clip { file, .. } => file,
        }
    }
}

/// For a repeated-vertex error, the `f32` spacing at the vertex when it is coarse next to the
/// cage's size (over a ten-thousandth of its extent): then the two vertices may well differ in the
/// file, and only the parse into `f32` made them equal.
fn merged_by_f32(cage: &[(f32, f32)], error: &CageError) -> Option<f32> {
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
    /// Reads, parses and validates a cage file from disk, with the image it names, within
    /// `limits`.
    pub fn load(path: &Path, limits: &Limits) -> Result<Self, CageFileError> {
        let name = path.to_string_lossy().to_string();
        let read = |file: &str| {
            std::fs::read(file).map_err(|source| CageFileError::Io {
                file: file.to_string(),
                source,
            })
        };
        let parsed = parse_bytes(&name, &read(&name)?)?;
        let image = match &parsed.sprite {
            Some(sprite) => Some(read(&sibling(&name, &sprite.image))?),
            None => None,
        };
        Self::from_file(&name, parsed, image.as_deref(), limits)
    }

    /// Validates a parsed file within `limits`: every setting's range, the cage, the mesh (or
    /// the sprite, from the bytes of its image in `sprite_png`, which the caller reads so a
    /// game's asset system can), the clips, and the harmonic solve's estimated memory against
    /// the budget, so what a bind would refuse is refused here, before anything is spent.
    pub fn from_file(
        file: &str,
        parsed: CageFile,
        sprite_png: Option<&[u8]>,
        limits: &Limits,
    ) -> Result<Self, CageFileError> {
        let mask = match (&parsed.sprite, sprite_png) {
            (Some(sprite), Some(bytes)) => {
                Some(AlphaMask::from_png(bytes, limits).map_err(|source| {
                    CageFileError::Sprite {
                        file: file.to_string(),
                        image: sprite.image.clone(),
                        source,
                    }
                })?)
            }
            _ => None,
        };
        Self::from_file_with_mask(file, parsed, mask.as_ref(), limits)
    }

    /// [`Rig::from_file`] with the sprite's image already decoded to its alpha channel (by a
    /// game engine's own image loader, say, so any format it reads will do).
    pub fn from_file_with_mask(
        file: &str,
        parsed: CageFile,
        sprite_mask: Option<&AlphaMask>,
        limits: &Limits,
    ) -> Result<Self, CageFileError> {
        let name = || file.to_string();
        let shape = |problem: String| CageFileError::MeshShape {
            file: name(),
            problem,
        };
        check_settings(&parsed).map_err(|(field, problem)| CageFileError::Setting {
            file: name(),
            field,
            problem,
        })?;
        let cage = Cage::new(
            parsed
                .cage
                .iter()
                .map(|&(x, y)| DVec2::new(x as f64, y as f64)),
        )
        .map_err(|source| match merged_by_f32(&parsed.cage, &source) {
            Some(spacing) => CageFileError::Precision {
                file: name(),
                source,
                spacing,
            },
            None => CageFileError::Cage {
                file: name(),
                source,
            },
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
                let mask = sprite_mask.ok_or_else(|| {
                    sprite_error(ImageError::Decode("the image was not read".into()).into())
                })?;
                let mesh = tessellate(&cage, mask, sprite, limits).map_err(sprite_error)?;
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
            memory_budget: limits.memory_budget,
            outside: parsed.outside,
            solver: parsed.solver.grid_solver,
        };
        settings
            .check_budget(&cage)
            .map_err(|source| CageFileError::Solver {
                file: name(),
                source,
            })?;
        let parts = parts(&parsed, &cage).map_err(|(part, problem)| CageFileError::Part {
            file: name(),
            part,
            problem,
        })?;
        Ok(Self {
            name: name(),
            cage,
            positions,
            triangles,
            uvs,
            settings,
            clips,
            parts,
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

    /// Every point the rig binds, in double precision: the rest mesh's vertices, then the three
    /// [`Socket::frame_points`](crate::Socket::frame_points) of each socket in name order. One
    /// solve serves them all, and a baked file holds a row for each.
    pub fn bound_points(&self) -> Vec<DVec2> {
        let mut points = self.rest_mesh();
        for socket in self.parts.sockets.values() {
            points.extend(socket.frame_points().iter().map(|p| p.as_dvec2()));
        }
        points
    }

    /// Solves (or evaluates) the binding the file asks for: the mesh's rows only (see
    /// [`Rig::bind_all`] for the sockets' too).
    pub fn bind(&self) -> Result<Binding, RigError> {
        Ok(self.split_binding(self.bind_all()?).0)
    }

    /// Solves the binding of every [bound point](Rig::bound_points): what a baked file holds.
    pub fn bind_all(&self) -> Result<Binding, RigError> {
        bind(&self.cage, &self.bound_points(), &self.settings)
    }

    /// A binding of every bound point split into the mesh's rows and the sockets' (three per
    /// socket, in name order; [`Socket::frame`](crate::Socket::frame) reads them).
    pub fn split_binding(&self, mut all: Binding) -> (Binding, Binding) {
        let sockets = all.split_off(self.positions.len().min(all.mesh_vertices()));
        (all, sockets)
    }

    /// The key of what the weights depend on: cage, bound points (rest mesh and sockets), method,
    /// resolution, tolerance and outside policy (not the memory budget, which only refuses).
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
        bake_key(&self.cage, &self.bound_points(), &settings)
    }

    /// Reads baked weights made for this rig (a row for every [bound point](Rig::bound_points));
    /// any mismatch is an error, never wrong weights.
    pub fn read_baked(&self, bytes: &[u8]) -> Result<Binding, BakeError> {
        read_baked(
            bytes,
            self.bake_key(),
            self.cage.len(),
            self.positions.len() + 3 * self.parts.sockets.len(),
        )
    }
}
