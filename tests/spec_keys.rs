//! The keys of every study's resolved spec, read from the specs themselves (so the tests that
//! walk them keep working when keys move): each named experiment's `[params]` after the study's
//! defaults < the spec file, as `run <exp> --print-spec` shows them.

use sensorimotor::experiment::runner::{self, Prepared};
use sensorimotor::experiment::{Registry, Spec};

use crate::common;

/// The registry the binary runs.
pub fn registry() -> Registry {
    sensorimotor::studies::register(Registry::new())
}

/// Every named experiment's spec.
pub fn specs() -> Vec<Spec> {
    let specs = runner::specs_for_target("all", &common::root().join("experiments")).unwrap();
    assert!(specs.len() >= 6, "{} specs", specs.len());
    specs
}

/// One leaf of a resolved `[params]`: its dotted key (relative to `[params]`) and value.
#[derive(Debug, Clone)]
pub struct Leaf {
    pub key: String,
    pub value: toml::Value,
}

/// Every leaf of `params` (an empty table is a leaf: a map whose keys the user names).
pub fn leaves(params: &toml::Table) -> Vec<Leaf> {
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<Leaf>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) if !sub.is_empty() => walk(sub, &key, out),
                _ => out.push(Leaf {
                    key,
                    value: v.clone(),
                }),
            }
        }
    }
    let mut out = Vec::new();
    walk(params, "", &mut out);
    out
}

/// Prepares `spec` with `--set` overrides (nothing runs).
pub fn prepare(spec: &Spec, sets: &[String]) -> Result<Prepared, String> {
    runner::prepare(spec, &registry(), sets).map_err(|e| sensorimotor::experiment::error_chain(&e))
}

/// `key=value` for `--set`.
pub fn set(key: &str, value: &toml::Value) -> String {
    format!("{key}={value}")
}

/// The planning studies learn at a fifth of the overshoot they must resolve (claim C7a's
/// threshold), as the loop's default learns at a fifth of the reaching tolerance; a partial
/// `agent` override keeps it, and `--set` can still give the loop's 0.01 rad.
#[test]
fn planning_learns_at_a_fifth_of_its_overshoot_threshold() {
    let planning: Vec<Spec> = specs()
        .into_iter()
        .filter(|s| s.study == "planning")
        .collect();
    assert_eq!(planning.len(), 2, "planning and planning_light");
    for spec in &planning {
        let c7a = spec.claims["C7a"].threshold;
        let resolution = |sets: &[String]| {
            let p = prepare(spec, sets).unwrap();
            p.resolved.spec.params["agent"]["learn_resolution"]
                .as_float()
                .unwrap()
        };
        let r = resolution(&[]);
        assert!(
            (r - c7a / 5.0).abs() < 1e-15,
            "{}: {r} vs C7a {c7a}",
            spec.name
        );
        assert_eq!(
            resolution(&["agent.select.starts=5".into()]),
            r,
            "{}: a partial agent override keeps the study's resolution",
            spec.name
        );
        assert_eq!(resolution(&["agent.learn_resolution=0.01".into()]), 0.01);
    }
    // The other control studies keep the loop's default.
    let learning = specs().into_iter().find(|s| s.name == "learning").unwrap();
    let p = prepare(&learning, &[]).unwrap();
    assert_eq!(
        p.resolved.spec.params["agent"]["learn_resolution"].as_float(),
        Some(0.01)
    );
}
