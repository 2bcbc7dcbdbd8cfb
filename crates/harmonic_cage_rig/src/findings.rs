//! What a rig file that loads may still be wrong about, found once here so that
//! `harmonic-cage validate` prints it and the Bevy plugin reports it (when it binds the rig) in the
//! same words: mesh problems the loader keeps as warnings, triangles with no area or wound against
//! the others, and clip poses that tangle the cage.

use harmonic_cage::{Outside, Problem};

use crate::clip_faults::ClipProblem;
use crate::rig::Rig;

/// One thing a loaded rig is wrong about. `Display` gives the text after the file's name:
/// `mesh: vertex 3 is outside the cage by 5.000e-1`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Finding {
    /// A rest-mesh problem: an edge leaving a concave cage, or a vertex outside the cage.
    Mesh {
        /// What, with indices.
        problem: Problem,
        /// Whether the file's `outside` policy allows it (a vertex outside, with `Clamp` or
        /// `Extrapolate`): a note, not a problem.
        allowed: bool,
    },
    /// A triangle with no area.
    FlatTriangle {
        /// The triangle, by index.
        triangle: usize,
    },
    /// A triangle wound against the majority: the pose checks compare each triangle with its
    /// rest orientation, so a mixed mesh is almost always a mistake.
    AgainstWinding {
        /// The triangle, by index.
        triangle: usize,
        /// Whether it is clockwise (and the majority counter-clockwise).
        clockwise: bool,
        /// How many triangles are wound the other way.
        majority: usize,
    },
    /// A clip pose that is not a simple polygon, at a key or between two.
    Clip(ClipProblem),
    /// Opaque pixels of the sprite that lie outside the rest cage: the mesh leaves them out
    /// (hair tips, toes). A note: a cage may cut art off on purpose.
    CutOff(crate::CutOff),
}

impl Finding {
    /// Whether this is a problem (`validate` exits 1) rather than a note.
    pub fn is_problem(&self) -> bool {
        !matches!(
            self,
            Finding::Mesh { allowed: true, .. } | Finding::CutOff(_)
        )
    }
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Finding::Mesh {
                problem,
                allowed: false,
            } => write!(f, "mesh: {problem}"),
            Finding::Mesh {
                problem,
                allowed: true,
            } => write!(f, "mesh: {problem} (allowed by `outside`)"),
            Finding::FlatTriangle { triangle } => {
                write!(f, "mesh: triangle {triangle} has no area")
            }
            Finding::AgainstWinding {
                triangle,
                clockwise,
                majority,
            } => {
                let (this, other) = if *clockwise {
                    ("clockwise", "counter-clockwise")
                } else {
                    ("counter-clockwise", "clockwise")
                };
                write!(
                    f,
                    "mesh: triangle {triangle} is {this}, against {majority} {other} triangles"
                )
            }
            Finding::Clip(p) => {
                match p.key {
                    Some(k) => write!(f, "clip `{}` key {k} (t = {})", p.clip, p.time)?,
                    None => write!(f, "clip `{}` between keys, at t = {:.4}", p.clip, p.time)?,
                }
                // The fault says whether the posed cage or the posed mesh is at fault.
                write!(f, ": {}", p.problem)
            }
            Finding::CutOff(cut) => write!(f, "sprite: {cut}"),
        }
    }
}

impl Rig {
    /// Everything this rig is wrong about that did not refuse it, in file order: mesh problems,
    /// triangles, clips.
    pub fn findings(&self) -> Vec<Finding> {
        let mut findings: Vec<Finding> = self
            .warnings
            .iter()
            .map(|problem| Finding::Mesh {
                problem: problem.clone(),
                allowed: matches!(problem, Problem::VertexOutside { .. })
                    && self.settings.outside != Outside::Error,
            })
            .collect();
        findings.extend(self.cut_off.map(Finding::CutOff));
        findings.extend(self.triangle_findings());
        findings.extend(self.clip_problems().into_iter().map(Finding::Clip));
        findings
    }

    /// Triangles with no area, and triangles wound against the majority.
    fn triangle_findings(&self) -> Vec<Finding> {
        let area = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| self.positions[v as usize].as_dvec2());
            (b - a).perp_dot(c - a)
        };
        let areas: Vec<f64> = self.triangles.iter().map(area).collect();
        let scale = self.cage.diagonal().powi(2) * 1e-12;
        let ccw = areas.iter().filter(|&&a| a > scale).count();
        let cw = areas.iter().filter(|&&a| a < -scale).count();
        let majority_ccw = ccw >= cw;
        areas
            .iter()
            .enumerate()
            .filter_map(|(triangle, a)| {
                if a.abs() <= scale {
                    Some(Finding::FlatTriangle { triangle })
                } else if (*a > 0.0) != majority_ccw {
                    Some(Finding::AgainstWinding {
                        triangle,
                        clockwise: majority_ccw,
                        majority: ccw.max(cw),
                    })
                } else {
                    None
                }
            })
            .collect()
    }
}
