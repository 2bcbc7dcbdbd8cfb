//! What the plugin tells a game: a rig ready, a rig failed, containment problems and what a file
//! is wrong about, as Bevy messages naming the rig entity and the indices at fault. The lifecycle
//! messages ([`RigReady`], [`RigFailed`], [`RigWarning`]) are also entity events, triggered on the
//! rig the same frame, so a game can `.observe()` one rig instead of reading every rig's
//! messages. The problems are the core crate's own [`Problem`] values (reflected through its `bevy_reflect` feature), not a copy of them, so a
//! game matches the same variants the core's checks return.

use std::sync::Arc;

use bevy::ecs::system::SystemParam;
use bevy::platform::collections::HashSet;
use bevy::prelude::*;
use harmonic_cage::Problem;

use crate::error::CageRigError;

/// When a problem was found.
#[derive(Reflect, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProblemStage {
    /// When the mesh was bound to the rest cage.
    Bind,
    /// While posed.
    Pose,
}

/// A rig's mesh is not (or no longer) inside its cage.
#[derive(Message, Reflect, Debug, Clone, PartialEq)]
pub struct CageProblem {
    /// The rig entity.
    pub entity: Entity,
    /// At bind time or while posed.
    pub stage: ProblemStage,
    /// What, with indices.
    pub kind: Problem,
}

/// A rig has a new binding (its first, or one of a changed file): its mesh follows its
/// [`CagePose`](crate::CagePose) from now on. A message, and an entity event on the rig.
#[derive(Message, EntityEvent, Reflect, Debug, Clone, Copy, PartialEq)]
pub struct RigReady {
    /// The rig entity.
    pub entity: Entity,
}

/// A rig could not be bound (bad cage file, failed solve), or a pose it was given was not used.
/// The mesh keeps its last good shape.
#[derive(Message, EntityEvent, Reflect, Debug, Clone, PartialEq)]
pub struct RigFailed {
    /// The rig entity.
    pub entity: Entity,
    /// Why, naming the file and the index at fault where there is one. When the rig's status
    /// became [`RigStatus::Failed`](crate::RigStatus::Failed), the same value (one [`Arc`]).
    /// Reflected as an opaque value.
    pub error: Arc<CageRigError>,
}

/// Something a rig's file is wrong about that did not stop it binding: a mesh edge leaving the
/// cage, a triangle wound against the others, a clip whose poses tangle the cage, a baked weights
/// file that was refused. The findings are the ones `harmonic-cage validate` prints for the
/// file, in its words ([`harmonic_cage_rig::Finding`]); sent once per binding, beside the
/// typed [`CageProblem`] of each mesh problem.
#[derive(Message, EntityEvent, Reflect, Debug, Clone, PartialEq)]
pub struct RigWarning {
    /// The rig entity.
    pub entity: Entity,
    /// The file's name and the finding, as `validate` prints it
    /// (`hero.cage.ron: clip `walk` key 2 (t = 0.5): posed cage: ...`).
    pub message: String,
}

/// A stage's warnings about the part children of rigs (a handle naming a group the file lacks, a
/// socket it does not have), each said once per child and message: such a child is wrong every
/// frame, and a log line per frame would bury everything else.
#[derive(SystemParam)]
pub(crate) struct PartWarnings<'w, 's> {
    told: Local<'s, HashSet<(Entity, String)>>,
    writer: MessageWriter<'w, RigWarning>,
}

impl PartWarnings<'_, '_> {
    /// Logs `message` about `child` of `rig` and sends it as a [`RigWarning`], unless this stage
    /// said it before.
    pub(crate) fn once(&mut self, rig: Entity, child: Entity, message: String) {
        if self.told.insert((child, message.clone())) {
            warn!("cage rig {rig}: {message}");
            self.writer.write(RigWarning {
                entity: rig,
                message,
            });
        }
    }
}

/// Adds the plugin's messages, registered for reflection (the core's `Problem` with them).
pub(crate) fn register(app: &mut App) {
    app.add_message::<CageProblem>()
        .add_message::<RigReady>()
        .add_message::<RigFailed>()
        .add_message::<RigWarning>()
        .register_type::<CageProblem>()
        .register_type::<RigReady>()
        .register_type::<RigFailed>()
        .register_type::<RigWarning>();
}

/// This frame's lifecycle messages, triggered as entity events on their rigs: one place, after
/// every stage that writes them, so an observer sees exactly what a message reader sees.
pub(crate) fn trigger_rig_events(
    mut commands: Commands,
    mut ready: MessageReader<RigReady>,
    mut failed: MessageReader<RigFailed>,
    mut warned: MessageReader<RigWarning>,
) {
    for event in ready.read() {
        commands.trigger(*event);
    }
    for event in failed.read() {
        commands.trigger(event.clone());
    }
    for event in warned.read() {
        commands.trigger(event.clone());
    }
}
