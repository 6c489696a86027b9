//! Runs of the fake study: the run directory's files, claims, exit codes, atomicity.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use sensorimotor::experiment::runner::{self, exit_code, Outcome, RunOptions};
use sensorimotor::experiment::table::Csv;
use sensorimotor::experiment::{error_chain, ExperimentError, Registry, Spec};

use crate::common::{registry, run_opts, specs_dir, write_spec};
use crate::fake_study::{Constant, Fake};

fn run_dirs(exp_dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(exp_dir)
        .map(|rd| rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn params_are_checked_once_and_shared_by_every_seed() {
    let d = tempfile::tempdir().unwrap();
    let f = Fake::default();
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    runner::run_spec(&spec, &registry(f.clone()), &run_opts(d.path())).unwrap();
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
            ..run_opts(d.path())
        },
    )
    .unwrap();
    assert!(r.metrics.iter().all(|(_, m)| m["value"] == 4.0), "{r:?}");
    let fake = runner::run_spec(
        &Spec::load(&specs_dir().join("fake.toml")).unwrap(),
        &reg,
        &run_opts(d.path()),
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
        &run_opts(d.path()),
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
        &run_opts(d.path()),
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
    let pass = runner::run_target("fake", &reg, &run_opts(d.path()), &mut Vec::new());
    assert_eq!(exit_code(&pass), 0);
    // gain = 5 -> err = 0.5.. fails C1 (< 0.5).
    let fail = runner::run_target(
        "fake",
        &reg,
        &RunOptions {
            overrides: vec!["gain=5".into()],
            ..run_opts(d.path())
        },
        &mut Vec::new(),
    );
    assert_eq!(exit_code(&fail), 1);
    let err = runner::run_target("nosuch", &reg, &run_opts(d.path()), &mut Vec::new());
    assert_eq!(exit_code(&err), 2);
    assert!(err.unwrap_err().to_string().contains("available: fake"));
    // A single seed via --seed.
    let one = runner::run_spec(
        &Spec::load(&specs_dir().join("fake.toml")).unwrap(),
        &reg,
        &RunOptions {
            seed: Some(3),
            ..run_opts(d.path())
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
        ..run_opts(&d.path().join("runs"))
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
    let first = runner::run_spec(&spec, &registry(Fake::default()), &run_opts(d.path())).unwrap();
    let before = std::fs::read(first.run_dir.join("claims.json")).unwrap();
    let second = runner::run_spec(&spec, &registry(Fake::default()), &run_opts(d.path())).unwrap();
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
        &run_opts(d.path()),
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
            ..run_opts(d.path())
        },
    )
    .unwrap_err();
    // The panic is the error's cause (its source), not part of its own message.
    assert!(error_chain(&e).contains("panicked: unlucky starts"), "{e}");
    assert_eq!(run_dirs(&d.path().join("fake")).len(), 2);
}

#[test]
fn an_input_edited_during_a_run_changes_no_later_seed_nor_the_recorded_hash() {
    let d = tempfile::tempdir().unwrap();
    let original = "<mujoco/> the first version";
    std::fs::write(d.path().join("arm.xml"), original).unwrap();
    let spec = crate::common::spec_with_input(d.path(), "fake", "arm.xml");
    let f = Fake {
        edit_input_to: Some("<mujoco/> edited while seed 0 ran: longer".into()),
        ..Fake::default()
    };
    let r = runner::run_spec(
        &spec,
        &registry(f.clone()),
        &RunOptions {
            base_dir: d.path().to_path_buf(),
            jobs: Some(1),
            ..run_opts(&d.path().join("runs"))
        },
    )
    .unwrap();
    // The edit happened, during the run ...
    assert_ne!(
        std::fs::read_to_string(d.path().join("arm.xml")).unwrap(),
        original
    );
    // ... and every seed read the bytes the run hashed.
    for (seed, m) in &r.metrics {
        assert_eq!(m["input_bytes"], original.len() as f64, "seed {seed}");
    }
    let recorded: Vec<&str> = r
        .provenance
        .inputs
        .iter()
        .map(|i| i.sha256.as_str())
        .collect();
    assert_eq!(
        recorded,
        [sensorimotor::util::sha256_hex(original.as_bytes()).as_str()]
    );
}

#[test]
fn a_study_s_arm_is_built_from_the_run_s_snapshot_of_its_model() {
    use sensorimotor::experiment::inputs::InputFiles;
    use sensorimotor::experiment::study::RunCtx;
    use sensorimotor::studies::common::{load_arm, ArmSetup};
    let d = tempfile::tempdir().unwrap();
    let model = d.path().join("arm.xml");
    std::fs::copy(crate::common::data("light_two_link.xml"), &model).unwrap();
    let files = InputFiles::new();
    files.read(&model).unwrap();
    // The file on disk is replaced by one that does not compile ...
    std::fs::write(&model, "<mujoco><not-mjcf/></mujoco>").unwrap();
    let ctx = |inputs| RunCtx {
        model_override: Some(&model),
        inputs,
        ..RunCtx::at("x", 0, d.path())
    };
    let setup = ArmSetup::default();
    // ... the run's snapshot still builds the arm it read; the file as it is now does not.
    let arm = load_arm(&ctx(Some(&files)), &setup).unwrap();
    assert_eq!(arm.joint_names().len(), 2);
    assert!(load_arm(&ctx(None), &setup).is_err());
}

#[test]
fn a_sweep_axis_that_model_overrides_is_an_error() {
    let d = crate::probe_util::scratch();
    let light = crate::common::data("light_two_link.xml");
    let light = light.to_str().unwrap();
    let axis = format!("arm.model=models/pr2_right_arm.xml,{light}");
    let line = crate::probe_util::fails_in(
        d.path(),
        &[
            "sweep", "learning", "--set", &axis, "--model", light, "--seeds", "0..1", "--out", "s",
        ],
        &[
            "the axis `arm.model`",
            "--model",
            "drop --model, or the axis",
        ],
    );
    assert!(!d.path().join("s").exists(), "{line}");
    // Another axis with --model is a sweep of that arm.
    let out = crate::probe_util::bin_in(d.path())
        .args([
            "sweep",
            "learning",
            "--set",
            "agent.babble_samples=5,6",
            "--model",
            light,
            "--shard",
            "1/1000",
            "--out",
            "t",
        ])
        .output()
        .unwrap();
    assert_ne!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The fake spec with a claim on the metric `metric` (`err` = 0.1 * gain + 0.01 * seed: 0.20 to
/// 0.24 over seeds 0-4 at the spec's gain 2), `err < threshold`.
fn spec_with_metric_claim(dir: &Path, metric: &str, threshold: f64) -> PathBuf {
    let body = std::fs::read_to_string(specs_dir().join("fake.toml")).unwrap();
    write_spec(
        dir,
        "fake",
        &format!(
            "{body}\n[claims.err_small]\nmetric = \"{metric}\"\ndescription = \"err below {{threshold}}\"\nthreshold = {threshold}\ncomparison = \"<\"\n"
        ),
    )
}

/// A fresh directory, the fake study's registry, and options running into `<dir>/runs`.
fn metric_claim_setup() -> (tempfile::TempDir, Registry, RunOptions) {
    let d = tempfile::tempdir().unwrap();
    let o = run_opts(&d.path().join("runs"));
    (d, registry(Fake::default()), o)
}

#[test]
fn a_claim_on_a_metric_is_checked_like_the_studys() {
    let (d, reg, o) = metric_claim_setup();
    let pass = spec_with_metric_claim(&d.path().join("pass"), "err", 0.25);
    let r = runner::run_spec(&Spec::load(&pass).unwrap(), &reg, &o).unwrap();
    let c = r.claims.iter().find(|c| c.id == "err_small").unwrap();
    assert!(c.passed, "{c:?}");
    assert_eq!(c.description, "err below 0.25");
    // Each seed's value is its metric, the claim's the worst of them.
    for s in &c.per_seed {
        let m = r.metrics.iter().find(|(seed, _)| *seed == s.seed).unwrap();
        assert_eq!(s.value, Some(m.1["err"]), "seed {}", s.seed);
    }
    assert!((c.value.unwrap() - 0.24).abs() < 1e-12, "{c:?}");
    // A threshold two seeds miss: the claim fails, exit 1, as a study's claim does.
    let fail = spec_with_metric_claim(&d.path().join("fail"), "err", 0.225);
    let out = runner::run_target(fail.to_str().unwrap(), &reg, &o, &mut Vec::new());
    assert_eq!(exit_code(&out), 1);
    let json = std::fs::read_to_string(
        run_dirs(&d.path().join("runs/fake"))
            .last()
            .unwrap()
            .join("claims.json"),
    )
    .unwrap();
    let claims: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let c = claims.iter().find(|c| c["id"] == "err_small").unwrap();
    assert_eq!(c["passed"], false);
    assert_eq!(
        c["per_seed"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| s["passed"] == false)
            .count(),
        2
    );
}

#[test]
fn a_claim_on_an_unknown_metric_is_an_error_naming_the_closest() {
    let (d, reg, o) = metric_claim_setup();
    let spec = spec_with_metric_claim(&d.path().join("specs"), "er", 0.25);
    let out = runner::run_target(spec.to_str().unwrap(), &reg, &o, &mut Vec::new());
    assert_eq!(exit_code(&out), 2);
    let e = error_chain(&out.unwrap_err());
    assert!(
        e.contains("`claims.err_small.metric` = \"er\" names no metric")
            && e.contains("closest: err,"),
        "{e}"
    );
    // Nothing is published.
    assert!(run_dirs(&d.path().join("runs/fake")).is_empty());
}

#[test]
fn a_label_names_the_run_directory_and_is_recorded() {
    let d = tempfile::tempdir().unwrap();
    let spec = Spec::load(&specs_dir().join("fake.toml")).unwrap();
    let opts = |label: Option<&str>| RunOptions {
        label: label.map(str::to_string),
        seed: Some(0),
        ..run_opts(d.path())
    };
    let r = runner::run_spec(&spec, &registry(Fake::default()), &opts(Some("tuned.1"))).unwrap();
    let name = r.run_dir.file_name().unwrap().to_string_lossy().to_string();
    let (stamp, rest) = name.split_once('-').unwrap();
    assert!(
        stamp.ends_with('Z') && rest.starts_with("tuned.1-s0-"),
        "{name}"
    );
    assert_eq!(r.provenance.run_id, name);
    assert_eq!(r.provenance.label.as_deref(), Some("tuned.1"));
    let prov = std::fs::read_to_string(r.run_dir.join("provenance.toml")).unwrap();
    assert!(prov.contains("label = \"tuned.1\""), "{prov}");
    // Without one: no label in the name or the provenance.
    let r = runner::run_spec(&spec, &registry(Fake::default()), &opts(None)).unwrap();
    let name = r.run_dir.file_name().unwrap().to_string_lossy().to_string();
    assert!(name.split_once('-').unwrap().1.starts_with("s0-"), "{name}");
    assert!(r.provenance.label.is_none());
    // A label a directory name cannot carry is refused before anything runs.
    for bad in ["a/b", ".hidden", "", "-x", "a b"] {
        let f = Fake::default();
        let e = runner::run_spec(&spec, &registry(f.clone()), &opts(Some(bad))).unwrap_err();
        assert!(matches!(e, ExperimentError::BadLabel { .. }), "{bad}: {e}");
        assert_eq!(f.calls.load(Ordering::SeqCst), 0, "{bad}");
    }
}

#[test]
fn a_sweep_records_its_label_and_a_resume_under_another_is_refused() {
    use sensorimotor::experiment::sweep::{self, SweepOptions};
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    let opts = |label: &str| SweepOptions {
        label: Some(label.to_string()),
        ..crate::common::gain_sweep_opts(&out)
    };
    let spec = crate::common::fake_spec();
    sweep::sweep(&spec, &registry(Fake::default()), &opts("first")).unwrap();
    let meta = std::fs::read_to_string(out.join("sweep.toml")).unwrap();
    assert!(meta.contains("label = \"first\""), "{meta}");
    let r = sweep::sweep(&spec, &registry(Fake::default()), &opts("first")).unwrap();
    assert_eq!(r.ran, 0, "resumed");
    let e = sweep::sweep(&spec, &registry(Fake::default()), &opts("second")).unwrap_err();
    assert!(e.to_string().contains("label `first`, not `second`"), "{e}");
    assert_eq!(
        sweep::default_dir("fake", Some("first")),
        Path::new("sweeps/fake-first")
    );
    assert_eq!(sweep::default_dir("fake", None), Path::new("sweeps/fake"));
}

#[test]
fn a_bad_label_is_one_error_line_naming_it() {
    let d = crate::common::scratch();
    for cmd in ["run", "sweep"] {
        crate::common::fails_with_one_line(
            d.path(),
            &[cmd, "learning", "--label", "a/b"],
            &["--label `a/b`", "letters, digits"],
        );
    }
}
