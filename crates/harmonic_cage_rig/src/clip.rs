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

    /// [`Clip::sample`], appended to `out` (an animation evaluator's stack of poses).
    pub fn sample_onto(&self, t: f32, out: &mut Vec<Vec2>) {
        let Some(first) = self.keys.first() else {
            return;
        };
        let duration = self.duration();
        let t = if self.looping && duration > 0.0 {
            t.rem_euclid(duration)
        } else {
            t.clamp(first.0, duration)
        };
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
/// `cage_len` vertices, times finite and non-decreasing.
pub(crate) fn clips(
    file: &str,
    parsed: &CageFile,
    cage_len: usize,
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
            Ok((
                clip.clone(),
                Clip {
                    looping: spec.looping,
                    keys,
                },
            ))
        })
        .collect()
}
