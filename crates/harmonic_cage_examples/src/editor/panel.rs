//! The editor's egui window: the overlay checkboxes, the solver settings and a button that
//! re-solves in the background (with a progress bar), the solve's figures, the smallest weight
//! of the harmonic binding beside the mean value twin's, the keyframe fields, and undo, redo and
//! save. Only the UI lives here; it changes the [`Editor`] resource and its document, whose rig
//! it hands to the cage asset.

use bevy::prelude::*;
use bevy_egui::{EguiContexts, egui};
use bevy_harmonic_cage::RigProblems;
use bevy_harmonic_cage::SolverSpec;
use bevy_harmonic_cage::harmonic_cage_rig::Rigging;
use bevy_harmonic_cage::prelude::*;
use harmonic_cage::{Binding, HarmonicSolver, Method};

use super::keyframes::save_keyframe;
use super::{Edit, Editor, Twin, publish};
use crate::Player;

/// The file's groups (a click selects the group: its vertices the selection, which `,` and `.`
/// turn; the chosen group can be renamed or deleted), its sockets and its springs, by name.
/// Returns the group edit asked for, if any.
fn rigging_list(
    ui: &mut egui::Ui,
    editor: &mut Editor,
    rigging: &Rigging,
    pose: &[Vec2],
) -> Option<Edit> {
    if rigging.groups.is_empty() && rigging.sockets.is_empty() {
        return None;
    }
    ui.separator();
    ui.strong("Groups and sockets");
    ui.horizontal_wrapped(|ui| {
        for (name, vertices) in &rigging.groups {
            // The chosen group, or (none chosen) the groups holding the selected vertex.
            let chosen = match editor.group.as_deref() {
                Some(group) => group == name,
                None => vertices.contains(&editor.selected),
            };
            let text = format!("{name} {vertices:?}");
            if ui.selectable_label(chosen, text).clicked()
                && let Some(&first) = vertices.first()
                && vertices.iter().all(|&v| v < pose.len())
            {
                editor.selected = first;
                editor.selection = vertices.iter().copied().collect();
                editor.group = Some(name.clone());
                editor.group_name = name.clone();
            }
        }
    });
    let mut edit = None;
    if let Some(group) = editor
        .group
        .clone()
        .filter(|g| rigging.groups.contains_key(g))
    {
        ui.horizontal(|ui| {
            ui.label("group");
            ui.text_edit_singleline(&mut editor.group_name);
            if ui.button("Rename").clicked() && editor.group_name != group {
                edit = Some(Edit::RenameGroup {
                    from: group.clone(),
                    to: editor.group_name.clone(),
                });
            }
            if ui.button("Delete group").clicked() {
                edit = Some(Edit::DeleteGroup(group.clone()));
            }
        });
    }
    for (name, socket) in &rigging.sockets {
        ui.label(format!(
            "socket {name}: at ({:.1}, {:.1}), pointing ({:.2}, {:.2})",
            socket.at.x, socket.at.y, socket.direction.x, socket.direction.y
        ));
    }
    for (group, spring) in &rigging.springs {
        ui.label(format!(
            "spring on {group}: stiffness {}, damping {}",
            spring.stiffness, spring.damping
        ));
    }
    edit
}

/// The window, while the editor is open.
pub(super) fn panel(
    mut contexts: EguiContexts,
    mut editor: ResMut<Editor>,
    players: Query<
        (
            &CageRig,
            &CagePose,
            &RigStatus,
            Option<&RigBinding>,
            Option<&RigProblems>,
        ),
        With<Player>,
    >,
    twins: Query<(&CageRig, &RigStatus, Option<&RigBinding>), With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
    server: Res<AssetServer>,
) -> Result {
    let Ok((rig, pose, status, binding, problems)) = players.single() else {
        return Ok(());
    };
    let ctx = contexts.ctx_mut()?;
    let editor = &mut *editor;
    egui::Window::new("Rigging editor")
        .anchor(egui::Align2::RIGHT_TOP, [-8.0, 8.0])
        .default_width(300.0)
        .resizable(false)
        .show(ctx, |ui| {
            ui.label(format!(
                "Selected cage vertex: {} of {}",
                editor.selected,
                pose.0.len()
            ));
            if !editor.selection.is_empty() {
                ui.label(format!(
                    "Selection: {:?} and the selected vertex (Ctrl+G groups it, , and . turn \
                     it, Esc clears)",
                    editor.selection
                ));
            }
            ui.separator();
            ui.strong("Overlays");
            ui.checkbox(&mut editor.show_cage, "cage");
            ui.checkbox(
                &mut editor.show_labels,
                "grid labels (interior / boundary; the uniform grid solvers)",
            );
            ui.checkbox(
                &mut editor.show_heat,
                "weight of the selected vertex (heat map)",
            );
            ui.checkbox(&mut editor.show_wireframe, "mesh wireframe");
            ui.checkbox(&mut editor.show_problems, "containment problems");
            ui.checkbox(&mut editor.compare, "mean value twin beside (same pose)");
            ui.checkbox(
                &mut editor.edit_rest,
                "drag the rest cage (E): re-binds as you drag",
            );
            let count = problems.map_or(0, |p| p.bind.len() + p.pose.len());
            ui.label(if count == 0 {
                "Mesh inside its cage: no problems.".to_string()
            } else {
                format!("{count} containment problems (red)")
            });
            let group_edit = assets
                .get(&rig.asset)
                .and_then(|asset| rigging_list(ui, editor, &asset.rigging, &pose.0));
            if let Some(edit) = group_edit {
                let twins = twins.iter().map(|t| t.0.asset.clone());
                if let Some(done) = editor.edit_and_publish(&edit, &server, rig, twins, &mut assets)
                {
                    editor.message = match done {
                        Ok(()) => {
                            if let Edit::RenameGroup { to, .. } = &edit {
                                editor.group = Some(to.clone());
                            }
                            edit.describe()
                        }
                        Err(e) => e,
                    };
                }
            }
            ui.separator();
            ui.strong("Solver");
            egui::ComboBox::from_label("method")
                .selected_text(format!("{:?}", editor.method))
                .show_ui(ui, |ui| {
                    for m in [Method::Harmonic, Method::MeanValue, Method::Green] {
                        ui.selectable_value(&mut editor.method, m, format!("{m:?}"));
                    }
                });
            egui::ComboBox::from_label("harmonic solver")
                .selected_text(format!("{:?}", editor.harmonic_solver))
                .show_ui(ui, |ui| {
                    for s in [
                        HarmonicSolver::Auto,
                        HarmonicSolver::Cholesky,
                        HarmonicSolver::Multigrid,
                        HarmonicSolver::Graded,
                    ] {
                        ui.selectable_value(&mut editor.harmonic_solver, s, format!("{s:?}"));
                    }
                });
            ui.add(
                egui::Slider::new(&mut editor.cells, 16..=1024)
                    .logarithmic(true)
                    .text("cells on the longer side"),
            );
            egui::ComboBox::from_label("tolerance")
                .selected_text(format!("{:.0e}", editor.tolerance))
                .show_ui(ui, |ui| {
                    for t in [1e-6, 1e-8, 1e-10, 1e-12] {
                        ui.selectable_value(&mut editor.tolerance, t, format!("{t:.0e}"));
                    }
                });
            let twin_assets = || twins.iter().map(|(t, _, _)| t.asset.clone());
            if ui.button("Re-solve in the background").clicked() {
                let solver = SolverSpec {
                    method: editor.method,
                    cells: editor.cells,
                    tolerance: editor.tolerance,
                    harmonic_solver: editor.harmonic_solver,
                };
                let (message, document) = (&mut editor.message, &mut editor.document);
                if let Some(document) = document.as_mut() {
                    // Changing the asset bumps its version: the plugin re-solves off the main
                    // thread and the mesh keeps its last good shape meanwhile.
                    match document.apply(&Edit::SetSolver(solver)) {
                        Ok(()) => publish(document, None, rig, twin_assets(), &mut assets),
                        Err(e) => *message = format!("not changed: {e}"),
                    }
                }
            }
            match status {
                RigStatus::Solving { progress } => {
                    ui.add(
                        egui::ProgressBar::new(*progress)
                            .show_percentage()
                            .text("solving"),
                    );
                }
                RigStatus::Failed { error } => {
                    ui.colored_label(egui::Color32::RED, error.to_string());
                }
                RigStatus::Stale { error } => {
                    ui.colored_label(
                        egui::Color32::YELLOW,
                        format!("running on the last good version: {error}"),
                    );
                }
                _ => {}
            }
            if let Some(b) = binding {
                egui::Grid::new("figures").show(ui, |ui| {
                    ui.label("method");
                    ui.label(format!(
                        "{:?}{}",
                        b.method,
                        if b.baked { " (baked)" } else { "" }
                    ));
                    ui.end_row();
                    if b.interior > 0 {
                        let solver = match &b.solver {
                            Some(solver) => solver.to_string(),
                            None => String::new(),
                        };
                        ui.label("grid");
                        ui.label(format!("{} x {} cells, {solver}", b.cells.0, b.cells.1));
                        ui.end_row();
                        if let Some(why) = &b.fallback {
                            ui.label("fallback");
                            ui.label(format!("multigrid failed: {why}"))
                                .on_hover_text("HarmonicSolver::Auto solved directly instead");
                            ui.end_row();
                        }
                        ui.label("interior nodes");
                        ui.label(b.interior.to_string());
                        ui.end_row();
                        ui.label("solve");
                        ui.label(format!("{:.1} ms", b.solve_seconds * 1e3));
                        ui.end_row();
                        ui.label("residual");
                        ui.label(format!("{:.1e}", b.residual));
                        ui.end_row();
                    }
                    ui.label("bind (with look-up)");
                    ui.label(format!("{:.1} ms", b.bind_seconds * 1e3));
                    ui.end_row();
                });
            }
            if let Ok((_, _, Some(twin))) = twins.single()
                && let (Some(mvc), Some(harmonic)) =
                    (&twin.binding, binding.and_then(|b| b.binding.as_ref()))
            {
                let min = |b: &Binding| {
                    (0..b.mesh_vertices())
                        .flat_map(|v| (0..b.cage_vertices()).map(move |i| b.weight(v, i)))
                        .fold(f32::INFINITY, f32::min)
                };
                ui.label(format!(
                    "smallest weight: harmonic {:.3}, mean value {:.3}",
                    min(harmonic),
                    min(mvc)
                ));
            }
            ui.separator();
            ui.strong("Keyframes");
            ui.horizontal(|ui| {
                ui.label("clip");
                ui.text_edit_singleline(&mut editor.clip);
            });
            ui.add(egui::Slider::new(&mut editor.key_time, 0.0..=5.0).text("time (s)"));
            if ui.button("Save pose as keyframe to the file").clicked() {
                let (clip, time) = (editor.clip.clone(), editor.key_time);
                editor.message = match editor.document_for(&server, rig) {
                    Some(document) => match save_keyframe(document, &pose.0, &clip, time) {
                        Ok(path) => format!("saved `{clip}` at {time:.2} s to {path}"),
                        Err(e) => format!("not saved: {e}"),
                    },
                    None => std::mem::take(&mut editor.message),
                };
            }
            ui.separator();
            if let Some(document) = editor.document.as_mut() {
                let (undo, redo) = document.history();
                let (undo, redo) = (undo.map(str::to_owned), redo.map(str::to_owned));
                ui.horizontal(|ui| {
                    let undo_text = undo
                        .as_deref()
                        .map_or("Undo".into(), |w| format!("Undo {w}"));
                    if ui
                        .add_enabled(undo.is_some(), egui::Button::new(undo_text))
                        .clicked()
                        && document.undo()
                    {
                        publish(document, None, rig, twin_assets(), &mut assets);
                    }
                    if ui
                        .add_enabled(redo.is_some(), egui::Button::new("Redo"))
                        .clicked()
                        && document.redo()
                    {
                        publish(document, None, rig, twin_assets(), &mut assets);
                    }
                    if ui
                        .add_enabled(document.is_dirty(), egui::Button::new("Save"))
                        .clicked()
                    {
                        editor.message = match document.save() {
                            Ok(()) => format!("saved {}", document.path().display()),
                            Err(e) => format!("not saved: {e}"),
                        };
                    }
                });
                ui.label(format!(
                    "{}{}",
                    document.path().display(),
                    if document.is_dirty() {
                        " (unsaved changes)"
                    } else {
                        ""
                    }
                ));
            }
            if !editor.message.is_empty() {
                ui.label(&editor.message);
            }
        });
    Ok(())
}
