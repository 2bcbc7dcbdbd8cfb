//! The cage pose, and how Bevy animates it.
//!
//! A rig has three poses, one point per cage vertex each: [`CagePose`], what animation and game
//! code write (the input); [`ConstrainedPose`], what the constraint stage makes of it (handles,
//! IK, springs); and [`PosedCage`], the cage the mesh is deformed with (the constrained pose,
//! carried by its parent for a part of a layered character). Keeping them apart makes each a
//! function of the one before: nothing a constraint did sticks once the constraint is gone, and
//! a game reads any of them.
//!
//! Each clip of a cage file is an [`AnimationClip`] (the labelled sub-asset `FILE#Clip/NAME`)
//! holding one [`CagePoseCurve`], and every clip of the file sits under the root of one
//! [`AnimationGraph`] (`FILE#Graph`). Bevy's `AnimationPlayer`, `AnimationGraph` and
//! `AnimationTransitions` then play, blend, layer and crossfade cage poses exactly as they do
//! transforms, and fire a clip's events at its times.
//!
//! A pose is a list of points, blended point by point: a blend of two clips at weight `w` is the
//! linear blend of their poses; an additive layer adds its pose times its weight (so an additive
//! clip is authored as offsets from zero). The curve samples a clip the way the file defines it
//! ([`Clip::sample`]: linear between keys, wrapped for looping clips), so Bevy plays the same poses
//! `harmonic-cage validate` checked.
//!
//! A curve animates one target: [`cage_pose_target`] (a rig's own pose, the one every rig
//! carries unless the game gives it another) or [`cage_pose_target_named`] (one of several poses
//! a single `AnimationPlayer` drives: the parts of one character, each its own target).

use std::any::{Any, TypeId};
use std::sync::Arc;

use bevy::animation::animation_curves::{AnimationCurve, AnimationCurveEvaluator, EvaluatorId};
use bevy::animation::graph::AnimationNodeIndex;
use bevy::animation::{AnimationEntityMut, AnimationEvaluationError, AnimationTargetId};
use bevy::math::curve::Interval;
use bevy::prelude::*;
use harmonic_cage_rig::Clip;

/// The animated pose of a rig: one point per cage vertex, what clips, game code and the editor
/// write. Starts as the rest cage, and becomes the rest cage again when a reload changes the
/// cage's vertex count. A pose of any other wrong length is reported as a
/// [`RigFailed`](crate::RigFailed) message and replaced by the rest pose. The constraint stage
/// reads it and never writes it; the mesh follows [`ConstrainedPose`].
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct CagePose(pub Vec<Vec2>);

/// The pose the mesh is deformed with: the [`CagePose`] after the rig's
/// [`CageHandle`](crate::CageHandle)s, [`CageIk`](crate::CageIk) chains and springs, written by
/// [`CageSystems::Constrain`](crate::CageSystems::Constrain) every frame the result changes (a
/// rig with none of them gets its `CagePose` as it is, the same frame). Read it after that set:
/// the sockets, the containment check and the debug drawing all see this pose. Writing it is the
/// constraint stage's business (whatever else writes it is overwritten).
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct ConstrainedPose(pub Vec<Vec2>);

/// The cage the mesh is deformed with, in the rig entity's space: the [`ConstrainedPose`], and
/// for a part of a layered character ([`CagePart`](crate::CagePart)) that pose carried by its
/// parent (through the parent's field or by its socket, as the file says). Written by
/// [`CageSystems::Deform`](crate::CageSystems::Deform) before it deforms, only when it
/// changes; the sockets, the containment check and the debug drawing see this cage. For a rig
/// that is not a carried part it equals the `ConstrainedPose`.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct PosedCage(pub Vec<Vec2>);

/// A part's place in its character's draw order (back to front, ties in the file's order): at
/// first its place in the file, then what the character's clips key (`order` keys, stepped:
/// [`Clip::order_at`]); each clip sets it for every part some clip of the file reorders (a
/// part whose clip of that name keys nothing sits at its place in the file), and a part no
/// clip reorders keeps its place without an animation curve. The plugin sorts a character's parts by it each
/// frame and sets their z ([`PART_Z_STEP`](crate::PART_Z_STEP) apart), the order
/// `harmonic-cage render` draws them in.
#[derive(Component, Reflect, Debug, Clone, Copy, Default, PartialEq)]
#[reflect(Component)]
pub struct DrawOrder(pub f32);

/// A clip's draw-order keys for one part as a Bevy curve over [`DrawOrder`]: the part's place
/// in the file before the first key and in a clip without keys.
#[derive(Debug, Clone, Reflect)]
#[reflect(opaque)]
#[reflect(Debug, Clone)]
pub(crate) struct OrderCurve {
    clip: Option<Arc<Clip>>,
    place: f32,
}

impl OrderCurve {
    /// The order curve of part number `place` in the file under its `clip` of a character's
    /// clip (`None`: the part has no clip of that name).
    pub(crate) fn new(clip: Option<Clip>, place: usize) -> Self {
        Self {
            clip: clip.map(Arc::new),
            place: place as f32,
        }
    }

    /// This curve over a part's [`DrawOrder`], for its clip.
    pub(crate) fn animating(self) -> impl AnimationCurve {
        bevy::animation::animation_curves::AnimatableCurve::new(
            bevy::animation::animated_field!(DrawOrder::0),
            self,
        )
    }
}

impl Curve<f32> for OrderCurve {
    fn domain(&self) -> Interval {
        clip_domain(self.clip.as_ref().map_or(0.0, |c| c.duration()))
    }

    fn sample_unchecked(&self, t: f32) -> f32 {
        self.clip
            .as_ref()
            .and_then(|c| c.order_at(t))
            .unwrap_or(self.place)
    }

    /// Not clamped to the domain: the clip wraps (looping) or holds the time itself, as
    /// [`CagePoseCurve`] samples it, so both curves of a part see one time.
    fn sample_clamped(&self, t: f32) -> f32 {
        self.sample_unchecked(t)
    }
}

/// The name every cage pose target starts from.
const TARGET: &str = "bevy_harmonic_cage::CagePose";

/// The animation target of a rig's own pose: the [`CagePose`] of the entity that carries this id
/// (every [`CageRig`](crate::CageRig) does unless the game inserts another id, with `AnimatedBy`
/// naming the rig itself, so an `AnimationPlayer` on the rig plays its clips). The clips a file's
/// loader makes animate it.
pub fn cage_pose_target() -> AnimationTargetId {
    AnimationTargetId::from_name(&Name::new(TARGET))
}

/// The animation target of a pose named `name`: for several poses driven by one
/// `AnimationPlayer` (the parts of one character, each a rig whose `AnimatedBy` names the same
/// player), each rig carries its own id and a clip holds one curve per target
/// ([`CagePoseCurve::add_to`]). Distinct names give distinct targets, none equal to
/// [`cage_pose_target`].
pub fn cage_pose_target_named(name: &str) -> AnimationTargetId {
    AnimationTargetId::from_iter([TARGET, name])
}

/// One clip of a cage file as an [`AnimationCurve`] over the rig's [`CagePose`]: the file's keys,
/// sampled as the file defines them.
#[derive(Debug, Clone)]
pub struct CagePoseCurve {
    clip: Arc<Clip>,
}

impl CagePoseCurve {
    /// The curve of a validated clip.
    pub fn new(clip: Clip) -> Self {
        Self {
            clip: Arc::new(clip),
        }
    }

    /// The clip it plays.
    pub fn clip(&self) -> &Clip {
        &self.clip
    }

    /// An [`AnimationClip`] holding this curve for [`cage_pose_target`], as long as the clip.
    pub fn into_animation_clip(self) -> AnimationClip {
        let mut clip = AnimationClip::default();
        self.add_to(&mut clip, cage_pose_target());
        clip
    }

    /// Adds this curve to `clip`, animating `target` (one clip may hold a curve per target: the
    /// poses of several rigs that one `AnimationPlayer` drives).
    pub fn add_to(self, clip: &mut AnimationClip, target: AnimationTargetId) {
        clip.add_curve_to_target(target, self);
    }
}

/// Bevy's intervals are never empty: a clip of one key (a held pose) lasts this long.
const SHORTEST: f32 = 1e-6;

/// The domain of a curve over a clip of `duration` seconds (at least [`SHORTEST`]): the pose's
/// and the draw order's curves of one clip share it.
pub(crate) fn clip_domain(duration: f32) -> Interval {
    Interval::new(0.0, duration.max(SHORTEST)).unwrap_or(Interval::UNIT)
}

impl AnimationCurve for CagePoseCurve {
    fn clone_value(&self) -> Box<dyn AnimationCurve> {
        Box::new(self.clone())
    }

    fn domain(&self) -> Interval {
        clip_domain(self.clip.duration())
    }

    fn evaluator_id(&self) -> EvaluatorId<'_> {
        EvaluatorId::Type(TypeId::of::<CagePoseEvaluator>())
    }

    fn create_evaluator(&self) -> Box<dyn AnimationCurveEvaluator> {
        Box::<CagePoseEvaluator>::default()
    }

    fn apply(
        &self,
        evaluator: &mut dyn AnimationCurveEvaluator,
        t: f32,
        weight: f32,
        graph_node: AnimationNodeIndex,
    ) -> Result<(), AnimationEvaluationError> {
        let evaluator = evaluator
            .downcast_mut::<CagePoseEvaluator>()
            .ok_or_else(inconsistent)?;
        let before = evaluator.stack.len();
        self.clip.sample_onto(t, &mut evaluator.stack);
        let len = evaluator.stack.len() - before;
        // Every pose blended for one rig has the rig's vertex count; a clip of another cage
        // cannot be blended with it.
        if evaluator.entries.is_empty() && evaluator.register_weight.is_none() {
            evaluator.len = len;
        } else if len != evaluator.len {
            evaluator.stack.truncate(before);
            return Err(inconsistent());
        }
        evaluator.entries.push((weight, graph_node));
        Ok(())
    }

    fn sample_clamped(&self, t: f32) -> Box<dyn Any> {
        let mut pose = Vec::new();
        self.clip.sample(t, &mut pose);
        Box::new(CagePose(pose))
    }
}

fn inconsistent() -> AnimationEvaluationError {
    AnimationEvaluationError::InconsistentEvaluatorImplementation(TypeId::of::<CagePoseEvaluator>())
}

/// Bevy's evaluation stack for cage poses: the poses are kept end to end in one buffer (no
/// allocation per frame once it has grown), with a weight and graph node per pose, and a blend
/// register holding the running blend.
#[derive(Default)]
struct CagePoseEvaluator {
    /// The stack's poses, `len` points each.
    stack: Vec<Vec2>,
    /// Each stacked pose's weight and graph node.
    entries: Vec<(f32, AnimationNodeIndex)>,
    /// Points per pose.
    len: usize,
    /// The blend register's pose (meaningful while `register_weight` is set).
    register: Vec<Vec2>,
    /// The blend register's weight; `None` when it is empty.
    register_weight: Option<f32>,
}

impl CagePoseEvaluator {
    /// Pops the top pose into the blend register, if it belongs to `graph_node`: interpolated by
    /// weight (a blend), or added times its weight (additive).
    fn combine(&mut self, graph_node: AnimationNodeIndex, additive: bool) {
        match self.entries.last() {
            Some(&(_, node)) if node == graph_node => {}
            _ => return,
        }
        let Some((weight, _)) = self.entries.pop() else {
            return;
        };
        let top = self.stack.len() - self.len;
        let pose = &self.stack[top..];
        match self.register_weight {
            None => {
                self.register.clear();
                if additive {
                    self.register.extend(pose.iter().map(|p| *p * weight));
                } else {
                    self.register.extend_from_slice(pose);
                }
                self.register_weight = Some(weight);
            }
            Some(total) => {
                let total = total + weight;
                for (out, p) in self.register.iter_mut().zip(pose) {
                    *out = if additive {
                        *out + *p * weight
                    } else if total > 0.0 {
                        out.lerp(*p, weight / total)
                    } else {
                        *out
                    };
                }
                self.register_weight = Some(total);
            }
        }
        self.stack.truncate(top);
    }
}

impl AnimationCurveEvaluator for CagePoseEvaluator {
    fn blend(&mut self, graph_node: AnimationNodeIndex) -> Result<(), AnimationEvaluationError> {
        self.combine(graph_node, false);
        Ok(())
    }

    fn add(&mut self, graph_node: AnimationNodeIndex) -> Result<(), AnimationEvaluationError> {
        self.combine(graph_node, true);
        Ok(())
    }

    fn push_blend_register(
        &mut self,
        weight: f32,
        graph_node: AnimationNodeIndex,
    ) -> Result<(), AnimationEvaluationError> {
        if self.register_weight.take().is_some() {
            self.len = self.register.len();
            self.stack.append(&mut self.register);
            self.entries.push((weight, graph_node));
        }
        Ok(())
    }

    fn commit(&mut self, mut entity: AnimationEntityMut) -> Result<(), AnimationEvaluationError> {
        if self.entries.is_empty() {
            return Ok(());
        }
        let top = self.stack.len() - self.len;
        let mut pose =
            entity
                .get_mut::<CagePose>()
                .ok_or(AnimationEvaluationError::ComponentNotPresent(TypeId::of::<
                    CagePose,
                >(
                )))?;
        // Written only when it changed, so that a still pose does not re-deform the mesh.
        if pose.0 != self.stack[top..] {
            pose.0.clear();
            pose.0.extend_from_slice(&self.stack[top..]);
        }
        self.stack.clear();
        self.entries.clear();
        Ok(())
    }
}
