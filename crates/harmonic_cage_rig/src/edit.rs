//! Edits of a rig file's cage that keep everything tied to its vertices in place: inserting a
//! vertex on an edge and deleting one renumber every group and every key of every clip with the
//! cage, so no group moves onto other vertices and no key loses its length ("key 0 has 22
//! vertices, the cage has 23"). What refers to places rather than indices (sockets, springs by
//! their group's name, draw-order and attachment keys) needs nothing. The editor calls these;
//! the result is then validated like any file.

use std::collections::BTreeMap;

use crate::file::{CageFile, ClipSpec, PartSpec};

/// The fields of a one-part file, or of one part, that hold cage vertex indices.
pub struct CageFields<'a> {
    /// The rest cage.
    pub cage: &'a mut Vec<(f32, f32)>,
    /// Clips, whose keys hold a point per cage vertex.
    pub clips: &'a mut BTreeMap<String, ClipSpec>,
    /// Groups of cage vertex indices.
    pub groups: &'a mut BTreeMap<String, Vec<u32>>,
    /// Springs, by group name (a group a deletion empties loses its spring).
    pub springs: &'a mut BTreeMap<String, crate::file::SpringSpec>,
}

impl CageFile {
    /// The one-part file's cage and what indexes it (a layered file's parts: [`PartSpec::fields`]).
    pub fn fields(&mut self) -> CageFields<'_> {
        CageFields {
            cage: &mut self.cage,
            clips: &mut self.clips,
            groups: &mut self.groups,
            springs: &mut self.springs,
        }
    }
}

impl PartSpec {
    /// The part's cage and what indexes it.
    pub fn fields(&mut self) -> CageFields<'_> {
        CageFields {
            cage: &mut self.cage,
            clips: &mut self.clips,
            groups: &mut self.groups,
            springs: &mut self.springs,
        }
    }
}

/// Why an edit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    /// The edge or vertex is not one of the cage's.
    #[error("the cage has {len} vertices: there is no {what} {index}")]
    NoSuch {
        /// `edge` or `vertex`.
        what: &'static str,
        /// The index asked for.
        index: usize,
        /// The cage's vertex count.
        len: usize,
    },
    /// A new vertex must lie strictly between its edge's ends.
    #[error(
        "a vertex inserted on an edge lies strictly between its ends: `t` = {t} is not in (0, 1)"
    )]
    NotBetween {
        /// The fraction asked for.
        t: f32,
    },
    /// A cage keeps at least three vertices.
    #[error("a cage keeps at least 3 vertices")]
    TooFew,
    /// A group needs a name and at least one vertex.
    #[error("a group needs a name and at least one vertex")]
    Unnamed,
    /// Another group has that name.
    #[error("a group is named `{0}` already")]
    Taken(String),
    /// No group has that name.
    #[error("no group is named `{0}`")]
    NoGroup(String),
}

/// What a deletion took with it.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Deleted {
    /// Groups left with no vertex, removed (and the springs on them).
    pub groups: Vec<String>,
}

fn lerp(a: (f32, f32), b: (f32, f32), t: f32) -> (f32, f32) {
    (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
}

impl CageFields<'_> {
    /// Inserts a vertex on edge `edge` (from vertex `edge` to the next), `t` of the way along:
    /// the new vertex is number `edge + 1`, at that point of the rest cage and, in every key of
    /// every clip, of that key's edge (so no pose changes shape); every later index moves up by
    /// one; a group holding both ends of the edge holds the new vertex too (moved whole, the edge
    /// stays straight). Returns the new vertex's index.
    pub fn insert_vertex(&mut self, edge: usize, t: f32) -> Result<usize, EditError> {
        let n = self.cage.len();
        if edge >= n {
            return Err(EditError::NoSuch {
                what: "edge",
                index: edge,
                len: n,
            });
        }
        if !(t > 0.0 && t < 1.0) {
            return Err(EditError::NotBetween { t });
        }
        let (a, b) = (edge, (edge + 1) % n);
        let at = edge + 1;
        let point = lerp(self.cage[a], self.cage[b], t);
        self.cage.insert(at, point);
        for clip in self.clips.values_mut() {
            for key in &mut clip.keys {
                // A key of another length is the file's own mistake: left for validation to name.
                if key.pose.len() == n {
                    let point = lerp(key.pose[a], key.pose[b], t);
                    key.pose.insert(at, point);
                }
            }
        }
        for group in self.groups.values_mut() {
            let both = group.contains(&(a as u32)) && group.contains(&(b as u32));
            for v in group.iter_mut() {
                if *v as usize >= at {
                    *v += 1;
                }
            }
            if both {
                group.push(at as u32);
                group.sort_unstable();
            }
        }
        Ok(at)
    }

    /// Deletes cage vertex `vertex` from the rest cage, every key of every clip and every group;
    /// later indices move down by one. A group it leaves empty is removed, with its spring.
    pub fn delete_vertex(&mut self, vertex: usize) -> Result<Deleted, EditError> {
        let n = self.cage.len();
        if vertex >= n {
            return Err(EditError::NoSuch {
                what: "vertex",
                index: vertex,
                len: n,
            });
        }
        if n <= 3 {
            return Err(EditError::TooFew);
        }
        self.cage.remove(vertex);
        for clip in self.clips.values_mut() {
            for key in &mut clip.keys {
                if key.pose.len() == n {
                    key.pose.remove(vertex);
                }
            }
        }
        let mut deleted = Deleted::default();
        for (name, group) in self.groups.iter_mut() {
            group.retain(|&v| v as usize != vertex);
            for v in group.iter_mut() {
                if *v as usize > vertex {
                    *v -= 1;
                }
            }
            if group.is_empty() {
                deleted.groups.push(name.clone());
            }
        }
        for name in &deleted.groups {
            self.groups.remove(name);
            self.springs.remove(name);
        }
        Ok(deleted)
    }
}

impl CageFields<'_> {
    /// Makes the group `name` of `vertices` (sorted, each once), replacing one of that name.
    pub fn set_group(&mut self, name: &str, vertices: &[usize]) -> Result<(), EditError> {
        let n = self.cage.len();
        if let Some(&v) = vertices.iter().find(|&&v| v >= n) {
            return Err(EditError::NoSuch {
                what: "vertex",
                index: v,
                len: n,
            });
        }
        if name.trim().is_empty() || vertices.is_empty() {
            return Err(EditError::Unnamed);
        }
        let mut list: Vec<u32> = vertices.iter().map(|&v| v as u32).collect();
        list.sort_unstable();
        list.dedup();
        self.groups.insert(name.to_string(), list);
        Ok(())
    }

    /// Renames group `from` to `to`, its spring with it.
    pub fn rename_group(&mut self, from: &str, to: &str) -> Result<(), EditError> {
        if to.trim().is_empty() {
            return Err(EditError::Unnamed);
        }
        if self.groups.contains_key(to) {
            return Err(EditError::Taken(to.to_string()));
        }
        let group = self
            .groups
            .remove(from)
            .ok_or_else(|| EditError::NoGroup(from.to_string()))?;
        self.groups.insert(to.to_string(), group);
        if let Some(spring) = self.springs.remove(from) {
            self.springs.insert(to.to_string(), spring);
        }
        Ok(())
    }

    /// Deletes group `name` and its spring.
    pub fn delete_group(&mut self, name: &str) -> Result<(), EditError> {
        self.groups
            .remove(name)
            .ok_or_else(|| EditError::NoGroup(name.to_string()))?;
        self.springs.remove(name);
        Ok(())
    }
}
