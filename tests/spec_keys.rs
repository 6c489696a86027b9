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
