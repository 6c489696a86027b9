//! Every number that work scales with has a documented bound: the Bounds table of
//! `docs/FORMATS.md` is read here, each spec key it lists is set just above its bound in every
//! experiment that has it (`run <exp> --print-spec --set key=...`), and the run must stop with
//! exit 2 and one line naming the key and the bound. Every integer or list key of every resolved
//! spec must be in that table or in the table of keys no work scales with. The file inputs (the
//! MJCF's timestep and joints, a CSV's width, length and size) are tested by hand below.

use std::collections::BTreeSet;
use std::path::Path;

use assert_cmd::Command;

use crate::common;
use crate::spec_keys;

fn bin() -> Command {
    Command::cargo_bin("sensorimotor").expect("binary built")
}

/// Runs the binary from the crate root; returns (exit code, stderr).
fn run(args: &[&str]) -> (Option<i32>, String) {
    let out = bin()
        .current_dir(common::root())
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Expects exit 2 and one error line holding every needle.
fn fails_naming(args: &[&str], needles: &[&str]) {
    let (code, err) = run(args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// One row of the Bounds table: the bound's name, its value (`None`: another key's value), and
/// the backticked tokens of its keys column.
#[derive(Debug)]
struct Row {
    name: String,
    value: Option<u64>,
    tokens: Vec<String>,
}

fn backticked(cell: &str) -> Vec<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// The two tables of `docs/FORMATS.md`'s Bounds section: the bounds, and the keys no work
/// scales with.
fn bounds_tables() -> (Vec<Row>, BTreeSet<String>) {
    let text = std::fs::read_to_string(common::root().join("docs/FORMATS.md")).unwrap();
    let start = text.find("## 8. Bounds").expect("a Bounds section");
    let section = &text[start..];
    let section = &section[..section[3..].find("\n## ").map_or(section.len(), |e| e + 3)];
    let mut tables: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in section.lines() {
        if line.starts_with('|') {
            if !in_table {
                tables.push(Vec::new());
                in_table = true;
            }
            let cells: Vec<String> = line
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            if !cells[0].starts_with("---") {
                tables.last_mut().unwrap().push(cells);
            }
        } else {
            in_table = false;
        }
    }
    assert_eq!(tables.len(), 2, "the Bounds section has two tables");
    let rows = tables[0][1..]
        .iter()
        .map(|c| {
            let digits: String = c[1].chars().filter(|ch| !ch.is_whitespace()).collect();
            Row {
                name: c[0].trim_matches('`').to_string(),
                value: digits.parse().ok(),
                tokens: backticked(&c[2]),
            }
        })
        .collect();
    let free = tables[1][1..]
        .iter()
        .flat_map(|c| backticked(&c[0]))
        .collect();
    (rows, free)
}

/// A key token of the table: `k`, `len(k)` or `max(k)`.
fn parse_token(t: &str) -> (&str, &str) {
    for f in ["len", "max"] {
        if let Some(k) = t.strip_prefix(f).and_then(|r| r.strip_prefix('(')) {
            return (f, k.trim_end_matches(')'));
        }
    }
    ("", t)
}

fn lookup<'a>(params: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut v = params.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

#[test]
fn every_scaling_key_just_above_its_bound_is_exit_2_naming_key_and_bound() {
    let (rows, free) = bounds_tables();
    assert!(rows.len() >= 25, "{} bound rows", rows.len());
    let mut covered: BTreeSet<String> = free.clone();
    let mut verified: BTreeSet<String> = BTreeSet::new();
    let mut listed: BTreeSet<String> = BTreeSet::new();
    let specs = spec_keys::specs();
    for spec in &specs {
        let prepared = spec_keys::prepare(spec, &[]).unwrap();
        let params = &prepared.resolved.spec.params;
        for row in &rows {
            for token in &row.tokens {
                let (form, key) = parse_token(token);
                let Some(current) = lookup(params, key) else {
                    continue;
                };
                covered.insert(key.to_string());
                listed.insert(key.to_string());
                let (bound, needle) = match row.value {
                    Some(b) => (b, row.name.clone()),
                    // A bound that is another key's value.
                    None => {
                        let other = lookup(params, &row.name).and_then(|v| v.as_integer());
                        (other.expect("a bound key") as u64, row.name.clone())
                    }
                };
                let above = match (form, current) {
                    ("", toml::Value::Float(_)) => format!("{}", bound as f64 * (1.0 + 1e-6)),
                    ("", _) => (bound + 1).to_string(),
                    ("max", _) => format!("[{}]", bound + 1),
                    ("len", toml::Value::Array(a)) => {
                        let one = match a.first() {
                            Some(v) => v.to_string(),
                            None if key.ends_with("explicit") => "[0.1, 0.1]".into(),
                            None => "0.1".into(),
                        };
                        format!("[{}]", vec![one; bound as usize + 1].join(","))
                    }
                    _ => panic!("{token}: not a list"),
                };
                let set = format!("{key}={above}");
                let (code, err) = run(&["run", &spec.name, "--print-spec", "--set", &set]);
                assert_eq!(code, Some(2), "{} {set}: {err}", spec.name);
                assert_eq!(err.lines().count(), 1, "{} {set}: {err}", spec.name);
                assert!(
                    err.contains(&format!("`params.{key}`")),
                    "{} {set}: {err}",
                    spec.name
                );
                // Where the key is read, the message names its bound; where it is not, it says
                // the key has no effect (tests/silent_keys.rs).
                let bare = needle.trim_start_matches("agent.model.");
                if err.contains(bare) {
                    verified.insert(key.to_string());
                } else {
                    assert!(err.contains("has no effect"), "{} {set}: {err}", spec.name);
                }
            }
        }
        // Every integer or list key of the resolved spec has a bound or is listed as free.
        for leaf in spec_keys::leaves(params) {
            let scaling = matches!(leaf.value, toml::Value::Integer(_) | toml::Value::Array(_));
            if scaling && !covered.contains(&leaf.key) {
                let bounded = rows
                    .iter()
                    .any(|r| r.tokens.iter().any(|t| parse_token(t).1 == leaf.key));
                assert!(
                    bounded || free.contains(&leaf.key),
                    "{}: `{}` = {} is in neither table of docs/FORMATS.md's Bounds section: give it a bound (src/util/limits.rs) or say why no work scales with it",
                    spec.name,
                    leaf.key,
                    leaf.value
                );
            }
        }
    }
    // Every spec key the bounds table lists exists in some spec, and its bound was seen.
    let missing: Vec<&String> = listed.difference(&verified).collect();
    assert!(
        missing.is_empty(),
        "bounds never named in an error: {missing:?}"
    );
    assert!(verified.len() >= 25, "{} keys verified", verified.len());
}

/// An MJCF chain of `n` motor-driven hinge joints at `timestep`.
fn chain_mjcf(n: usize, timestep: f64) -> String {
    let mut bodies = String::new();
    let mut motors = String::new();
    for i in 0..n {
        bodies.push_str(&format!(
            "<body name=\"b{i}\" pos=\"0 0 0.1\"><joint name=\"j{i}\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\" range=\"-1 1\"/><geom type=\"capsule\" size=\"0.02\" fromto=\"0 0 0 0 0 0.1\" mass=\"0.1\"/>"
        ));
        motors.push_str(&format!(
            "<motor name=\"m{i}\" joint=\"j{i}\" ctrlrange=\"-1 1\" ctrllimited=\"true\"/>"
        ));
    }
    bodies.push_str(&"</body>".repeat(n));
    format!(
        "<mujoco><compiler angle=\"radian\"/><option timestep=\"{timestep}\"/><worldbody>{bodies}</worldbody><actuator>{motors}</actuator></mujoco>"
    )
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn file_inputs_are_bounded_too() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("out.csv");
    let out = out.to_str().unwrap();
    // The MJCF's own timestep: 0.5 s at 1 µs is 500 000 steps per period.
    let fine = write(d, "fine.xml", &chain_mjcf(2, 1e-6));
    fails_naming(
        &["babble", "--model", &fine, "--samples", "2", "--out", out],
        &["control_period_s", "MAX_STEPS_PER_PERIOD"],
    );
    fails_naming(&["model", "info", &fine], &["MAX_STEPS_PER_PERIOD"]);
    // ... also as a study's arm, before anything runs.
    fails_naming(
        &[
            "run",
            "learning",
            "--model",
            &fine,
            "--seed",
            "0",
            "--out",
            d.to_str().unwrap(),
        ],
        &["MAX_STEPS_PER_PERIOD"],
    );
    // A model with more controlled joints than MAX_JOINTS.
    let wide = write(d, "wide.xml", &chain_mjcf(65, 1e-3));
    fails_naming(&["model", "info", &wide], &["MAX_JOINTS", "65"]);
    // At the bounds, the same models load.
    let ok = write(d, "ok.xml", &chain_mjcf(2, 5e-6));
    assert_eq!(run(&["model", "info", &ok]).0, Some(0));
    // A CSV header wider than MAX_CSV_COLUMNS.
    let header: Vec<String> = (0..10_001).map(|i| format!("c{i}")).collect();
    let row: Vec<&str> = vec!["1"; 10_001];
    let wide_csv = write(
        d,
        "wide.csv",
        &format!(
            "{}\n{}\n{}\n",
            header.join(","),
            row.join(","),
            row.join(",")
        ),
    );
    fails_naming(
        &["fit", &wide_csv, "--inputs", "c0", "--outputs", "c1"],
        &["wide.csv", "MAX_CSV_COLUMNS"],
    );
    // More rows than MAX_CSV_ROWS (read whole before the sample budget applies).
    let mut long = String::from("a,b\n");
    long.push_str(&"1,2\n".repeat(1_000_001));
    let long_csv = write(d, "long.csv", &long);
    fails_naming(
        &["fit", &long_csv, "--inputs", "a", "--outputs", "b"],
        &["long.csv", "MAX_CSV_ROWS"],
    );
    fails_naming(
        &["predict", &long_csv, &long_csv, "--out", out],
        &["long.csv"],
    );
    // The fit's own flags.
    let data = common::data("babble_two_link.csv");
    let data = data.to_str().unwrap();
    for (flag, value, bound) in [
        ("--max-iters", "100001", "MAX_FIT_ITERS"),
        ("--restarts", "1001", "MAX_FIT_RESTARTS"),
        ("--max-samples", "2001", "MAX_MODEL_SAMPLES"),
        ("--max-iters", "-1", "--max-iters"),
        ("--restarts", "-2", "--restarts"),
    ] {
        fails_naming(
            &[
                "fit",
                data,
                "--inputs",
                "q.j2",
                "--outputs",
                "dq.j1",
                flag,
                value,
            ],
            &[flag, bound],
        );
    }
}

#[test]
fn run_wide_limits_hold_across_keys() {
    // targets x iterations: each below its own bound, their product above MAX_RUN_ITERATIONS.
    fails_naming(
        &[
            "run",
            "learning",
            "--print-spec",
            "--set",
            "targets.count=10000",
            "--set",
            "targets.iterations=101",
        ],
        &["params.targets.iterations", "MAX_RUN_ITERATIONS"],
    );
    // Zero, where it used to be run as one, is refused.
    for key in [
        "agent.planner.extend_starts",
        "agent.planner.rewire_starts",
        "agent.planner.rewire_max_iters",
        "agent.select.max_iters",
    ] {
        fails_naming(
            &[
                "run",
                "planning",
                "--print-spec",
                "--set",
                &format!("{key}=0"),
            ],
            &[&format!("params.{key}"), "at least"],
        );
    }
    // An extra start listed twice.
    fails_naming(
        &[
            "run",
            "learning",
            "--print-spec",
            "--set",
            "agent.select.extra_starts=[\"zero\", \"zero\"]",
        ],
        &["params.agent.select.extra_starts", "twice"],
    );
}
