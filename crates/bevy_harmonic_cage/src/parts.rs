//! Layered characters ([`CageSystems::Prepare`] and [`CageSystems::Validate`]): a file with
//! `parts` is a character, and a [`CageRig`] on it becomes the character's entity. The plugin
//! gives it one child entity per part ([`CagePart`]), each a rig of its own (the part's
//! sub-asset `FILE#Part/NAME`: its cage, mesh, texture, clips and rigging), so every stage
//! (constraints, solve, deform, sockets, checks) works on a part as on any rig. The character's
//! entity keeps the list ([`CageCharacter`]) and a [`RigStatus`] summing up its parts': `Ready`
//! (and a [`RigReady`]) once every part is bound.
//!
//! What ties the parts together happens elsewhere: the deform stage carries each part's pose by
//! its parent ([`PosedCage`](crate::PosedCage)), and the character's clips (`FILE#Clip/NAME`,
//! played by the character's `AnimationPlayer`) hold one curve per part, each part animated as
//! its own target ([`cage_pose_target_named`] of its name). A part's place in the draw order is
//! its `Transform`'s z: [`PART_Z_STEP`] times its rank among the character's parts sorted by
//! their [`DrawOrder`] (their place in the file, and what the clips key), back to front.
//!
//! Names are unique across a file's parts, so game code names a group or socket without its
//! part: a [`CageHandle`](crate::CageHandle), [`CageIk`](crate::CageIk) or
//! [`CageSocket`](crate::CageSocket) spawned on the character's entity is moved (by
//! [`route_to_parts`], in `Prepare`) to the part entity that has what it names. Its
//! `Transform` keeps its meaning: a part's entity sits at the character's origin (only its z
//! differs), so the character's space and each part's are one.

use bevy::animation::AnimatedBy;
use bevy::prelude::*;

use bevy::ecs::component::Mutable;
use harmonic_cage_rig::{Rig, quoted};

use crate::asset::CageAsset;
use crate::messages::{self, ChildWarnings, RigFailed, RigReady, WarningKind};
use crate::pose::{DrawOrder, cage_pose_target_named};
use crate::prepare::Prepared;
use crate::rig::{CageRig, RigStatus};
use crate::schedule::{self, CageSystems};

/// How far apart in z the parts of a character are drawn, back to front in the file's order: a
/// character of the most parts a file may have ([`Limits::max_parts`](crate::Limits), 256)
/// spans about a quarter of a unit above its entity's z.
pub const PART_Z_STEP: f32 = 1e-3;

/// The character stage: part entities for every rig on a layered file, and the character's
/// status.
pub struct CagePartsPlugin;

impl Plugin for CagePartsPlugin {
    fn build(&self, app: &mut App) {
        schedule::configure(app);
        app.register_type::<CageCharacter>()
            .register_type::<CagePart>()
            .add_systems(
                PostUpdate,
                (spawn_parts, sort_parts)
                    .chain()
                    .in_set(CageSystems::Prepare),
            )
            .add_systems(
                PostUpdate,
                character_status
                    .in_set(CageSystems::Validate)
                    .before(messages::trigger_rig_events),
            );
    }
}

/// On the entity of a character (a [`CageRig`] whose file has `parts`), inserted by the plugin:
/// its part entities, in the file's order. The entity itself has no mesh; its [`RigStatus`]
/// sums up its parts'.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct CageCharacter {
    /// The part entities: `parts[k]` is the file's part `k`.
    pub parts: Vec<Entity>,
    /// The part assets they were spawned for: a reload that adds, removes or renames a part
    /// spawns the parts afresh.
    #[reflect(ignore)]
    assets: Vec<AssetId<CageAsset>>,
}

/// On each part entity of a character, spawned by the plugin as a child of the character's
/// entity with its own [`CageRig`] (the part's sub-asset), a `Name`, its place in the draw
/// order as its z, and its own animation target played by the character's `AnimationPlayer`.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
pub struct CagePart {
    /// The character's entity.
    pub character: Entity,
    /// Which of the file's parts (its place in the file's `parts`).
    pub index: usize,
    /// The part's name.
    pub name: String,
}

/// Spawns the parts of every character whose file (or its list of parts) is new, despawning
/// the parts of the version before; a rig whose handle moved to a one-part file loses them.
pub(crate) fn spawn_parts(
    mut commands: Commands,
    roots: Query<(Entity, &CageRig, Option<&CageCharacter>)>,
    kids: Query<&Children>,
    assets: Res<Assets<CageAsset>>,
) {
    for (root, rig, character) in &roots {
        let parts = assets.get(&rig.asset).and_then(|a| a.parts.as_ref());
        let wanted = || {
            parts
                .into_iter()
                .flat_map(|p| p.assets.iter().map(Handle::id))
        };
        match (character, parts) {
            // Compared in place: this runs every frame for every rig.
            (Some(c), _) if c.assets.iter().copied().eq(wanted()) => continue,
            (None, None) => continue,
            _ => {}
        }
        if let Some(c) = character {
            for &part in &c.parts {
                // The game's children of a part (handles, chains, sockets the plugin moved
                // there, and what hangs on them) go back to the character, to be moved onto
                // the new parts: only the part entities the plugin made are despawned.
                for &child in kids.get(part).into_iter().flatten() {
                    commands.entity(child).insert(ChildOf(root));
                }
                commands.entity(part).try_despawn();
            }
        }
        let Some(parts) = parts else {
            commands.entity(root).remove::<CageCharacter>();
            continue;
        };
        let entities = parts
            .assets
            .iter()
            .zip(&parts.character.parts)
            .enumerate()
            .map(|(index, (handle, part))| {
                let name = part.name.clone();
                commands
                    .spawn((
                        CageRig::new(handle.clone()),
                        CagePart {
                            character: root,
                            index,
                            name: name.clone(),
                        },
                        cage_pose_target_named(&name),
                        DrawOrder(index as f32),
                        AnimatedBy(root),
                        Transform::from_xyz(0.0, 0.0, PART_Z_STEP * index as f32),
                        Name::new(name),
                        ChildOf(root),
                    ))
                    .id()
            })
            .collect();
        commands.entity(root).insert(CageCharacter {
            parts: entities,
            assets: wanted().collect(),
        });
    }
}

/// Sets each part's z from its place among its character's parts sorted by [`DrawOrder`] (ties
/// in the file's order), as `Character::draw_order` sorts them: written only where it moved.
fn sort_parts(
    characters: Query<&CageCharacter>,
    orders: Query<&DrawOrder>,
    mut transforms: Query<&mut Transform, With<CagePart>>,
    mut sorted: Local<Vec<(f32, usize)>>,
) {
    for character in &characters {
        sorted.clear();
        for (k, &part) in character.parts.iter().enumerate() {
            let order = orders.get(part).map_or(k as f32, |o| o.0);
            sorted.push((order, k));
        }
        harmonic_cage_rig::back_to_front(&mut sorted);
        for (rank, &(_, k)) in sorted.iter().enumerate() {
            if let Ok(mut transform) = transforms.get_mut(character.parts[k]) {
                let z = PART_Z_STEP * rank as f32;
                if transform.translation.z != z {
                    transform.translation.z = z;
                }
            }
        }
    }
}

/// A character's status from its parts': failed if one failed, solving while one is (progress
/// the parts' mean), stale if its file's newest version was refused or a part is, else ready.
/// Becoming bound sends [`RigReady`] for the character, failing a [`RigFailed`] with the part's
/// error.
fn character_status(
    mut roots: Query<(Entity, &CageCharacter, &Prepared, &mut RigStatus)>,
    parts: Query<&RigStatus, Without<CageCharacter>>,
    mut ready: MessageWriter<RigReady>,
    mut failed: MessageWriter<RigFailed>,
) {
    for (root, character, prepared, mut status) in &mut roots {
        // Read in place (no list a frame): every part's status is one query away.
        let statuses = || character.parts.iter().filter_map(|&e| parts.get(e).ok());
        let count = statuses().count();
        if count != character.parts.len() || count == 0 {
            continue; // spawned this frame
        }
        let next = if let Some(error) = statuses().find_map(|s| match s {
            RigStatus::Failed { error } => Some(error.clone()),
            _ => None,
        }) {
            RigStatus::Failed { error }
        } else if statuses().any(|s| !s.is_bound()) {
            let done: f32 = statuses()
                .map(|s| match s {
                    RigStatus::Solving { progress } => *progress,
                    s if s.is_bound() => 1.0,
                    _ => 0.0,
                })
                .sum();
            RigStatus::Solving {
                progress: done / count as f32,
            }
        } else if let Some(error) = prepared.refused.clone().or_else(|| {
            statuses().find_map(|s| match s {
                RigStatus::Stale { error } => Some(error.clone()),
                _ => None,
            })
        }) {
            RigStatus::Stale { error }
        } else {
            RigStatus::Ready
        };
        if *status == next {
            continue;
        }
        match &next {
            RigStatus::Failed { error } => {
                failed.write(RigFailed {
                    entity: root,
                    error: error.clone(),
                });
            }
            s if s.is_bound() && !status.is_bound() => {
                ready.write(RigReady { entity: root });
            }
            _ => {}
        }
        *status = next;
    }
}

/// A child of a rig that names what it acts on: moved from a character's entity to the part
/// that has the name.
pub(crate) trait PartChild: Component<Mutability = Mutable> {
    /// What the child is, for messages ("handle", "IK chain", "socket").
    const WHAT: &'static str;
    /// The name that picks the part (a group's, a socket's), if it names one.
    fn name(&self) -> Option<&str>;
    /// Whether `rig` has that name.
    fn has(rig: &Rig, name: &str) -> bool;
    /// The warning when no part has it.
    fn unknown(name: &str) -> WarningKind;
    /// Other names that must be in the same part (an IK chain's further groups), with the
    /// warning when they are not.
    fn with_it(&self) -> (&[String], Option<WarningKind>) {
        (&[], None)
    }
}

/// Moves every `C` child of a character's entity to the part that has what it names, or warns
/// once (on the character) that no part has it, naming the parts.
pub(crate) fn route_to_parts<C: PartChild>(
    mut commands: Commands,
    roots: Query<(Entity, &CageRig, &CageCharacter, &Children)>,
    children: Query<(Entity, &C)>,
    assets: Res<Assets<CageAsset>>,
    mut warnings: ChildWarnings,
) {
    for (root, rig, character, kids) in &roots {
        let Some(parts) = assets.get(&rig.asset).and_then(|a| a.parts.as_ref()) else {
            continue;
        };
        let (file, parts) = (&parts.character.name, &parts.character.parts);
        if parts.len() != character.parts.len() {
            continue; // being spawned afresh
        }
        for (entity, child) in children.iter_many(kids) {
            let Some(name) = child.name() else { continue };
            match parts.iter().position(|part| C::has(&part.rig, name)) {
                Some(k) => {
                    // Names that must come along and are in another part: say where each is.
                    let (others, kind) = child.with_it();
                    let strays: Vec<String> = others
                        .iter()
                        .filter(|other| !C::has(&parts[k].rig, other))
                        .map(|other| {
                            let at = parts.iter().find(|p| C::has(&p.rig, other));
                            match at {
                                Some(p) => format!("{} is in {}", quoted(other), quoted(&p.name)),
                                None => format!("{} is in no part", quoted(other)),
                            }
                        })
                        .collect();
                    if let (false, Some(kind)) = (strays.is_empty(), kind) {
                        let message = format!(
                            "{}: {} {} (on entity {entity}) spans parts: {} is in {}, {}; its                              names must all be in one part (a limb of two parts is a chain in                              the child part, which its parent carries)",
                            file,
                            C::WHAT,
                            quoted(name),
                            quoted(name),
                            quoted(&parts[k].name),
                            strays.join(", ")
                        );
                        warnings.once(root, entity, kind, message);
                    }
                    commands.entity(entity).insert(ChildOf(character.parts[k]));
                }
                None => {
                    let names: Vec<String> = parts.iter().map(|p| quoted(&p.name)).collect();
                    let message = format!(
                        "{}: {} {} (on entity {entity}) names what no part of the character \
                         has (its parts: {})",
                        file,
                        C::WHAT,
                        quoted(name),
                        names.join(", ")
                    );
                    warnings.once(root, entity, C::unknown(name), message);
                }
            }
        }
    }
}
