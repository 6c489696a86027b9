//! The experiment harness with fake studies: specs, runs, run directories, claims, exit codes,
//! atomicity, sweeps (grid, shards, merge, resume, failing cells), check, plot.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use sensorimotor::experiment::check::{self, CheckOptions};
use sensorimotor::experiment::plot::{self, PlotOptions};
use sensorimotor::experiment::runner::{self, exit_code, Outcome, RunOptions};
use sensorimotor::experiment::sweep::{self, SweepOptions};
use sensorimotor::experiment::table::Csv;
use sensorimotor::experiment::{error_chain, ExperimentError, Registry, Spec};

use crate::common;
use crate::fake_study::{Constant, Fake};

fn registry(f: Fake) -> Registry {
    Registry::new().with(f)
}

fn specs_dir() -> PathBuf {
    common::data("specs")
}

fn opts(out: &Path) -> RunOptions {
    RunOptions {
        experiments_dir: specs_dir(),
        out: out.to_path_buf(),
        jobs: Some(2),
        ..RunOptions::default()
    }
}

fn run_dirs(exp_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(exp_dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn write_spec(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(&p, body).unwrap();
    p
}

// ------------------------------------------------------------------ specs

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
            ..opts(d.path())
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
fn spec_bad_set_key_names_key_and_valid_keys() {
    let d = tempfile::tempdir().unwrap();
    let e = runner::run_target(
        "fake",
        &registry(Fake::default()),
        &RunOptions {
            overrides: vec!["control.strats=2".into()],
            ..opts(d.path())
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
        &opts(d.path()),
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
            ..opts(d.path())
        },
        &mut Vec::new(),
    )
    .unwrap_err();
    assert!(error_chain(&e).contains("params.gain"), "{e}");
}

// ------------------------------------------------------------------ run

#[test]
fn params_are_checked_once_and_shared_by_every_seed() {
    let d = tempfile::tempdir().unwrap();
    let f = Fake::default();
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    runner::run_spec(&spec, &registry(f.clone()), &opts(d.path())).unwrap();
    assert_eq!(f.calls.load(Ordering::SeqCst), 5, "five seeds ran");
    assert_eq!(
        f.checks.load(Ordering::SeqCst),
        1,
        "the params were checked once"
    );
}

#[test]
fn one_registry_holds_studies_with_different_params() {
    let d = tempfile::tempdir().unwrap();
    let reg = Registry::new().with(Fake::default()).with(Constant);
    assert_eq!(reg.names(), ["fake", "constant"]);
    let constant = write_spec(
        d.path(),
        "constant",
        "name = \"constant\"\ndescription = \"d\"\n[params]\nvalue = 2.5\n",
    );
    let r = runner::run_spec(
        &Spec::load(&constant).unwrap(),
        &reg,
        &RunOptions {
            overrides: vec!["value=4".into()],
            ..opts(d.path())
        },
    )
    .unwrap();
    assert!(r.metrics.iter().all(|(_, m)| m["value"] == 4.0), "{r:?}");
    let fake = runner::run_spec(
        &Spec::load(&specs_dir().join("fake.toml")).unwrap(),
        &reg,
        &opts(d.path()),
    )
    .unwrap();
    assert!(fake.passed());
}

#[test]
fn run_writes_every_file_of_the_layout() {
    let d = tempfile::tempdir().unwrap();
    let mut printed = Vec::new();
    let o = runner::run_target(
        "fake",
        &registry(Fake::default()),
        &opts(d.path()),
        &mut printed,
    )
    .unwrap();
    assert_eq!(o, Outcome::Pass);
    let dirs = run_dirs(&d.path().join("fake"));
    assert_eq!(dirs.len(), 1, "{dirs:?}");
    let run = &dirs[0];
    let name = run.file_name().unwrap().to_str().unwrap();
    assert!(name.contains("-s0-4-"), "{name}");
    for f in [
        "spec.resolved.toml",
        "provenance.toml",
        "metrics.csv",
        "claims.json",
    ] {
        assert!(run.join(f).is_file(), "{f} missing");
    }
    for s in 0..5 {
        for f in ["trajectory.csv", "ard.csv", "metrics.csv"] {
            assert!(
                run.join(format!("seed-{s}/{f}")).is_file(),
                "seed-{s}/{f} missing"
            );
        }
        let m = Csv::read(&run.join(format!("seed-{s}/metrics.csv"))).unwrap();
        assert_eq!(m.rows.len(), 1);
        assert_eq!(m.columns, vec!["seed", "err", "starts", "wall_s"]);
    }
    let m = Csv::read(&run.join("metrics.csv")).unwrap();
    assert_eq!(m.rows.len(), 5);
    assert_eq!(m.f64s("seed").unwrap(), vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    // The resolved spec is itself a valid spec with the merged params.
    let resolved = Spec::load(&run.join("spec.resolved.toml")).unwrap();
    assert_eq!(resolved.params["control"]["iters"].as_integer(), Some(20));
    // Provenance.
    let prov: toml::Table = std::fs::read_to_string(run.join("provenance.toml"))
        .unwrap()
        .parse()
        .unwrap();
    for k in [
        "seeds",
        "git_revision",
        "git_dirty",
        "mujoco_version",
        "crate_version",
        "host",
        "start_time",
        "duration_s",
        "spec_hash",
    ] {
        assert!(prov.contains_key(k), "provenance lacks {k}");
    }
    assert!(prov["start_time"].as_str().unwrap().ends_with('Z'));
    let text = String::from_utf8(printed).unwrap();
    assert!(
        text.contains("C1") && text.contains("PASS") && text.contains("error below threshold"),
        "{text}"
    );
}

#[test]
fn claims_json_has_the_contract_keys_and_worst_case_values() {
    let d = tempfile::tempdir().unwrap();
    let r = runner::run_spec(
        &Spec::load(&specs_dir().join("fake.toml")).unwrap(),
        &registry(Fake::default()),
        &opts(d.path()),
    )
    .unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(r.run_dir.join("claims.json")).unwrap())
            .unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 2);
    for c in list {
        for k in ["id", "description", "value", "threshold", "passed"] {
            assert!(c.get(k).is_some(), "claims.json entry lacks `{k}`: {c}");
        }
    }
    let c1 = list.iter().find(|c| c["id"] == "C1").unwrap();
    // err = 0.2 + 0.01 * seed: worst case over seeds 0..4 for "<" is the maximum.
    assert!((c1["value"].as_f64().unwrap() - 0.24).abs() < 1e-12, "{c1}");
    assert_eq!(c1["passed"], true);
    assert_eq!(c1["per_seed"].as_array().unwrap().len(), 5);
    assert_eq!(c1["note"], "fake note");
}

#[test]
fn exit_codes_pass_fail_error() {
    let d = tempfile::tempdir().unwrap();
    let reg = registry(Fake::default());
    let pass = runner::run_target("fake", &reg, &opts(d.path()), &mut Vec::new());
    assert_eq!(exit_code(&pass), 0);
    // gain = 5 -> err = 0.5.. fails C1 (< 0.5).
    let fail = runner::run_target(
        "fake",
        &reg,
        &RunOptions {
            overrides: vec!["gain=5".into()],
            ..opts(d.path())
        },
        &mut Vec::new(),
    );
    assert_eq!(exit_code(&fail), 1);
    let err = runner::run_target("nosuch", &reg, &opts(d.path()), &mut Vec::new());
    assert_eq!(exit_code(&err), 2);
    assert!(err.unwrap_err().to_string().contains("available: fake"));
    // A single seed via --seed.
    let one = runner::run_spec(
        &Spec::load(&specs_dir().join("fake.toml")).unwrap(),
        &reg,
        &RunOptions {
            seed: Some(3),
            ..opts(d.path())
        },
    )
    .unwrap();
    assert_eq!(one.metrics.len(), 1);
    assert!(one
        .run_dir
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .contains("-s3-"));
}

#[test]
fn run_by_path_and_all() {
    let d = tempfile::tempdir().unwrap();
    let specs = d.path().join("specs");
    let body = std::fs::read_to_string(specs_dir().join("fake.toml")).unwrap();
    write_spec(&specs, "fake", &body);
    write_spec(
        &specs,
        "fake2",
        &body.replace("name = \"fake\"", "name = \"fake2\""),
    );
    let o = RunOptions {
        experiments_dir: specs.clone(),
        ..opts(&d.path().join("runs"))
    };
    let reg = registry(Fake::default());
    assert_eq!(
        runner::run_target("all", &reg, &o, &mut Vec::new()).unwrap(),
        Outcome::Pass
    );
    assert_eq!(run_dirs(&d.path().join("runs/fake")).len(), 1);
    assert_eq!(run_dirs(&d.path().join("runs/fake2")).len(), 1);
    let path = specs.join("fake2.toml");
    assert_eq!(
        runner::run_target(path.to_str().unwrap(), &reg, &o, &mut Vec::new()).unwrap(),
        Outcome::Pass
    );
    assert_eq!(run_dirs(&d.path().join("runs/fake2")).len(), 2);
}

#[test]
fn a_failing_seed_leaves_no_run_dir_and_runs_never_overwrite() {
    let d = tempfile::tempdir().unwrap();
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    let first = runner::run_spec(&spec, &registry(Fake::default()), &opts(d.path())).unwrap();
    let before = std::fs::read(first.run_dir.join("claims.json")).unwrap();
    let second = runner::run_spec(&spec, &registry(Fake::default()), &opts(d.path())).unwrap();
    assert_ne!(first.run_dir, second.run_dir, "a run id was reused");
    assert_eq!(
        std::fs::read(first.run_dir.join("claims.json")).unwrap(),
        before
    );
    let e = runner::run_spec(
        &spec,
        &registry(Fake {
            fail_seed: Some(3),
            ..Fake::default()
        }),
        &opts(d.path()),
    )
    .unwrap_err();
    assert!(
        matches!(e, ExperimentError::StudyFailed { seed: 3, .. }),
        "{e}"
    );
    let dirs = run_dirs(&d.path().join("fake"));
    assert_eq!(dirs.len(), 2, "a failed run left a directory: {dirs:?}");
    assert!(dirs.iter().all(|p| !p
        .file_name()
        .unwrap()
        .to_str()
        .unwrap()
        .ends_with(".partial")));
    // A panicking study is an error too (exit 2), not a crash.
    let e = runner::run_spec(
        &spec,
        &registry(Fake::default()),
        &RunOptions {
            overrides: vec!["control.starts=13".into()],
            ..opts(d.path())
        },
    )
    .unwrap_err();
    // The panic is the error's cause (its source), not part of its own message.
    assert!(error_chain(&e).contains("panicked: unlucky starts"), "{e}");
    assert_eq!(run_dirs(&d.path().join("fake")).len(), 2);
}

// ------------------------------------------------------------------ binary

#[test]
fn binary_list_shows_experiments_and_claims() {
    let out = assert_cmd::Command::cargo_bin("sensorimotor")
        .unwrap()
        .args(["list", "--experiments"])
        .arg(specs_dir())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        s.contains("fake")
            && s.contains("C1")
            && s.contains("error below threshold")
            && s.contains("< 0.5"),
        "{s}"
    );
}

#[test]
fn binary_run_errors_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        assert_cmd::Command::cargo_bin("sensorimotor")
            .unwrap()
            .args(args)
            .arg("--experiments")
            .arg(specs_dir())
            .arg("--out")
            .arg(d.path())
            .output()
            .unwrap()
    };
    let o = run(&["run", "nosuch"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown experiment `nosuch`"));
    // The fake study is not registered in the binary: unknown study, exit 2, nothing written.
    let o = run(&["run", "fake"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown study `fake`"));
    let o = run(&["run", "fake", "--set", "nokey"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.path().join("fake").exists());
}

#[test]
fn bad_nested_agent_setting_fails_before_the_run_naming_the_key() {
    // A setting the optimiser, the model or the planner rejects is caught when the spec is
    // resolved: exit 2, the key named, no panic, nothing written.
    let d = tempfile::tempdir().unwrap();
    let specs = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments");
    for (set, names) in [
        (
            "agent.select.rprop.tol_value=-1",
            ["params.agent.select", "tol_value"],
        ),
        ("agent.model.tau_k=2.0", ["params.agent.model", "tau_k"]),
        (
            "agent.model.retest_on_change=-1",
            ["params.agent.model.retest_on_change", "usize"],
        ),
        // The arm's environment is checked before a seed starts, with its full key.
        (
            "arm.env.control_period_s=-1",
            ["params.arm.env.control_period_s", "positive"],
        ),
        // Never read by the model: an error, not silently ignored.
        (
            "agent.model.rprop.max_iters=5",
            ["params.agent.model.rprop.max_iters", "refit_iters"],
        ),
    ] {
        let o = assert_cmd::Command::cargo_bin("sensorimotor")
            .unwrap()
            .args(["run", "adaptation", "--seed", "0", "--set", set])
            .arg("--experiments")
            .arg(&specs)
            .arg("--out")
            .arg(d.path())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        for n in names {
            assert!(err.contains(n), "{set}: `{n}` not in: {err}");
        }
        assert!(!err.contains("panicked"), "{set}: {err}");
        assert!(
            !d.path().join("adaptation").exists(),
            "{set}: a run directory was written"
        );
    }
}

#[test]
fn retest_settings_reach_the_resolved_spec() {
    // The paper's procedure by default (no timer) with the re-test on change at 10 updates;
    // both keys are settable from the command line.
    let print = |sets: &[&str]| {
        let mut c = assert_cmd::Command::cargo_bin("sensorimotor").unwrap();
        c.args(["run", "relevance", "--print-spec"])
            .arg("--experiments")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments"));
        for s in sets {
            c.args(["--set", s]);
        }
        let o = c.output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{sets:?}");
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let d = print(&[]);
    assert!(d.contains("retest_every = 0\n"), "{d}");
    assert!(d.contains("retest_on_change = 10\n"), "{d}");
    let s = print(&[
        "agent.model.retest_on_change=0",
        "agent.model.retest_every=7",
    ]);
    assert!(s.contains("retest_on_change = 0\n"), "{s}");
    assert!(s.contains("retest_every = 7\n"), "{s}");
}

// ------------------------------------------------------------------ sweep

fn sweep_opts(out: &Path) -> SweepOptions {
    SweepOptions {
        axes: vec!["gain=1,2".into(), "control.starts=1,3".into()],
        seeds: vec![0, 1, 2],
        jobs: Some(2),
        out: Some(out.to_path_buf()),
        progress: false,
        ..SweepOptions::default()
    }
}

fn fake_spec() -> Spec {
    Spec::load(&specs_dir().join("fake.toml")).unwrap()
}

/// summary.csv without the (timing) duration column.
fn summary_without_duration(dir: &Path) -> Vec<Vec<String>> {
    let c = Csv::read(&dir.join("summary.csv")).unwrap();
    let i = c.index("duration_s").unwrap();
    let mut rows: Vec<Vec<String>> = c
        .rows
        .iter()
        .map(|r| {
            r.iter()
                .enumerate()
                .filter(|(k, _)| *k != i)
                .map(|(_, v)| v.clone())
                .collect()
        })
        .collect();
    rows.insert(
        0,
        c.columns
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != i)
            .map(|(_, v)| v.clone())
            .collect(),
    );
    rows
}

#[test]
fn sweep_runs_the_cartesian_grid_and_writes_summaries() {
    let d = tempfile::tempdir().unwrap();
    let r = sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &sweep_opts(d.path()),
    )
    .unwrap();
    assert_eq!(r.records.len(), 12);
    assert_eq!((r.ran, r.skipped, r.failed), (12, 0, 0));
    let s = Csv::read(&d.path().join("summary.csv")).unwrap();
    assert_eq!(s.rows.len(), 12);
    assert_eq!(
        &s.columns[..4],
        &["param_control.starts", "param_gain", "seed", "status"]
    );
    for c in [
        "err",
        "starts",
        "claim_C1",
        "claim_C1_passed",
        "claim_C4",
        "error",
    ] {
        assert!(
            s.index(c).is_some(),
            "summary.csv lacks {c}: {:?}",
            s.columns
        );
    }
    let a = Csv::read(&d.path().join("aggregate.csv")).unwrap();
    assert_eq!(a.rows.len(), 4);
    for c in [
        "n_seeds",
        "err_mean",
        "err_std",
        "err_ci95_lo",
        "err_ci95_hi",
        "claim_C1_pass_rate",
    ] {
        assert!(
            a.index(c).is_some(),
            "aggregate.csv lacks {c}: {:?}",
            a.columns
        );
    }
    // Cell gain=1, starts=1: err = 0.1 + 0.01 * seed over seeds 0..2 -> mean 0.11, std 0.01.
    let mean = a.f64s("err_mean").unwrap();
    let std = a.f64s("err_std").unwrap();
    assert!(
        (mean[0] - 0.11).abs() < 1e-12 && (std[0] - 0.01).abs() < 1e-12,
        "{mean:?} {std:?}"
    );
    let hi = a.f64s("err_ci95_hi").unwrap();
    // t(0.975, 2) in closed form, (2p - 1) / sqrt(2p(1 - p)) = 4.30265... (tables: 4.303).
    let t = 0.95 / (2.0 * 0.975 * 0.025f64).sqrt();
    assert!(
        (hi[0] - (0.11 + t * 0.01 / 3f64.sqrt())).abs() < 1e-9,
        "{hi:?}"
    );
    assert!(d.path().join("sweep.toml").is_file() && d.path().join("spec.resolved.toml").is_file());
    assert_eq!(
        std::fs::read_dir(d.path().join("cells")).unwrap().count(),
        12
    );
}

#[test]
fn sweep_records_failing_cells_and_goes_on() {
    let d = tempfile::tempdir().unwrap();
    let o = SweepOptions {
        axes: vec!["control.starts=1,7,13".into()],
        ..sweep_opts(d.path())
    };
    let r = sweep::sweep(&fake_spec(), &registry(Fake::default()), &o).unwrap();
    assert_eq!(r.records.len(), 9);
    assert_eq!(r.failed, 6);
    let errs: Vec<&str> = r
        .records
        .iter()
        .filter_map(|x| x.error.as_deref())
        .collect();
    assert!(
        errs.iter().any(|e| e.contains("boom"))
            && errs.iter().any(|e| e.contains("panicked: unlucky starts")),
        "{errs:?}"
    );
    let a = Csv::read(&d.path().join("aggregate.csv")).unwrap();
    assert_eq!(a.strings("n_error").unwrap(), vec!["0", "3", "3"]);
    assert_eq!(
        a.strings("claim_C1_pass_rate").unwrap(),
        vec!["1", "0", "0"]
    );
    // Through the command: a failed cell is exit 1.
    let mut out = Vec::new();
    let oc = sweep::sweep_command(
        "fake",
        &specs_dir(),
        &registry(Fake::default()),
        &o,
        &mut out,
    )
    .unwrap();
    assert_eq!(oc, Outcome::Fail);
}

#[test]
fn sweep_rerun_skips_finished_cells() {
    let d = tempfile::tempdir().unwrap();
    let f = Fake::default();
    let r = sweep::sweep(&fake_spec(), &registry(f.clone()), &sweep_opts(d.path())).unwrap();
    assert_eq!(f.calls.load(Ordering::SeqCst), 12);
    let first = summary_without_duration(d.path());
    // "Interrupt": lose two cell files, then rerun.
    let cells: Vec<PathBuf> = std::fs::read_dir(d.path().join("cells"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    std::fs::remove_file(&cells[0]).unwrap();
    std::fs::remove_file(&cells[5]).unwrap();
    let r2 = sweep::sweep(&fake_spec(), &registry(f.clone()), &sweep_opts(d.path())).unwrap();
    assert_eq!((r2.ran, r2.skipped), (2, 10));
    assert_eq!(f.calls.load(Ordering::SeqCst), 14);
    assert_eq!(summary_without_duration(d.path()), first);
    assert_eq!(r.records.len(), r2.records.len());
}

#[test]
fn sweep_shards_partition_and_merge_reproduces_the_full_sweep() {
    let d = tempfile::tempdir().unwrap();
    let full = d.path().join("full");
    sweep::sweep(&fake_spec(), &registry(Fake::default()), &sweep_opts(&full)).unwrap();
    let mut shard_dirs = vec![];
    let mut n = 0;
    for k in 1..=3 {
        let sd = d.path().join(format!("shard-{k}"));
        let r = sweep::sweep(
            &fake_spec(),
            &registry(Fake::default()),
            &SweepOptions {
                shard: Some((k, 3)),
                ..sweep_opts(&sd)
            },
        )
        .unwrap();
        n += r.records.len();
        shard_dirs.push(sd);
    }
    assert_eq!(n, 12, "shards must partition the grid");
    let merged = d.path().join("merged");
    let mut out = Vec::new();
    assert_eq!(
        sweep::merge_command(&shard_dirs, &merged, &mut out).unwrap(),
        Outcome::Pass
    );
    assert_eq!(
        summary_without_duration(&merged),
        summary_without_duration(&full)
    );
    // Incomplete: only two shards -> reported, exit 1.
    let mut out = Vec::new();
    assert_eq!(
        sweep::merge_command(&shard_dirs[..2], &d.path().join("m2"), &mut out).unwrap(),
        Outcome::Fail
    );
    assert!(String::from_utf8(out).unwrap().contains("missing"));
    // Duplicates that agree are dropped; ones that disagree are a conflict.
    let r = sweep::merge(
        &[
            shard_dirs[0].clone(),
            shard_dirs[0].clone(),
            shard_dirs[1].clone(),
        ],
        &d.path().join("m3"),
    )
    .unwrap();
    assert_eq!(r.duplicates, 4);
    let cell = std::fs::read_dir(shard_dirs[1].join("cells"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let text = std::fs::read_to_string(&cell).unwrap();
    let mut rec: sweep::CellRecord = serde_json::from_str(&text).unwrap();
    rec.metrics.insert("err".into(), Some(99.0));
    let conflict = d.path().join("conflict");
    std::fs::create_dir_all(conflict.join("cells")).unwrap();
    std::fs::write(
        conflict.join("cells").join(cell.file_name().unwrap()),
        serde_json::to_string(&rec).unwrap(),
    )
    .unwrap();
    let e = sweep::merge(&[shard_dirs[1].clone(), conflict], &d.path().join("m4")).unwrap_err();
    assert!(matches!(e, ExperimentError::MergeConflict { .. }), "{e}");
}

#[test]
fn sweep_rejects_bad_axes_before_running() {
    let d = tempfile::tempdir().unwrap();
    let f = Fake::default();
    let e = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            axes: vec!["control.nope=1,2".into()],
            ..sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("params.control.nope"), "{e}");
    let e = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            axes: vec!["control.starts=0,1".into()],
            ..sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::InvalidParams { .. }), "{e}");
    assert_eq!(f.calls.load(Ordering::SeqCst), 0);
}

// ------------------------------------------------------------------ check

fn check_opts(root: &Path, update: bool) -> CheckOptions {
    CheckOptions {
        baseline: root.join("baseline"),
        update,
        only: vec![],
        verbose: false,
        run: RunOptions {
            experiments_dir: specs_dir(),
            out: root.join("runs"),
            jobs: Some(2),
            ..RunOptions::default()
        },
    }
}

#[test]
fn check_passes_unchanged_and_detects_a_moved_metric() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    // No baseline yet: an error with advice, exit 2.
    let e = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("--update"), "{e}");
    // Write it explicitly.
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), true),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
    for f in check::BASELINE_FILES {
        assert!(d.path().join("baseline/fake").join(f).is_file(), "{f}");
    }
    // Unchanged: pass. wall_s differs? It is deterministic here, and skipped anyway.
    let mut out = Vec::new();
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
    // A moved metric: regression, exit 1, and the table says what moved.
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake {
            offset: 1e-3,
            ..Fake::default()
        }),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    assert_eq!(o, Outcome::Fail);
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("err") && text.contains("MOVED"), "{text}");
    assert!(
        !text.contains("wall_s"),
        "skipped metrics are not shown: {text}"
    );
    // A claim that passed in the baseline and fails now.
    let mut out = Vec::new();
    let o = check::check(
        &registry(Fake {
            offset: 0.5,
            ..Fake::default()
        }),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap();
    assert_eq!(o, Outcome::Fail);
    assert!(String::from_utf8(out).unwrap().contains("REGRESSED"));
}

// ------------------------------------------------------------------ plot

fn write(p: &Path, s: &str) {
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(p, s).unwrap();
}

fn synthetic_trajectory(payload: bool, wobble: f64) -> String {
    let mut s = String::from("time,phase,q.j1,qd.j1,tau.j1,target.j1,q.j2,qd.j2,tau.j2,target.j2,pred_err,replaced,payload_kg,decide_s\n");
    for i in 0..200 {
        let t = i as f64 * 0.05;
        let phase = if i < 40 { "babble" } else { "control" };
        let target1 = if i < 100 { 0.5 } else { -0.3 };
        let q1 = target1 * (1.0 - (-(t % 5.0)).exp()) + wobble * (3.0 * t).sin() * (-t).exp();
        let p = if payload && (120..160).contains(&i) {
            0.3
        } else {
            0.0
        };
        s.push_str(&format!(
            "{t},{phase},{q1},{},{},{target1},{},{},{},0.2,{},{},{p},0.001\n",
            (3.0 * t).cos(),
            (2.0 * t).sin(),
            0.1 * t.cos(),
            -0.2,
            t.cos(),
            0.01 * (t - 6.0).abs(),
            if p > 0.0 && i % 5 == 0 { 1 } else { 0 }
        ));
    }
    s
}

#[test]
fn plot_draws_every_figure_as_svg_and_png() {
    let d = tempfile::tempdir().unwrap();
    let seed = d.path().join("run/seed-0");
    write(
        &seed.join("trajectory.csv"),
        &synthetic_trajectory(true, 0.0),
    );
    write(
        &seed.join("trajectory_no_relevance.csv"),
        &synthetic_trajectory(false, 0.3),
    );
    let mut grid = String::from("a.j1,a.j2,cost\n");
    for i in 0..21 {
        for j in 0..21 {
            let (x, y) = (-1.0 + 0.1 * i as f64, -1.0 + 0.1 * j as f64);
            grid.push_str(&format!(
                "{x},{y},{}\n",
                (x - 0.3).powi(2) + 2.0 * (y + 0.2).powi(2)
            ));
        }
    }
    write(&seed.join("cost_grid.csv"), &grid);
    let mut paths = String::from("start,iter,a.j1,a.j2,cost\n");
    for s in 0..3 {
        for it in 0..10 {
            let f = 0.7f64.powi(it);
            let (x, y) = (0.3 + (s as f64 - 1.0) * 0.8 * f, -0.2 + 0.7 * f);
            paths.push_str(&format!("{s},{it},{x},{y},0\n"));
        }
    }
    write(&seed.join("rprop_paths.csv"), &paths);
    let mut ard = String::from("iteration,output,input,weight\n");
    for it in [0, 1, 5, 10, 20] {
        for o in ["dq.j1", "dq.j2", "dqd.j1"] {
            for i in ["q.j1", "q.j2", "qd.j1", "qd.j2", "tau.j1", "tau.j2"] {
                ard.push_str(&format!(
                    "{it},{o},{i},{}\n",
                    ((it as f64 + o.len() as f64 * i.len() as f64) % 7.0) / 7.0
                ));
            }
        }
    }
    write(&seed.join("ard.csv"), &ard);
    let mut tree =
        String::from("node,parent,on_path,cost,variance,q.j1,qd.j1,tau.j1,q.j2,qd.j2,tau.j2\n");
    for n in 0..60 {
        let parent = if n == 0 { -1 } else { (n - 1) / 2 };
        let on_path = [0, 1, 3, 7, 15, 31].contains(&n) as i32;
        let a = n as f64 * 0.37;
        tree.push_str(&format!(
            "{n},{parent},{on_path},{},0.01,{},{},{},0,0,0\n",
            n as f64 * 0.1,
            a.cos() * n as f64 / 60.0,
            a.sin() * n as f64 / 60.0,
            (a * 2.0).sin()
        ));
    }
    write(&seed.join("tree.csv"), &tree);

    let r = plot::plot(&d.path().join("run"), &PlotOptions::default()).unwrap();
    assert_eq!(
        r.drawn,
        vec!["fig3", "fig6", "fig4", "fig5", "fig7", "fig8"],
        "{:?}",
        r.skipped
    );
    for fig in ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8"] {
        let svg = std::fs::read_to_string(seed.join(format!("figures/{fig}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.len() > 5_000 && svg.contains("<text"),
            "{fig}.svg is trivial"
        );
        let png = std::fs::read(seed.join(format!("figures/{fig}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        assert!(
            png.len() > 10_000,
            "{fig}.png is trivial ({} bytes)",
            png.len()
        );
    }
}

#[test]
fn plot_skips_figures_without_csvs_and_errors_without_any() {
    let d = tempfile::tempdir().unwrap();
    write(
        &d.path().join("seed-2/trajectory.csv"),
        &synthetic_trajectory(false, 0.0),
    );
    let r = plot::plot(
        d.path(),
        &PlotOptions {
            out: Some(d.path().join("figs")),
            ..PlotOptions::default()
        },
    )
    .unwrap();
    assert_eq!(r.drawn, vec!["fig3"]);
    let skipped: BTreeMap<String, String> = r.skipped.into_iter().collect();
    assert!(skipped.contains_key("fig6") && skipped.contains_key("fig8"));
    assert!(d.path().join("figs/fig3.png").is_file());
    let empty = tempfile::tempdir().unwrap();
    assert!(plot::plot(empty.path(), &PlotOptions::default()).is_err());
    // Through the binary: no CSVs -> exit 2.
    let o = assert_cmd::Command::cargo_bin("sensorimotor")
        .unwrap()
        .arg("plot")
        .arg(empty.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}
