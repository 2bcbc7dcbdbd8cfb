//! The file's rigging (groups and sockets), drawn while the editor is open: each socket where the
//! deformation puts it, with its direction (the editor gives the player a `CageSocket` child per
//! socket of the file, and draws at the child's place), and the vertices of the group holding the
//! selected vertex (the panel's group list selects one).

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;

use super::Editor;
use crate::Player;

/// A `CageSocket` child of the player that the editor draws.
#[derive(Component)]
pub(super) struct SocketMarker;

const SOCKET_COLOUR: Color = Color::srgb(0.12, 0.35, 0.86);
const GROUP_COLOUR: Color = Color::srgb(0.16, 0.63, 0.24);

/// A marker for each of the file's sockets, under the player.
pub(super) fn spawn_markers(commands: &mut Commands, player: Entity, asset: &CageAsset) {
    for name in asset.rigging.sockets.keys() {
        commands.spawn((SocketMarker, CageSocket::new(name.clone()), ChildOf(player)));
    }
}

/// Draws the sockets (a ring and an arrow along the direction) and the selected group.
pub(super) fn draw_rigging(
    mut gizmos: Gizmos,
    editor: Res<Editor>,
    markers: Query<&GlobalTransform, With<SocketMarker>>,
    players: Query<(&CageRig, &CagePose, &GlobalTransform), With<Player>>,
    assets: Res<Assets<CageAsset>>,
) {
    for at in &markers {
        let (p, along) = (at.translation().truncate(), at.right().truncate());
        gizmos.circle_2d(p, 6.0, SOCKET_COLOUR);
        gizmos.arrow_2d(p, p + along * 28.0, SOCKET_COLOUR);
    }
    let Ok((rig, pose, transform)) = players.single() else {
        return;
    };
    let Some(asset) = assets.get(&rig.asset) else {
        return;
    };
    // The smallest group holding the selected vertex (a hand rather than its arm).
    let group = asset
        .rigging
        .groups
        .values()
        .filter(|vertices| vertices.contains(&editor.selected))
        .min_by_key(|vertices| vertices.len());
    for &v in group.into_iter().flatten() {
        if let Some(p) = pose.0.get(v) {
            let world = transform.transform_point(p.extend(0.0)).truncate();
            gizmos.circle_2d(world, 9.0, GROUP_COLOUR);
        }
    }
}
