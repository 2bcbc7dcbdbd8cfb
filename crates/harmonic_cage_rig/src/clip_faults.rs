//! The check of a rig's clips ([`Rig::clip_problems`]): every key, and every stretch between keys
//! exactly, not at samples.

use glam::Vec2;
use harmonic_cage::{
    Binding, Cage, CageError, DeformError, FirstFault, MotionFault, first_cage_fault,
    first_triangle_fold,
};

use crate::rig::Rig;

/// A problem in a clip's poses, found by [`Rig::clip_problems`].
#[derive(Debug, Clone, PartialEq)]
pub struct ClipProblem {
    /// The clip.
    pub clip: String,
    /// The clip time at which the pose is bad (a key's time, or the first bad time between two
    /// keys).
    pub time: f32,
    /// The key at that time, if it is one.
    pub key: Option<usize>,
    /// What is wrong.
    pub problem: ClipFault,
}

/// What is wrong with a clip's pose at a [`ClipProblem`]'s time.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum ClipFault {
    /// A key's pose is not a cage: what [`Cage::new`] says about it.
    Key(CageError),
    /// Between two keys: the interpolated cage first stops being simple here, or (checked with
    /// a binding) a mesh triangle first folds flat.
    Between(MotionFault),
    /// At a key (checked with a binding): mesh triangles whose orientation differs from the rest
    /// mesh's (or that are flat), the first of them and how many more.
    Flipped {
        /// The first flipped triangle, by index.
        triangle: u32,
        /// How many others are flipped at the same key.
        more: usize,
    },
}

impl std::fmt::Display for ClipFault {
    /// One line, saying first whether the posed cage or the posed mesh is at fault.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ClipFault::Key(error) => write!(f, "posed cage: {error}"),
            ClipFault::Between(fault @ MotionFault::TriangleFolds { .. }) => {
                write!(f, "posed mesh: {fault}")
            }
            ClipFault::Between(fault) => write!(f, "posed cage: {fault}"),
            ClipFault::Flipped { triangle, more: 0 } => {
                write!(f, "posed mesh: triangle {triangle} is flipped")
            }
            ClipFault::Flipped { triangle, more } => {
                write!(
                    f,
                    "posed mesh: triangle {triangle} is flipped (and {more} more)"
                )
            }
        }
    }
}

/// Stretches whose first fault falls this close to a bad end key (as a fraction of the stretch)
/// are not reported: the end key's own report says it, and a key that merely touches would
/// otherwise be reported twice, once a rounding before its time.
const AT_THE_END: f64 = 1e-6;

impl Rig {
    /// Every problem in the clips' cage poses: each key that is not a simple polygon (as
    /// [`Cage::new`] says), and, for each stretch between consecutive keys, the first time at
    /// which the interpolated cage stops being simple (with `key: None`).
    ///
    /// Between keys the check is exact, not sampled ([`first_cage_fault`]): a key that mirrors
    /// the rest pose collapses the cage for one instant half way, and an evenly spaced sample
    /// (the check before this one took eight) lands on that instant only by luck. The time
    /// reported is the clip time, the stretch's share of the way between its keys' times. One
    /// report per stretch: the first fault, as later ones follow from it.
    ///
    /// Stretches are what [`Clip::sample`](crate::Clip::sample) interpolates: consecutive keys with different times.
    /// A looping clip jumps from its last key back to its first (`sample` wraps the time into
    /// `[0, duration)`, where the last key is never interpolated towards the first), so there is
    /// no stretch between them; keys at the same time are a jump too. A stretch from a key that is
    /// itself not a cage is not checked (there is no first time it goes wrong; the key is
    /// reported), and a fault at the very end of a stretch is the end key's, reported as a key.
    ///
    /// This needs no binding, so a file is validated without solving anything;
    /// [`Rig::clip_problems_with_binding`] also checks the mesh.
    pub fn clip_problems(&self) -> Vec<ClipProblem> {
        // Without a binding nothing is deformed, so nothing can fail.
        self.find_clip_problems(None).unwrap_or_default()
    }

    /// [`Rig::clip_problems`], and the mesh under `binding` too: at each key the triangles whose
    /// orientation differs from the rest mesh's ([`ClipFault::Flipped`]), and between keys the
    /// first triangle to fold flat ([`first_triangle_fold`]).
    ///
    /// Exact between keys for every binding this crate makes: each mesh position is a fixed
    /// linear map of the cage pose (harmonic and mean value weights, `p = sum_i w_i C_i`; Green
    /// coordinates add edge normals scaled by the posed edge over its rest length, which is the
    /// edge turned a quarter over a constant, so linear too). The straight-line cage motion
    /// between two keys therefore moves the mesh in straight lines between its poses at the two
    /// keys, and each triangle's signed area is a quadratic in time.
    ///
    /// Refused with [`DeformError`] when the binding is for another cage or mesh (its vertex
    /// counts differ from the rig's).
    pub fn clip_problems_with_binding(
        &self,
        binding: &Binding,
    ) -> Result<Vec<ClipProblem>, DeformError> {
        if binding.cage_vertices() != self.cage.len() {
            return Err(DeformError::PoseLength {
                expected: binding.cage_vertices(),
                got: self.cage.len(),
            });
        }
        if binding.mesh_vertices() != self.positions.len() {
            return Err(DeformError::OutputLength {
                expected: binding.mesh_vertices(),
                got: self.positions.len(),
            });
        }
        self.find_clip_problems(Some(binding))
    }

    fn find_clip_problems(
        &self,
        binding: Option<&Binding>,
    ) -> Result<Vec<ClipProblem>, DeformError> {
        // Each triangle's rest orientation (0 for flat ones and ones naming missing vertices,
        // which have none to lose).
        let rest_sides: Vec<f64> = self
            .triangles
            .iter()
            .map(|t| side(&self.positions, t))
            .collect();
        let mut problems = Vec::new();
        for (name, clip) in &self.clips {
            let mut report = |time: f64, key: Option<usize>, problem: ClipFault| {
                problems.push(ClipProblem {
                    clip: name.clone(),
                    time: time as f32,
                    key,
                    problem,
                });
            };
            // Keys are checked as written: sampling a looping clip at its last key's time would
            // wrap to the first key.
            let cage_faults: Vec<Option<CageError>> = clip
                .keys
                .iter()
                .map(|(_, pose)| Cage::from_vec2(pose).err())
                .collect();
            // The mesh at each key, and which triangles keep their rest orientation there.
            let mut meshes: Vec<(Vec<Vec2>, Vec<bool>)> = Vec::new();
            if let Some(binding) = binding {
                for (_, pose) in &clip.keys {
                    let mesh = binding.deform(pose)?;
                    let kept = self
                        .triangles
                        .iter()
                        .zip(&rest_sides)
                        .map(|(t, rest)| side(&mesh, t) * rest > 0.0)
                        .collect();
                    meshes.push((mesh, kept));
                }
            }
            for (k, (time, pose)) in clip.keys.iter().enumerate() {
                let time = f64::from(*time);
                if let Some(error) = &cage_faults[k] {
                    report(time, Some(k), ClipFault::Key(error.clone()));
                }
                if let Some((_, kept)) = meshes.get(k) {
                    let mut flipped = (0..self.triangles.len())
                        .filter(|&i| rest_sides[i] != 0.0 && !kept[i])
                        .map(|i| i as u32);
                    if let Some(triangle) = flipped.next() {
                        let more = flipped.count();
                        report(time, Some(k), ClipFault::Flipped { triangle, more });
                    }
                }
                let Some((next_time, next_pose)) = clip.keys.get(k + 1) else {
                    continue;
                };
                let next_time = f64::from(*next_time);
                if next_time <= time {
                    continue;
                }
                let clip_time = |fault: &FirstFault| time + fault.t * (next_time - time);
                let reportable = |fault: &FirstFault, end_bad: bool| {
                    fault.t < 1.0 && !(end_bad && fault.t >= 1.0 - AT_THE_END)
                };
                if cage_faults[k].is_none()
                    && let Ok(Some(fault)) = first_cage_fault(pose, next_pose)
                    && reportable(&fault, cage_faults[k + 1].is_some())
                {
                    report(clip_time(&fault), None, ClipFault::Between(fault.fault));
                }
                if let (Some((mesh, kept)), Some((next_mesh, next_kept))) =
                    (meshes.get(k), meshes.get(k + 1))
                {
                    // Only the triangles the right way round at the start can fold; the others are
                    // the start key's report.
                    let (indices, triangles): (Vec<u32>, Vec<[u32; 3]>) = self
                        .triangles
                        .iter()
                        .zip(kept)
                        .enumerate()
                        .filter(|(_, (_, kept))| **kept)
                        .map(|(i, (t, _))| (i as u32, *t))
                        .unzip();
                    let end_bad = next_kept
                        .iter()
                        .zip(&rest_sides)
                        .any(|(kept, rest)| *rest != 0.0 && !kept);
                    if let Ok(Some(mut fault)) = first_triangle_fold(mesh, next_mesh, &triangles)
                        && reportable(&fault, end_bad)
                    {
                        if let MotionFault::TriangleFolds { triangle, .. } = &mut fault.fault {
                            *triangle = indices[*triangle as usize];
                        }
                        report(clip_time(&fault), None, ClipFault::Between(fault.fault));
                    }
                }
            }
        }
        Ok(problems)
    }
}

/// Twice a triangle's signed area (in `f64`, from `f32` points: exact up to one rounding, so its
/// sign is right); zero for a triangle naming missing vertices.
fn side(positions: &[Vec2], t: &[u32; 3]) -> f64 {
    let point = |v: u32| positions.get(v as usize).map(|p| p.as_dvec2());
    match (point(t[0]), point(t[1]), point(t[2])) {
        (Some(a), Some(b), Some(c)) => (b - a).perp_dot(c - a),
        _ => 0.0,
    }
}
