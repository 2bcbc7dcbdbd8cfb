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
    /// While posed, a layered character's part carried through its parent's field: the
    /// problem's `VertexOutside` names a vertex of the part's *cage* that left the parent's
    /// posed cage (the parent's deformation is not defined there, so the part no longer moves
    /// as the parent does).
    Carried,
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

/// Something a rig's file, or what the game put on the rig, is wrong about that did not stop it
/// working: a mesh edge leaving the cage, a triangle wound against the others, a clip whose poses
/// tangle the cage, a baked weights file that was refused (the findings `harmonic-cage validate`
/// prints for the file, in its words, sent once per binding beside the typed [`CageProblem`] of
/// each mesh problem); a handle, IK chain or socket child naming what the file lacks, a clip
/// player asking for a clip it lacks (each said once). [`RigWarning::kind`] says which, for
/// game code to match on; [`RigWarning::message`] says it in words.
#[derive(Message, EntityEvent, Reflect, Debug, Clone, PartialEq)]
pub struct RigWarning {
    /// The rig entity.
    pub entity: Entity,
    /// What kind of thing is wrong, with the name at fault.
    pub kind: WarningKind,
    /// The file's name and the finding, as `validate` prints it
    /// (`hero.cage.ron: clip `walk` key 2 (t = 0.5): posed cage: ...`).
    pub message: String,
}

/// What a [`RigWarning`] is about.
#[derive(Reflect, Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum WarningKind {
    /// A finding about the file: `CageAsset::findings[index]` (typed, with indices).
    Finding {
        /// Its index in the asset's findings.
        index: usize,
    },
    /// Baked weights next to the file were refused (the rig solves instead):
    /// `CageAsset::baked_refused` says why.
    BakedRefused,
    /// A [`CageHandle`](crate::CageHandle) or [`CageIk`](crate::CageIk) child names a group the
    /// file does not have.
    UnknownGroup {
        /// The name it gives.
        group: String,
    },
    /// A [`CageSocket`](crate::CageSocket) child names a socket the file does not have.
    UnknownSocket {
        /// The name it gives.
        socket: String,
    },
    /// A [`CageIk`](crate::CageIk) chain on a layered character whose groups lie in different
    /// parts (a chain bends one part's cage; a limb of two parts is a chain in the child part,
    /// which its socket or field carries).
    ChainSpansParts {
        /// The chain's groups, root first.
        chain: Vec<String>,
    },
    /// A [`CageIk`](crate::CageIk) chain of a length other than two or three groups.
    ChainLength {
        /// Its length.
        groups: usize,
    },
    /// A handle or an IK chain's target is not at a finite place (not applied).
    NotFinite,
    /// A [`ClipPlayer`](crate::ClipPlayer) plays a clip the file does not have.
    UnknownClip {
        /// The name it gives.
        clip: String,
    },
    /// A [`ClipPlayer`](crate::ClipPlayer) on an asset made in code without an animation graph
    /// (`CageAsset::add_animation` gives it one).
    NoAnimationGraph,
}

/// A stage's warnings about what the game put on rigs (a handle naming a group the file lacks, a
/// socket it does not have), each said once per child and message: such a child is wrong every
/// frame, and a log line per frame would bury everything else.
#[derive(SystemParam)]
pub(crate) struct ChildWarnings<'w, 's> {
    told: Local<'s, HashSet<(Entity, String)>>,
    writer: MessageWriter<'w, RigWarning>,
}

impl ChildWarnings<'_, '_> {
    /// Logs `message` about `child` of `rig` and sends it as a [`RigWarning`] of `kind`, unless
    /// this stage said it before.
    pub(crate) fn once(&mut self, rig: Entity, child: Entity, kind: WarningKind, message: String) {
        if self.told.insert((child, message.clone())) {
            warn!("cage rig {rig}: {message}");
            self.writer.write(RigWarning {
                entity: rig,
                kind,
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
        .register_type::<RigWarning>()
        .register_type::<WarningKind>();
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
