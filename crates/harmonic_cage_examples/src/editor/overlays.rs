//! What the editor draws over the rigs: the selected vertex's weight as a heat map (on the player
//! and its twin), the grid cells the solve labelled, and the debug plugin's drawing (cage,
//! wireframe, containment problems, selected vertex) switched with the editor's checkboxes. The
//! overlays are spawned when the editor first opens (in the parent); these systems run in
//! both modes, so closing the editor hides them.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use bevy_harmonic_cage::CageDebug;
use bevy_harmonic_cage::prelude::*;
use harmonic_cage::{Grid, Label, Labels};

use super::{Editor, Heat, LabelsOverlay, is_open};
use crate::{Mode, Player};

/// Heat colours: 0 dark blue, 1 yellow; negative weights magenta, so they stand out.
fn heat(w: f32) -> [f32; 4] {
    if w < -1e-4 {
        return [0.85, 0.0, 0.8, 0.85];
    }
    let t = w.clamp(0.0, 1.0).sqrt();
    [0.05 + 0.95 * t, 0.08 + 0.8 * t, 0.45 - 0.4 * t, 0.75]
}

/// Rewrites each heat overlay from its rig's posed mesh and the selected vertex's weights.
pub(super) fn update_heat(
    mode: Res<State<Mode>>,
    editor: Res<Editor>,
    rigs: Query<(&Mesh2d, &RigBinding)>,
    mut overlays: Query<(&ChildOf, &Mesh2d, &mut Visibility), (With<Heat>, Without<RigBinding>)>,
    mut meshes: ResMut<Assets<Mesh>>,
) {
    let show = is_open(&mode) && editor.show_heat;
    for (parent, overlay, mut visibility) in &mut overlays {
        let wanted = if show {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        };
        if *visibility != wanted {
            *visibility = wanted;
        }
        if !show {
            continue;
        }
        let Ok((mesh, binding)) = rigs.get(parent.parent()) else {
            continue;
        };
        let (Some(source), Some(binding)) = (meshes.get(&mesh.0).cloned(), binding.binding.clone())
        else {
            continue;
        };
        let n = binding.cage_vertices();
        let v = editor.selected.min(n - 1);
        let colours: Vec<[f32; 4]> = (0..binding.mesh_vertices())
            .map(|m| heat(binding.weight(m, v)))
            .collect();
        if colours.len() != source.count_vertices() {
            continue;
        }
        let mut copy = source;
        copy.remove_attribute(Mesh::ATTRIBUTE_UV_0);
        copy.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        meshes.insert(overlay.0.id(), copy).ok();
    }
}

/// The grid cells the solve used, on the rest cage: interior green, boundary orange. Rebuilt when
/// the binding changes.
pub(super) fn update_labels(
    mode: Res<State<Mode>>,
    editor: Res<Editor>,
    players: Query<(&CageRig, Ref<RigBinding>), With<Player>>,
    mut overlays: Query<(&Mesh2d, &mut Visibility), With<LabelsOverlay>>,
    assets: Res<Assets<CageAsset>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut built: Local<bool>,
) {
    let Ok((mesh, mut visibility)) = overlays.single_mut() else {
        return;
    };
    let show = is_open(&mode) && editor.show_labels;
    *visibility = if show {
        Visibility::Inherited
    } else {
        Visibility::Hidden
    };
    let Ok((rig, binding)) = players.single() else {
        return;
    };
    if !show || (*built && !binding.is_changed()) {
        return;
    }
    let Some(asset) = assets.get(&rig.asset) else {
        return;
    };
    let Ok(grid) = Grid::fit(
        &asset.cage,
        asset.settings.resolution,
        asset.settings.memory_budget,
    ) else {
        return;
    };
    let labels = Labels::new(&asset.cage, &grid);
    let (mut positions, mut colours, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..grid.cells_y as usize {
        for i in 0..grid.cells_x as usize {
            let colour = match labels.cell(i, j) {
                Label::Interior => [0.2, 0.75, 0.3, 0.35],
                Label::Boundary => [1.0, 0.55, 0.1, 0.7],
                Label::Exterior => continue,
            };
            let base = positions.len() as u32;
            for (di, dj) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                let p = grid.node_position(i + di, j + dj).as_vec2();
                // A hair inside the cell, so the grid lines show.
                let inset = (Vec2::new(di as f32, dj as f32) - 0.5) * -0.1 * grid.spacing as f32;
                positions.push([p.x + inset.x, p.y + inset.y, 0.0]);
                colours.push(colour);
            }
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
    }
    let overlay = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_POSITION,
        VertexAttributeValues::Float32x3(positions),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, colours)
    .with_inserted_indices(Indices::U32(indices));
    meshes.insert(mesh.0.id(), overlay).ok();
    *built = true;
}

/// The debug plugin's toggles follow the editor's.
pub(super) fn show_debug(
    mode: Res<State<Mode>>,
    editor: Res<Editor>,
    mut debug: Query<&mut CageDebug>,
) {
    let open = is_open(&mode);
    for mut d in &mut debug {
        let wanted = CageDebug {
            cage: open && editor.show_cage,
            wireframe: open && editor.show_wireframe,
            problems: open && editor.show_problems,
            selected: open.then_some(editor.selected),
        };
        if *d != wanted {
            *d = wanted;
        }
    }
}
