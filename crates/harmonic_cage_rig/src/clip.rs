//! Validated clips: keys sorted by time, each pose as long as the cage, sampled as a pure function
//! of time. The check of a rig's clips, [`crate::Rig::clip_problems`], is in `clip_faults`.

use std::collections::BTreeMap;

use glam::Vec2;

use crate::error::CageFileError;
use crate::file::CageFile;

/// A validated clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// Whether the clip repeats.
    pub looping: bool,
    /// `(time, pose)` keys in non-decreasing time.
    pub keys: Vec<(f32, Vec<Vec2>)>,
    /// `(time, order)` draw-order keys of a part, in non-decreasing time (empty for most clips).
    pub order: Vec<(f32, f32)>,
    /// `(time, attachment)` keys in non-decreasing time: which picture the sprite shows from
    /// then on (`None`: its own). Empty for most clips.
    pub attachment: Vec<(f32, Option<String>)>,
}

impl Clip {
    /// Length in seconds (time of the last key).
    pub fn duration(&self) -> f32 {
        self.keys.last().map_or(0.0, |k| k.0)
    }

    /// The pose at time `t`: linear interpolation between the keys around `t`, wrapped for looping
    /// clips and held at the ends otherwise. A pure function of `t`.
    pub fn sample(&self, t: f32, out: &mut Vec<Vec2>) {
        out.clear();
        self.sample_onto(t, out);
    }

    /// The clip's time `t` wrapped (looping) or held (not) as [`Clip::sample`] does.
    pub fn local_time(&self, t: f32) -> f32 {
        let first = self.keys.first().map_or(0.0, |k| k.0);
        let duration = self.duration();
        if self.looping && duration > 0.0 {
            t.rem_euclid(duration)
        } else {
            t.clamp(first, duration.max(first))
        }
    }

    /// Where the part sorts in the draw order at time `t`: the last order key at or before it,
    /// `None` before the first (the part's place in the file then). Draw order steps; it is
    /// not interpolated.
    pub fn order_at(&self, t: f32) -> Option<f32> {
        let t = self.local_time(t);
        let next = self.order.partition_point(|k| k.0 <= t);
        next.checked_sub(1).map(|k| self.order[k].1)
    }

    /// Which picture the clip keys at time `t`: `None` before its first attachment key (or
    /// without any: the game's choice, a skin, stands), `Some(None)` for the sprite's own
    /// picture, `Some(Some(name))` for an attachment. Stepped, like the draw order.
    pub fn attachment_at(&self, t: f32) -> Option<Option<&str>> {
        let t = self.local_time(t);
        let next = self.attachment.partition_point(|k| k.0 <= t);
        next.checked_sub(1).map(|k| self.attachment[k].1.as_deref())
    }

    /// [`Clip::sample`], appended to `out` (an animation evaluator's stack of poses).
    pub fn sample_onto(&self, t: f32, out: &mut Vec<Vec2>) {
        if self.keys.is_empty() {
            return;
        }
        let t = self.local_time(t);
        let next = self.keys.partition_point(|k| k.0 <= t);
        if next == 0 || next >= self.keys.len() {
            let key = &self.keys[next.min(self.keys.len() - 1)];
            out.extend_from_slice(&key.1);
            return;
        }
        let (a, b) = (&self.keys[next - 1], &self.keys[next]);
        let f = if b.0 > a.0 {
            (t - a.0) / (b.0 - a.0)
        } else {
            0.0
        };
        out.extend(a.1.iter().zip(&b.1).map(|(p, q)| p.lerp(*q, f)));
    }
}

/// The clips of `parsed` (named `file` in errors), checked: keys present, each pose of
/// `cage_len` vertices, times finite and non-decreasing; draw-order keys (`order`, which only a
/// part's clip may have: `parted`) finite and in time order within the clip.
pub(crate) fn clips(
    file: &str,
    parsed: &CageFile,
    cage_len: usize,
    parted: bool,
) -> Result<BTreeMap<String, Clip>, CageFileError> {
    let name = || file.to_string();
    parsed
        .clips
        .iter()
        .map(|(clip, spec)| {
            let fail = |problem: String| CageFileError::Clip {
                file: name(),
                clip: clip.clone(),
                problem,
            };
            if spec.keys.is_empty() {
                return Err(fail("no keys".into()));
            }
            let mut keys: Vec<(f32, Vec<Vec2>)> = Vec::with_capacity(spec.keys.len());
            for (k, key) in spec.keys.iter().enumerate() {
                if key.pose.len() != cage_len {
                    return Err(fail(format!(
                        "key {k} has {} vertices, the cage has {}",
                        key.pose.len(),
                        cage_len
                    )));
                }
                if !key.time.is_finite() || keys.last().is_some_and(|(t, _)| key.time < *t) {
                    return Err(fail(format!(
                        "key {k} time {} is not finite and increasing",
                        key.time
                    )));
                }
                keys.push((
                    key.time,
                    key.pose.iter().map(|&(x, y)| Vec2::new(x, y)).collect(),
                ));
            }
            if !parted && !spec.order.is_empty() {
                return Err(fail(
                    "`order` keys set a part's place in the draw order, and this file has no \
                     `parts`"
                        .into(),
                ));
            }
            let mut order: Vec<(f32, f32)> = Vec::with_capacity(spec.order.len());
            for (k, key) in spec.order.iter().enumerate() {
                if !key.time.is_finite() || order.last().is_some_and(|(t, _)| key.time < *t) {
                    return Err(fail(format!(
                        "order key {k} time {} is not finite and increasing",
                        key.time
                    )));
                }
                if !key.order.is_finite() {
                    return Err(fail(format!(
                        "order key {k}: `order` must be finite, {}",
                        crate::check::got(key.order)
                    )));
                }
                order.push((key.time, key.order));
            }
            let mut attachment: Vec<(f32, Option<String>)> =
                Vec::with_capacity(spec.attachment.len());
            for (k, key) in spec.attachment.iter().enumerate() {
                if !key.time.is_finite() || attachment.last().is_some_and(|(t, _)| key.time < *t) {
                    return Err(fail(format!(
                        "attachment key {k} time {} is not finite and increasing",
                        key.time
                    )));
                }
                attachment.push((key.time, key.name.clone()));
            }
            crate::attachment::check_names(
                parsed,
                spec.attachment
                    .iter()
                    .enumerate()
                    .filter_map(|(k, key)| key.name.as_deref().map(|n| (k, n))),
            )
            .map_err(fail)?;
            Ok((
                clip.clone(),
                Clip {
                    looping: spec.looping,
                    keys,
                    order,
                    attachment,
                },
            ))
        })
        .collect()
}
