//! Moved `[params]` keys: every old spelling, in a spec file or a `--set`, is an error that names
//! the key holding the setting now (exit 2 through the binary), and the experiments use none.

use sensorimotor::experiment::{runner, ExperimentError, Registry, Spec};

use crate::common;

fn studies() -> Registry {
    sensorimotor::studies::register(Registry::new())
}

fn learning_spec() -> String {
    std::fs::read_to_string(common::root().join("experiments/learning.toml")).unwrap()
}

/// The spec text with `key = 1` set under `[params]`: below the header of its table if the spec
/// has one (a TOML table is defined once), else in a table of its own.
fn with_key(text: &str, key: &str) -> String {
    let (table, last) = key.rsplit_once('.').unwrap();
    let header = format!("[params.{table}]\n");
    match text.find(&header) {
        Some(i) => {
            let at = i + header.len();
            format!("{}{last} = 1\n{}", &text[..at], &text[at..])
        }
        None => format!("{text}\n{header}{last} = 1\n"),
    }
}

fn moved_error(e: ExperimentError) -> (String, String, String) {
    match e {
        ExperimentError::MovedKey { origin, key, new } => (origin, key, new),
        e => panic!("not a moved-key error: {e}"),
    }
}

#[test]
fn the_studies_know_every_moved_key() {
    let r = studies();
    let olds: Vec<&str> = r.moved_keys().iter().map(|m| m.old.as_str()).collect();
    for k in [
        "agent.model.fit_iters",
        "agent.model.rprop",
        "agent.model.bounds",
        "agent.model.restarts",
        "agent.model.seed",
        "agent.model.noise_prior",
        "agent.model.kind",
        "agent.model.true_step_factor",
        "arm.joints",
    ] {
        assert!(olds.contains(&k), "{k} missing from {olds:?}");
    }
    assert!(olds.len() >= 19, "{olds:?}");
    for m in r.moved_keys() {
        assert_ne!(m.old, m.new);
    }
}

#[test]
fn every_moved_key_given_by_set_names_its_new_key() {
    let r = studies();
    let spec = Spec::load(&common::root().join("experiments/learning.toml")).unwrap();
    assert!(runner::prepare(&spec, &r, &[]).is_ok());
    for m in r.moved_keys() {
        let set = format!("{}=1", m.old);
        let e = runner::prepare(&spec, &r, std::slice::from_ref(&set)).unwrap_err();
        let (origin, key, new) = moved_error(e);
        assert_eq!(origin, "--set", "{set}");
        assert_eq!(key, format!("params.{}", m.old));
        assert_eq!(new, format!("params.{}", m.new));
        // Also with the `params.` prefix, and for a key below the old one.
        let e = runner::prepare(&spec, &r, &[format!("params.{}.x=1", m.old)]).unwrap_err();
        let (_, key, new) = moved_error(e);
        assert_eq!(key, format!("params.{}.x", m.old));
        assert_eq!(new, format!("params.{}.x", m.new));
    }
}

#[test]
fn every_moved_key_in_a_spec_file_names_its_new_key() {
    let r = studies();
    let d = tempfile::tempdir().unwrap();
    for m in r.moved_keys() {
        let p = d.path().join("learning.toml");
        std::fs::write(&p, with_key(&learning_spec(), &m.old)).unwrap();
        let spec = Spec::load(&p).unwrap();
        let e = runner::prepare(&spec, &r, &[]).unwrap_err();
        let msg = e.to_string();
        let (origin, key, new) = moved_error(e);
        assert_eq!(origin, p.display().to_string());
        assert_eq!(key, format!("params.{}", m.old));
        assert_eq!(new, format!("params.{}", m.new));
        assert!(
            msg.contains(&format!("set `params.{}` instead", m.new)),
            "{msg}"
        );
    }
}

#[test]
fn the_binary_rejects_a_moved_key_in_a_spec_file_with_one_line() {
    let d = common::scratch();
    let p = d.path().join("old.toml");
    std::fs::write(&p, with_key(&learning_spec(), "agent.model.fit_iters")).unwrap();
    common::fails_with_one_line(
        d.path(),
        &["run", p.to_str().unwrap(), "--print-spec"],
        &[
            "`params.agent.model.fit_iters` has moved",
            "set `params.agent.model.fit.rprop.max_iters` instead",
        ],
    );
}

#[test]
fn the_model_kind_is_the_agents_dynamics() {
    let r = studies();
    let spec = Spec::load(&common::root().join("experiments/learning.toml")).unwrap();
    let e = runner::prepare(&spec, &r, &["agent.model.kind=\"true\"".to_string()]).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("`params.agent.model.kind` has moved")
            && msg.contains("set `params.agent.dynamics` instead"),
        "{msg}"
    );
    let e =
        runner::prepare(&spec, &r, &["agent.model.true_step_factor=2".to_string()]).unwrap_err();
    let (_, _, new) = moved_error(e);
    assert_eq!(new, "params.agent.true_step_factor");
    // The new keys are accepted.
    let sets = [
        "agent.dynamics=\"true\"".to_string(),
        "agent.true_step_factor=1".to_string(),
    ];
    runner::prepare(&spec, &r, &sets).unwrap();
}

#[test]
fn no_experiment_uses_a_moved_key() {
    let r = studies();
    for e in std::fs::read_dir(common::root().join("experiments")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let spec = Spec::load(&p).unwrap();
            runner::prepare(&spec, &r, &[]).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        }
    }
}
