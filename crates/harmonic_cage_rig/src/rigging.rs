//! A rig's rigging: named groups of cage vertices, sockets (named points in rest space) and
//! springs on groups, checked against the rest cage when the file is read, so that code, the
//! editor and handles name them rather than hard-code vertex indices.

use std::collections::BTreeMap;

use glam::Vec2;
use harmonic_cage::{BOUNDARY_TOLERANCE, Cage, Location};

use crate::check::got;
use crate::file::CageFile;
use crate::names::quoted;

/// A named point in rest space, and its direction there (unit length).
///
/// A socket is bound like a mesh vertex, with two more points beside it ([`Socket::frame_points`]):
/// one `reach` along its direction and one `reach` across it. Deformed, the three give the
/// socket's place and the deformation's local frame there ([`Socket::frame`]): what a sword in a
/// hand turns and stretches with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Socket {
    /// Where it is in the rest pose.
    pub at: Vec2,
    /// Which way it points in the rest pose.
    pub direction: Vec2,
    /// How far the frame points lie from the socket: [`SOCKET_REACH`] of the cage's diagonal, or
    /// half the socket's distance to the cage's boundary where that is less (so all three points
    /// are inside the cage).
    pub reach: f32,
}

/// The frame points' distance from their socket, as a fraction of the cage's diagonal: small
/// enough that the deformation is close to linear over it (the frame is its local derivative),
/// large enough that single-precision weights still resolve the difference.
pub const SOCKET_REACH: f64 = 1e-3;

/// Where a socket is in a pose, and the deformation's local frame there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocketFrame {
    /// The deformed socket point.
    pub position: Vec2,
    /// The angle of the deformed direction, counter-clockwise from +x, in radians (at rest: the
    /// angle of the socket's direction).
    pub rotation: f32,
    /// How much the deformation stretches lengths along the deformed direction (x) and across it
    /// (y): 1 at rest.
    pub scale: Vec2,
}

impl Socket {
    /// The three rest points bound for this socket: the socket, `reach` along its direction, and
    /// `reach` a quarter turn counter-clockwise from it.
    pub fn frame_points(&self) -> [Vec2; 3] {
        [
            self.at,
            self.at + self.direction * self.reach,
            self.at + self.direction.perp() * self.reach,
        ]
    }

    /// The socket's frame from its three frame points as deformed (in [`Socket::frame_points`]'
    /// order).
    pub fn frame(&self, deformed: [Vec2; 3]) -> SocketFrame {
        let along = (deformed[1] - deformed[0]) / self.reach;
        let across = (deformed[2] - deformed[0]) / self.reach;
        SocketFrame {
            position: deformed[0],
            rotation: along.y.atan2(along.x),
            scale: Vec2::new(along.length(), across.length()),
        }
    }
}

/// The groups, sockets and springs of a rig, by name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rigging {
    /// Cage vertex indices by group name, in the file's order.
    pub groups: BTreeMap<String, Vec<usize>>,
    /// Sockets by name.
    pub sockets: BTreeMap<String, Socket>,
    /// Springs by the name of the group they move.
    pub springs: BTreeMap<String, Spring>,
}

/// A damped spring on a group (checked: finite, positive stiffness, non-negative damping, both
/// within bounds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// Pull per unit of distance (1/s^2).
    pub stiffness: f32,
    /// Damping per unit of velocity (1/s).
    pub damping: f32,
}

/// The stiffest spring a file may ask for (1/s^2: a spring of about 160 Hz, past which a spring
/// is a rigid attachment at any frame rate).
pub const MAX_STIFFNESS: f32 = 1e6;
/// The most damping a file may ask for (1/s).
pub const MAX_DAMPING: f32 = 1e4;

/// Longest name a group or socket may have, in bytes.
pub const MAX_NAME_LENGTH: usize = 64;

/// The file's rigging, checked against `cage`: names non-empty and at most [`MAX_NAME_LENGTH`]
/// bytes, groups non-empty with every index a cage vertex and none twice, sockets finite, inside
/// the rest cage (not on its boundary) and with a non-zero direction. The first problem as
/// `(part, problem)`, `part` as the file names it (`group `hand_r``, `socket `grip``).
pub(crate) fn rigging(file: &CageFile, cage: &Cage) -> Result<Rigging, (String, String)> {
    let named = |kind: &str, name: &str| -> Result<String, (String, String)> {
        let part = format!("{kind} {}", quoted(name));
        if name.is_empty() || name.len() > MAX_NAME_LENGTH {
            return Err((part, format!("a name needs 1 to {MAX_NAME_LENGTH} bytes")));
        }
        Ok(part)
    };
    let mut groups = BTreeMap::new();
    for (name, vertices) in &file.groups {
        let part = named("group", name)?;
        if vertices.is_empty() {
            return Err((part, "names no vertices".into()));
        }
        let mut seen = vec![false; cage.len()];
        let mut indices = Vec::with_capacity(vertices.len());
        for &v in vertices {
            let v = v as usize;
            match seen.get_mut(v) {
                None => {
                    return Err((
                        part,
                        format!(
                            "vertex {v} is not a cage vertex (the cage has {})",
                            cage.len()
                        ),
                    ));
                }
                Some(true) => return Err((part, format!("names vertex {v} twice"))),
                Some(s) => *s = true,
            }
            indices.push(v);
        }
        groups.insert(name.clone(), indices);
    }
    let mut sockets = BTreeMap::new();
    for (name, spec) in &file.sockets {
        let part = named("socket", name)?;
        let at = Vec2::new(spec.at.0, spec.at.1);
        if let Some(bad) = [at.x, at.y].into_iter().find(|v| !v.is_finite()) {
            return Err((part, format!("`at` must be finite, {}", got(bad))));
        }
        // Normalised in f64: any finite non-zero vector is a direction, however short or long
        // (its length in f32 may underflow to zero or overflow to infinity).
        let (dx, dy) = spec.direction.unwrap_or((1.0, 0.0));
        let wide = glam::DVec2::new(f64::from(dx), f64::from(dy));
        if let Some(bad) = [dx, dy].into_iter().find(|v| !v.is_finite()) {
            return Err((part, format!("`direction` must be finite, {}", got(bad))));
        }
        if wide == glam::DVec2::ZERO {
            return Err((part, "`direction` must not be zero, got (0, 0)".into()));
        }
        let direction = (wide / wide.length()).as_vec2();
        let tolerance = BOUNDARY_TOLERANCE * cage.diagonal();
        let room = match cage.locate(at.as_dvec2(), tolerance) {
            Location::Inside => cage.closest_boundary_point(at.as_dvec2()).distance,
            Location::OnBoundary(_) => {
                return Err((
                    part,
                    format!(
                        "({}, {}) is on the rest cage's boundary: a socket needs room inside \
                         the cage for its frame",
                        at.x, at.y
                    ),
                ));
            }
            Location::Outside(closest) => {
                return Err((
                    part,
                    format!(
                        "({}, {}) is outside the rest cage by {:.3e}",
                        at.x, at.y, closest.distance
                    ),
                ));
            }
        };
        sockets.insert(
            name.clone(),
            Socket {
                at,
                direction,
                reach: (SOCKET_REACH * cage.diagonal()).min(0.5 * room) as f32,
            },
        );
    }
    let mut springs = BTreeMap::new();
    for (name, spec) in &file.springs {
        let part = format!("spring {}", quoted(name));
        if !groups.contains_key(name) {
            return Err((
                part,
                format!("moves group {}, which the file does not have", quoted(name)),
            ));
        }
        let (k, c) = (spec.stiffness, spec.damping);
        if !(k.is_finite() && k > 0.0 && k <= MAX_STIFFNESS) {
            return Err((
                part,
                format!(
                    "`stiffness` must be above 0 and at most {MAX_STIFFNESS:e}, {}",
                    got(k)
                ),
            ));
        }
        if !(c.is_finite() && (0.0..=MAX_DAMPING).contains(&c)) {
            return Err((
                part,
                format!("`damping` must be from 0 to {MAX_DAMPING:e}, {}", got(c)),
            ));
        }
        springs.insert(
            name.clone(),
            Spring {
                stiffness: k,
                damping: c,
            },
        );
    }
    Ok(Rigging {
        groups,
        sockets,
        springs,
    })
}
