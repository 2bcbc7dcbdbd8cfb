//! A validated rig: the cage file checked and resolved into the data a binding needs. Reading
//! composes the other modules: [`crate::parse`] (text to [`CageFile`]), the range checks, the
//! cage, [`crate::mesh`] (the rest mesh), [`crate::clip`] (the clips), the solve's budget and
//! [`crate::rigging`] (groups, sockets, springs).

use std::collections::BTreeMap;
use std::path::Path;

use glam::{DVec2, Vec2};
use harmonic_cage::{
    BakeError, BindSettings, Binding, Cage, HarmonicSolver, PoseCheck, Problem, Resolution,
    RigError, bake_key, bind, read_baked,
};

use crate::attachment::{Attachment, Masks, attachments, united};
use crate::check::check_settings;
use crate::clip::{Clip, clips};
use crate::error::{CageFileError, merged_by_f32};
use crate::file::CageFile;
use crate::limits::Limits;
use crate::mesh::{RestMesh, rest_mesh};
use crate::parse::parse_bytes;
use crate::paths::sibling;
use crate::rigging::{Rigging, rigging};
use crate::sprite::AlphaMask;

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
    pub rigging: Rigging,
    /// Rest-mesh edges that leave the cage (reported, not refused).
    pub warnings: Vec<Problem>,
    /// A sprite's opaque pixels the rest cage leaves out (a [`crate::Finding::CutOff`]).
    pub cut_off: Option<crate::CutOff>,
    /// Other pictures the sprite may show, by name (see [`crate::Attachment`]).
    pub attachments: BTreeMap<String, Attachment>,
    /// Rest points bound after the sockets' frame points for the parts this one carries
    /// through its field (three per carried cage vertex, [`crate::Character`] sets them):
    /// empty for a one-part file.
    pub carried: Vec<Vec2>,
    /// The file as parsed (for tools that write it back).
    pub file: CageFile,
}

impl Rig {
    /// Reads, parses and validates a cage file from disk, with the image it names, within
    /// `limits`.
    pub fn load(path: &Path, limits: &Limits) -> Result<Self, CageFileError> {
        let name = path.to_string_lossy().to_string();
        let bytes = std::fs::read(&name).map_err(|source| CageFileError::Io {
            file: name.clone(),
            source,
        })?;
        let parsed = parse_bytes(&name, &bytes)?;
        let masks = read_images(&name, &name, &parsed, limits)?;
        Self::from_file_with_masks(&name, parsed, &masks, limits)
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
    /// game engine's own image loader, say, so any format it reads will do). A file whose
    /// attachments have images of their own is read by [`Rig::from_file_with_masks`].
    pub fn from_file_with_mask(
        file: &str,
        parsed: CageFile,
        sprite_mask: Option<&AlphaMask>,
        limits: &Limits,
    ) -> Result<Self, CageFileError> {
        let masks = Masks {
            sprite: sprite_mask.cloned(),
            attachments: BTreeMap::new(),
        };
        Self::from_file_with_masks(file, parsed, &masks, limits)
    }

    /// [`Rig::from_file`] with the sprite's image and its attachments' decoded by the caller.
    pub fn from_file_with_masks(
        file: &str,
        parsed: CageFile,
        masks: &Masks,
        limits: &Limits,
    ) -> Result<Self, CageFileError> {
        if !parsed.parts.is_empty() {
            return Err(CageFileError::Part {
                file: file.to_string(),
                part: parsed.parts[0].name.clone(),
                problem: "the file is a layered character (it has `parts`): \
                          `harmonic_cage_rig::Character` reads it (and the Bevy plugin's \
                          loader, a part entity per part); a `Rig` is one part"
                    .into(),
            });
        }
        Self::validate(file, parsed, masks, limits, false)
    }

    /// The checks of [`Rig::from_file_with_mask`], for a one-part file or (`parted`) one part
    /// of a layered character, whose clips may key its draw order.
    pub(crate) fn validate(
        file: &str,
        parsed: CageFile,
        masks: &Masks,
        limits: &Limits,
        parted: bool,
    ) -> Result<Self, CageFileError> {
        let name = || file.to_string();
        if parsed.cage.is_empty() {
            return Err(CageFileError::Setting {
                file: name(),
                field: "cage".into(),
                problem: "missing: a file gives its rest `cage` (or `parts`, each with its own)"
                    .into(),
            });
        }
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
        // The mesh is cut from the sprite's picture and its attachments' together.
        let attachments = attachments(file, &parsed, masks.sprite.as_ref(), masks)?;
        let sprite_mask = masks.sprite.as_ref().map(|m| united(&parsed, m, masks));
        let RestMesh {
            positions,
            triangles,
            uvs,
            warnings,
            cut_off,
        } = rest_mesh(file, &parsed, &cage, sprite_mask.as_ref(), limits)?;
        let clips = clips(file, &parsed, cage.len(), parted)?;
        let settings = BindSettings {
            method: parsed.solver.method,
            resolution: Resolution::CellsOnLongerSide(parsed.solver.cells),
            tolerance: parsed.solver.tolerance,
            memory_budget: limits.memory_budget,
            outside: parsed.outside,
            solver: parsed.solver.harmonic_solver,
        };
        settings
            .check_budget(&cage)
            .map_err(|source| CageFileError::Solver {
                file: name(),
                source,
            })?;
        let rigging =
            rigging(&parsed, &cage).map_err(|(item, problem)| CageFileError::Rigging {
                file: name(),
                item,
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
            rigging,
            warnings,
            cut_off,
            attachments,
            carried: Vec::new(),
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
        for socket in self.rigging.sockets.values() {
            points.extend(socket.frame_points().iter().map(|p| p.as_dvec2()));
        }
        points.extend(self.carried.iter().map(|p| p.as_dvec2()));
        points
    }

    /// The per-frame check of this rig's posed mesh (`PoseCheck::new` on its rest mesh): what
    /// `render` and a test of poses check each pose with.
    pub fn pose_check(&self) -> PoseCheck {
        let rest: Vec<DVec2> = self.positions.iter().map(|p| p.as_dvec2()).collect();
        PoseCheck::new(&rest, &self.triangles)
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
        if s.solver != HarmonicSolver::Auto {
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
            self.positions.len() + 3 * self.rigging.sockets.len() + self.carried.len(),
        )
    }
}

/// Reads and decodes the images `parsed` names, relative to the cage file `file`: a sprite's
/// image and its attachments' to their alpha, and a mesh's texture (decoded only to be refused
/// here as a game's loader would refuse it). `label` names the file, or the part, in errors.
pub(crate) fn read_images(
    file: &str,
    label: &str,
    parsed: &CageFile,
    limits: &Limits,
) -> Result<Masks, CageFileError> {
    let read = |path: &str| {
        std::fs::read(path).map_err(|source| CageFileError::Io {
            file: path.to_string(),
            source,
        })
    };
    let mut masks = Masks::default();
    if let Some(sprite) = &parsed.sprite {
        let decode = |image: &str| {
            AlphaMask::from_png(&read(&sibling(file, image))?, limits).map_err(|source| {
                CageFileError::Sprite {
                    file: label.to_string(),
                    image: image.to_string(),
                    source,
                }
            })
        };
        masks.sprite = Some(decode(&sprite.image)?);
        for (name, attachment) in &parsed.attachments {
            if let Some(image) = &attachment.image {
                masks.attachments.insert(name.clone(), decode(image)?);
            }
        }
        return Ok(masks);
    }
    if let Some(texture) = &parsed.texture {
        let bytes = read(&sibling(file, texture))?;
        AlphaMask::from_png(&bytes, limits).map_err(|e| CageFileError::Texture {
            file: label.to_string(),
            image: texture.clone(),
            source: match e {
                crate::sprite::SpriteError::Image(e) => e,
                other => crate::image::ImageError::Decode(other.to_string()),
            },
        })?;
    }
    Ok(masks)
}
