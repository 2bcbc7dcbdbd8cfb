//! The file being edited, as the editor holds it: a [`Document`] is a cage file read from its own
//! path, the [`Rig`] it validates into, and the undo and redo stacks of the [`Edit`]s made to it.
//! Every edit is validated through the path the loader takes (`Rig::from_file_with_mask`, with
//! the same [`Limits`]), so an edit the game would refuse is refused here, with the loader's
//! words, and the document stays as it was. Saving writes the file back to the path it was read
//! from. The document knows nothing of Bevy: the editor's systems turn input into edits and the
//! document's rig into the asset the game shows.
//!
//! Undo keeps the whole file as it was before each edit (a cage file is kilobytes), so undoing
//! restores it exactly, whatever the edit was: nothing has to be inverted by hand.

use std::path::{Path, PathBuf};

use bevy::math::Vec2;
use bevy_harmonic_cage::harmonic_cage_rig::{
    AlphaMask, CageFile, CageFileError, ClipSpec, KeySpec, Limits, Rig, SolverSpec, parse,
    parse_bytes, sibling,
};

/// One change to a document.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// The whole rest cage (a drag of one of its vertices: the pose moves with it).
    SetRest(Vec<Vec2>),
    /// The solver settings.
    SetSolver(SolverSpec),
    /// Sets the key at `time` of `clip` to `pose`, adding the clip and the key if need be (a key
    /// within a ten-thousandth of a second of `time` is replaced; keys stay sorted).
    SetKey {
        /// The clip's name.
        clip: String,
        /// Seconds into the clip.
        time: f32,
        /// One point per cage vertex.
        pose: Vec<Vec2>,
    },
    /// Inserts a cage vertex on edge `edge`, `t` of the way to the next vertex: every group and
    /// every key of every clip follows (`CageFields::insert_vertex`).
    InsertVertex {
        /// The edge (from vertex `edge` to the next).
        edge: usize,
        /// How far along, strictly between 0 and 1.
        t: f32,
    },
    /// Deletes a cage vertex from the rest cage, every key and every group (a group it leaves
    /// empty goes, with its spring).
    DeleteVertex(usize),
    /// Makes (or replaces) the group `name` of these vertices.
    SetGroup {
        /// The group's name.
        name: String,
        /// Its cage vertices.
        vertices: Vec<usize>,
    },
    /// Renames a group (and its spring).
    RenameGroup {
        /// Its name now.
        from: String,
        /// Its new name.
        to: String,
    },
    /// Deletes a group (and its spring).
    DeleteGroup(String),
}

impl Edit {
    /// What the edit does, for the editor's messages and the undo list.
    pub fn describe(&self) -> String {
        match self {
            Edit::SetRest(_) => "move the rest cage".into(),
            Edit::SetSolver(_) => "change the solver settings".into(),
            Edit::SetKey { clip, time, .. } => format!("key `{clip}` at {time} s"),
            Edit::InsertVertex { edge, .. } => format!("insert a vertex on edge {edge}"),
            Edit::DeleteVertex(vertex) => format!("delete vertex {vertex}"),
            Edit::SetGroup { name, vertices } => format!("group `{name}` of {vertices:?}"),
            Edit::RenameGroup { from, to } => format!("rename group `{from}` to `{to}`"),
            Edit::DeleteGroup(name) => format!("delete group `{name}`"),
        }
    }

    /// Makes the edit on `file`, or says why it cannot be made (before any validation).
    pub(super) fn apply(&self, file: &mut CageFile) -> Result<(), String> {
        let point = |p: &Vec2| (p.x, p.y);
        match self {
            Edit::SetRest(rest) => {
                if rest.len() != file.cage.len() {
                    return Err(format!(
                        "a rest cage of {} vertices for a file of {}",
                        rest.len(),
                        file.cage.len()
                    ));
                }
                file.cage = rest.iter().map(point).collect();
            }
            Edit::SetSolver(solver) => file.solver = *solver,
            Edit::InsertVertex { edge, t } => {
                file.fields()
                    .insert_vertex(*edge, *t)
                    .map_err(|e| e.to_string())?;
            }
            Edit::DeleteVertex(vertex) => {
                file.fields()
                    .delete_vertex(*vertex)
                    .map_err(|e| e.to_string())?;
            }
            Edit::SetGroup { name, vertices } => file
                .fields()
                .set_group(name, vertices)
                .map_err(|e| e.to_string())?,
            Edit::RenameGroup { from, to } => file
                .fields()
                .rename_group(from, to)
                .map_err(|e| e.to_string())?,
            Edit::DeleteGroup(name) => file
                .fields()
                .delete_group(name)
                .map_err(|e| e.to_string())?,
            Edit::SetKey { clip, time, pose } => {
                if clip.trim().is_empty() {
                    return Err("give the clip a name".into());
                }
                if !time.is_finite() || *time < 0.0 {
                    return Err(format!("a key's time must be at least 0, got {time}"));
                }
                let keys = &mut file
                    .clips
                    .entry(clip.clone())
                    .or_insert_with(|| ClipSpec {
                        looping: false,
                        keys: Vec::new(),
                        order: Vec::new(),
                        attachment: Vec::new(),
                    })
                    .keys;
                keys.retain(|k| (k.time - time).abs() > 1e-4);
                let at = keys.partition_point(|k| k.time < *time);
                let rounded = |x: f32| (x * 100.0).round() / 100.0;
                keys.insert(
                    at,
                    KeySpec {
                        time: *time,
                        pose: pose.iter().map(|p| (rounded(p.x), rounded(p.y))).collect(),
                    },
                );
            }
        }
        Ok(())
    }
}

/// Why an edit, an open or a save did not happen. The document is as it was.
#[derive(Debug, thiserror::Error)]
pub enum DocumentError {
    /// The edit cannot be made at all (a key without a name, a rest cage of another length).
    #[error("{edit}: {why}")]
    Edit {
        /// What was tried.
        edit: String,
        /// Why not.
        why: String,
    },
    /// The edited file would be refused by the loader (a rest cage that crosses itself, a mesh
    /// vertex left outside it, a key of the wrong length, ...): its words.
    #[error("{edit}: {source}")]
    Refused {
        /// What was tried.
        edit: String,
        /// The loader's error.
        source: Box<CageFileError>,
    },
    /// Reading or validating the file failed.
    #[error(transparent)]
    File(Box<CageFileError>),
    /// Writing the file failed.
    #[error("{path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

impl From<CageFileError> for DocumentError {
    fn from(error: CageFileError) -> Self {
        Self::File(Box::new(error))
    }
}

/// A cage file being edited.
#[derive(Debug, Clone)]
pub struct Document {
    path: PathBuf,
    name: String,
    limits: Limits,
    /// The sprite image's alpha, read once (a sprite's mesh is re-made from it by every edit).
    mask: Option<AlphaMask>,
    file: CageFile,
    rig: Rig,
    /// The file before each edit, and the edit's description; the last is the latest.
    undo: Vec<(String, CageFile)>,
    /// What was undone, the latest undone last.
    redo: Vec<(String, CageFile)>,
    /// The file as on disk.
    saved: CageFile,
}

impl Document {
    /// Reads the cage file at `path` (and the image it names, beside it) within `limits`, as
    /// `harmonic-cage validate` reads it.
    pub fn open(path: &Path, limits: Limits) -> Result<Self, DocumentError> {
        let name = path.display().to_string();
        let read = |file: &str| {
            std::fs::read(file).map_err(|source| CageFileError::Io {
                file: file.to_string(),
                source,
            })
        };
        let file = parse_bytes(&name, &read(&name)?)?;
        let mask = match &file.sprite {
            Some(sprite) => {
                let bytes = read(&sibling(&name, &sprite.image))?;
                Some(AlphaMask::from_png(&bytes, &limits).map_err(|source| {
                    CageFileError::Sprite {
                        file: name.clone(),
                        image: sprite.image.clone(),
                        source,
                    }
                })?)
            }
            None => None,
        };
        let rig = Rig::from_file_with_mask(&name, file.clone(), mask.as_ref(), &limits)?;
        Ok(Self {
            path: path.to_path_buf(),
            name,
            limits,
            mask,
            saved: file.clone(),
            file,
            rig,
            undo: Vec::new(),
            redo: Vec::new(),
        })
    }

    /// The file's path: where [`Document::save`] writes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file as edited.
    pub fn file(&self) -> &CageFile {
        &self.file
    }

    /// The file as edited, validated.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// Whether the file differs from the one on disk.
    pub fn is_dirty(&self) -> bool {
        self.file != self.saved
    }

    /// What [`Document::undo`] would undo, and [`Document::redo`] redo.
    pub fn history(&self) -> (Option<&str>, Option<&str>) {
        (
            self.undo.last().map(|(what, _)| what.as_str()),
            self.redo.last().map(|(what, _)| what.as_str()),
        )
    }

    /// `file` validated as the loader would, or the loader's error.
    fn validate(&self, file: &CageFile) -> Result<Rig, CageFileError> {
        Rig::from_file_with_mask(&self.name, file.clone(), self.mask.as_ref(), &self.limits)
    }

    /// Makes `edit` if the loader accepts its result: one undo step.
    pub fn apply(&mut self, edit: &Edit) -> Result<(), DocumentError> {
        let before = self.file.clone();
        self.change(edit)?;
        self.undo.push((edit.describe(), before));
        self.redo.clear();
        Ok(())
    }

    /// Makes `edit` as part of the last undo step (a drag: the whole drag undoes at once), or as
    /// a step of its own when there is none.
    pub fn amend(&mut self, edit: &Edit) -> Result<(), DocumentError> {
        if self.undo.is_empty() {
            return self.apply(edit);
        }
        self.change(edit)?;
        self.redo.clear();
        Ok(())
    }

    fn change(&mut self, edit: &Edit) -> Result<(), DocumentError> {
        let mut file = self.file.clone();
        edit.apply(&mut file).map_err(|why| DocumentError::Edit {
            edit: edit.describe(),
            why,
        })?;
        let rig = self
            .validate(&file)
            .map_err(|source| DocumentError::Refused {
                edit: edit.describe(),
                source: Box::new(source),
            })?;
        self.file = file;
        self.rig = rig;
        Ok(())
    }

    /// Undoes the last edit; `false` when there is none.
    pub fn undo(&mut self) -> bool {
        self.step(true)
    }

    /// Makes the last undone edit again; `false` when there is none.
    pub fn redo(&mut self) -> bool {
        self.step(false)
    }

    fn step(&mut self, back: bool) -> bool {
        let (from, to) = if back {
            (&mut self.undo, &mut self.redo)
        } else {
            (&mut self.redo, &mut self.undo)
        };
        let Some((what, file)) = from.pop() else {
            return false;
        };
        // Every file on either stack was validated when it was current.
        let Ok(rig) =
            Rig::from_file_with_mask(&self.name, file.clone(), self.mask.as_ref(), &self.limits)
        else {
            return false;
        };
        to.push((what, std::mem::replace(&mut self.file, file)));
        self.rig = rig;
        true
    }

    /// The file as the editor writes it: a comment line, then the file's RON.
    pub fn text(&self) -> String {
        format!(
            "// Saved by the harmonic_cage rigging editor.\n{}\n",
            self.file.to_ron()
        )
    }

    /// Writes the file back to its path. The text is parsed back first, and written to a file
    /// beside it that then replaces it, so a failure leaves the file on disk as it was.
    pub fn save(&mut self) -> Result<(), DocumentError> {
        let text = self.text();
        let reread = parse(&self.name, &text)?;
        debug_assert_eq!(reread, self.file, "a saved file reads back as it was");
        let write = |path: &Path, text: &str| {
            std::fs::write(path, text).map_err(|source| DocumentError::Write {
                path: path.display().to_string(),
                source,
            })
        };
        let temporary = self.path.with_extension("ron.saving");
        write(&temporary, &text)?;
        std::fs::rename(&temporary, &self.path).map_err(|source| DocumentError::Write {
            path: self.path.display().to_string(),
            source,
        })?;
        self.saved = self.file.clone();
        Ok(())
    }
}
