//! A layered character: a file's parts, each a validated [`Rig`] with its own cage, in a tree
//! (a part carried by a part) with a draw order. A file without `parts` is a character of one
//! part, so every tool reads both kinds the same way. How the tree turns each part's own pose
//! into its cage in the character's space is in `carry`.

use std::collections::BTreeMap;
use std::path::Path;

use glam::Vec2;
use harmonic_cage::{BOUNDARY_TOLERANCE, BakeError, Binding, Location, RigError};

use crate::attachment::Masks;
use crate::error::CageFileError;
use crate::file::{Attach, CageFile, SolverSpec};
use crate::limits::Limits;
use crate::names::{escaped, quoted};
use crate::parse::parse_bytes;
use crate::paths::baked_path;
use crate::rig::{Rig, read_images};
use crate::rigging::{MAX_NAME_LENGTH, SOCKET_REACH, Socket};

/// The name of the only part of a file without `parts`.
pub const MAIN_PART: &str = "main";

/// A validated character: its parts in the file's order, which is the draw order back to front
/// when no clip keys it.
#[derive(Debug, Clone)]
pub struct Character {
    /// The file's name, as errors print it.
    pub name: String,
    /// The parts, in the file's order.
    pub parts: Vec<Part>,
    /// The file as parsed.
    pub file: CageFile,
    /// Part indices with every parent before its children.
    carry_order: Vec<usize>,
}

/// One part: its rig, and what carries it.
#[derive(Debug, Clone)]
pub struct Part {
    /// The part's name ([`MAIN_PART`] in a one-part file).
    pub name: String,
    /// The part's own rig: cage, mesh, clips and rigging, as a one-part file's. Its file name
    /// in errors is the character's with the part (`hero.cage.ron: part `arm``).
    pub rig: Rig,
    /// The part that carries it (an index into [`Character::parts`]).
    pub parent: Option<usize>,
    /// How the parent carries it.
    pub mount: Mount,
}

/// How a part follows its parent, resolved against the parent's rig.
#[derive(Debug, Clone, PartialEq)]
pub enum Mount {
    /// Not carried: the part's own pose is its cage.
    Root,
    /// Through the parent's field: one frame per cage vertex of the part, bound in the parent's
    /// rig (its [`Rig::carried`] points from `first` on, three per vertex).
    Field {
        /// A frame at each of the part's rest cage vertices, inside the parent's rest cage.
        frames: Vec<Socket>,
        /// The index of the first frame's first point in the parent's [`Rig::carried`].
        first: usize,
    },
    /// By a socket of the parent.
    Socket {
        /// The socket's name.
        name: String,
        /// Its index among the parent's sockets (name order, the order they are bound in).
        index: usize,
        /// Whether the part stretches as the socket's frame does (`ScaledSocket`).
        scaled: bool,
    },
}

impl Character {
    /// Reads a character from disk with the images its parts name (relative to the file),
    /// within `limits` (each part's solve against `limits.memory_budget`).
    pub fn load(path: &Path, limits: &Limits) -> Result<Self, CageFileError> {
        let name = path.to_string_lossy().to_string();
        let bytes = std::fs::read(path).map_err(|source| CageFileError::Io {
            file: name.clone(),
            source,
        })?;
        let parsed = parse_bytes(&name, &bytes)?;
        let files = part_files(&name, &parsed, limits)?;
        let mut masks = Vec::with_capacity(files.len());
        for (label, file) in &files {
            masks.push(read_images(&name, label, file, limits)?);
        }
        Self::from_file_with_masks(&name, parsed, &masks, limits)
    }

    /// Validates a parsed file: each part as a one-part file is validated (its sprite's and
    /// its attachments' alpha in `masks`, one entry per part in the file's order, decoded by the caller), then the
    /// parts together: names unique (parts, and groups and sockets across every part), each
    /// parent named and no part its own ancestor, a socket mount naming a socket of the
    /// parent, a field mount's cage inside the parent's rest cage.
    pub fn from_file_with_masks(
        file: &str,
        parsed: CageFile,
        masks: &[Masks],
        limits: &Limits,
    ) -> Result<Self, CageFileError> {
        let files = part_files(file, &parsed, limits)?;
        let mut parts = Vec::with_capacity(files.len());
        for (k, (label, part_file)) in files.into_iter().enumerate() {
            let none = Masks::default();
            let mask = masks.get(k).unwrap_or(&none);
            let parted = !parsed.parts.is_empty();
            let rig = Rig::validate(&label, part_file, mask, limits, parted)?;
            let name = parsed
                .parts
                .get(k)
                .map_or(MAIN_PART.to_string(), |p| p.name.clone());
            parts.push(Part {
                name,
                rig,
                parent: None,
                mount: Mount::Root,
            });
        }
        let part_error = |part: &str, problem: String| CageFileError::Part {
            file: file.to_string(),
            part: part.to_string(),
            problem,
        };
        unique_names(&parts).map_err(|(part, problem)| part_error(&part, problem))?;
        for (k, spec) in parsed.parts.iter().enumerate() {
            let parent = match &spec.parent {
                None if spec.attach == Attach::Field => continue,
                None => {
                    return Err(part_error(
                        &spec.name,
                        "attaches to a socket but names no `parent`".into(),
                    ));
                }
                Some(parent) => parent,
            };
            let Some(p) = parts.iter().position(|q| &q.name == parent) else {
                return Err(part_error(
                    &spec.name,
                    format!(
                        "`parent` {} is not a part of the file (its parts: {})",
                        quoted(parent),
                        list(parts.iter().map(|q| q.name.as_str()))
                    ),
                ));
            };
            if p == k {
                return Err(part_error(&spec.name, "is its own `parent`".into()));
            }
            parts[k].parent = Some(p);
        }
        let carry_order = carry_order(&parts).map_err(|k| {
            part_error(
                &parts[k].name,
                "is its own ancestor (its parents run in a circle)".into(),
            )
        })?;
        for (k, spec) in parsed.parts.iter().enumerate() {
            let Some(p) = parts[k].parent else { continue };
            let mount = attach(&parts[p], &parts[k], &spec.attach)
                .map_err(|problem| part_error(&spec.name, problem))?;
            if let Mount::Field { frames, first } = &mount {
                let carried = &mut parts[p].rig.carried;
                debug_assert_eq!(*first, carried.len());
                carried.extend(frames.iter().flat_map(Socket::frame_points));
            }
            parts[k].mount = mount;
        }
        Ok(Self {
            name: file.to_string(),
            parts,
            file: parsed,
            carry_order,
        })
    }

    /// The index of the part named `name`.
    pub fn part(&self, name: &str) -> Option<usize> {
        self.parts.iter().position(|p| p.name == name)
    }

    /// Part indices with every parent before its children: the order [`Character::compose`]
    /// poses them in.
    pub fn carry_order(&self) -> &[usize] {
        &self.carry_order
    }

    /// Every clip name any part has, in name order: a character's clip plays the parts' clips
    /// of that name together.
    pub fn clip_names(&self) -> Vec<&str> {
        let mut names: Vec<&str> = self
            .parts
            .iter()
            .flat_map(|p| p.rig.clips.keys().map(String::as_str))
            .collect();
        names.sort_unstable();
        names.dedup();
        names
    }

    /// Where part `k`'s baked weights live: for a one-part file [`baked_path`]'s
    /// `hero.cage.weights`, for part `arm` of a layered one `hero.cage.arm.weights` (any byte
    /// of the name but a letter, digit, `_` or `-` written `%XX`, so every name is one file
    /// name beside the character's).
    pub fn baked_path(&self, k: usize) -> String {
        if self.file.parts.is_empty() {
            return baked_path(&self.name);
        }
        let stem = self.name.strip_suffix(".ron").unwrap_or(&self.name);
        format!("{stem}.{}.weights", escaped(&self.parts[k].name))
    }

    /// Part `k`'s rows from its baked file's bytes, refused (never wrong rows) when they were
    /// not made for the part as it is now ([`Rig::read_baked`]).
    pub fn read_baked(&self, k: usize, bytes: &[u8]) -> Result<PartRows, BakeError> {
        let rig = &self.parts[k].rig;
        Ok(PartRows::split(rig, rig.read_baked(bytes)?))
    }

    /// Solves every part's binding (each of every bound point of its rig, so its sockets' and
    /// carried frames' rows too), in the file's order.
    pub fn bind(&self) -> Result<Vec<PartRows>, RigError> {
        self.parts
            .iter()
            .map(|part| Ok(PartRows::split(&part.rig, part.rig.bind_all()?)))
            .collect()
    }
}

/// One part's binding in its three kinds of rows.
#[derive(Debug, Clone)]
pub struct PartRows {
    /// The mesh's rows.
    pub mesh: Binding,
    /// Three rows per socket, in name order.
    pub sockets: Binding,
    /// The frames of the parts carried through this one's field ([`Rig::carried`]).
    pub carried: Binding,
}

impl PartRows {
    /// Splits a binding of every bound point of `rig` (what [`Rig::bind_all`] and a baked file
    /// give) into its kinds.
    pub fn split(rig: &Rig, all: Binding) -> Self {
        let (mesh, mut sockets) = rig.split_binding(all);
        let carried =
            sockets.split_off((3 * rig.rigging.sockets.len()).min(sockets.mesh_vertices()));
        Self {
            mesh,
            sockets,
            carried,
        }
    }
}

/// The file's parts as one-part files, each with the name errors give it: the file itself for
/// a file without `parts`, which must then give nothing a part would.
fn part_files(
    file: &str,
    parsed: &CageFile,
    limits: &Limits,
) -> Result<Vec<(String, CageFile)>, CageFileError> {
    if parsed.parts.len() > limits.max_parts {
        return Err(CageFileError::Setting {
            file: file.to_string(),
            field: "parts".into(),
            problem: format!(
                "{} parts, more than the limit of {} (`Limits::max_parts`)",
                parsed.parts.len(),
                limits.max_parts
            ),
        });
    }
    if parsed.parts.is_empty() {
        let mut one = parsed.clone();
        one.parts.clear();
        return Ok(vec![(file.to_string(), one)]);
    }
    let stray = [
        ("cage", !parsed.cage.is_empty()),
        ("mesh", parsed.mesh.is_some()),
        ("sprite", parsed.sprite.is_some()),
        ("texture", parsed.texture.is_some()),
        ("solver", parsed.solver != SolverSpec::default()),
        ("outside", parsed.outside != Default::default()),
        ("clips", !parsed.clips.is_empty()),
        ("groups", !parsed.groups.is_empty()),
        ("sockets", !parsed.sockets.is_empty()),
        ("springs", !parsed.springs.is_empty()),
    ];
    if let Some((field, _)) = stray.iter().find(|(_, given)| *given) {
        return Err(CageFileError::Setting {
            file: file.to_string(),
            field: (*field).into(),
            problem: "a file with `parts` gives this in each part, not beside them".into(),
        });
    }
    Ok(parsed
        .parts
        .iter()
        .map(|part| {
            (
                format!("{file}: part {}", quoted(&part.name)),
                part.to_file(parsed.version),
            )
        })
        .collect())
}

/// The first name given twice: a part's, or a group's or socket's across parts (game code
/// finds them by name alone), as `(part, problem)`.
fn unique_names(parts: &[Part]) -> Result<(), (String, String)> {
    let mut seen: BTreeMap<(&str, &str), &str> = BTreeMap::new();
    for part in parts {
        if part.name.is_empty() || part.name.len() > MAX_NAME_LENGTH {
            return Err((
                part.name.clone(),
                format!("a name needs 1 to {MAX_NAME_LENGTH} bytes"),
            ));
        }
        let rigging = &part.rig.rigging;
        let names = std::iter::once(("part", part.name.as_str()))
            .chain(rigging.groups.keys().map(|g| ("group", g.as_str())))
            .chain(rigging.sockets.keys().map(|s| ("socket", s.as_str())));
        for (kind, name) in names {
            if let Some(other) = seen.insert((kind, name), &part.name) {
                let problem = if kind == "part" {
                    "is the name of two parts".to_string()
                } else {
                    format!(
                        "{kind} {} is also a {kind} of part {}: names are unique across the \
                         file, so code finds a {kind} by its name alone",
                        quoted(name),
                        quoted(other)
                    )
                };
                return Err((part.name.clone(), problem));
            }
        }
    }
    Ok(())
}

/// How `parent` carries `child`, checked: a socket the parent has, or the child's rest cage
/// strictly inside the parent's (each vertex given a frame with room inside).
fn attach(parent: &Part, child: &Part, how: &Attach) -> Result<Mount, String> {
    let socket = |name: &String, scaled: bool| {
        let sockets = &parent.rig.rigging.sockets;
        match sockets.keys().position(|s| s == name) {
            Some(index) => Ok(Mount::Socket {
                name: name.clone(),
                index,
                scaled,
            }),
            None => Err(format!(
                "attaches to socket {} of part {}, which has no such socket (its sockets: {})",
                quoted(name),
                quoted(&parent.name),
                list(sockets.keys().map(String::as_str))
            )),
        }
    };
    match how {
        Attach::Socket(name) => socket(name, false),
        Attach::ScaledSocket(name) => socket(name, true),
        Attach::Field => {
            let cage = &parent.rig.cage;
            let tolerance = BOUNDARY_TOLERANCE * cage.diagonal();
            let mut frames = Vec::with_capacity(child.rig.cage.len());
            for (v, &at) in child.rig.cage.vertices().iter().enumerate() {
                // As the file gives it (in f32).
                let shown = at.as_vec2();
                let outside = |why: String| {
                    format!(
                        "cage vertex {v} at ({}, {}) {why}, and the part is carried through \
                         part {}'s field (attach by a socket to leave it)",
                        shown.x,
                        shown.y,
                        quoted(&parent.name)
                    )
                };
                let room = match cage.locate(at, tolerance) {
                    Location::Inside => cage.closest_boundary_point(at).distance,
                    Location::OnBoundary(_) => {
                        return Err(outside(format!(
                            "is on part {}'s rest cage",
                            quoted(&parent.name)
                        )));
                    }
                    Location::Outside(closest) => {
                        return Err(outside(format!(
                            "is outside part {}'s rest cage by {:.3e}",
                            quoted(&parent.name),
                            closest.distance
                        )));
                    }
                };
                frames.push(Socket {
                    at: at.as_vec2(),
                    direction: Vec2::X,
                    reach: (SOCKET_REACH * cage.diagonal()).min(0.5 * room) as f32,
                });
            }
            Ok(Mount::Field {
                frames,
                first: parent.rig.carried.len(),
            })
        }
    }
}

/// Part indices parents first, or the index of a part on a circle of parents.
fn carry_order(parts: &[Part]) -> Result<Vec<usize>, usize> {
    let depth = |mut k: usize| {
        let mut steps = 0;
        while let Some(p) = parts[k].parent {
            steps += 1;
            if steps > parts.len() {
                return None;
            }
            k = p;
        }
        Some(steps)
    };
    let mut depths = Vec::with_capacity(parts.len());
    for k in 0..parts.len() {
        depths.push((depth(k).ok_or(k)?, k));
    }
    depths.sort_unstable();
    Ok(depths.into_iter().map(|(_, k)| k).collect())
}

/// Names for a message: quoted and joined, or "none".
fn list<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let names: Vec<String> = names.map(quoted).collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}
