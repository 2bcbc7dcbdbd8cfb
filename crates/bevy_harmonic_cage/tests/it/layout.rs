//! The crate's layout as its docs describe it: its top-level modules import each other in one
//! direction only (no two import each other, directly or around a circle), and the module tree
//! in the crate docs names exactly the modules there are.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const SRC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/src");

/// Every `.rs` file under `dir`.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
    files
}

/// The top-level module a source file belongs to (`solve/mod.rs` -> `solve`), `None` for lib.rs.
fn module_of(file: &Path) -> Option<String> {
    let relative = file.strip_prefix(SRC).unwrap();
    let first = relative.components().next()?.as_os_str().to_string_lossy();
    (first != "lib.rs").then(|| first.trim_end_matches(".rs").to_string())
}

/// The top-level modules `text` names through `crate::` paths (doc comments and strings count
/// too: a doc link to another module is a dependency of its reader).
fn imports(text: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for (at, _) in text.match_indices("crate::") {
        let rest = &text[at + "crate::".len()..];
        let name: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect();
        // `crate::Name` (a re-export at the root) is not a module.
        if name.chars().next().is_some_and(|c| c.is_ascii_lowercase()) {
            found.insert(name);
        }
    }
    found
}

/// Module -> the modules it imports, from the code (not the docs' prose: only `use` lines and
/// paths outside comments).
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in sources(Path::new(SRC)) {
        let Some(module) = module_of(&file) else {
            continue;
        };
        let text = std::fs::read_to_string(&file).unwrap();
        let code: String = text
            .lines()
            .filter(|line| !line.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let entry = graph.entry(module.clone()).or_default();
        entry.extend(imports(&code).into_iter().filter(|m| *m != module));
    }
    graph
}

/// A circle of imports through `from`, if there is one.
fn circle(
    graph: &BTreeMap<String, BTreeSet<String>>,
    from: &str,
    path: &mut Vec<String>,
) -> Option<Vec<String>> {
    if let Some(at) = path.iter().position(|m| m == from) {
        let mut found = path[at..].to_vec();
        found.push(from.to_string());
        return Some(found);
    }
    path.push(from.to_string());
    for next in graph.get(from).into_iter().flatten() {
        if let Some(found) = circle(graph, next, path) {
            return Some(found);
        }
    }
    path.pop();
    None
}

#[test]
fn the_modules_import_each_other_in_one_direction() {
    let graph = graph();
    assert!(
        graph.len() >= 10,
        "the crate's modules were found: {graph:?}"
    );
    for module in graph.keys() {
        if let Some(found) = circle(&graph, module, &mut Vec::new()) {
            panic!("an import circle: {}", found.join(" -> "));
        }
    }
}

#[test]
fn the_crate_docs_module_tree_names_every_module() {
    let lib = std::fs::read_to_string(Path::new(SRC).join("lib.rs")).unwrap();
    let declared: BTreeSet<String> = lib
        .lines()
        .filter_map(|line| {
            let line = line.trim();
            let rest = line
                .strip_prefix("pub mod ")
                .or_else(|| line.strip_prefix("mod "))?;
            Some(rest.trim_end_matches(';').to_string())
        })
        .filter(|name| name != "prelude" && !name.contains('{'))
        .collect();
    let tree = lib
        .split("//! ## Modules")
        .nth(1)
        .and_then(|rest| rest.split("//! ```text").nth(1))
        .and_then(|rest| rest.split("//! ```").next())
        .expect("the crate docs have a module tree");
    let documented: BTreeSet<String> = tree
        .lines()
        .filter_map(|line| {
            let name = line.trim_start_matches("//!").trim_start();
            let word: String = name
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // Continuation lines are indented past the names' column.
            let indented = line.trim_start_matches("//!").starts_with("  ");
            (!word.is_empty() && !indented).then_some(word)
        })
        .collect();
    assert_eq!(documented, declared, "the crate docs' module tree");
}

#[test]
fn the_import_reader_sees_module_paths_only() {
    let found = imports("use crate::solve::Bound; use crate::CageRig; crate::pose::CagePose");
    assert_eq!(
        found,
        BTreeSet::from(["pose".to_string(), "solve".to_string()])
    );
}
