//! The cage pose as Bevy animates it: each clip of a cage file is an [`AnimationClip`] (the
//! labelled sub-asset `FILE#Clip/NAME`) holding one [`CagePoseCurve`], and every clip of the file
//! sits under the root of one [`AnimationGraph`] (`FILE#Graph`). Bevy's `AnimationPlayer`,
//! `AnimationGraph` and `AnimationTransitions` then play, blend, layer and crossfade cage poses
//! exactly as they do transforms, and fire a clip's events at its times.
//!
//! A pose is a list of points, blended point by point: a blend of two clips at weight `w` is the
//! linear blend of their poses; an additive layer adds its pose times its weight (so an additive
//! clip is authored as offsets from zero). The curve samples a clip the way the file defines it
//! ([`Clip::sample`]: linear between keys, wrapped for looping clips), so Bevy plays the same poses
//! `harmonic-cage validate` checked.

use std::any::{Any, TypeId};
use std::sync::Arc;

use bevy::animation::animation_curves::{AnimationCurve, AnimationCurveEvaluator, EvaluatorId};
use bevy::animation::graph::AnimationNodeIndex;
use bevy::animation::{AnimationEntityMut, AnimationEvaluationError, AnimationTargetId};
use bevy::math::curve::Interval;
use bevy::prelude::*;
use harmonic_cage_rig::Clip;

use crate::components::CagePose;

/// The animation target every cage clip animates: the [`CagePose`] of the entity that carries this
/// id (the plugin gives every [`CageRig`](crate::CageRig) it, with `AnimatedBy` naming the rig
/// itself, so an `AnimationPlayer` on the rig plays its clips).
pub fn cage_pose_target() -> AnimationTargetId {
    AnimationTargetId::from_name(&Name::new("bevy_harmonic_cage::CagePose"))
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
        clip.add_curve_to_target(cage_pose_target(), self);
        clip
    }
}

/// Bevy's intervals are never empty: a clip of one key (a held pose) lasts this long.
const SHORTEST: f32 = 1e-6;

impl AnimationCurve for CagePoseCurve {
    fn clone_value(&self) -> Box<dyn AnimationCurve> {
        Box::new(self.clone())
    }

    fn domain(&self) -> Interval {
        Interval::new(0.0, self.clip.duration().max(SHORTEST)).unwrap_or(Interval::UNIT)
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
