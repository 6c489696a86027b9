//! The harness's specs with the fake study: defaults < file < `--set`, and the errors that
//! name a key and the valid ones.

use sensorimotor::experiment::runner::{self, RunOptions};
use sensorimotor::experiment::{error_chain, ExperimentError, Spec};

use crate::common::{registry, run_opts, specs_dir, write_spec};
use crate::fake_study::Fake;

#[test]
fn spec_unknown_top_level_key_names_key_and_valid_keys() {
    let d = tempfile::tempdir().unwrap();
    let p = write_spec(
        d.path(),
        "x",
        "name = \"x\"\ndescription = \"d\"\nseed = [1,2,3,4,5]\n",
    );
    // The spec is a serde type: the unknown key is serde's error, the cause of `SpecSchema`.
    let e = Spec::load(&p).unwrap_err();
    assert!(matches!(e, ExperimentError::SpecSchema { .. }), "{e}");
    let m = error_chain(&e);
    assert!(
        m.contains("`seed`") && m.contains("seeds") && m.contains("claims") && m.contains("x.toml"),
        "{m}"
    );
}

#[test]
fn spec_out_of_range_param_is_rejected_by_validate_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let r = runner::run_target(
        "fake",
        &registry(Fake::default()),
        &RunOptions {
            overrides: vec!["control.starts=0".into()],
            ..run_opts(d.path())
        },
        &mut Vec::new(),
    );
    let e = r.unwrap_err();
    assert!(matches!(e, ExperimentError::InvalidParams { .. }), "{e}");
    assert!(e.to_string().contains("control.starts"), "{e}");
    assert!(
        !d.path().join("fake").exists(),
        "nothing may run when the spec is invalid"
    );
}

#[test]
fn spec_precedence_defaults_file_set() {
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    let reg = registry(Fake::default());
    let r = runner::prepare(
        &spec,
        &reg,
        &["control.iters=40".into(), "params.label=y".into()],
    )
    .unwrap();
    let p = &r.resolved.spec.params;
    assert_eq!(p["gain"].as_float(), Some(2.0), "file over default");
    assert_eq!(
        p["control"]["starts"].as_integer(),
        Some(3),
        "file over default"
    );
    assert_eq!(
        p["control"]["iters"].as_integer(),
        Some(40),
        "--set over default"
    );
    assert_eq!(p["label"].as_str(), Some("y"));
    let r = runner::prepare(&spec, &reg, &["gain=5".into()]).unwrap();
    assert_eq!(
        r.resolved.spec.params["gain"].as_float(),
        Some(5.0),
        "--set over file"
    );
}

#[test]
fn an_inline_table_in_set_keeps_the_spec_s_other_keys() {
    // The spec file sets control.starts = 3 and the defaults control.iters; an inline table
    // that sets only iters keeps both, exactly as the dotted key does.
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    let reg = registry(Fake::default());
    let inline = runner::prepare(&spec, &reg, &["control={iters=40}".into()]).unwrap();
    let dotted = runner::prepare(&spec, &reg, &["control.iters=40".into()]).unwrap();
    let p = &inline.resolved.spec.params;
    assert_eq!(p["control"]["starts"].as_integer(), Some(3));
    assert_eq!(p["control"]["iters"].as_integer(), Some(40));
    assert_eq!(p, &dotted.resolved.spec.params);
    // On the binary: the optimisation spec's `max_iters = 20` survives `{starts=5}`.
    let out = crate::common::bin()
        .args([
            "run",
            "optimisation",
            "--print-spec",
            "--set",
            "agent.select={starts=5}",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let resolved: toml::Table = text.parse().unwrap();
    let select = &resolved["params"]["agent"]["select"];
    assert_eq!(select["starts"].as_integer(), Some(5), "{text}");
    assert_eq!(select["max_iters"].as_integer(), Some(20), "{text}");
    assert!(select.get("rprop").is_some(), "{text}");
}

#[test]
fn spec_bad_set_key_names_key_and_valid_keys() {
    let d = tempfile::tempdir().unwrap();
    let e = runner::run_target(
        "fake",
        &registry(Fake::default()),
        &RunOptions {
            overrides: vec!["control.strats=2".into()],
            ..run_opts(d.path())
        },
        &mut Vec::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("params.control.strats") && e.contains("starts") && e.contains("iters"),
        "{e}"
    );
}

#[test]
fn spec_unknown_params_key_names_the_full_key_and_the_valid_ones() {
    let d = tempfile::tempdir().unwrap();
    let p = write_spec(
        d.path(),
        "bad",
        "name = \"bad\"\ndescription = \"d\"\nstudy = \"fake\"\n[params.control]\nstrats = 2\n",
    );
    let e = runner::run_target(
        p.to_str().unwrap(),
        &registry(Fake::default()),
        &run_opts(d.path()),
        &mut Vec::new(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ExperimentError::InvalidParams { key, .. } if key == "control.strats"),
        "{e}"
    );
    let m = error_chain(&e);
    assert!(
        m.contains("`params.control.strats`") && m.contains("starts") && m.contains("iters"),
        "{m}"
    );
    let e = runner::run_target(
        "fake",
        &registry(Fake::default()),
        &RunOptions {
            overrides: vec!["gain=\"high\"".into()],
            ..run_opts(d.path())
        },
        &mut Vec::new(),
    )
    .unwrap_err();
    assert!(error_chain(&e).contains("params.gain"), "{e}");
}
