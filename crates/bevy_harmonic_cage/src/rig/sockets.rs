//! The socket stage ([`CageSystems::Sockets`](super::CageSystems::Sockets)): writes the
//! `Transform` of every [`CageSocket`] child of a rig from the frame points the deform stage
//! deformed, before Bevy propagates transforms, so what hangs on a socket is drawn there the
//! frame the pose is set. A socket is written only when its place changed (a still rig's sockets
//! are not marked changed), and a socket the file does not name is reported once.

use bevy::prelude::*;

use crate::asset::CageAsset;
use crate::components::{CageRig, RigState};
use crate::messages::PartWarnings;
use crate::parts::CageSocket;

pub(super) fn place_sockets(
    rigs: Query<(&CageRig, &RigState)>,
    assets: Res<Assets<CageAsset>>,
    mut sockets: Query<(Entity, &CageSocket, &ChildOf, &mut Transform)>,
    mut warnings: PartWarnings,
) {
    for (entity, socket, child_of, mut transform) in &mut sockets {
        let Ok((rig, state)) = rigs.get(child_of.parent()) else {
            continue;
        };
        let Some(bound) = &state.sockets else {
            continue;
        };
        let Some(index) = bound.index(&socket.name) else {
            let file = assets
                .get(&rig.asset)
                .map_or("the cage file", |a| a.name.as_str());
            let message = format!(
                "{file}: socket `{}` (on entity {entity}) is not in the file (it has {})",
                socket.name,
                if bound.names.is_empty() {
                    "no sockets".to_string()
                } else {
                    bound.names.join(", ")
                }
            );
            warnings.once(child_of.parent(), entity, message);
            continue;
        };
        let Some(points) = state.socket_points.get(3 * index..3 * index + 3) else {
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
