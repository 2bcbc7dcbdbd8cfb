//! Reading what the commands take: a cage from a `.cage.ron` rig file or from a JSON file with a
//! `"cage"` key (the seed cases), and points from a CSV file.

use std::path::Path;

use glam::DVec2;
use harmonic_cage::Cage;
use harmonic_cage_rig::{Character, Rig, quoted};

/// A cage, and the rig file it came from when it came from one.
pub struct CageInput {
    pub cage: Cage,
    pub rig: Option<Rig>,
}

/// An input error: what the exit-code-2 path prints.
pub type InputError = Box<dyn std::error::Error>;

/// `--memory-budget` (MiB) in bytes: the game's default when not given.
pub fn budget_bytes(mib: Option<u64>) -> u64 {
    mib.map_or(harmonic_cage::DEFAULT_MEMORY_BUDGET, |m| {
        m.saturating_mul(1 << 20)
    })
}

/// Reads a cage from `path`: a rig file when the name ends in `.ron` (loaded with the game's
/// limits, but `memory_budget` bytes for the solve; of a layered file, the cage of the part
/// `part` names), JSON otherwise.
pub fn read_cage(
    path: &Path,
    memory_budget: u64,
    part: Option<&str>,
) -> Result<CageInput, InputError> {
    let name = path.display().to_string();
    if name.ends_with(".ron") {
        let limits = harmonic_cage_rig::Limits {
            memory_budget,
            ..Default::default()
        };
        let character = Character::load(path, &limits)?;
        let names = || {
            let names: Vec<String> = character.parts.iter().map(|p| quoted(&p.name)).collect();
            names.join(", ")
        };
        let k = match part {
            Some(part) => character
                .part(part)
                .ok_or_else(|| format!("{name}: no part {} (parts: {})", quoted(part), names()))?,
            None if character.parts.len() == 1 => 0,
            None => {
                return Err(format!(
                    "{name}: a layered file has a cage per part: name one with `--part` \
                     (parts: {})",
                    names()
                )
                .into());
            }
        };
        let rig = character.parts.into_iter().nth(k).expect("k is a part").rig;
        return Ok(CageInput {
            cage: rig.cage.clone(),
            rig: Some(rig),
        });
    }
    if let Some(part) = part {
        return Err(format!(
            "{name}: `--part {part}` names a part of a layered rig file, and this is not one"
        )
        .into());
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| format!("{name}:{}:{}: {e}", e.line(), e.column()))?;
    let points = value
        .get("cage")
        .ok_or_else(|| format!("{name}: no \"cage\" key"))?;
    let points: Vec<[f64; 2]> = serde_json::from_value(points.clone())
        .map_err(|e| format!("{name}: \"cage\" is not a list of [x, y] pairs: {e}"))?;
    let cage =
        Cage::new(points.into_iter().map(DVec2::from)).map_err(|e| format!("{name}: cage: {e}"))?;
    Ok(CageInput { cage, rig: None })
}

/// Reads `x,y` points, one per line; a first line that is not two numbers is taken as a header.
pub fn read_points(path: &Path) -> Result<Vec<DVec2>, InputError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut points = Vec::new();
    for (index, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("{name}: {e}"))?;
        // The line in the file: csv's own count skips blank lines, and a record's position may
        // be the end of the line before it, so skip line breaks first.
        let line = record.position().map_or(index + 1, |p| {
            let start = (p.byte() as usize).min(text.len());
            let skipped =
                text[start..].len() - text[start..].trim_start_matches(['\r', '\n']).len();
            text[..start + skipped].matches('\n').count() + 1
        });
        if record.iter().all(|f| f.is_empty()) {
            continue;
        }
        let numbers: Vec<Option<f64>> = record.iter().map(|f| f.parse().ok()).collect();
        match numbers.as_slice() {
            [Some(x), Some(y)] if x.is_finite() && y.is_finite() => points.push(DVec2::new(*x, *y)),
            // A header is a first line with no number in it; a mistyped first point is an error.
            fields if index == 0 && fields.iter().all(Option::is_none) => continue,
            _ => {
                return Err(format!(
                    "{name}:{line}: expected two finite numbers `x,y`, got `{}`",
                    record.iter().collect::<Vec<_>>().join(",")
                )
                .into());
            }
        }
    }
    Ok(points)
}
