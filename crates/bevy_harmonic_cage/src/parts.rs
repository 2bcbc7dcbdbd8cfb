//! The components that put the file's named parts to work, each on a child entity of the rig:
//! [`CageSocket`] (the plugin places it where the deformation puts a socket), [`CageHandle`] (it
//! places a group) and [`CageIk`] (a chain of groups reaching for it); and [`SpringsOff`], on the
//! rig itself, which holds its file's springs still. The stages that use them are
//! `rig::sockets`, `rig::handles`, `rig::ik` and `rig::springs`.

use bevy::prelude::*;

/// A socket of the rig's file on a child entity of the rig: the plugin writes the entity's
/// `Transform` (relative to the rig) each frame the pose changes, from the deformation: the socket
/// point's deformed position, the rotation of the deformation's local frame there (at rest, the
/// socket's direction), and, if `scale` is set, its stretch along and across that direction. It
/// is written after [`CageSystems::Deform`](crate::CageSystems::Deform) and before Bevy's
/// transform propagation, so a sprite parented to it is drawn at the socket the same frame.
/// The `Transform`'s `z` is the game's.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct CageSocket {
    /// The socket's name in the file (`sockets: { "grip_r": ... }`).
    pub name: String,
    /// Whether the deformation's stretch is written into the `Transform`'s scale (off: the scale
    /// is the game's).
    pub scale: bool,
}

impl CageSocket {
    /// The socket `name`, its scale left to the game.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            scale: false,
        }
    }

    /// Writes the deformation's stretch into the scale too.
    pub fn with_scale(mut self) -> Self {
        self.scale = true;
        self
    }
}

/// A handle on a group of the rig's file, on a child entity of the rig: its `Transform`
/// (relative to the rig) places the group rigidly, its translation where the group's rest
/// centroid goes and its rotation turning the group about it. The group's vertices then go
/// `weight` of the way from the animated pose to that placement. Applied in
/// [`CageSystems::Constrain`](crate::CageSystems::Constrain), after animation and game code and
/// before deformation, the same frame.
///
/// A handle spawned without a `Transform` of its own (the identity) starts at its group's rest
/// centroid, so it holds the group at rest until moved.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct CageHandle {
    /// The group's name in the file (`groups: { "hand_r": [17, 18] }`).
    pub group: String,
    /// How far the group goes from the animated pose to the handle's placement: 0 leaves it
    /// to animation, 1 (the default) puts it where the handle is. Clamped to `0..=1`.
    pub weight: f32,
    /// Whether the plugin has placed a handle spawned at the identity at its group's rest.
    #[reflect(ignore)]
    pub(crate) placed: bool,
}

impl CageHandle {
    /// A handle on `group`, at full weight.
    pub fn group(group: impl Into<String>) -> Self {
        Self {
            group: group.into(),
            weight: 1.0,
            placed: false,
        }
    }

    /// The same handle at `weight`.
    pub fn with_weight(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }
}

/// A chain of two or three groups of the rig's file, on a child entity of the rig, that reaches
/// for the entity's `Transform` (its translation, in the rig's space): `root -> middle -> end`
/// (a hip, a knee and a foot; a shoulder, an elbow and a hand) bends at the middle group to put
/// the end group's centroid on the target, or, out of reach, points straight at it. A chain of
/// two groups (`root -> end`) turns the end group about the root to aim at the target. The bones'
/// lengths are the rest pose's; the root group stays where the animated pose has it; the moved
/// groups go `weight` of the way from the pose to the solution. Applied in
/// [`CageSystems::Constrain`](crate::CageSystems::Constrain), after the handles.
///
/// A chain spawned without a `Transform` of its own (the identity) starts with its target at the
/// end group's rest centroid.
#[derive(Component, Reflect, Debug, Clone, PartialEq)]
#[reflect(Component)]
#[require(Transform)]
pub struct CageIk {
    /// The groups from the root to the end (two or three).
    pub chain: Vec<String>,
    /// Which way the middle joint bends, seen from the root looking at the target: positive to
    /// the left (counter-clockwise), negative to the right, `0.0` (the default) the side the rest
    /// pose bends to (a knee drawn bent forward keeps bending forward). Only its sign counts.
    pub bend: f32,
    /// How far the chain goes from the animated pose to the solution: 0 to 1 (the default).
    pub weight: f32,
    /// Whether the plugin has placed a chain spawned at the identity at its end's rest.
    #[reflect(ignore)]
    pub(crate) placed: bool,
}

impl CageIk {
    /// A two-bone chain `root -> middle -> end`, bending the way its rest pose bends, at full
    /// weight.
    pub fn two_bone(
        root: impl Into<String>,
        middle: impl Into<String>,
        end: impl Into<String>,
    ) -> Self {
        Self {
            chain: vec![root.into(), middle.into(), end.into()],
            bend: 0.0,
            weight: 1.0,
            placed: false,
        }
    }

    /// A one-bone chain: `end` turns about `root` to aim at the target.
    pub fn aim(root: impl Into<String>, end: impl Into<String>) -> Self {
        Self {
            chain: vec![root.into(), end.into()],
            bend: 0.0,
            weight: 1.0,
            placed: false,
        }
    }

    /// The same chain bending to the left of the root-target line, whatever its rest pose does.
    pub fn bending_left(mut self) -> Self {
        self.bend = 1.0;
        self
    }

    /// The same chain bending to the right of the root-target line, whatever its rest pose does.
    pub fn bending_right(mut self) -> Self {
        self.bend = -1.0;
        self
    }

    /// The same chain at `weight`.
    pub fn with_weight(mut self, weight: f32) -> Self {
        self.weight = weight;
        self
    }
}

/// On a rig: its file's springs hold still, their groups following the pose exactly, as if the
/// file had none. For a pose that must be seen as set (an editor, a photo mode, a cut scene's
/// first frame); taking it away starts the springs again at rest on the pose of that frame.
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[reflect(Component, Default)]
pub struct SpringsOff;
