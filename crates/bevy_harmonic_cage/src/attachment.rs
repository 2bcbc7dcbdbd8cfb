//! Attachments in the plugin: which picture a rig's sprite shows. A clip's attachment keys
//! animate [`KeyedAttachment`] (a curve of its own beside the pose's, in the file's
//! `AnimationClip`s, so Bevy's players, blends and crossfades drive it as they drive the pose),
//! and a game chooses a skin with [`CageSkin`] on a rig or on a layered character (every part
//! with an attachment of that name shows it). Clip keys win over the skin, the skin over the
//! sprite's own picture ([`Rig::shown`](harmonic_cage_rig::Rig::shown)). The mesh and weights
//! stay: showing another picture is another texture and uv map for the material (the
//! `material` feature's [`RigTexture`](crate::RigTexture)).

use std::any::TypeId;
use std::sync::Arc;

use bevy::animation::animatable::{Animatable, BlendInput};
use bevy::animation::animation_curves::{
    AnimatableCurve, AnimatableProperty, AnimationCurve, EvaluatorId,
};
use bevy::animation::{AnimationEntityMut, AnimationEvaluationError};
use bevy::math::curve::Interval;
use bevy::prelude::*;
use harmonic_cage_rig::Clip;

/// What the playing clips key a rig's sprite to show: `None` while no clip keys it (the skin or
/// the sprite's own picture shows), `Some(None)` for the sprite's own picture, `Some(Some(name))`
/// for an attachment ([`Clip::attachment_at`]). Written by the file's clips; a game chooses
/// with [`CageSkin`] instead. Blended clips show the heavier one's.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq)]
#[reflect(Component)]
pub struct KeyedAttachment(pub Option<Option<String>>);

impl KeyedAttachment {
    /// As [`Rig::shown`](harmonic_cage_rig::Rig::shown) takes it.
    pub fn keyed(&self) -> Option<Option<&str>> {
        self.0.as_ref().map(Option::as_deref)
    }
}

/// The skin a game chose: on a rig, or on a layered character's entity for all its parts; each
/// rig with an attachment of this name shows it (unless a clip keys another), the rest their
/// own pictures.
#[derive(Component, Reflect, Debug, Clone, Default, PartialEq, Eq)]
#[reflect(Component)]
pub struct CageSkin(pub String);

impl Animatable for KeyedAttachment {
    /// Pictures do not blend: the later one from halfway on.
    fn interpolate(a: &Self, b: &Self, time: f32) -> Self {
        if time < 0.5 { a.clone() } else { b.clone() }
    }

    /// The heaviest input's (the later one at a tie), ignoring additive layers.
    fn blend(inputs: impl Iterator<Item = BlendInput<Self>>) -> Self {
        let mut best: Option<(f32, Self)> = None;
        for input in inputs.filter(|i| !i.additive) {
            if best.as_ref().is_none_or(|(w, _)| input.weight >= *w) {
                best = Some((input.weight, input.value));
            }
        }
        best.map(|(_, value)| value).unwrap_or_default()
    }
}

/// The [`KeyedAttachment`] component as an animated property.
#[derive(Debug, Clone, Copy, Reflect)]
struct KeyedAttachmentProperty;

impl AnimatableProperty for KeyedAttachmentProperty {
    type Property = KeyedAttachment;

    fn get_mut<'a>(
        &self,
        entity: &'a mut AnimationEntityMut,
    ) -> Result<&'a mut KeyedAttachment, AnimationEvaluationError> {
        entity
            .get_mut::<KeyedAttachment>()
            .map(|c| c.into_inner())
            .ok_or_else(|| {
                AnimationEvaluationError::ComponentNotPresent(TypeId::of::<KeyedAttachment>())
            })
    }

    fn evaluator_id(&self) -> EvaluatorId<'_> {
        EvaluatorId::Type(TypeId::of::<Self>())
    }
}

/// A clip's attachment keys as a Bevy curve over [`KeyedAttachment`]; a clip without keys (or
/// a part without a clip of the name) keys nothing, so switching to it hands the rig back to
/// its skin.
#[derive(Debug, Clone, Reflect)]
#[reflect(opaque)]
#[reflect(Debug, Clone)]
pub(crate) struct AttachmentCurve {
    clip: Option<Arc<Clip>>,
}

impl AttachmentCurve {
    /// The curve of `clip` (`None`: a part without a clip of the character's clip's name), as
    /// an animation curve.
    pub(crate) fn animating(clip: Option<Clip>) -> impl AnimationCurve {
        AnimatableCurve::new(
            KeyedAttachmentProperty,
            Self {
                clip: clip.map(Arc::new),
            },
        )
    }
}

impl Curve<KeyedAttachment> for AttachmentCurve {
    fn domain(&self) -> Interval {
        crate::pose::clip_domain(self.clip.as_ref().map_or(0.0, |c| c.duration()))
    }

    fn sample_unchecked(&self, t: f32) -> KeyedAttachment {
        KeyedAttachment(
            self.clip
                .as_ref()
                .and_then(|c| c.attachment_at(t))
                .map(|a| a.map(str::to_string)),
        )
    }

    /// Not clamped: the clip wraps or holds the time itself, as the pose's curve samples it.
    fn sample_clamped(&self, t: f32) -> KeyedAttachment {
        self.sample_unchecked(t)
    }
}
