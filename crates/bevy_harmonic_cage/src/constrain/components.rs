//! The components that constrain a rig's pose: [`CageHandle`] (a child entity that places a
//! group of the file) and [`CageIk`] (a child entity a chain of groups reaches for), and
//! [`SpringsOff`], on the rig itself, which holds its file's springs still.

use bevy::prelude::*;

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
/// Joint limits keep a chain to the poses its art allows: [`CageIk::limits`] bounds a two-bone
/// chain's bend and an aim's direction, so a target the chain may not reach (an arm asked to
/// point through the face) is reached as near as the limits allow, without a fold.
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
    /// pose bends to (a knee drawn bent forward keeps bending forward). Only its sign counts. A
    /// system may flip it at any time ([`CageIk::set_bend`]); the next frame bends the other way.
    pub bend: f32,
    /// The joint limits, radians: `None` (the default) for none.
    pub limits: Option<JointLimits>,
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
            limits: None,
            weight: 1.0,
            placed: false,
        }
    }

    /// A one-bone chain: `end` turns about `root` to aim at the target.
    pub fn aim(root: impl Into<String>, end: impl Into<String>) -> Self {
        Self {
            chain: vec![root.into(), end.into()],
            bend: 0.0,
            limits: None,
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

    /// The same chain within `limits`.
    pub fn with_limits(mut self, limits: JointLimits) -> Self {
        self.limits = Some(limits);
        self
    }

    /// Bends to the left for `side > 0`, to the right for `side < 0`, as the rest pose does for
    /// `0` (in place, for a system that switches sides as the character turns).
    pub fn set_bend(&mut self, side: f32) {
        self.bend = side;
    }
}

/// Limits on a [`CageIk`] chain, in radians. Each range is `(least, most)`; a range given the
/// wrong way round is read the right way round.
#[derive(Reflect, Debug, Clone, Copy, PartialEq)]
pub enum JointLimits {
    /// A two-bone chain's bend at its middle joint: 0 with the bones in line, up to pi folded
    /// back, on the side [`CageIk::bend`] names. A target too near for the most bend, or too far
    /// for the least, is reached as near as the range allows, along the root-target line (a knee
    /// kept from locking straight: `Bend(0.1, 2.6)`).
    Bend(f32, f32),
    /// An aim's direction, turned from the end's direction in the rest pose (counter-clockwise
    /// positive): a target outside the range is aimed at as near as the range allows, by the
    /// smaller turn (an arm kept on its own side of the body: `Aim(-1.5, 0.25)`).
    Aim(f32, f32),
}

impl JointLimits {
    /// The range, least first, within what the angle can be (a bend within `0..=pi`).
    pub(crate) fn range(self) -> (f32, f32) {
        let ordered = |a: f32, b: f32| {
            let (a, b) = (
                if a.is_finite() { a } else { 0.0 },
                if b.is_finite() { b } else { 0.0 },
            );
            (a.min(b), a.max(b))
        };
        match self {
            JointLimits::Bend(a, b) => {
                let (a, b) = ordered(a, b);
                (
                    a.clamp(0.0, std::f32::consts::PI),
                    b.clamp(0.0, std::f32::consts::PI),
                )
            }
            JointLimits::Aim(a, b) => ordered(a, b),
        }
    }
}

/// On a rig: its file's springs hold still, their groups following the pose exactly, as if the
/// file had none. For a pose that must be seen as set (an editor, a photo mode, a cut scene's
/// first frame); taking it away starts the springs again at rest on the pose of that frame.
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq, Eq)]
#[reflect(Component, Default)]
pub struct SpringsOff;
