//! No silently ignored or overwritten setting: every key of every study's resolved spec, set to
//! a changed valid value, either changes what the run is given (the checked params every seed
//! receives, `PreparedStudy::describe`) or is rejected with an error that names the key and says
//! it has no effect (and what governs it). Walked from the specs themselves
//! ([`crate::spec_keys`]), from each spec as it is and from the other states of the keys that
//! govern others (`learn_threshold`, `optimizer`, `dynamics`, explicit targets, ...).

use crate::spec_keys::{self, Leaf};

/// States of the governing keys the walk also starts from (each where the study accepts it).
const BASES: &[&[&str]] = &[
    &[],
    &["agent.learn_threshold=\"rms\""],
    &[
        "agent.learn_threshold=\"rms\"",
        "agent.model.tau_q_abs=[0.1, 0.1, 0.1, 0.1]",
    ],
    &["agent.select.optimizer=\"gradient_descent\""],
    &["agent.planner.select.optimizer=\"gradient_descent\""],
    &["agent.dynamics=\"true\""],
    &["agent.model.relevance=false"],
    &["agent.model.noise_prior.enabled=false"],
    &["targets.explicit=[[0.1, 0.1], [0.2, 0.2]]"],
    &["baselines.pid=false"],
    &["baselines.true_model=false"],
    &["all_joints_targets.count=0"],
];

/// Candidate changed values of a leaf, in the order tried (the first valid one decides).
fn candidates(leaf: &Leaf, variants: &[String]) -> Vec<toml::Value> {
    use toml::Value;
    let floats = |x: f64| -> Vec<Value> {
        let mut c = vec![
            x * 1.1,
            x * 0.9,
            x + 0.01,
            x - 0.01,
            x * 2.0,
            x * 0.5,
            0.5,
            2.0,
        ];
        if x == 0.0 {
            c.insert(0, 0.01);
        }
        c.into_iter()
            .filter(|v| *v != x)
            .map(Value::Float)
            .collect()
    };
    match &leaf.value {
        Value::Boolean(b) => vec![Value::Boolean(!b)],
        Value::Integer(i) => [i + 1, i - 1, i * 2 + 1, 1]
            .into_iter()
            .filter(|v| v != i && *v >= 0)
            .map(Value::Integer)
            .collect(),
        Value::Float(x) => floats(*x),
        Value::String(s) => {
            let mut c: Vec<Value> = variants
                .iter()
                .filter(|v| *v != s)
                .map(|v| Value::String(v.clone()))
                .collect();
            if variants.is_empty() {
                c.push(Value::String(format!("{s}_changed")));
            }
            c
        }
        Value::Array(a) if a.is_empty() => [
            "[[0.1, 0.1], [0.2, 0.2]]",
            "[0.1]",
            "[[0.1, 0.1]]",
            "[\"r_shoulder_pan_joint\"]",
            "[1]",
        ]
        .iter()
        .map(|s| toml_value(s))
        .collect(),
        Value::Array(a) => {
            let mut c = Vec::new();
            if a.len() > 1 {
                c.push(Value::Array(a[..a.len() - 1].to_vec()));
            }
            let first = Leaf {
                key: leaf.key.clone(),
                value: a[0].clone(),
            };
            for v in candidates(&first, variants) {
                let mut b = a.clone();
                b[0] = v;
                c.push(Value::Array(b));
            }
            c
        }
        Value::Table(t) if t.is_empty() => [
            "{ r_shoulder_pan_joint = 0.1 }",
            "{ r_shoulder_pan_joint = { k_velocity = 1.0, k_position = 0.0 } }",
            "{ r_shoulder_pan_joint = { p = 10.0, i = 0.0, d = 1.0, i_clamp = 1.0 } }",
        ]
        .iter()
        .map(|s| toml_value(s))
        .collect(),
        _ => Vec::new(),
    }
}

fn toml_value(s: &str) -> toml::Value {
    format!("v = {s}")
        .parse::<toml::Table>()
        .unwrap()
        .remove("v")
        .unwrap()
}

/// The variants an enum-valued string key takes, from the deserialiser's error for a value it
/// is not (`expected `a` or `b`` / `expected one of `a`, `b``); empty for a free string.
fn variants(spec: &sensorimotor::experiment::Spec, base: &[String], key: &str) -> Vec<String> {
    let mut sets = base.to_vec();
    sets.push(format!("{key}=\"zz_not_a_variant\""));
    let Err(e) = spec_keys::prepare(spec, &sets) else {
        return Vec::new();
    };
    let Some((_, tail)) = e.split_once("expected ") else {
        return Vec::new();
    };
    tail.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

#[derive(Debug, PartialEq)]
enum Verdict {
    /// The checked params changed.
    Honoured,
    /// Rejected as having no effect, naming the key.
    Rejected,
    /// Every changed value is refused by an error that names the key (a key the study fixes).
    Fixed,
}

#[test]
fn every_key_of_every_spec_changes_the_run_or_is_rejected_naming_its_governor() {
    let mut problems = Vec::new();
    let (mut honoured, mut rejected, mut fixed, mut walked) = (0usize, 0usize, 0usize, 0usize);
    for spec in spec_keys::specs() {
        for base in BASES {
            let base: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            let Ok(prepared) = spec_keys::prepare(&spec, &base) else {
                continue; // a state this study does not accept
            };
            walked += 1;
            let before = prepared.study.describe();
            for leaf in spec_keys::leaves(&prepared.resolved.spec.params) {
                let vars = match leaf.value {
                    toml::Value::String(_) => variants(&spec, &base, &leaf.key),
                    _ => Vec::new(),
                };
                let mut verdict = None;
                let mut last_error = String::new();
                let mut named_by_all: Option<bool> = None;
                for c in candidates(&leaf, &vars) {
                    let mut sets = base.clone();
                    sets.push(spec_keys::set(&leaf.key, &c));
                    match spec_keys::prepare(&spec, &sets) {
                        Ok(p) => {
                            if p.study.describe() == before {
                                problems.push(format!(
                                    "{} {base:?}: `{}` = {c} is accepted and changes nothing the run is given",
                                    spec.name, leaf.key
                                ));
                            }
                            verdict = Some(Verdict::Honoured);
                            break;
                        }
                        Err(e)
                            if e.contains("has no effect")
                                && e.contains(&format!("`params.{}", leaf.key)) =>
                        {
                            // The message names what governs the key, or why nothing reads it.
                            if !(e.contains("governs it") || e.contains(" no ")) {
                                problems.push(format!(
                                    "{} {base:?}: {e}: says neither what governs it nor why nothing reads it",
                                    spec.name
                                ));
                            }
                            verdict = Some(Verdict::Rejected);
                            break;
                        }
                        Err(e) => {
                            // Whether every refusal names the key itself.
                            let names = e.contains(&format!("`params.{}", leaf.key));
                            named_by_all = Some(named_by_all.unwrap_or(true) && names);
                            last_error = e;
                        }
                    }
                }
                if verdict.is_none() && named_by_all == Some(true) {
                    verdict = Some(Verdict::Fixed);
                }
                match verdict {
                    Some(Verdict::Honoured) => honoured += 1,
                    Some(Verdict::Rejected) => rejected += 1,
                    Some(Verdict::Fixed) => fixed += 1,
                    None => problems.push(format!(
                        "{} {base:?}: no changed valid value found for `{}` = {} (last error: {last_error})",
                        spec.name, leaf.key, leaf.value
                    )),
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    // The walk reached every spec in several states, and both outcomes occur.
    assert!(walked >= 6 * 8, "{walked} (spec, state) pairs walked");
    assert!(
        honoured > 500 && rejected > 100,
        "{honoured} honoured, {rejected} rejected, {fixed} fixed"
    );
    eprintln!(
        "{walked} (spec, state) pairs: {honoured} keys honoured, {rejected} refused as having no effect, {fixed} fixed by their study"
    );
}

/// The cases the issue names, each with the key its message must name.
#[test]
fn the_known_silent_keys_are_rejected_naming_the_governing_key() {
    let specs = spec_keys::specs();
    let spec = |n: &str| specs.iter().find(|s| s.name == n).unwrap();
    let cases: &[(&str, &[&str], &str)] = &[
        (
            "learning",
            &["agent.select.rprop.max_iters=50"],
            "agent.select.max_iters",
        ),
        (
            "learning",
            &["agent.select.rprop.record_path=true"],
            "agent.select.record_paths",
        ),
        (
            "learning",
            &["agent.select.gd.max_iters=7"],
            "agent.select.max_iters",
        ),
        (
            "learning",
            &["agent.model.tau_q_abs=[0.1]"],
            "agent.learn_threshold",
        ),
        (
            "learning",
            &["agent.model.tau_q=0.2"],
            "agent.learn_threshold",
        ),
        (
            "learning",
            &[
                "agent.learn_threshold=\"rms\"",
                "agent.learn_resolution=0.02",
            ],
            "agent.learn_threshold",
        ),
        (
            "learning",
            &["agent.select.gd.learning_rate=0.1"],
            "agent.select.optimizer",
        ),
        (
            "planning",
            &["agent.planner.select.starts=5"],
            "agent.planner.extend_starts",
        ),
        (
            "planning",
            &["agent.planner.select.rprop.max_iters=5"],
            "agent.planner.select.max_iters",
        ),
        ("relevance", &["agent.true_step_factor=2"], "agent.dynamics"),
        (
            "learning",
            &["agent.dynamics=\"true\"", "agent.diagnose_true_best=true"],
            "agent.dynamics",
        ),
        (
            "learning",
            &[
                "targets.explicit=[[0.1,0.1,0.1,0.1,0.1]]",
                "targets.count=2",
            ],
            "targets.explicit",
        ),
        (
            "learning",
            &[
                "baselines.pid=false",
                "baselines.pid_gains={ j = { p = 1.0, i = 0.0, d = 0.0, i_clamp = 0.0 } }",
            ],
            "baselines.pid",
        ),
        (
            "learning",
            &["agent.model.relevance=false", "agent.model.retest_every=3"],
            "agent.model.relevance",
        ),
    ];
    for (exp, sets, governor) in cases {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = spec_keys::prepare(spec(exp), &sets).unwrap_err();
        assert!(e.contains("has no effect"), "{exp} {sets:?}: {e}");
        assert!(
            e.contains(&format!("`params.{governor}` governs it")),
            "{exp} {sets:?}: {e}"
        );
    }
    // Studies that never plan say so for the planner's keys.
    for exp in ["learning", "relevance", "adaptation", "optimisation"] {
        for set in [
            "agent.planner.max_nodes=300",
            "agent.max_replans=2",
            "agent.after_plan=\"greedy\"",
        ] {
            let e = spec_keys::prepare(spec(exp), &[set.to_string()]).unwrap_err();
            assert!(e.contains("makes no planned moves"), "{exp} {set}: {e}");
        }
    }
    // The same keys are honoured where they are read, and a value equal to the default passes.
    assert!(spec_keys::prepare(spec("planning"), &["agent.planner.max_nodes=300".into()]).is_ok());
    assert!(spec_keys::prepare(
        spec("optimisation"),
        &["agent.select.gd.learning_rate=0.01".into()]
    )
    .is_ok());
    assert!(spec_keys::prepare(
        spec("learning"),
        &["agent.select.rprop.max_iters=100".into()]
    )
    .is_ok());
    assert!(spec_keys::prepare(
        spec("learning"),
        &[
            "agent.learn_threshold=\"rms\"".into(),
            "agent.model.tau_q=0.2".into()
        ]
    )
    .is_ok());
}
