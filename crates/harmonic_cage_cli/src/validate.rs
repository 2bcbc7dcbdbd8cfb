//! `harmonic-cage validate`: one line per problem in each file; exit 0 clean, 1 problems, 2 unreadable.

use std::io::Write;
use std::path::PathBuf;

use harmonic_cage::{Outside, human_bytes};
use harmonic_cage_rig::{
    AlphaMask, CageFileError, Limits, Rig, SpriteError, baked_path, parse_bytes, sibling,
};

/// What one file's check found.
#[derive(Debug, PartialEq, Eq, PartialOrd, Ord, Clone, Copy)]
pub enum Verdict {
    Clean = 0,
    Problems = 1,
    Unreadable = 2,
}

/// Checks every file and prints its problems; returns the worst verdict. A reader that stops
/// early (`| head`) ends the printing, not the checking.
pub fn run(files: &[PathBuf], memory_budget: u64) -> Verdict {
    let mut worst = Verdict::Clean;
    let mut out = std::io::stdout().lock();
    let mut printing = true;
    for file in files {
        let (verdict, lines) = check(file, memory_budget);
        for line in lines {
            printing = printing && writeln!(out, "{line}").is_ok();
        }
        worst = worst.max(verdict);
    }
    worst
}

/// The verdict and the lines to print for one file: what the game's loader would refuse (the
/// same checks, through [`Rig::from_file`] with the game's default [`Limits`]), then what it
/// would warn about or fail on later: mesh edges outside the cage, triangles against the
/// majority's winding, clips whose interpolation folds the cage, a baked weights file it would
/// refuse, and the solve's estimated memory and time.
pub fn check(path: &PathBuf, memory_budget: u64) -> (Verdict, Vec<String>) {
    let name = path.display().to_string();
    let limits = Limits {
        memory_budget,
        ..Limits::default()
    };
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) => {
            return (
                Verdict::Unreadable,
                vec![format!("{name}: cannot read: {e}")],
            );
        }
    };
    let mut parsed = match parse_bytes(&name, &bytes) {
        Ok(parsed) => parsed,
        Err(e) => return (Verdict::Unreadable, vec![e.to_string()]),
    };
    // Load with a lenient outside policy, so every vertex outside is listed, not only the first.
    let policy = parsed.outside;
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
    let mut rig = match Rig::from_file(&name, parsed, image.as_deref(), &limits) {
        Ok(rig) => rig,
        Err(
            e @ (CageFileError::Io { .. }
            | CageFileError::Syntax { .. }
            | CageFileError::Encoding { .. }
            | CageFileError::Sprite {
                source: SpriteError::Image(_),
                ..
            }),
        ) => {
            return (Verdict::Unreadable, vec![e.to_string()]);
        }
        Err(e) => return (Verdict::Problems, vec![e.to_string()]),
    };
    // The file's own policy again: it is part of the key baked weights were made for.
    rig.settings.outside = policy;
    rig.file.outside = policy;
    if let Some(line) = texture_problem(&rig, &name, &limits) {
        return (Verdict::Unreadable, vec![line]);
    }
    // Lines that are problems, and notes (allowed by the file's own settings) that are not:
    // the rig's findings, which the plugin reports in the same words when it binds the rig.
    let (problems, notes): (Vec<_>, Vec<_>) =
        rig.findings().into_iter().partition(|f| f.is_problem());
    let mut lines: Vec<String> = problems.iter().map(|f| format!("{name}: {f}")).collect();
    let notes: Vec<String> = notes.iter().map(|f| format!("{name}: {f}")).collect();
    let baked = baked_path(&name);
    let baked_note = match std::fs::read(&baked) {
        Ok(bytes) => match rig.read_baked(&bytes) {
            Ok(_) => Some(format!("baked weights `{baked}` match")),
            Err(e) => {
                lines.push(format!(
                    "{name}: baked weights `{baked}`: {e} (the game solves instead)"
                ));
                None
            }
        },
        Err(_) => None,
    };
    let verdict = if lines.is_empty() {
        Verdict::Clean
    } else {
        Verdict::Problems
    };
    lines.extend(notes);
    if verdict == Verdict::Clean {
        let orientation = if rig.cage.is_counter_clockwise() {
            "counter-clockwise"
        } else {
            "clockwise"
        };
        let solve = match (baked_note, rig.settings.estimate(&rig.cage)) {
            (Some(note), _) => format!("; {note}"),
            (None, Ok(Some(e))) => format!(
                "; solve: {} x {} cells, {:?}, about {} and {}",
                e.cells.0,
                e.cells.1,
                e.solver,
                human_bytes(e.bytes),
                seconds(e.seconds)
            ),
            _ => String::new(),
        };
        lines.push(format!(
            "{name}: ok: {} cage vertices ({orientation}), {} mesh vertices, {} triangles, {} \
             clips{solve}",
            rig.cage.len(),
            rig.positions.len(),
            rig.triangles.len(),
            rig.clips.len()
        ));
    }
    (verdict, lines)
}

/// `0.0123` -> `"12 ms"`, `3.4` -> `"3.4 s"`.
fn seconds(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", (s * 1e3).max(1.0))
    } else {
        format!("{s:.1} s")
    }
}

/// A mesh's texture that is missing, not a PNG, or larger than the limits: the line to print.
/// (A sprite's image is read by [`Rig::from_file`] itself.)
fn texture_problem(rig: &Rig, name: &str, limits: &Limits) -> Option<String> {
    let texture = rig
        .file
        .texture
        .as_deref()
        .filter(|_| rig.file.sprite.is_none())?;
    let path = sibling(name, texture);
    let problem = match std::fs::read(&path) {
        Ok(bytes) => AlphaMask::from_png(&bytes, limits).err()?.to_string(),
        Err(e) => format!("{path}: {e}"),
    };
    // The texture as the file names it, as the game's loader says it.
    Some(format!("{name}: texture `{texture}`: {problem}"))
}
