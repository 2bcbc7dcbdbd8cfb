//! `docs/guide.md` and the README run as written: every `$ harmonic-cage ...` line of their
//! text blocks, in a folder set up as the guide says (`hero.png`, the example rig in `reference/`), each printing
//! exactly the lines the guide shows under it (`…` in a shown line stands for any text: a time).

use std::path::Path;
use std::process::Command;

use crate::commands::{Scratch, scratch, stderr};

/// The guide's commands, each with the lines it should print, in order.
fn commands(guide: &str) -> Vec<(String, Vec<String>)> {
    let mut commands: Vec<(String, Vec<String>)> = Vec::new();
    // Inside a text block, and whether a command of this block is open (lines before a block's
    // first `$` are a listing, not a command's output).
    let (mut in_text, mut open) = (false, false);
    for line in guide.lines() {
        if line.starts_with("```") {
            in_text = line == "```text";
            open = false;
            continue;
        }
        if !in_text {
            continue;
        }
        if let Some(command) = line.strip_prefix("$ ") {
            commands.push((command.to_string(), Vec::new()));
            open = true;
        } else if open && let Some((_, lines)) = commands.last_mut() {
            lines.push(line.to_string());
        }
    }
    commands
}

/// Whether `line` is `shown`, where each `…` in `shown` matches any text.
fn matches(shown: &str, line: &str) -> bool {
    let pieces: Vec<&str> = shown.split('…').collect();
    let (first, last) = (pieces[0], pieces[pieces.len() - 1]);
    if pieces.len() == 1 {
        return shown == line;
    }
    let Some(mut rest) = line.strip_prefix(first) else {
        return false;
    };
    for piece in &pieces[1..pieces.len() - 1] {
        match rest.find(piece) {
            Some(at) => rest = &rest[at + piece.len()..],
            None => return false,
        }
    }
    rest.len() >= last.len() && rest.ends_with(last)
}

#[test]
fn the_guide_runs_as_written() {
    let dir = run_as_written("docs/guide.md", 5);
    // What the commands wrote is there: the rig, its preview, frames, baked weights.
    for file in [
        "hero.cage.ron",
        "hero.preview.png",
        "walk-003.png",
        "hero.cage.weights",
    ] {
        assert!(dir.join(file).exists(), "{file}");
    }
}

/// The README's `new` example too.
#[test]
fn the_readme_runs_as_written() {
    let dir = run_as_written("README.md", 1);
    assert!(dir.join("hero.cage.ron").exists());
}

/// Runs the `$ harmonic-cage` lines of the workspace's `document` (at least `least` of them) in
/// a fresh folder set up as the guide says, checking what each prints; returns the folder.
fn run_as_written(document: &str, least: usize) -> Scratch {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let text = std::fs::read_to_string(root.join(document)).unwrap();
    let dir = scratch("guide");
    let assets = root.join("assets");
    std::fs::copy(assets.join("character.png"), dir.join("hero.png")).unwrap();
    std::fs::create_dir(dir.join("reference")).unwrap();
    for file in ["character.cage.ron", "character.png"] {
        std::fs::copy(assets.join(file), dir.join("reference").join(file)).unwrap();
    }
    let commands = commands(&text);
    assert!(commands.len() >= least, "{document}: {commands:?}");
    for (command, shown) in &commands {
        let mut words = command.split_whitespace();
        assert_eq!(words.next(), Some("harmonic-cage"), "{command}");
        let out = Command::new(env!("CARGO_BIN_EXE_harmonic-cage"))
            .args(words)
            .current_dir(&*dir)
            .output()
            .unwrap();
        let printed = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "{command}: {printed}{}", stderr(&out));
        let lines: Vec<&str> = printed.lines().collect();
        assert_eq!(lines.len(), shown.len(), "{command} printed:\n{printed}");
        for (line, shown) in lines.iter().zip(shown) {
            assert!(
                matches(shown, line),
                "{document}: {command}:\n  shown   {shown}\n  printed {line}"
            );
        }
    }
    dir
}

#[test]
fn an_ellipsis_stands_for_any_text_and_nothing_else_differs() {
    assert!(matches("in … s -> x", "in 0.10 s -> x"));
    assert!(matches("in … s -> x", "in  s -> x"));
    assert!(!matches("in … s -> x", "in 0.10 s -> y"));
    assert!(!matches("a", "ab"));
    assert!(matches("…", "anything"));
    assert!(!matches("a…a", "a"));
}
