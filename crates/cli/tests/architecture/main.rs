//! The shape of the workspace, checked: the crates depend on each other only down the layers
//! (geometry ← servo, vision, results ← sim ← report ← cli; report never on sim; the Python
//! module `python/` beside cli, on anything but cli), no source file
//! is longer than 600 lines, and the files of each crate import each other without circles.
//!
//! The import graph is read from the sources: an edge goes from a file to the file that defines
//! an item it names (`use crate::…`, `use super::…`, a child module's path, or a `crate::`/
//! `super::` path in code), re-exports (`pub use`) followed to the definition; `mod` and `pub
//! use` lines themselves are declarations, not uses, and test code (`tests.rs` files,
//! `#[cfg(test)] mod tests { … }` blocks) is left out. `cargo test --test architecture --
//! --nocapture` prints each crate's graph size and any circle.

mod imports;

use imports::{circles, import_graph, parse_file};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const WORKSPACE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

/// Each crate folder, the workspace crates its library may depend on, and those it must not.
const LAYERS: &[(&str, &[&str])] = &[
    ("geometry", &[]),
    ("servo", &["geometry"]),
    ("vision", &["geometry"]),
    ("results", &["geometry"]),
    ("sim", &["geometry", "servo", "vision", "results"]),
    ("report", &["results"]),
    (
        "cli",
        &["geometry", "servo", "vision", "results", "sim", "report"],
    ),
    (
        "python",
        &["geometry", "servo", "vision", "results", "sim", "report"],
    ),
];

/// A crate's folder: `crates/<name>`, or `python/` for the Python module.
fn crate_dir(krate: &str) -> PathBuf {
    match krate {
        "python" => Path::new(WORKSPACE).join("python"),
        _ => Path::new(WORKSPACE).join("crates").join(krate),
    }
}

/// The longest a source file may be.
const MAX_LINES: usize = 600;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
}

/// The workspace crates a crate's library depends on (its `[dependencies]` table).
fn dependencies(krate: &str) -> BTreeSet<String> {
    let manifest = crate_dir(krate).join("Cargo.toml");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut deps = BTreeSet::new();
    let mut in_deps = false;
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
            continue;
        }
        if !in_deps {
            continue;
        }
        let name = line.split(['.', '=', ' ']).next().unwrap_or("");
        if LAYERS.iter().any(|(c, _)| *c == name) {
            deps.insert(name.to_string());
        }
    }
    deps
}

#[test]
fn crates_depend_only_down_the_layers() {
    for (krate, allowed) in LAYERS {
        let deps = dependencies(krate);
        println!("{krate} -> {deps:?}");
        for d in &deps {
            assert!(
                allowed.contains(&d.as_str()),
                "crates/{krate} depends on {d}, which is not below it"
            );
        }
    }
    assert!(!dependencies("report").contains("sim"));
    assert!(!dependencies("python").contains("cli"));
}

#[test]
fn no_source_file_is_longer_than_600_lines() {
    let mut longest = (0, PathBuf::new());
    let mut too_long = Vec::new();
    for (krate, _) in LAYERS {
        let dir = crate_dir(krate);
        let mut paths = Vec::new();
        rust_files(&dir, &mut paths);
        for p in paths {
            let lines = std::fs::read_to_string(&p).unwrap().lines().count();
            let rel = p.strip_prefix(WORKSPACE).unwrap_or(&p).to_path_buf();
            if lines > longest.0 {
                longest = (lines, rel.clone());
            }
            if lines > MAX_LINES {
                too_long.push(format!("{} ({lines} lines)", rel.display()));
            }
        }
    }
    println!(
        "longest source file: {} ({} lines)",
        longest.1.display(),
        longest.0
    );
    assert!(too_long.is_empty(), "over {MAX_LINES} lines: {too_long:?}");
}

#[test]
fn no_import_circles_between_the_files_of_a_crate() {
    let mut found = Vec::new();
    for (krate, _) in LAYERS {
        let graph = import_graph(&crate_dir(krate).join("src"));
        let edge_count: usize = graph.values().map(BTreeSet::len).sum();
        let cycles = circles(&graph);
        println!(
            "{krate}: {} files, {edge_count} import edges, {}",
            graph.len(),
            if cycles.is_empty() {
                "no circles".to_string()
            } else {
                format!("circles: {cycles:?}")
            }
        );
        found.extend(cycles.into_iter().map(|c| format!("{krate}: {c:?}")));
    }
    assert!(found.is_empty(), "import circles: {found:#?}");
}

/// The checker finds a circle where there is one (and none in a chain).
#[test]
fn the_circle_check_can_fail() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut edge = |a: &str, b: &str| {
        g.entry(a.into()).or_default().insert(b.into());
        g.entry(b.into()).or_default();
    };
    edge("a.rs", "b.rs");
    edge("b.rs", "c.rs");
    assert!(circles(&g).is_empty());
    g.get_mut("c.rs").unwrap().insert("a.rs".into());
    assert_eq!(circles(&g), vec![vec!["a.rs", "b.rs", "c.rs"]]);
    // and the parser sees a re-export followed to its definition
    let dir = std::env::temp_dir().join("architecture-check");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("m")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod m;\npub use m::Thing;\n").unwrap();
    std::fs::write(dir.join("m.rs"), "mod inner;\npub use inner::Thing;\n").unwrap();
    std::fs::write(
        dir.join("m/inner.rs"),
        "use crate::Thing;\npub struct Thing;\n",
    )
    .unwrap();
    let f = parse_file(&dir, &dir.join("m/inner.rs"));
    assert_eq!(f.items.iter().collect::<Vec<_>>(), ["Thing"]);
    assert_eq!(f.uses[0], ["crate", "Thing"]);
    let lib = parse_file(&dir, &dir.join("lib.rs"));
    assert_eq!(lib.reexports["Thing"], ["m", "Thing"]);
    assert!(lib.uses.is_empty());
}
