//! `harmonic-cage validate`: one line per problem in each file; exit 0 clean, 1 problems, 2 unreadable.

use std::io::Write;
use std::path::PathBuf;

use harmonic_cage::{Outside, Problem};
use harmonic_cage_rig::{CageFileError, Rig, SpriteError, parse, sibling};

/// What one file's check found.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord, Clone, Copy)]
pub enum Verdict {
    Clean = 0,
    Problems = 1,
    Unreadable = 2,
}

/// Checks every file and prints its problems; returns the worst verdict. A reader that stops
/// early (`| head`) ends the printing, not the checking.
pub fn run(files: &[PathBuf]) -> Verdict {
    let mut worst = Verdict::Clean;
    let mut out = std::io::stdout().lock();
    let mut printing = true;
    for file in files {
        let (verdict, lines) = check(file);
        for line in lines {
            printing = printing && writeln!(out, "{line}").is_ok();
        }
        worst = worst.max(verdict);
    }
    worst
}

/// The verdict and the lines to print for one file.
pub fn check(path: &PathBuf) -> (Verdict, Vec<String>) {
    let name = path.display().to_string();
    let text = match std::fs::read(path) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) => {
            return (
                Verdict::Unreadable,
                vec![format!("{name}: cannot read: {e}")],
            );
        }
    };
    let mut parsed = match parse(&name, &text) {
        Ok(parsed) => parsed,
        Err(e) => return (Verdict::Unreadable, vec![e.to_string()]),
    };
    // Load with a lenient outside policy, so every vertex outside is listed, not only the first.
    let strict = parsed.outside == Outside::Error;
    parsed.outside = Outside::Extrapolate;
    let image = match &parsed.sprite {
        Some(sprite) => match std::fs::read(sibling(&name, &sprite.image)) {
            Ok(bytes) => Some(bytes),
            Err(e) => {
                let image = sibling(&name, &sprite.image);
                return (
                    Verdict::Unreadable,
                    vec![format!("{name}: sprite `{image}`: {e}")],
                );
            }
        },
        None => None,
    };
    let rig = match Rig::from_file(&name, parsed, image.as_deref()) {
        Ok(rig) => rig,
        Err(
            e @ (CageFileError::Io { .. }
            | CageFileError::Syntax { .. }
            | CageFileError::Sprite {
                source: SpriteError::Decode(_),
                ..
            }),
        ) => {
            return (Verdict::Unreadable, vec![e.to_string()]);
        }
        Err(e) => return (Verdict::Problems, vec![e.to_string()]),
    };
    let mut lines = Vec::new();
    for problem in &rig.warnings {
        let allowed = matches!(problem, Problem::VertexOutside { .. }) && !strict;
        let note = if allowed {
            " (allowed by `outside`)"
        } else {
            ""
        };
        lines.push(format!("{name}: mesh: {problem}{note}"));
    }
    lines.extend(
        triangle_orientation(&rig)
            .into_iter()
            .map(|l| format!("{name}: mesh: {l}")),
    );
    for p in rig.clip_problems(8) {
        let at = match p.key {
            Some(k) => format!("key {k} (t = {})", p.time),
            None => format!("between keys, at t = {:.3}", p.time),
        };
        lines.push(format!(
            "{name}: clip `{}` {at}: posed cage: {}",
            p.clip, p.problem
        ));
    }
    let verdict = if lines.is_empty() {
        Verdict::Clean
    } else {
        Verdict::Problems
    };
    if verdict == Verdict::Clean {
        let orientation = if rig.cage.is_counter_clockwise() {
            "counter-clockwise"
        } else {
            "clockwise"
        };
        lines.push(format!(
            "{name}: ok: {} cage vertices ({orientation}), {} mesh vertices, {} triangles, {} clips",
            rig.cage.len(),
            rig.positions.len(),
            rig.triangles.len(),
            rig.clips.len()
        ));
    }
    (verdict, lines)
}

/// Triangles with no area, and triangles wound against the majority (the pose checks compare each
/// triangle with its rest orientation, so a mixed mesh is almost always a mistake).
fn triangle_orientation(rig: &Rig) -> Vec<String> {
    let area = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|v| rig.positions[v as usize].as_dvec2());
        (b - a).perp_dot(c - a)
    };
    let areas: Vec<f64> = rig.triangles.iter().map(area).collect();
    let scale = rig.cage.diagonal().powi(2) * 1e-12;
    let ccw = areas.iter().filter(|&&a| a > scale).count();
    let cw = areas.iter().filter(|&&a| a < -scale).count();
    let majority_ccw = ccw >= cw;
    let mut lines = Vec::new();
    for (t, a) in areas.iter().enumerate() {
        if a.abs() <= scale {
            lines.push(format!("triangle {t} has no area"));
        } else if (*a > 0.0) != majority_ccw {
            let (this, other) = if majority_ccw {
                ("clockwise", "counter-clockwise")
            } else {
                ("counter-clockwise", "clockwise")
            };
            lines.push(format!(
                "triangle {t} is {this}, against {} {other} triangles",
                ccw.max(cw)
            ));
        }
    }
    lines
}
