//! The rigging editor (Tab): drag or nudge cage vertices (of the pose, or of the rest cage with
//! a live re-bind), overlays (cage, grid labels, the selected
//! vertex's weight as a heat map, wireframe, containment problems), the solver panel with a
//! progress bar and the solve's figures, the same character bound with mean value coordinates side
//! by side, and saving the pose as a keyframe back into the cage file.
//!
//! Every change to the file goes through a [`Document`]: the cage file read from its own path,
//! the rig it validates into, and the undo and redo stacks. An edit the loader would refuse is
//! refused (its words in the panel), and what the game shows is the document's rig: the editor
//! hands it to the cage asset, which the plugin re-binds off the main thread. Ctrl+Z undoes,
//! Ctrl+Y (or Ctrl+Shift+Z) redoes, Ctrl+S saves back to the file's path.
//!
//! This module holds what the editor's parts share: the plugin, the [`Editor`] resource (with
//! its document), the marker components of the twin and the overlays, the Tab toggle and what
//! opening sets up. Each part is a child that reads these and uses no other part's items, except
//! the panel calling the keyframe writer:
//!
//! - `document`: the file being edited ([`Document`], [`Edit`]), with no Bevy state;
//! - `pose`: dragging and nudging vertices, the demo pose, the twin taking the player's pose;
//! - `rest`: a dragged rest cage as an edit of the document, so the character re-binds live;
//! - `overlays`: the heat map, the grid labels and the debug drawing's toggles;
//! - `panel`: the egui window (overlays, solver, figures, keyframes, undo, save);
//! - `keyframes`: saving a pose as a key of the file ([`write_keyframe`]).
//!
//! Whether the editor is open is the crate root's [`Mode`] (`Edit`), so the game can read it
//! without depending on the editor.

mod document;
mod groups;
mod keyframes;
mod overlays;
mod panel;
mod pose;
mod rest;
mod rigging;

use bevy::animation::AnimatedBy;
use bevy::asset::RenderAssetUsages;
use bevy::input::InputSystems;
use bevy::mesh::PrimitiveTopology;
use bevy::prelude::*;
use bevy::sprite_render::AlphaMode2d;
use bevy_harmonic_cage::prelude::*;
use bevy_harmonic_cage::{CageDebug, CageSystems};
use harmonic_cage::{HarmonicSolver, Method, Resolution};

use crate::{Mode, Player};

pub use document::{Document, DocumentError, Edit};
pub use groups::{KEY_TIME_STEP, TURN_STEP};
pub use keyframes::write_keyframe;
pub use rest::{LIVE_CELLS, RestEdit, apply_rest_edit};

/// Editor state: the selection, the overlays, the solver panel's fields. Whether it is open is
/// [`Mode::Edit`].
#[derive(Resource, Debug)]
pub struct Editor {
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
    /// Drags move the rest cage (and the pose with it), and the character re-binds live.
    pub edit_rest: bool,
    dragging: bool,
    method: Method,
    harmonic_solver: HarmonicSolver,
    cells: u32,
    tolerance: f64,
    pub clip: String,
    pub key_time: f32,
    message: String,
    /// The file being edited: opened for the player's cage file when first needed.
    pub document: Option<Document>,
    /// Vertices selected besides `selected` (A adds or removes the selected one, Escape
    /// clears): what Ctrl+G makes a group of and `,` `.` turn.
    pub selection: std::collections::BTreeSet<usize>,
    /// The group chosen in the panel's list (to rename or delete), and the name field's text.
    pub group: Option<String>,
    group_name: String,
    /// The folder the game's asset paths are under (where the document is read from and saved
    /// to): the workspace's `assets/` unless an app reads its assets elsewhere.
    pub asset_root: String,
}

impl Default for Editor {
    fn default() -> Self {
        Self {
            selected: 4,
            show_cage: true,
            show_labels: false,
            show_heat: true,
            show_wireframe: false,
            show_problems: true,
            compare: true,
            edit_rest: false,
            dragging: false,
            method: Method::Harmonic,
            harmonic_solver: HarmonicSolver::default(),
            cells: 128,
            tolerance: 1e-10,
            clip: "pose".into(),
            key_time: 0.0,
            message: String::new(),
            document: None,
            selection: Default::default(),
            group: None,
            group_name: String::new(),
            asset_root: crate::asset_root(),
        }
    }
}

/// The editor's systems and UI. `demo` opens it on a prepared pose (for screenshots).
pub struct EditorPlugin {
    pub demo: bool,
}

/// The mean value twin of the player, posed like it.
#[derive(Component)]
pub struct Twin;

/// A heat-map mesh drawn over a rig (its child).
#[derive(Component)]
struct Heat;

/// The grid-labels mesh under the player (its child), and the binding it was made for.
#[derive(Component)]
struct LabelsOverlay;

/// Whether the demo pose is still to be applied.
#[derive(Resource)]
struct DemoPose(bool);

impl Plugin for EditorPlugin {
    fn build(&self, app: &mut App) {
        let mut editor = Editor::default();
        if self.demo {
            editor.selected = 9;
            editor.show_labels = true;
            app.insert_state(Mode::Edit);
        } else {
            crate::add_mode(app);
        }
        let editing = in_state(Mode::Edit);
        app.insert_resource(editor)
            .insert_resource(DemoPose(self.demo))
            .init_resource::<RestEdit>()
            // Before the state transition, so Tab takes effect in the frame it is pressed.
            .add_systems(
                PreUpdate,
                (toggle, history.run_if(editing.clone())).after(InputSystems),
            )
            .add_systems(
                Update,
                (
                    follow_mode,
                    prepare.run_if(editing.clone()),
                    pose::demo_pose,
                    pose::edit_pose.run_if(editing.clone()),
                    apply_rest_edit.run_if(editing.clone()),
                    groups::edit_groups.run_if(editing.clone()),
                    pose::follow_player,
                )
                    .chain(),
            )
            .add_systems(
                PostUpdate,
                (
                    overlays::update_heat,
                    overlays::update_labels,
                    overlays::show_debug,
                )
                    .after(CageSystems::Deform),
            )
            .add_systems(
                PostUpdate,
                rigging::draw_rigging
                    .run_if(editing.clone())
                    .after(bevy::transform::TransformSystems::Propagate),
            )
            .add_systems(
                bevy_egui::EguiPrimaryContextPass,
                panel::panel.run_if(editing),
            );
    }
}

/// Whether the editor is open.
fn is_open(mode: &State<Mode>) -> bool {
    *mode.get() == Mode::Edit
}

/// Tab opens and closes the editor.
fn toggle(
    keys: Res<ButtonInput<KeyCode>>,
    mode: Res<State<Mode>>,
    mut next: ResMut<NextState<Mode>>,
) {
    if keys.just_pressed(KeyCode::Tab) {
        next.set(if is_open(&mode) {
            Mode::Play
        } else {
            Mode::Edit
        });
    }
}

impl Editor {
    /// The document of `rig`'s cage file, opened from its path under the asset folder the first
    /// time (`None`, with the reason in the panel's message, when the file cannot be read: an
    /// asset made in code has no path).
    pub fn document_for(&mut self, server: &AssetServer, rig: &CageRig) -> Option<&mut Document> {
        if self.document.is_none() {
            let path = server.get_path(&rig.asset)?;
            let file = std::path::Path::new(&self.asset_root).join(path.path());
            match Document::open(&file, Default::default()) {
                Ok(document) => self.document = Some(document),
                Err(e) => {
                    self.message = format!("cannot edit: {e}");
                    return None;
                }
            }
        }
        self.document.as_mut()
    }
}

impl Editor {
    /// Makes `edit` on the player's document (opened first if need be) and, when the loader
    /// accepts it, shows it in the game (`publish`): `None` when there is no document to edit,
    /// else whether the edit was made or why not (the words for the panel's message).
    pub(super) fn edit_and_publish(
        &mut self,
        edit: &Edit,
        server: &AssetServer,
        player: &CageRig,
        twins: impl IntoIterator<Item = Handle<CageAsset>>,
        assets: &mut Assets<CageAsset>,
    ) -> Option<Result<(), String>> {
        let document = self.document_for(server, player)?;
        Some(match document.apply(edit) {
            Ok(()) => {
                publish(document, None, player, twins, assets);
                Ok(())
            }
            Err(e) => Err(format!("not done: {e}")),
        })
    }
}

/// Hands the document's rig to the player's cage asset (and the twin's, bound with mean value
/// coordinates), so the character shows the file as edited; `cells` overrides the resolution
/// (the live re-binds of a drag). The assets' findings are the document's, except while live.
pub fn publish(
    document: &Document,
    cells: Option<u32>,
    player: &CageRig,
    twins: impl IntoIterator<Item = Handle<CageAsset>>,
    assets: &mut Assets<CageAsset>,
) {
    let mut rig = document.rig().clone();
    if let Some(cells) = cells {
        rig.settings.resolution = Resolution::CellsOnLongerSide(cells);
    }
    let findings = cells.is_none().then(|| rig.findings());
    let twins: Vec<_> = twins.into_iter().collect();
    for (handle, method) in std::iter::once((&player.asset, None))
        .chain(twins.iter().map(|t| (t, Some(Method::MeanValue))))
    {
        if let Some(mut asset) = assets.get_mut(handle) {
            asset.rig = rig.clone();
            if let Some(method) = method {
                asset.rig.settings.method = method;
            }
            if let Some(findings) = &findings {
                asset.findings = findings.clone();
            }
            asset.baked = None;
        }
    }
}

/// Ctrl+Z undoes the document's last edit, Ctrl+Y or Ctrl+Shift+Z redoes, Ctrl+S saves it to its
/// file, Insert and Delete insert a vertex after the selected one or delete it; what the game
/// shows follows.
fn history(
    keys: Res<ButtonInput<KeyCode>>,
    server: Res<AssetServer>,
    mut editor: ResMut<Editor>,
    players: Query<&CageRig, With<Player>>,
    twins: Query<&CageRig, With<Twin>>,
    mut assets: ResMut<Assets<CageAsset>>,
) {
    let control = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    // Insert: a vertex in the middle of the selected vertex's edge to the next; Delete: the
    // selected vertex. Every group and key follows (the rig crate's `CageFields`).
    let cage_edit = if keys.just_pressed(KeyCode::Insert) {
        Some(Edit::InsertVertex {
            edge: editor.selected,
            t: 0.5,
        })
    } else if keys.just_pressed(KeyCode::Delete) {
        Some(Edit::DeleteVertex(editor.selected))
    } else {
        None
    };
    if let Some(edit) = cage_edit {
        let Ok(player) = players.single() else {
            return;
        };
        let twins = twins.iter().map(|t| t.asset.clone());
        let Some(done) = editor.edit_and_publish(&edit, &server, player, twins, &mut assets) else {
            return;
        };
        editor.message = match done {
            Ok(()) => {
                let n = editor.document.as_ref().map_or(0, |d| d.file().cage.len());
                if let Edit::InsertVertex { edge, .. } = edit {
                    editor.selected = edge + 1;
                }
                editor.selected = editor.selected.min(n.saturating_sub(1));
                format!("{} ({n} vertices)", edit.describe())
            }
            Err(e) => e,
        };
        return;
    }
    let (undo, redo, save) = (
        control && !shift && keys.just_pressed(KeyCode::KeyZ),
        control
            && (keys.just_pressed(KeyCode::KeyY) || (shift && keys.just_pressed(KeyCode::KeyZ))),
        control && keys.just_pressed(KeyCode::KeyS),
    );
    if !(undo || redo || save) {
        return;
    }
    let Ok(player) = players.single() else {
        return;
    };
    let editor = &mut *editor;
    let Some(document) = editor.document.as_mut() else {
        return;
    };
    if save {
        editor.message = match document.save() {
            Ok(()) => format!("saved {}", document.path().display()),
            Err(e) => format!("not saved: {e}"),
        };
        return;
    }
    let (what, done) = if undo {
        (document.history().0.map(str::to_owned), document.undo())
    } else {
        (document.history().1.map(str::to_owned), document.redo())
    };
    if done {
        let twins = twins.iter().map(|t| t.asset.clone());
        publish(document, None, player, twins, &mut assets);
        editor.message = format!(
            "{} {}",
            if undo { "undid" } else { "redid" },
            what.unwrap_or_default()
        );
    }
}

/// Opening detaches the player from its animation (the editor owns the pose: Bevy's animation
/// would write the clip's pose over it every frame, paused or not) and holds its springs still,
/// closing gives both back; the twin shows while the editor is open and comparing.
fn follow_mode(
    mut commands: Commands,
    mode: Res<State<Mode>>,
    editor: Res<Editor>,
    players: Query<(Entity, Has<AnimatedBy>), With<Player>>,
    mut twins: Query<&mut Visibility, With<Twin>>,
) {
    let open = is_open(&mode);
    let Ok((player, animated)) = players.single() else {
        return;
    };
    // The springs hold still too, so that an edited pose (and a keyframe made of it) is the
    // pose as set; they start again at rest on the pose when the editor closes.
    if open && animated {
        commands
            .entity(player)
            .remove::<AnimatedBy>()
            .insert(SpringsOff);
    } else if !open && !animated {
        commands
            .entity(player)
            .insert(AnimatedBy(player))
            .remove::<SpringsOff>();
    }
    for mut visibility in &mut twins {
        *visibility = if open && editor.compare {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        };
    }
}

/// On first opening (once the cage file has loaded): the solver panel's fields from the file, the
/// twin, the overlays and the debug drawing.
fn prepare(
    mut commands: Commands,
    mut editor: ResMut<Editor>,
    server: Res<AssetServer>,
    players: Query<(Entity, &CageRig, Option<&CageDebug>), With<Player>>,
    mut assets: ResMut<Assets<CageAsset>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<ColorMaterial>>,
) {
    let Ok((player, rig, debug)) = players.single() else {
        return;
    };
    if debug.is_some() {
        return;
    }
    let Some(asset) = assets.get(&rig.asset).cloned() else {
        return;
    };
    editor.document_for(&server, rig);
    editor.method = asset.settings.method;
    editor.harmonic_solver = asset.settings.solver;
    editor.tolerance = asset.settings.tolerance;
    if let Resolution::CellsOnLongerSide(cells) = asset.settings.resolution {
        editor.cells = cells;
    }
    commands.entity(player).insert(CageDebug::default());
    rigging::spawn_markers(&mut commands, player, &asset);
    // The twin: the same file bound with mean value coordinates.
    let mut mvc = asset.clone();
    mvc.rig.settings.method = Method::MeanValue;
    mvc.baked = None;
    let material = materials.add(ColorMaterial {
        texture: asset.texture.clone(),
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
