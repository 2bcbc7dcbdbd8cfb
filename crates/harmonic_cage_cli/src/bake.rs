//! `harmonic-cage bake`: solves a rig file's binding and writes the baked weights next to it, where
//! the Bevy plugin picks them up instead of solving.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use harmonic_cage::{Progress, bind_with_progress, write_baked};
use harmonic_cage_rig::{Character, Rig};
use indicatif::{ProgressBar, ProgressStyle};

use crate::input::InputError;

/// Bakes every part of the file (one-part files: the file's one binding) next to it, or to
/// `out` for a one-part file.
pub fn run(rig_path: &Path, out: Option<PathBuf>, memory_budget: u64) -> Result<(), InputError> {
    let limits = harmonic_cage_rig::Limits {
        memory_budget,
        ..Default::default()
    };
    let character = Character::load(rig_path, &limits)?;
    if out.is_some() && character.parts.len() > 1 {
        return Err(format!(
            "{}: a layered file bakes one weights file per part, next to it: `--out` names one",
            rig_path.display()
        )
        .into());
    }
    for (k, part) in character.parts.iter().enumerate() {
        let out = out
            .clone()
            .unwrap_or_else(|| PathBuf::from(character.baked_path(k)));
        bake(&part.rig, &out)?;
    }
    Ok(())
}

/// Solves `rig`'s binding of every bound point and writes it to `out`.
fn bake(rig: &Rig, out: &Path) -> Result<(), InputError> {
    let progress = Progress::new();
    let started = Instant::now();
    let (binding, _) = std::thread::scope(|scope| {
        let solve = scope
            .spawn(|| bind_with_progress(&rig.cage, &rig.bound_points(), &rig.settings, &progress));
        report_progress(&progress, || solve.is_finished());
        solve.join().expect("the solve thread does not panic")
    })
    .map_err(|e| format!("{}: {e}", rig.name))?;
    let bytes = write_baked(&binding, rig.bake_key()).map_err(|e| format!("{}: {e}", rig.name))?;
    std::fs::write(out, &bytes).map_err(|e| format!("{}: {e}", out.display()))?;
    writeln!(
        std::io::stdout(),
        "{}: {} mesh vertices{}{} x {} cage vertices, {:?} in {:.2} s -> {} ({} bytes)",
        rig.name,
        rig.positions.len(),
        match rig.rigging.sockets.len() {
            0 => String::new(),
            n => format!(" and {n} sockets"),
        },
        match rig.carried.len() / 3 {
            0 => String::new(),
            n => format!(" and {n} carried cage vertices"),
        },
        binding.cage_vertices(),
        rig.settings.method,
        started.elapsed().as_secs_f64(),
        out.display(),
        bytes.len()
    )?;
    Ok(())
}

/// A progress bar on a terminal; plain `progress NN%` lines (at most one per 10 %) otherwise, so
/// logs stay readable.
fn report_progress(progress: &Progress, finished: impl Fn() -> bool) {
    let terminal = std::io::stderr().is_terminal();
    let bar = terminal.then(|| {
        let bar = ProgressBar::new(100);
        bar.set_style(
            ProgressStyle::with_template("{spinner} solving [{bar:40}] {pos}% {elapsed}")
                .expect("a valid template")
                .progress_chars("=> "),
        );
        bar
    });
    let mut last_line = 0;
    loop {
        let done = finished();
        let percent = (progress.get() * 100.0).round() as u64;
        match &bar {
            Some(bar) => bar.set_position(percent),
            None => {
                while last_line + 10 <= percent {
                    last_line += 10;
                    eprintln!("progress {last_line}%");
                }
            }
        }
        if done {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
}
