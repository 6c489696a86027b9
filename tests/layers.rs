//! The crate's layers, written down and held: each top-level module of `src/` may name (in code,
//! comments aside) only the modules its row of [`LAYERS`] allows, and no two files of one folder
//! name each other in a circle. The harness (`experiment`) knows the `Study` contract, the
//! settings vocabulary and the data files, not the arm, the model or the simulator.
//!
//! [`KNOWN`] lists the crossings not yet removed (issue 34, item 2): the test fails on any
//! crossing or circle not in it, and on an entry of it that no longer occurs, so the list only
//! shrinks.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::common::{root, rust_files};

/// Module → the modules it may name, bottom to top.
const LAYERS: &[(&str, &[&str])] = &[
    ("util", &[]),
    ("mujoco", &[]),
    ("optim", &[]),
    ("data", &["util"]),
    ("dynamics", &[]),
    ("gp", &["optim", "util"]),
    ("model", &["dynamics", "gp", "optim", "util", "data"]),
    ("env", &["dynamics", "mujoco", "util"]),
    (
        "control",
        &["dynamics", "gp", "optim", "util", "model", "env"],
    ),
    ("plan", &["control", "dynamics", "util", "model", "env"]),
    (
        "error",
        &[
            "control", "data", "env", "gp", "model", "mujoco", "optim", "plan", "util",
        ],
    ),
    (
        "agent",
        &[
            "control", "dynamics", "env", "error", "model", "plan", "util", "gp", "optim",
        ],
    ),
    ("experiment", &["data", "error", "util"]),
    (
        "studies",
        &[
            "agent",
            "control",
            "dynamics",
            "env",
            "error",
            "experiment",
            "gp",
            "model",
            "mujoco",
            "optim",
            "plan",
            "util",
            "data",
        ],
    ),
];

/// Crossings still there: (file, module it names).
const KNOWN: &[(&str, &str)] = &[
    // Figures read the run's MJCF for joint kinds, and Fig. 5 applies C5a's dominance rule:
    // both belong behind the `Study` contract.
    ("src/experiment/plot/units.rs", "env"),
    ("src/experiment/plot/units.rs", "mujoco"),
    ("src/experiment/plot/fig5.rs", "model"),
];

/// Pairs of files of one folder still in a circle (each pair sorted; a pair is listed when each
/// file reaches the other through the folder's files).
const KNOWN_CIRCLES: &[&[&str]] = &[
    &["src/env/arm.rs", "src/env/safety.rs"],
    &["src/experiment/identity.rs", "src/experiment/provenance.rs"],
    &["src/experiment/identity.rs", "src/experiment/runner.rs"],
    &["src/experiment/identity.rs", "src/experiment/spec.rs"],
    &["src/experiment/overrides.rs", "src/experiment/profile.rs"],
    &["src/experiment/overrides.rs", "src/experiment/registry.rs"],
    &["src/experiment/overrides.rs", "src/experiment/study.rs"],
    &["src/experiment/provenance.rs", "src/experiment/run_dir.rs"],
    &["src/experiment/provenance.rs", "src/experiment/runner.rs"],
    &["src/experiment/registry.rs", "src/experiment/study.rs"],
    &["src/experiment/run_dir.rs", "src/experiment/runner.rs"],
    &["src/experiment/runner.rs", "src/experiment/spec.rs"],
    &["src/studies/baselines.rs", "src/studies/common.rs"],
];

/// The file's code without its comments (line comments, and `//` doc lines) and without its
/// unit tests (a `#[cfg(test)] mod tests` at its end may use any layer, as the integration
/// tests do).
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines()
        .map(|l| {
            let t = l.trim_start();
            if t.starts_with("//") {
                ""
            } else {
                match l.find(" //") {
                    Some(i) if !l[..i].contains('"') => &l[..i],
                    _ => l,
                }
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The identifiers after each `prefix` (`crate::env::arm::X` with prefix `crate::` gives
/// `["env", "arm", "X"]`).
fn paths_after<'a>(code: &'a str, prefix: &str) -> Vec<Vec<&'a str>> {
    code.match_indices(prefix)
        .filter(|(i, _)| {
            *i == 0
                || !code.as_bytes()[i - 1].is_ascii_alphanumeric() && code.as_bytes()[i - 1] != b'_'
        })
        .map(|(i, _)| {
            let rest = &code[i + prefix.len()..];
            let end = rest
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(rest.len());
            rest[..end].split("::").filter(|s| !s.is_empty()).collect()
        })
        .collect()
}

/// `src/<top>/...` or `src/<top>.rs` → `top` (None for `lib.rs`, `main.rs`).
fn top_module(rel: &Path) -> Option<String> {
    let mut parts = rel.iter().skip(1);
    let first = parts.next()?.to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    (!["lib", "main"].contains(&name)).then(|| name.to_string())
}

#[test]
fn every_import_stays_in_its_layer_and_no_files_form_a_circle() {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let layers: BTreeMap<&str, &[&str]> = LAYERS.iter().copied().collect();
    let mut crossings: BTreeSet<(String, String)> = BTreeSet::new();
    // Edges between sibling files of one folder (mod.rs aside: a folder's mod.rs re-exports its
    // files, which is no circle).
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(root()).unwrap().to_path_buf();
        let Some(top) = top_module(&rel) else {
            continue;
        };
        if top == "cli" {
            continue;
        }
        let allowed = layers
            .get(top.as_str())
            .unwrap_or_else(|| panic!("src/{top}: not in the layer table; give it a row"));
        let code = code_of(&std::fs::read_to_string(f).unwrap());
        for p in paths_after(&code, "crate::") {
            // The crate root re-exports the error module's `Error` and `Result`.
            let Some(m) = p.first().map(|m| match *m {
                "Error" | "Result" => "error",
                m => m,
            }) else {
                continue;
            };
            if m != top && !allowed.contains(&m) {
                crossings.insert((rel.display().to_string(), m.to_string()));
            }
            // crate::<top>::<file>::...: a file of this folder?
            if m == top && p.len() > 1 {
                let sib = f.with_file_name(format!("{}.rs", p[1]));
                if f.parent().unwrap() == src.join(&top) && sib.is_file() && sib != *f {
                    edges.entry(f.clone()).or_default().insert(sib);
                }
            }
        }
        for p in paths_after(&code, "super::") {
            let Some(name) = p.first() else { continue };
            let sib = f.with_file_name(format!("{name}.rs"));
            if f.file_name().unwrap() != "mod.rs" && sib.is_file() && sib != *f {
                edges.entry(f.clone()).or_default().insert(sib);
            }
        }
    }
    let known: BTreeSet<(String, String)> = KNOWN
        .iter()
        .map(|(f, m)| (f.to_string(), m.to_string()))
        .collect();
    ratchet(
        &crossings,
        &known,
        "imports across layers (file, module); see LAYERS",
        "KNOWN",
    );
    // Circles: two sibling files that reach each other.
    let reach = |a: &PathBuf, b: &PathBuf| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![a.clone()];
        while let Some(x) = todo.pop() {
            if &x == b {
                return true;
            }
            if seen.insert(x.clone()) {
                todo.extend(edges.get(&x).into_iter().flatten().cloned());
            }
        }
        false
    };
    let mut circles: BTreeSet<Vec<String>> = BTreeSet::new();
    for (a, outs) in &edges {
        for b in outs {
            if reach(b, a) {
                let mut pair = vec![
                    a.strip_prefix(root()).unwrap().display().to_string(),
                    b.strip_prefix(root()).unwrap().display().to_string(),
                ];
                pair.sort();
                circles.insert(pair);
            }
        }
    }
    let known_circles: BTreeSet<Vec<String>> = KNOWN_CIRCLES
        .iter()
        .map(|c| c.iter().map(|s| s.to_string()).collect())
        .collect();
    ratchet(
        &circles,
        &known_circles,
        "files that name each other in a circle",
        "KNOWN_CIRCLES",
    );
}

/// `found` equals the `list` of known cases: nothing new (`what`), nothing listed that is gone.
fn ratchet<T: Ord + std::fmt::Debug>(
    found: &BTreeSet<T>,
    known: &BTreeSet<T>,
    what: &str,
    list: &str,
) {
    let new: Vec<_> = found.difference(known).collect();
    let gone: Vec<_> = known.difference(found).collect();
    assert!(new.is_empty(), "{what}: {new:?}");
    assert!(
        gone.is_empty(),
        "{list} lists cases that are gone: {gone:?}; remove them"
    );
}

#[test]
fn the_scanner_reads_code_not_comments() {
    let code = code_of("use crate::env::Arm; // crate::mujoco here is a comment\n/// [`crate::model`]\nlet x = super::safety::f();");
    assert_eq!(paths_after(&code, "crate::"), vec![vec!["env", "Arm"]]);
    assert_eq!(paths_after(&code, "super::"), vec![vec!["safety", "f"]]);
    assert_eq!(
        top_module(Path::new("src/env/arm.rs")).as_deref(),
        Some("env")
    );
    assert_eq!(
        top_module(Path::new("src/error.rs")).as_deref(),
        Some("error")
    );
    assert_eq!(top_module(Path::new("src/lib.rs")), None);
}
