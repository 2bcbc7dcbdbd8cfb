//! Editing the rest cage live: with "drag the rest cage" on (the panel's checkbox, or E), a drag
//! moves the vertex in the rest cage and in the pose alike, so the pose keeps its offsets from the
//! rest, and the character re-binds as the vertex moves.
//!
//! The edit goes into the editor's [`Document`](super::Document) (validated as the loader would:
//! a rest cage that crosses itself, or leaves the mesh outside it, is refused there, its words in
//! the panel; a whole drag is one undo step), and the document's rig into the cage asset, which
//! the plugin re-binds off the main thread; a new edit is handed over only once the last one is
//! bound (not every frame), so each re-bind runs to its end instead of being cancelled by the
//! next frame's. While the mouse is down the re-binds use
//! [`LIVE_CELLS`]; on release the rest cage is bound once more at the panel's resolution. The
//! mean value twin takes the same rest cage.

use bevy::prelude::*;
use bevy_harmonic_cage::prelude::*;

use super::{Edit, Editor, Twin, publish};
use crate::Player;

/// The resolution of the re-binds while a rest vertex is dragged: the graded mesh at 64 cells
/// re-binds the seed human cage in about 10 ms (`docs/benchmarks.md`, *Re-binding after a rest
/// vertex moved*), and its error near the corners is below the uniform grid's at 256 cells.
pub const LIVE_CELLS: u32 = 64;

/// The rest cage being edited, and whether it still has to reach the asset.
#[derive(Resource, Default, Debug)]
pub struct RestEdit {
    /// The edited rest cage (the rig's local space), once a drag has started.
    pub rest: Option<Vec<Vec2>>,
    /// Whether `rest` differs from the asset's.
    pub pending: bool,
    /// Whether a rest vertex is being dragged (the mouse is down in rest mode).
    pub dragging: bool,
    /// Whether the last hand-over was at [`LIVE_CELLS`] (so the release binds at full resolution).
    pub live: bool,
    /// Since the last hand-over: frames waited, and whether its solve was seen running. The next
    /// edit waits for that solve to end (or for a few frames, for one that never starts: baked,
    /// or refused at once).
    awaiting: Option<(u32, bool)>,
    /// Hand-overs so far.
    pub handed: usize,
}

impl RestEdit {
    /// Moves rest vertex `v` by `delta` (from the asset's rest cage on the first move).
    pub fn moved(&mut self, asset_rest: impl FnOnce() -> Vec<Vec2>, v: usize, delta: Vec2) {
        let rest = self.rest.get_or_insert_with(asset_rest);
        if let Some(p) = rest.get_mut(v) {
            *p += delta;
            self.pending = true;
        }
    }
}

/// Hands the edited rest cage to the player's asset (and the twin's) when the last one is bound:
/// at [`LIVE_CELLS`] while dragging, at the panel's resolution after.
pub fn apply_rest_edit(
    mut editor: ResMut<Editor>,
    mut edit: ResMut<RestEdit>,
    server: Res<AssetServer>,
    players: Query<(&CageRig, &RigStatus), With<Player>>,
    twins: Query<&CageRig, With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
) {
    let Ok((rig, status)) = players.single() else {
        return;
    };
    let solving = matches!(status, RigStatus::Solving { .. });
    if let Some((frames, seen)) = &mut edit.awaiting {
        *frames += 1;
        *seen |= solving;
        if (*seen && !solving) || (!*seen && *frames > 10) {
            edit.awaiting = None;
        } else {
            return;
        }
    }
    let released = !edit.dragging && edit.live;
    if !(edit.pending || released) {
        return;
    }
    let Some(rest) = edit.rest.clone() else {
        return;
    };
    let cells = edit.dragging.then_some(LIVE_CELLS);
    let editor = &mut *editor;
    let Some(document) = editor.document_for(&server, rig) else {
        edit.pending = false;
        return;
    };
    // The hand-overs of one drag are one undo step: the first makes it, the others amend it.
    let made = if edit.live {
        document.amend(&Edit::SetRest(rest))
    } else {
        document.apply(&Edit::SetRest(rest))
    };
    if let Err(e) = made {
        // Refused (a rest cage that crosses itself, say): not handed over; the drag can undo it.
        editor.message = format!("rest cage not bound: {e}");
        edit.pending = false;
        return;
    }
    let twins = twins.iter().map(|t| t.asset.clone());
    publish(document, cells, rig, twins, &mut assets);
    edit.pending = false;
    edit.live = edit.dragging;
    edit.awaiting = Some((0, false));
    edit.handed += 1;
    editor.message.clear();
}
