//! The rigging editor (Tab): drag or nudge cage vertices, overlays (cage, grid labels, the selected
//! vertex's weight as a heat map, wireframe, containment problems), the solver panel with a
//! progress bar and the solve's figures, the same character bound with mean value coordinates side
//! by side, and saving the pose as a keyframe back into the cage file.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology, VertexAttributeValues};
use bevy::prelude::*;
use bevy::sprite_render::AlphaMode2d;
use bevy_egui::input::EguiWantsInput;
use bevy_egui::{EguiContexts, egui};
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageDebug, CageFile, CageSystems, ClipSpec, KeySpec, RigProblems};
use harmonic_cage::{Binding, Grid, GridSolver, Label, Labels, Method, Resolution};

use crate::game::{CHARACTER, Player};

/// Editor state: whether it is open, the selection, the overlays, the solver panel's fields.
#[derive(Resource, Debug)]
pub struct Editor {
    /// Open (Tab toggles).
    pub open: bool,
    /// Selected cage vertex.
    pub selected: usize,
    /// Overlays.
    pub show_cage: bool,
    pub show_labels: bool,
    pub show_heat: bool,
    pub show_wireframe: bool,
    pub show_problems: bool,
    /// Show the mean value twin beside the character.
    pub compare: bool,
    dragging: bool,
    method: Method,
    grid_solver: GridSolver,
    cells: u32,
    tolerance: f64,
    clip: String,
    key_time: f32,
    message: String,
}

impl Default for Editor {
    fn default() -> Self {
        Self {
            open: false,
            selected: 4,
            show_cage: true,
            show_labels: false,
            show_heat: true,
            show_wireframe: false,
            show_problems: true,
            compare: true,
            dragging: false,
            method: Method::Harmonic,
            grid_solver: GridSolver::Auto,
            cells: 128,
            tolerance: 1e-10,
            clip: "pose".into(),
            key_time: 0.0,
            message: String::new(),
        }
    }
}

/// The editor's systems and UI. `demo` opens it on a prepared pose (for screenshots).
pub struct EditorPlugin {
    pub demo: bool,
}

/// The mean value twin of the player, posed like it.
#[derive(Component)]
struct Twin;

/// A heat-map mesh drawn over a rig (its child).
#[derive(Component)]
struct Heat;

/// The grid-labels mesh under the player (its child), and the binding it was made for.
#[derive(Component)]
struct LabelsOverlay;

impl Plugin for EditorPlugin {
    fn build(&self, app: &mut App) {
        let mut editor = Editor::default();
        if self.demo {
            editor.open = true;
            editor.selected = 9;
            editor.show_labels = true;
        }
        app.insert_resource(editor)
            .insert_resource(DemoPose(self.demo))
            .add_systems(
                Update,
                (toggle, demo_pose, edit_pose, follow_player).chain(),
            )
            .add_systems(
                PostUpdate,
                (update_heat, update_labels, show_debug).after(CageSystems::Deform),
            )
            .add_systems(bevy_egui::EguiPrimaryContextPass, panel);
    }
}

#[derive(Resource)]
struct DemoPose(bool);

/// Tab opens and closes; opening pauses the player's clip (the editor owns the pose) and makes the
/// twin, the overlays and the debug drawing on first use.
fn toggle(
    mut commands: Commands,
    keys: Res<ButtonInput<KeyCode>>,
    mut editor: ResMut<Editor>,
    mut players: Query<(Entity, &CageRig, &mut ClipPlayer, Option<&CageDebug>), With<Player>>,
    mut twins: Query<&mut Visibility, With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
    server: Res<AssetServer>,
) {
    if keys.just_pressed(KeyCode::Tab) {
        editor.open = !editor.open;
    }
    let Ok((player, rig, mut clip, debug)) = players.single_mut() else {
        return;
    };
    if clip.playing == editor.open {
        clip.playing = !editor.open;
    }
    for mut visibility in &mut twins {
        *visibility = if editor.open && editor.compare {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        };
    }
    if !editor.open || debug.is_some() {
        return;
    }
    let Some(asset) = assets.get(&rig.asset).cloned() else {
        return;
    };
    editor.method = asset.settings.method;
    editor.grid_solver = asset.settings.solver;
    editor.tolerance = asset.settings.tolerance;
    if let Resolution::CellsOnLongerSide(cells) = asset.settings.resolution {
        editor.cells = cells;
    }
    commands.entity(player).insert(CageDebug::default());
    // The twin: the same file bound with mean value coordinates.
    let mut mvc = asset.clone();
    mvc.rig.settings.method = Method::MeanValue;
    mvc.baked = None;
    let material = materials.add(ColorMaterial {
        texture: asset.texture.clone().map(|path| server.load(path)),
        ..default()
    });
    let heat_material = materials.add(ColorMaterial {
        alpha_mode: AlphaMode2d::Blend,
        ..default()
    });
    let twin = commands
        .spawn((
            Twin,
            CageRig::new(assets.add(mvc)),
            MeshMaterial2d(material),
            CageDebug::default(),
            Transform::default(),
            Visibility::Inherited,
        ))
        .id();
    for owner in [player, twin] {
        commands.spawn((
            Heat,
            ChildOf(owner),
            Mesh2d(meshes.add(Mesh::new(
                PrimitiveTopology::TriangleList,
                RenderAssetUsages::default(),
            ))),
            MeshMaterial2d(heat_material.clone()),
            Transform::from_xyz(0.0, 0.0, 0.1),
        ));
    }
    commands.spawn((
        LabelsOverlay,
        ChildOf(player),
        Mesh2d(meshes.add(Mesh::new(
            PrimitiveTopology::TriangleList,
            RenderAssetUsages::default(),
        ))),
        MeshMaterial2d(heat_material),
        Transform::from_xyz(0.0, 0.0, -0.2),
    ));
}

/// The screenshot's prepared pose: the left leg kicked out to the side.
fn demo_pose(
    mut demo: ResMut<DemoPose>,
    mut players: Query<(&mut CagePose, &RigStatus), With<Player>>,
) {
    if !demo.0 {
        return;
    }
    let Ok((mut pose, status)) = players.single_mut() else {
        return;
    };
    if *status != RigStatus::Ready || pose.0.len() != 22 {
        return;
    }
    let hip = Vec2::new(-14.0, -14.0);
    for v in [8, 9, 10] {
        pose.0[v] = hip + Vec2::from_angle(-0.55).rotate(pose.0[v] - hip);
    }
    demo.0 = false;
}

/// Mouse drag and keyboard nudges of the selected vertex; R resets the pose.
fn edit_pose(
    mut editor: ResMut<Editor>,
    keys: Res<ButtonInput<KeyCode>>,
    mouse: Res<ButtonInput<MouseButton>>,
    egui_input: Res<EguiWantsInput>,
    windows: Query<&Window>,
    cameras: Query<(&Camera, &GlobalTransform)>,
    mut players: Query<(&CageRig, &mut CagePose, &GlobalTransform), With<Player>>,
    assets: Res<Assets<CageAsset>>,
) {
    if !editor.open {
        return;
    }
    let Ok((rig, mut pose, transform)) = players.single_mut() else {
        return;
    };
    let n = pose.0.len();
    if n == 0 {
        return;
    }
    let to_world = |p: Vec2| transform.transform_point(p.extend(0.0)).truncate();
    let to_local = |p: Vec2| {
        transform
            .affine()
            .inverse()
            .transform_point3(p.extend(0.0))
            .truncate()
    };
    if !egui_input.wants_any_keyboard_input() {
        if keys.just_pressed(KeyCode::BracketRight) {
            editor.selected = (editor.selected + 1) % n;
        }
        if keys.just_pressed(KeyCode::BracketLeft) {
            editor.selected = (editor.selected + n - 1) % n;
        }
        let step = if keys.pressed(KeyCode::ShiftLeft) {
            5.0
        } else {
            1.0
        };
        let mut nudge = Vec2::ZERO;
        for (key, d) in [
            (KeyCode::ArrowLeft, Vec2::NEG_X),
            (KeyCode::ArrowRight, Vec2::X),
            (KeyCode::ArrowUp, Vec2::Y),
            (KeyCode::ArrowDown, Vec2::NEG_Y),
        ] {
            if keys.just_pressed(key) {
                nudge += d * step;
            }
        }
        let selected = editor.selected.min(n - 1);
        if nudge != Vec2::ZERO {
            // Nudges are in screen directions, whichever way the character faces.
            let target = to_world(pose.0[selected]) + nudge;
            pose.0[selected] = to_local(target);
        }
        if keys.just_pressed(KeyCode::KeyR)
            && let Some(asset) = assets.get(&rig.asset)
        {
            pose.0 = asset.rest_pose();
        }
    }
    let (Ok(window), Ok((camera, camera_transform))) = (windows.single(), cameras.single()) else {
        return;
    };
    let Some(cursor) = window
        .cursor_position()
        .and_then(|c| camera.viewport_to_world_2d(camera_transform, c).ok())
    else {
        return;
    };
    if mouse.just_pressed(MouseButton::Left) && !egui_input.wants_any_pointer_input() {
        let nearest = (0..n)
            .map(|v| (v, to_world(pose.0[v]).distance(cursor)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((v, d)) = nearest
            && d < 14.0
        {
            editor.selected = v;
            editor.dragging = true;
        }
    }
    if !mouse.pressed(MouseButton::Left) {
        editor.dragging = false;
    }
    if editor.dragging {
        let v = editor.selected.min(n - 1);
        pose.0[v] = to_local(cursor);
    }
}

/// The twin stands beside the player and takes its pose.
fn follow_player(
    players: Query<(&CagePose, &Transform), (With<Player>, Without<Twin>)>,
    mut twins: Query<(&mut CagePose, &mut Transform), With<Twin>>,
) {
    let Ok((pose, transform)) = players.single() else {
        return;
    };
    for (mut twin_pose, mut twin_transform) in &mut twins {
        if twin_pose.0 != pose.0 {
            twin_pose.0.clone_from(&pose.0);
        }
        let at = transform.translation + Vec3::new(270.0, 0.0, 0.0);
        if twin_transform.translation != at || twin_transform.scale != transform.scale {
            twin_transform.translation = at;
            twin_transform.scale = transform.scale;
        }
    }
}

/// Heat colours: 0 dark blue, 1 yellow; negative weights magenta, so they stand out.
fn heat(w: f32) -> [f32; 4] {
    if w < -1e-4 {
        return [0.85, 0.0, 0.8, 0.85];
    }
    let t = w.clamp(0.0, 1.0).sqrt();
    [0.05 + 0.95 * t, 0.08 + 0.8 * t, 0.45 - 0.4 * t, 0.75]
}

/// Rewrites each heat overlay from its rig's posed mesh and the selected vertex's weights.
fn update_heat(
    editor: Res<Editor>,
    rigs: Query<(&Mesh2d, &RigBinding)>,
    mut overlays: Query<(&ChildOf, &Mesh2d, &mut Visibility), (With<Heat>, Without<RigBinding>)>,
    mut meshes: ResMut<Assets<Mesh>>,
) {
    for (parent, overlay, mut visibility) in &mut overlays {
        let show = editor.open && editor.show_heat;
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
fn update_labels(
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
    let show = editor.open && editor.show_labels;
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
fn show_debug(editor: Res<Editor>, mut debug: Query<&mut CageDebug>) {
    for mut d in &mut debug {
        let wanted = CageDebug {
            cage: editor.open && editor.show_cage,
            wireframe: editor.open && editor.show_wireframe,
            problems: editor.open && editor.show_problems,
            selected: editor.open.then_some(editor.selected),
        };
        if *d != wanted {
            *d = wanted;
        }
    }
}

fn panel(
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
    twins: Query<(&RigStatus, Option<&RigBinding>), With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
) -> Result {
    if !editor.open {
        return Ok(());
    }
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
            ui.separator();
            ui.strong("Overlays");
            ui.checkbox(&mut editor.show_cage, "cage");
            ui.checkbox(&mut editor.show_labels, "grid labels (interior / boundary)");
            ui.checkbox(
                &mut editor.show_heat,
                "weight of the selected vertex (heat map)",
            );
            ui.checkbox(&mut editor.show_wireframe, "mesh wireframe");
            ui.checkbox(&mut editor.show_problems, "containment problems");
            ui.checkbox(&mut editor.compare, "mean value twin beside (same pose)");
            let count = problems.map_or(0, |p| p.bind.len() + p.pose.len());
            ui.label(if count == 0 {
                "Mesh inside its cage: no problems.".to_string()
            } else {
                format!("{count} containment problems (red)")
            });
            ui.separator();
            ui.strong("Solver");
            egui::ComboBox::from_label("method")
                .selected_text(format!("{:?}", editor.method))
                .show_ui(ui, |ui| {
                    for m in [Method::Harmonic, Method::MeanValue, Method::Green] {
                        ui.selectable_value(&mut editor.method, m, format!("{m:?}"));
                    }
                });
            egui::ComboBox::from_label("grid solver")
                .selected_text(format!("{:?}", editor.grid_solver))
                .show_ui(ui, |ui| {
                    for s in [
                        GridSolver::Auto,
                        GridSolver::Cholesky,
                        GridSolver::Multigrid,
                    ] {
                        ui.selectable_value(&mut editor.grid_solver, s, format!("{s:?}"));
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
            if ui.button("Re-solve in the background").clicked()
                && let Some(mut asset) = assets.get_mut(&rig.asset)
            {
                // Changing the asset bumps its version: the plugin re-solves off the main thread and
                // the mesh keeps its last good shape meanwhile.
                asset.rig.settings.method = editor.method;
                asset.rig.settings.solver = editor.grid_solver;
                asset.rig.settings.resolution = Resolution::CellsOnLongerSide(editor.cells);
                asset.rig.settings.tolerance = editor.tolerance;
                asset.rig.file.solver.method = editor.method;
                asset.rig.file.solver.grid_solver = editor.grid_solver;
                asset.rig.file.solver.cells = editor.cells;
                asset.rig.file.solver.tolerance = editor.tolerance;
                asset.baked = None;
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
                    ui.colored_label(egui::Color32::RED, error);
                }
                _ => {}
            }
            if let Some(b) = binding {
                egui::Grid::new("figures").show(ui, |ui| {
                    ui.label("method");
                    ui.label(format!(
                        "{}{}",
                        b.method,
                        if b.baked { " (baked)" } else { "" }
                    ));
                    ui.end_row();
                    if b.interior > 0 {
                        ui.label("grid");
                        ui.label(format!("{} x {} cells, {}", b.cells.0, b.cells.1, b.solver));
                        ui.end_row();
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
            if let Ok((_, Some(twin))) = twins.single()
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
                editor.message =
                    match save_keyframe(&mut assets, rig, &pose.0, &editor.clip, editor.key_time) {
                        Ok(path) => format!(
                            "saved `{}` at {:.2} s to {path}",
                            editor.clip, editor.key_time
                        ),
                        Err(e) => format!("not saved: {e}"),
                    };
            }
            if !editor.message.is_empty() {
                ui.label(&editor.message);
            }
        });
    Ok(())
}

/// Adds (or replaces) the key at `time` of `clip` with `pose` and writes the file back.
fn save_keyframe(
    assets: &mut Assets<CageAsset>,
    rig: &CageRig,
    pose: &[Vec2],
    clip: &str,
    time: f32,
) -> std::result::Result<String, String> {
    let asset = assets
        .get(&rig.asset)
        .ok_or("the cage file is not loaded")?;
    let path = std::path::Path::new(&crate::asset_root()).join(CHARACTER);
    write_keyframe(&asset.rig.file, pose, clip, time, &path)?;
    Ok(path.display().to_string())
}

/// `file` with the key at `time` of `clip` set to `pose` (added, or replacing a key at that time;
/// keys stay sorted), written to `path`. The text is parsed back before the file is replaced, so
/// a failure leaves the file on disk as it was.
pub fn write_keyframe(
    file: &CageFile,
    pose: &[Vec2],
    clip: &str,
    time: f32,
    path: &std::path::Path,
) -> std::result::Result<(), String> {
    if clip.trim().is_empty() {
        return Err("give the clip a name".into());
    }
    if pose.len() != file.cage.len() || !time.is_finite() || time < 0.0 {
        return Err(format!(
            "a key needs {} vertices and a time of at least 0 (got {} and {time})",
            file.cage.len(),
            pose.len()
        ));
    }
    let mut file = file.clone();
    let keys = &mut file
        .clips
        .entry(clip.to_string())
        .or_insert_with(|| ClipSpec {
            looping: false,
            keys: Vec::new(),
        })
        .keys;
    keys.retain(|k| (k.time - time).abs() > 1e-4);
    let at = keys.partition_point(|k| k.time < time);
    let rounded = |x: f32| (x * 100.0).round() / 100.0;
    keys.insert(
        at,
        KeySpec {
            time,
            pose: pose.iter().map(|p| (rounded(p.x), rounded(p.y))).collect(),
        },
    );
    let text = format!(
        "// Saved by the rigging editor (examples/character.rs).\n{}\n",
        file.to_ron()
    );
    let name = path.display().to_string();
    bevy_harmonic_cage::harmonic_cage_rig::parse(&name, &text).map_err(|e| e.to_string())?;
    std::fs::write(path, text).map_err(|e| format!("{name}: {e}"))
}
