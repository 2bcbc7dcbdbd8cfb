//! How a character's tree poses its parts: each part's own pose (its clip, then whatever game
//! code or constraints make of it) is in the rest space every part shares; its parent carries
//! it from there into the character's space, through the parent's field or by a socket. Both
//! are pure functions of the parents' cages and the part's own pose, so a character's pose is
//! a function of its parts' poses, as a one-part rig's is of its cage's. Also here: the draw
//! order at a time.

use glam::{Mat2, Vec2};
use harmonic_cage::DeformError;

use crate::character::{Character, Mount, PartRows};
use crate::rigging::Socket;

impl Character {
    /// Each part's own pose at time `t` of the clip named `clip` (the part's clip of that name,
    /// or its rest cage when it has none, or when `clip` is `None`).
    pub fn own_poses(&self, clip: Option<&str>, t: f32) -> Vec<Vec<Vec2>> {
        self.parts
            .iter()
            .map(|part| match clip.and_then(|c| part.rig.clips.get(c)) {
                Some(clip) => {
                    let mut pose = Vec::new();
                    clip.sample(t, &mut pose);
                    pose
                }
                None => part.rig.rest_pose(),
            })
            .collect()
    }

    /// Each part's cage in the character's space, from each part's own pose (`own`, one per
    /// part in the file's order) and each part's rows (`rows`, from [`Character::bind`] or
    /// baked files): a root part's cage is its own pose; a part carried through its parent's
    /// field has each cage vertex where the parent's deformation puts that rest point, moved
    /// by the part's own displacement through the deformation's local frame there; a part on a
    /// socket moves rigidly with the socket's frame (rotation and translation, and stretch for
    /// `ScaledSocket`), its own pose applied first.
    ///
    /// At a part's rest pose, a field-carried cage is the parent's binding applied to the
    /// part's rest cage points, and a socket-carried one the socket's frame applied to it.
    pub fn compose(
        &self,
        own: &[Vec<Vec2>],
        rows: &[PartRows],
    ) -> Result<Vec<Vec<Vec2>>, DeformError> {
        let mut out: Vec<Vec<Vec2>> = vec![Vec::new(); self.parts.len()];
        for &k in self.carry_order() {
            let points = match self.parts[k].parent {
                None => Vec::new(),
                Some(p) => {
                    let mut points = rows[p].sockets.deform(&out[p])?;
                    points.extend(rows[p].carried.deform(&out[p])?);
                    points
                }
            };
            out[k] = self.carry(k, &own[k], &points)?;
        }
        Ok(out)
    }

    /// Part `k`'s cage in the character's space from its own pose `own`, given what its
    /// parent's deformation makes of the parent's bound points other than its mesh
    /// (`parent_points`: three per socket in name order, then the carried frames' points, the
    /// rows of [`PartRows::sockets`] then [`PartRows::carried`] applied to the parent's cage in
    /// the character's space). A root part's cage is its own pose. [`Character::compose`]
    /// carries every part this way, parents first; the Bevy plugin carries each part entity
    /// with it, so both give the same cage.
    pub fn carry(
        &self,
        k: usize,
        own: &[Vec2],
        parent_points: &[Vec2],
    ) -> Result<Vec<Vec2>, DeformError> {
        let mut cage = Vec::new();
        self.carry_into(k, own, parent_points, &mut cage)?;
        Ok(cage)
    }

    /// [`Character::carry`] into a caller's buffer (cleared first; no allocation once it has
    /// grown: for every frame).
    pub fn carry_into(
        &self,
        k: usize,
        own: &[Vec2],
        parent_points: &[Vec2],
        cage: &mut Vec<Vec2>,
    ) -> Result<(), DeformError> {
        cage.clear();
        let part = &self.parts[k];
        let expected = part.rig.cage.len();
        if own.len() != expected {
            return Err(DeformError::PoseLength {
                expected,
                got: own.len(),
            });
        }
        let Some(p) = part.parent else {
            cage.extend_from_slice(own);
            return Ok(());
        };
        let parent = &self.parts[p].rig;
        let sockets = 3 * parent.rigging.sockets.len();
        let needed = sockets + parent.carried.len();
        if parent_points.len() != needed {
            return Err(DeformError::OutputLength {
                expected: needed,
                got: parent_points.len(),
            });
        }
        match &part.mount {
            Mount::Root => cage.extend_from_slice(own),
            Mount::Field { frames, first } => {
                let carried = &parent_points[sockets..];
                let rest = part.rig.cage.vertices();
                cage.extend(frames.iter().enumerate().map(|(v, frame)| {
                    let at = first + 3 * v;
                    let d = [carried[at], carried[at + 1], carried[at + 2]];
                    local_map(frame, d, own[v] - rest[v].as_vec2())
                }));
            }
            Mount::Socket { index, scaled, .. } => {
                let socket = parent
                    .rigging
                    .sockets
                    .values()
                    .nth(*index)
                    .expect("a mount's socket index is checked at load");
                let d = [
                    parent_points[3 * index],
                    parent_points[3 * index + 1],
                    parent_points[3 * index + 2],
                ];
                let map = socket_map(socket, d, *scaled);
                cage.extend(own.iter().map(|&q| map(q)));
            }
        }
        Ok(())
    }

    /// The parts' draw order at time `t` of `clip`: part indices back to front, each sorted
    /// by its clip's draw-order key at `t` (see [`crate::Clip::order_at`]) or else by its place
    /// in the file, ties in file order.
    pub fn draw_order(&self, clip: Option<&str>, t: f32) -> Vec<usize> {
        let mut order: Vec<(f32, usize)> = self
            .parts
            .iter()
            .enumerate()
            .map(|(k, part)| {
                let keyed = clip
                    .and_then(|c| part.rig.clips.get(c))
                    .and_then(|c| c.order_at(t));
                (keyed.unwrap_or(k as f32), k)
            })
            .collect();
        back_to_front(&mut order);
        order.into_iter().map(|(_, k)| k).collect()
    }
}

/// Sorts parts given as `(draw-order key, place in the file)` back to front: by key, ties in file
/// order. [`Character::draw_order`] and the Bevy plugin's z sort both order parts with it.
pub fn back_to_front(parts: &mut [(f32, usize)]) {
    parts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
}

/// Where a rest-space displacement `delta` at `frame`'s point lands once the parent's field has
/// moved the frame's three points to `deformed`: the deformed point plus the field's local
/// derivative applied to `delta` (the frame's points lie `reach` along +x and +y).
fn local_map(frame: &Socket, deformed: [Vec2; 3], delta: Vec2) -> Vec2 {
    let x = (deformed[1] - deformed[0]) / frame.reach;
    let y = (deformed[2] - deformed[0]) / frame.reach;
    deformed[0] + x * delta.x + y * delta.y
}

/// The map a socket's frame makes of rest space: rest points about the socket turned by the
/// frame's rotation since rest and moved with it; stretched along and across the socket's
/// direction as the frame is when `scaled`.
fn socket_map(socket: &Socket, deformed: [Vec2; 3], scaled: bool) -> impl Fn(Vec2) -> Vec2 {
    let frame = socket.frame(deformed);
    let rest_axes = Mat2::from_cols(socket.direction, socket.direction.perp());
    let turned = Vec2::from_angle(frame.rotation);
    let scale = if scaled { frame.scale } else { Vec2::ONE };
    let axes = Mat2::from_cols(turned * scale.x, turned.perp() * scale.y);
    // Rest offsets in the socket's rest axes (orthonormal, so the transpose inverts them).
    let map = axes * rest_axes.transpose();
    let (at, position) = (socket.at, frame.position);
    move |q| position + map * (q - at)
}
