//! The socket stage ([`CageSystems::Sockets`](crate::CageSystems::Sockets)): writes the
//! `Transform` of every [`CageSocket`] child of a rig from the frame points the deform stage
//! deformed, before Bevy propagates transforms, so what hangs on a socket is drawn there the
//! frame the pose is set. A socket is written only when its place changed (a still rig's sockets
//! are not marked changed), and a socket the file does not name is reported once.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::deform::Deformed;
use crate::messages::{ChildWarnings, WarningKind};
use crate::parts::{self, PartChild};
use crate::rig::CageRig;
use crate::schedule::{self, CageSystems};
use crate::solve::Bound;
use harmonic_cage_rig::{Rig, quoted};

/// The socket stage, in [`CageSystems::Sockets`].
pub struct CageSocketsPlugin;

impl Plugin for CageSocketsPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_type::<CageSocket>()
            .add_systems(PostUpdate, place_sockets.in_set(CageSystems::Sockets))
            .add_systems(
                PostUpdate,
                parts::route_to_parts::<CageSocket>
                    .in_set(CageSystems::Prepare)
                    .after(parts::spawn_parts),
            );
    }
}

/// A socket of the rig's file on a child entity of the rig: the plugin writes the entity's
/// `Transform` (relative to the rig) each frame the pose changes, from the deformation: the socket
/// point's deformed position, the rotation of the deformation's local frame there (at rest, the
/// socket's direction), and, if `scale` is set, its stretch along and across that direction. It
/// is written after [`CageSystems::Deform`](crate::CageSystems::Deform) and before Bevy's
/// transform propagation, so a sprite parented to it is drawn at the socket the same frame.
/// The `Transform`'s `z` is the game's.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct CageSocket {
    /// The socket's name in the file (`sockets: { "grip_r": ... }`).
    pub name: String,
    /// Whether the deformation's stretch is written into the `Transform`'s scale (off: the scale
    /// is the game's).
    pub scale: bool,
}

impl CageSocket {
    /// The socket `name`, its scale left to the game.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            scale: false,
        }
    }

    /// Writes the deformation's stretch into the scale too.
    pub fn with_scale(mut self) -> Self {
        self.scale = true;
        self
    }
}

impl PartChild for CageSocket {
    const WHAT: &'static str = "socket";

    fn name(&self) -> Option<&str> {
        Some(&self.name)
    }

    fn has(rig: &Rig, name: &str) -> bool {
        rig.rigging.sockets.contains_key(name)
    }

    fn unknown(name: &str) -> WarningKind {
        WarningKind::UnknownSocket {
            socket: name.to_string(),
        }
    }
}

fn place_sockets(
    rigs: Query<(&CageRig, &Bound, &Deformed)>,
    assets: Res<Assets<CageAsset>>,
    mut sockets: Query<(Entity, &CageSocket, &ChildOf, &mut Transform)>,
    mut warnings: ChildWarnings,
) {
    for (entity, socket, child_of, mut transform) in &mut sockets {
        let Ok((rig, bound, deformed)) = rigs.get(child_of.parent()) else {
            continue;
        };
        let bound = &bound.sockets;
        let Some(index) = bound.index(&socket.name) else {
            let file = assets
                .get(&rig.asset)
                .map_or("the cage file", |a| a.name.as_str());
            let message = format!(
                "{file}: socket {} (on entity {entity}) is not in the file (it has {})",
                quoted(&socket.name),
                if bound.names.is_empty() {
                    "no sockets".to_string()
                } else {
                    let names: Vec<String> = bound.names.iter().map(|n| quoted(n)).collect();
                    names.join(", ")
                }
            );
            let kind = WarningKind::UnknownSocket {
                socket: socket.name.clone(),
            };
            warnings.once(child_of.parent(), entity, kind, message);
            continue;
        };
        let Some(points) = deformed.socket_points.get(3 * index..3 * index + 3) else {
            continue; // no deformed pose yet (or this pose was refused)
        };
        let frame = bound.sockets[index].frame([points[0], points[1], points[2]]);
        let mut placed = *transform;
        placed.translation = frame.position.extend(transform.translation.z);
        placed.rotation = Quat::from_rotation_z(frame.rotation);
        if socket.scale {
            placed.scale = frame.scale.extend(transform.scale.z);
        }
        // Written only when it moved: a still socket is not marked changed.
        if placed != *transform {
            *transform = placed;
        }
    }
}
