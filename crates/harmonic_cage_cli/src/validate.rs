//! `harmonic-cage validate`: one line per problem in each file; exit 0 clean, 1 problems, 2 unreadable.

use std::io::Write;
use std::path::PathBuf;

use harmonic_cage::{Outside, human_bytes};
use harmonic_cage_rig::{
    AlphaMask, CageFileError, Character, Limits, Masks, Rig, SpriteError, parse_bytes, quoted,
    sibling,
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
    let policies: Vec<Outside> = if parsed.parts.is_empty() {
        vec![std::mem::replace(&mut parsed.outside, Outside::Extrapolate)]
    } else {
        parsed
            .parts
            .iter_mut()
            .map(|p| std::mem::replace(&mut p.outside, Outside::Extrapolate))
            .collect()
    };
    // Each part's pictures, read here so an unreadable one is its own verdict.
    let parts: Vec<(String, harmonic_cage_rig::CageFile)> = if parsed.parts.is_empty() {
        vec![(name.clone(), parsed.clone())]
    } else {
        parsed
            .parts
            .iter()
            .map(|p| {
                (
                    format!("{name}: part {}", quoted(&p.name)),
                    p.to_file(parsed.version),
                )
            })
            .collect()
    };
    let mut masks = Vec::with_capacity(parts.len());
    for (label, part) in &parts {
        let mut part_masks = Masks::default();
        if let Some(sprite) = &part.sprite {
            let images = std::iter::once((None, &sprite.image)).chain(
                part.attachments
                    .iter()
                    .filter_map(|(n, a)| a.image.as_ref().map(|i| (Some(n), i))),
            );
            for (attachment, image_name) in images {
                let image = sibling(&name, image_name);
                let bytes = match std::fs::read(&image) {
                    Ok(bytes) => bytes,
                    Err(e) => {
                        return (
                            Verdict::Unreadable,
                            vec![format!("{label}: sprite `{image}`: {e}")],
                        );
                    }
                };
                match AlphaMask::from_png(&bytes, &limits) {
                    Ok(mask) => match attachment {
                        None => part_masks.sprite = Some(mask),
                        Some(n) => {
                            part_masks.attachments.insert(n.clone(), mask);
                        }
                    },
                    Err(source) => {
                        let e = CageFileError::Sprite {
                            file: label.clone(),
                            image: image_name.clone(),
                            source,
                        };
                        return (verdict_of(&e), vec![e.to_string()]);
                    }
                }
            }
        }
        masks.push(part_masks);
    }
    let mut character = match Character::from_file_with_masks(&name, parsed, &masks, &limits) {
        Ok(character) => character,
        Err(e) => return (verdict_of(&e), vec![e.to_string()]),
    };
    let mut lines = Vec::new();
    let mut notes = Vec::new();
    let mut summaries = Vec::new();
    for (k, policy) in policies.into_iter().enumerate() {
        // The file's own policy again: it is part of the key baked weights were made for.
        let rig = &mut character.parts[k].rig;
        rig.settings.outside = policy;
        rig.file.outside = policy;
        let rig = &character.parts[k].rig;
        if let Some(line) = texture_problem(rig, &name, &limits) {
            return (Verdict::Unreadable, vec![line]);
        }
        let report = report(rig, &character.baked_path(k));
        lines.extend(report.problems);
        notes.extend(report.notes);
        summaries.push(report.summary);
    }
    let verdict = if lines.is_empty() {
        Verdict::Clean
    } else {
        Verdict::Problems
    };
    lines.extend(notes);
    if verdict == Verdict::Clean {
        if character.file.parts.is_empty() {
            lines.push(format!("{name}: ok: {}", summaries[0]));
        } else {
            let order: Vec<String> = character.parts.iter().map(|p| quoted(&p.name)).collect();
            lines.push(format!(
                "{name}: ok: {} parts, back to front {}",
                character.parts.len(),
                order.join(", ")
            ));
            for (part, summary) in character.parts.iter().zip(summaries) {
                lines.push(format!("{}: ok: {summary}", part.rig.name));
            }
        }
    }
    (verdict, lines)
}

/// Whether a refusal means the file (or its image) could not be read at all, or was read and
/// is wrong.
fn verdict_of(e: &CageFileError) -> Verdict {
    match e {
        CageFileError::Io { .. }
        | CageFileError::Syntax { .. }
        | CageFileError::Encoding { .. }
        | CageFileError::Sprite {
            source: SpriteError::Image(_),
            ..
        } => Verdict::Unreadable,
        _ => Verdict::Problems,
    }
}

/// What one rig (a one-part file, or one part) gives the report.
struct Report {
    /// Lines that make the file fail.
    problems: Vec<String>,
    /// Lines allowed by the file's own settings.
    notes: Vec<String>,
    /// What the `ok` line says of it.
    summary: String,
}

/// The rig's findings, which the plugin reports in the same words when it binds the rig, its
/// baked weights at `baked` judged as the game judges them, and its summary: sizes and the
/// solve's estimate (or the baked weights that replace it).
fn report(rig: &Rig, baked: &str) -> Report {
    let name = &rig.name;
    let (problems, notes): (Vec<_>, Vec<_>) =
        rig.findings().into_iter().partition(|f| f.is_problem());
    let mut problems: Vec<String> = problems.iter().map(|f| format!("{name}: {f}")).collect();
    let notes: Vec<String> = notes.iter().map(|f| format!("{name}: {f}")).collect();
    let baked_note = match std::fs::read(baked) {
        Ok(bytes) => match rig.read_baked(&bytes) {
            Ok(_) => Some(format!("baked weights `{baked}` match")),
            Err(e) => {
                problems.push(format!(
                    "{name}: baked weights `{baked}`: {e} (the game solves instead)"
                ));
                None
            }
        },
        Err(_) => None,
    };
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
    // Attachments by name, when there are any (most files have none).
    let attachments = match rig.attachments.len() {
        0 => String::new(),
        n => format!(
            ", {n} attachment{} ({})",
            if n == 1 { "" } else { "s" },
            rig.attachments
                .keys()
                .map(|a| quoted(a))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    Report {
        problems,
        notes,
        summary: format!(
            "{} cage vertices ({orientation}), {} mesh vertices, {} triangles, {} clips\
             {attachments}{solve}",
            rig.cage.len(),
            rig.positions.len(),
            rig.triangles.len(),
            rig.clips.len()
        ),
    }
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
    Some(format!("{}: texture `{texture}`: {problem}", rig.name))
}
