//! Nothing lost, nothing silently wrong (issue 13): one section per class of failure, each with
//! the cases and others of the same class.
//!
//! - identity: a result computed on another model, another or an edited input file, another
//!   experiment or an older layout is never reused;
//! - no silent overwrite: inputs, earlier sweeps and merges, the baseline (atomic as a whole),
//!   stale `.partial` directories;
//! - every number checked where it is read (finite, in range, bounded where work scales);
//! - models read back are validated;
//! - `check` fails closed;
//! - the fit's sample budget and progress;
//! - exit codes and one-line errors, no panic text;
//! - the minor items (CRLF line numbers, merge of two runs of one shard, header-only CSVs).

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use sensorimotor::experiment::check;
use sensorimotor::experiment::runner::{self, Outcome, RunOptions};
use sensorimotor::experiment::sweep::{self, CellRecord, SweepOptions};
use sensorimotor::experiment::ExperimentError;

use crate::common::{
    self, bin, cell_files, check_opts, fails_with_one_line, fake_spec, gain_sweep_opts, read_all,
    registry, rows_csv, scratch, spec_with_input,
};
use crate::fake_study::Fake;

// ------------------------------------------------------------------ identity

#[test]
fn a_sweep_with_another_model_does_not_reuse_the_cells_of_the_default_one() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    let f = Fake::default();
    sweep::sweep(&fake_spec(), &registry(f.clone()), &gain_sweep_opts(&out)).unwrap();
    assert_eq!(f.calls.load(Ordering::SeqCst), 4);
    let before = read_all(&out);
    // The case: the same sweep with --model X into the directory of default-model cells.
    let model = d.path().join("other_arm.xml");
    std::fs::write(&model, "<mujoco/>").unwrap();
    let e = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            model: Some(model.clone()),
            ..gain_sweep_opts(&out)
        },
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::OtherSweep { .. }), "{e}");
    assert!(e.to_string().contains("--model"), "{e}");
    assert_eq!(f.calls.load(Ordering::SeqCst), 4, "nothing ran");
    assert_eq!(read_all(&out), before, "nothing was written");
    // Into a fresh directory it runs every cell, and its cells carry the model's hash.
    let out2 = d.path().join("sw2");
    let r = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            model: Some(model.clone()),
            ..gain_sweep_opts(&out2)
        },
    )
    .unwrap();
    assert_eq!((r.ran, r.skipped), (4, 0));
    let meta = std::fs::read_to_string(out2.join("sweep.toml")).unwrap();
    let sha = sensorimotor::util::sha256_file(&model).unwrap();
    assert!(meta.contains(&sha), "{meta}");
    let spec = std::fs::read_to_string(out2.join("spec.resolved.toml")).unwrap();
    assert!(spec.contains("# --model") && spec.contains(&sha), "{spec}");
}

#[test]
fn an_input_file_edited_in_place_is_noticed() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().to_path_buf();
    std::fs::write(base.join("arm.xml"), "<mujoco model='a'/>").unwrap();
    let spec = spec_with_input(&base, "fake", "arm.xml");
    let opts = SweepOptions {
        base_dir: base.clone(),
        ..gain_sweep_opts(&base.join("sw"))
    };
    let f = Fake::default();
    sweep::sweep(&spec, &registry(f.clone()), &opts).unwrap();
    // Resuming with the file unchanged reuses every cell.
    let r = sweep::sweep(&spec, &registry(f.clone()), &opts).unwrap();
    assert_eq!((r.ran, r.skipped), (0, 4));
    // Edited in place: the directory holds results of the old contents.
    std::fs::write(base.join("arm.xml"), "<mujoco model='b'/>").unwrap();
    let e = sweep::sweep(&spec, &registry(f.clone()), &opts).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, ExperimentError::OtherSweep { .. }) && msg.contains("arm.xml"),
        "{msg}"
    );
    assert_eq!(f.calls.load(Ordering::SeqCst), 4);
    // A run names the file and its hash in spec.resolved.toml and provenance.toml, and its run
    // id changes with the contents.
    let run = |o: &Path| {
        runner::run_spec(
            &spec,
            &registry(f.clone()),
            &RunOptions {
                experiments_dir: base.clone(),
                out: o.to_path_buf(),
                base_dir: base.clone(),
                seed: Some(0),
                jobs: Some(1),
                ..RunOptions::default()
            },
        )
        .unwrap()
    };
    let a = run(&base.join("runs"));
    std::fs::write(base.join("arm.xml"), "<mujoco model='c'/>").unwrap();
    let b = run(&base.join("runs"));
    let id = |r: &runner::RunReport| r.provenance.run_id.rsplit('-').next().unwrap().to_string();
    assert_ne!(id(&a), id(&b), "the run id carries the input's content");
    let sha = sensorimotor::util::sha256_file(&base.join("arm.xml")).unwrap();
    let resolved = std::fs::read_to_string(b.run_dir.join("spec.resolved.toml")).unwrap();
    assert!(resolved.contains(&format!("sha256:{sha}")), "{resolved}");
    assert_eq!(b.provenance.inputs.len(), 1);
    assert_eq!(b.provenance.inputs[0].sha256, sha);
    // A missing input is an error naming it, before anything runs.
    std::fs::remove_file(base.join("arm.xml")).unwrap();
    let e = runner::run_spec(
        &spec,
        &registry(f.clone()),
        &RunOptions {
            out: base.join("runs"),
            base_dir: base.clone(),
            ..RunOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("arm.xml"), "{e}");
}

#[test]
fn a_cell_file_of_another_identity_is_rerun_not_reused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    let f = Fake::default();
    sweep::sweep(&fake_spec(), &registry(f.clone()), &gain_sweep_opts(&out)).unwrap();
    // Tamper: one cell claims another identity; one predates identities (no field).
    let files = cell_files(&out);
    for (k, p) in files.iter().take(2).enumerate() {
        let mut rec: CellRecord =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        rec.identity = if k == 0 {
            Some("0000000000000000".into())
        } else {
            None
        };
        std::fs::write(p, serde_json::to_string(&rec).unwrap()).unwrap();
    }
    let r = sweep::sweep(&fake_spec(), &registry(f.clone()), &gain_sweep_opts(&out)).unwrap();
    assert_eq!((r.ran, r.skipped), (2, 2));
    assert!(r.records.iter().all(|x| x.identity.is_some()));
}

#[test]
fn run_ids_and_resolved_specs_differ_with_model() {
    let d = scratch();
    let spec_of = |extra: &[&str]| {
        let mut args = vec!["run", "learning", "--print-spec"];
        args.extend_from_slice(extra);
        let out = bin().current_dir(d.path()).args(&args).output().unwrap();
        assert!(out.status.success(), "{out:?}");
        String::from_utf8(out.stdout).unwrap()
    };
    let plain = spec_of(&[]);
    let other = spec_of(&["--model", "tests/data/two_link_arm.xml"]);
    let sha = sensorimotor::util::sha256_file(&common::data("two_link_arm.xml")).unwrap();
    assert!(
        other.contains("# --model") && other.contains(&sha),
        "{other}"
    );
    assert!(!plain.contains(&sha), "{plain}");
    let pr2 = sensorimotor::util::sha256_file(&common::pr2()).unwrap();
    assert!(
        plain.contains(&pr2),
        "the default model is named by its hash: {plain}"
    );
    let id = |s: &str| {
        s.lines()
            .find(|l| l.starts_with("# identity "))
            .unwrap()
            .to_string()
    };
    assert_ne!(id(&plain), id(&other));
}

#[test]
fn a_sweep_directory_of_an_older_layout_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &gain_sweep_opts(&out),
    )
    .unwrap();
    let p = out.join("sweep.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let old: String = text
        .lines()
        .take_while(|l| !l.starts_with("grid") && !l.starts_with("identity"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&p, old).unwrap();
    let e = sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &gain_sweep_opts(&out),
    )
    .unwrap_err();
    assert!(e.to_string().contains("earlier version"), "{e}");
}

// ------------------------------------------------------------------ no silent overwrite

#[test]
fn a_sweep_of_another_experiment_or_grid_does_not_overwrite_the_first() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("sw");
    let f = Fake::default();
    sweep::sweep(&fake_spec(), &registry(f.clone()), &gain_sweep_opts(&out)).unwrap();
    let before = read_all(&out);
    // The case: another experiment, the same axis, the same directory.
    let other = spec_with_input(d.path(), "other", "");
    let e = sweep::sweep(&other, &registry(f.clone()), &gain_sweep_opts(&out)).unwrap_err();
    assert!(
        e.to_string().contains("experiment `fake`, not `other`"),
        "{e}"
    );
    // Another grid or other seeds would replace the earlier summaries.
    for o in [
        SweepOptions {
            axes: vec!["gain=1,3".into()],
            ..gain_sweep_opts(&out)
        },
        SweepOptions {
            seeds: vec![0, 1, 2],
            ..gain_sweep_opts(&out)
        },
        SweepOptions {
            shard: Some((1, 2)),
            ..gain_sweep_opts(&out)
        },
    ] {
        let e = sweep::sweep(&fake_spec(), &registry(f.clone()), &o).unwrap_err();
        assert!(matches!(e, ExperimentError::OtherSweep { .. }), "{e}");
    }
    assert_eq!(read_all(&out), before, "the first sweep is untouched");
    // The order of the --set flags is not another grid.
    let r = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            axes: vec!["control.starts=3".into(), "gain=1,2".into()],
            ..gain_sweep_opts(&d.path().join("sw3"))
        },
    )
    .unwrap();
    let r2 = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            axes: vec!["gain=1,2".into(), "control.starts=3".into()],
            ..gain_sweep_opts(&d.path().join("sw3"))
        },
    )
    .unwrap();
    assert_eq!((r.ran, r2.skipped), (4, 4));
    // Cell file names of two experiments over one axis differ.
    assert_ne!(
        sweep::cell_file_name("fake", "gain=1", 0),
        sweep::cell_file_name("other", "gain=1", 0)
    );
}

#[test]
fn a_sweep_into_a_directory_of_other_results_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("summary.csv"), "my,own\n1,2\n").unwrap();
    let e = sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &gain_sweep_opts(&out),
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::OccupiedOut { .. }), "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv")).unwrap(),
        "my,own\n1,2\n"
    );
    // An empty or unrelated directory is fine.
    let free = d.path().join("free");
    std::fs::create_dir_all(&free).unwrap();
    std::fs::write(free.join("notes.txt"), "x").unwrap();
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &gain_sweep_opts(&free),
    )
    .unwrap();
    assert!(free.join("notes.txt").exists());
}

#[test]
fn merge_never_replaces_an_input_a_sweep_or_an_earlier_merge() {
    let d = tempfile::tempdir().unwrap();
    let shards: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let sd = d.path().join(format!("shard-{k}"));
            sweep::sweep(
                &fake_spec(),
                &registry(Fake::default()),
                &SweepOptions {
                    shard: Some((k, 2)),
                    ..gain_sweep_opts(&sd)
                },
            )
            .unwrap();
            sd
        })
        .collect();
    let before = read_all(&shards[0]);
    // Onto an input (the case), or inside one.
    for out in [shards[0].clone(), shards[0].join("merged")] {
        let e = sweep::merge(&shards, &out).unwrap_err();
        assert!(matches!(e, ExperimentError::OutputIsInput { .. }), "{e}");
    }
    assert_eq!(read_all(&shards[0]), before);
    // Into a sweep directory that is not an input.
    let other_sweep = d.path().join("other");
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &gain_sweep_opts(&other_sweep),
    )
    .unwrap();
    let e = sweep::merge(&shards, &other_sweep).unwrap_err();
    assert!(matches!(e, ExperimentError::OccupiedOut { .. }), "{e}");
    // A merge of everything, then again (the same result: fine), then of less: refused.
    let merged = d.path().join("merged");
    assert_eq!(sweep::merge(&shards, &merged).unwrap().records.len(), 4);
    assert_eq!(sweep::merge(&shards, &merged).unwrap().records.len(), 4);
    let kept = read_all(&merged);
    let e = sweep::merge(&shards[..1], &merged).unwrap_err();
    assert!(matches!(e, ExperimentError::MergeWouldLose { .. }), "{e}");
    assert_eq!(read_all(&merged), kept);
}

#[test]
fn merge_of_shares_of_different_sweeps_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a");
    let b = d.path().join("b");
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &SweepOptions {
            shard: Some((1, 2)),
            ..gain_sweep_opts(&a)
        },
    )
    .unwrap();
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &SweepOptions {
            shard: Some((2, 2)),
            axes: vec!["gain=1,5".into()],
            ..gain_sweep_opts(&b)
        },
    )
    .unwrap();
    let e = sweep::merge(&[a, b], &d.path().join("m")).unwrap_err();
    assert!(matches!(e, ExperimentError::MixedShards { .. }), "{e}");
}

#[test]
fn check_update_is_atomic_as_a_whole() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut out,
    )
    .unwrap();
    let base = d.path().join("baseline");
    let before = read_all(&base);
    // An update whose run fails writes nothing (before, the experiments that ran first were
    // written one by one).
    let failing = Fake {
        fail_seed: Some(3),
        offset: 1.0,
        ..Fake::default()
    };
    assert!(check::check(&registry(failing), &check_opts(d.path(), true), &mut out).is_err());
    assert_eq!(read_all(&base), before);
    // Killed after staging, half-way through the swap: the compare refuses the mixed baseline;
    // the next update finishes the interrupted one.
    let st = base.join(".update.partial");
    std::fs::create_dir_all(st.join("fake")).unwrap();
    for f in check::BASELINE_FILES {
        std::fs::copy(base.join("fake").join(f), st.join("fake").join(f)).unwrap();
    }
    std::fs::write(st.join("COMPLETE"), "fake\n").unwrap();
    std::fs::rename(base.join("fake"), st.join("fake.old")).unwrap();
    let e = check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), false),
        &mut out,
    )
    .unwrap_err();
    assert!(e.to_string().contains("interrupted"), "{e}");
    let mut log = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut log,
    )
    .unwrap();
    assert!(String::from_utf8(log)
        .unwrap()
        .contains("finished an interrupted"));
    assert!(!st.exists());
    assert_eq!(
        check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out
        )
        .unwrap(),
        Outcome::Pass
    );
    // Killed while staging (no COMPLETE): the staging is dropped, the baseline untouched.
    std::fs::create_dir_all(st.join("fake")).unwrap();
    std::fs::write(st.join("fake").join("metrics.csv"), "seed\n").unwrap();
    let before = read_all(&base.join("fake"));
    let mut log = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut log,
    )
    .unwrap();
    assert!(String::from_utf8(log).unwrap().contains("was not changed"));
    assert_eq!(read_all(&base.join("fake")).len(), before.len());
}

#[test]
fn check_says_when_the_baseline_was_computed_on_another_model() {
    let d = tempfile::tempdir().unwrap();
    let specs = d.path().join("specs");
    std::fs::create_dir_all(&specs).unwrap();
    spec_with_input(&specs, "fake", "arm.xml");
    std::fs::write(d.path().join("arm.xml"), "<mujoco model='a'/>").unwrap();
    let opts = |update| {
        let mut o = check_opts(d.path(), update);
        o.run.experiments_dir = specs.clone();
        o.run.base_dir = d.path().to_path_buf();
        o
    };
    let mut out = Vec::new();
    check::check(&registry(Fake::default()), &opts(true), &mut out).unwrap();
    let mut out = Vec::new();
    check::check(&registry(Fake::default()), &opts(false), &mut out).unwrap();
    assert!(!String::from_utf8(out).unwrap().contains("computed on"));
    std::fs::write(d.path().join("arm.xml"), "<mujoco model='b'/>").unwrap();
    let mut out = Vec::new();
    check::check(&registry(Fake::default()), &opts(false), &mut out).unwrap();
    let text = String::from_utf8(out).unwrap();
    assert!(
        text.contains("note: fake: the baseline was computed on") && text.contains("arm.xml"),
        "{text}"
    );
}

#[test]
fn stale_partial_run_directories_are_cleaned_and_live_ones_left() {
    let d = tempfile::tempdir().unwrap();
    let exp = d.path().join("runs").join("fake");
    std::fs::create_dir_all(&exp).unwrap();
    let host = sensorimotor::experiment::provenance::host();
    let dead = exp.join(".20260101T000000Z-s0-deadbeef.partial");
    std::fs::create_dir_all(&dead).unwrap();
    std::fs::write(dead.join(".owner"), format!("4194304 {host}\n")).unwrap();
    std::fs::write(dead.join("metrics.csv"), "half").unwrap();
    let live = exp.join(".20260101T000000Z-s1-deadbeef.partial");
    std::fs::create_dir_all(&live).unwrap();
    std::fs::write(
        live.join(".owner"),
        format!("{} {host}\n", std::process::id()),
    )
    .unwrap();
    runner::run_spec(
        &fake_spec(),
        &registry(Fake::default()),
        &RunOptions {
            out: d.path().join("runs"),
            seed: Some(0),
            ..RunOptions::default()
        },
    )
    .unwrap();
    assert!(!dead.exists(), "the interrupted run's directory is removed");
    assert!(live.exists(), "a run in progress is left alone");
}

// ------------------------------------------------------------------ numbers checked where read

#[test]
fn non_finite_and_unbounded_params_fail_before_running_naming_key_and_bound() {
    let d = scratch();
    let cases: &[(&[&str], &[&str])] = &[
        // the cases
        (
            &["run", "learning", "--set", "targets.tolerance=inf"],
            &["params.targets.tolerance", "finite"],
        ),
        (
            &["run", "learning", "--set", "targets.step=inf"],
            &["params.targets.step", "finite"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "targets.explicit=[[nan,0,0,0,0]]",
            ],
            &["params.targets.explicit[0]", "finite"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "agent.babble_samples=1000000000",
            ],
            &["params.agent.babble_samples", "max_samples"],
        ),
        (
            &["run", "optimisation", "--set", "grid_points=1000000"],
            &["params.grid_points", "MAX_GRID_POINTS"],
        ),
        (
            &["run", "learning", "--set", "arm.env.control_period_s=1e12"],
            &["params.arm.env.control_period_s", "MAX_CONTROL_PERIOD_S"],
        ),
        (
            &["run", "learning", "--seed", "9223372036854775808"],
            &["--seed", "MAX_SEED"],
        ),
        (
            &["run", "learning", "--jobs", "100000"],
            &["--jobs", "MAX_JOBS"],
        ),
        (
            &["sweep", "learning", "--seeds", "0..=18446744073709551615"],
            &["--seeds", "MAX_SEEDS"],
        ),
        (
            &["sweep", "learning", "--seeds", "0..100000000"],
            &["--seeds", "MAX_SEEDS"],
        ),
        (
            &["sweep", "learning", "--seeds", "9223372036854775808"],
            &["--seeds", "MAX_SEED"],
        ),
        (
            &["sweep", "learning", "--jobs", "100000", "--seeds", "0"],
            &["--jobs", "MAX_JOBS"],
        ),
        (
            &["sweep", "learning", "--set", "targets.count=2,2"],
            &["params.targets.count", "twice"],
        ),
        // others of the same class
        (
            &["run", "learning", "--set", "targets.margin=-1"],
            &["params.targets.margin"],
        ),
        (
            &["run", "learning", "--set", "targets.margin=nan"],
            &["params.targets.margin"],
        ),
        (
            &["run", "learning", "--set", "targets.iterations=100000"],
            &["params.targets.iterations", "MAX_TARGET_ITERATIONS"],
        ),
        (
            &["run", "learning", "--set", "targets.count=1000000"],
            &["params.targets.count", "MAX_TARGETS"],
        ),
        (
            &[
                "run",
                "learning",
                "--set",
                "targets.explicit=[[0,0,0,0,0],[0,0]]",
            ],
            &["params.targets.explicit[1]"],
        ),
        (
            &["run", "learning", "--set", "agent.model.max_samples=100000"],
            &["params.agent.model.max_samples", "MAX_MODEL_SAMPLES"],
        ),
        (
            &["run", "learning", "--set", "arm.env.control_period_s=nan"],
            &["params.arm.env.control_period_s"],
        ),
        (&["run", "learning", "--jobs", "0"], &["--jobs"]),
        (
            &["sweep", "learning", "--seeds", "0..=9223372036854775808"],
            &["MAX_SEED"],
        ),
        (
            &["sweep", "learning", "--seeds", "5..5"],
            &["--seeds", "empty"],
        ),
        (
            &["sweep", "learning", "--set", "targets.tolerance=0.1,inf"],
            &["params.targets.tolerance"],
        ),
        (
            &[
                "sweep",
                "learning",
                "--set",
                "targets.count=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.iterations=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "agent.babble_samples=2,3,4,5,6,7,8,9,10,11",
                "--set",
                "targets.step=0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0",
                "--set",
                "targets.margin=0,0.01,0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09",
            ],
            &["MAX_SWEEP_CELLS"],
        ),
        (
            &[
                "sweep",
                "learning",
                "--set",
                "targets.count=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.iterations=1,2,3,4,5,6,7,8,9,10",
                "--set",
                "targets.margin=0,0.01",
                "--seeds",
                "0..10000",
            ],
            &["MAX_SWEEP_ITEMS"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "1000000000",
                "--out",
                "b.csv",
            ],
            &["--samples", "MAX_BABBLE_SAMPLES"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "2",
                "--control-period-s",
                "1e12",
                "--out",
                "b.csv",
            ],
            &["control_period_s", "MAX_CONTROL_PERIOD_S"],
        ),
        (
            &[
                "babble",
                "--model",
                "models/pr2_right_arm.xml",
                "--samples",
                "2",
                "--control-period-s",
                "inf",
                "--out",
                "b.csv",
            ],
            &["control_period_s"],
        ),
    ];
    for (args, needles) in cases {
        let t0 = std::time::Instant::now();
        fails_with_one_line(d.path(), args, needles);
        assert!(
            t0.elapsed().as_secs_f64() < 30.0,
            "{args:?} took {:?}: rejected only after work",
            t0.elapsed()
        );
    }
    assert!(
        !d.path().join("runs").exists(),
        "no run directory was started"
    );
    assert!(!d.path().join("b.csv").exists());
}

#[test]
fn cells_that_resolve_to_one_spec_are_refused() {
    let d = tempfile::tempdir().unwrap();
    // `gain` is a float: 1 and 1.0 are one value.
    let e = sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &SweepOptions {
            axes: vec!["gain=1,1.0".into()],
            ..gain_sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::DuplicateCell { .. }), "{e}");
    // The library's own option checks, without the CLI's parser.
    for o in [
        SweepOptions {
            seeds: vec![u64::MAX],
            ..gain_sweep_opts(d.path())
        },
        SweepOptions {
            jobs: Some(1_000_000),
            ..gain_sweep_opts(d.path())
        },
    ] {
        let e = sweep::sweep(&fake_spec(), &registry(Fake::default()), &o).unwrap_err();
        assert!(matches!(e, ExperimentError::OverBound { .. }), "{e}");
    }
    assert!(!d.path().join("cells").exists());
}

// ------------------------------------------------------------------ models read back

/// A small fitted model: 40 rows of `y = sin(x1) + 0.1 x2`.
fn fitted(dir: &Path) -> (PathBuf, PathBuf) {
    let data = dir.join("d.csv");
    let mut text = String::from("x1,x2,y\n");
    for i in 0..40 {
        let (a, b) = ((i as f64 * 0.37).sin(), (i as f64 * 0.73).cos());
        text.push_str(&format!("{a},{b},{}\n", a.sin() + 0.1 * b));
    }
    std::fs::write(&data, text).unwrap();
    let model = dir.join("m.json");
    let out = bin()
        .args([
            "fit",
            data.to_str().unwrap(),
            "--inputs",
            "x1,x2",
            "--outputs",
            "y",
        ])
        .args(["--out", model.to_str().unwrap(), "--max-iters", "50"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    (data, model)
}

#[test]
fn predict_refuses_edited_models_with_one_line() {
    let d = tempfile::tempdir().unwrap();
    let (data, model) = fitted(d.path());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let edits: Vec<(&str, Edit, &str)> = vec![
        (
            "kept shuffled",
            Box::new(|j| j["model"]["outputs"][0]["kept"] = serde_json::json!([1, 0])),
            "kept inputs",
        ),
        (
            "kept out of range",
            Box::new(|j| j["model"]["outputs"][0]["kept"] = serde_json::json!([5])),
            "kept inputs",
        ),
        (
            "huge signal_var",
            Box::new(|j| {
                j["model"]["outputs"][0]["gp"]["hyperparams"]["signal_var"] = 1e300.into()
            }),
            "signal_var",
        ),
        (
            "negative noise",
            Box::new(|j| {
                j["model"]["outputs"][0]["gp"]["hyperparams"]["noise_std"] = (-1.0).into()
            }),
            "bad.json",
        ),
        (
            "input_names of another length",
            Box::new(|j| j["model"]["input_names"] = serde_json::json!(["x1"])),
            "bad.json",
        ),
        (
            "summary inputs edited",
            Box::new(|j| j["inputs"] = serde_json::json!(["x2", "x1"])),
            "inputs",
        ),
        (
            "summary kept edited",
            Box::new(|j| j["outputs"][0]["kept_inputs"] = serde_json::json!(["x2"])),
            "kept",
        ),
        (
            "training set truncated",
            Box::new(|j| {
                let t = j["model"]["outputs"][0]["x"].as_array().unwrap().len();
                j["model"]["outputs"][0]["x"] = serde_json::Value::Array(
                    j["model"]["outputs"][0]["x"].as_array().unwrap()[..t - 2].to_vec(),
                )
            }),
            "training input values",
        ),
    ];
    for (what, edit, needle) in edits {
        let mut j = json.clone();
        edit(&mut j);
        let bad = d.path().join("bad.json");
        std::fs::write(&bad, serde_json::to_string(&j).unwrap()).unwrap();
        let out = d.path().join("p.csv");
        let line = fails_with_one_line(
            d.path(),
            &[
                "predict",
                bad.to_str().unwrap(),
                data.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            &[needle],
        );
        assert!(!out.exists(), "{what}: {line}");
    }
    // The intact model predicts.
    let out = d.path().join("p.csv");
    let o = bin()
        .args([
            "predict",
            model.to_str().unwrap(),
            data.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success() && out.is_file(), "{o:?}");
}

#[test]
fn fit_and_predict_and_babble_refuse_to_write_over_their_inputs() {
    let d = tempfile::tempdir().unwrap();
    let (data, model) = fitted(d.path());
    let data_before = std::fs::read(&data).unwrap();
    let model_before = std::fs::read(&model).unwrap();
    let ds = data.to_str().unwrap();
    let ms = model.to_str().unwrap();
    let dotted = d.path().join(".").join("d.csv");
    let link = d.path().join("link.csv");
    std::fs::hard_link(&data, &link).unwrap();
    for out in [ds, dotted.to_str().unwrap(), link.to_str().unwrap()] {
        fails_with_one_line(
            d.path(),
            &[
                "fit",
                ds,
                "--inputs",
                "x1,x2",
                "--outputs",
                "y",
                "--out",
                out,
            ],
            &["--out", "is the input"],
        );
    }
    for out in [ms, ds] {
        fails_with_one_line(
            d.path(),
            &["predict", ms, ds, "--out", out],
            &["--out", "is the input"],
        );
    }
    let arm = d.path().join("arm.xml");
    std::fs::copy(common::data("two_link_arm.xml"), &arm).unwrap();
    let arm_before = std::fs::read(&arm).unwrap();
    let a = arm.to_str().unwrap();
    fails_with_one_line(
        d.path(),
        &["babble", "--model", a, "--samples", "2", "--out", a],
        &["--out", "model file"],
    );
    assert_eq!(std::fs::read(&data).unwrap(), data_before);
    assert_eq!(std::fs::read(&model).unwrap(), model_before);
    assert_eq!(std::fs::read(&arm).unwrap(), arm_before);
}

// ------------------------------------------------------------------ check fails closed

#[test]
fn check_fails_closed_on_a_missing_empty_or_unreadable_baseline_file() {
    let d = tempfile::tempdir().unwrap();
    let mut out = Vec::new();
    check::check(
        &registry(Fake::default()),
        &check_opts(d.path(), true),
        &mut out,
    )
    .unwrap();
    let base = d.path().join("baseline").join("fake");
    let pristine = read_all(&base);
    let restore = || {
        for (p, b) in &pristine {
            std::fs::write(p, b).unwrap();
        }
    };
    type Damage<'a> = Box<dyn Fn() + 'a>;
    let damage: Vec<(&str, Damage)> = vec![
        (
            "claims.json missing",
            Box::new(|| std::fs::remove_file(base.join("claims.json")).unwrap()),
        ),
        (
            "claims.json empty",
            Box::new(|| std::fs::write(base.join("claims.json"), "").unwrap()),
        ),
        (
            "claims.json lists no claims",
            Box::new(|| std::fs::write(base.join("claims.json"), "[]").unwrap()),
        ),
        (
            "claims.json not JSON",
            Box::new(|| std::fs::write(base.join("claims.json"), "{oops").unwrap()),
        ),
        (
            "metrics.csv empty",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "").unwrap()),
        ),
        (
            "metrics.csv header only",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "seed,err\n").unwrap()),
        ),
        (
            "metrics.csv without seeds",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "err\n0.1\n").unwrap()),
        ),
        (
            "metrics.csv garbage cell",
            Box::new(|| std::fs::write(base.join("metrics.csv"), "seed,err\n0,abc\n").unwrap()),
        ),
        (
            "provenance.toml missing",
            Box::new(|| std::fs::remove_file(base.join("provenance.toml")).unwrap()),
        ),
        (
            "spec.resolved.toml empty",
            Box::new(|| std::fs::write(base.join("spec.resolved.toml"), " \n").unwrap()),
        ),
    ];
    for (what, f) in damage {
        restore();
        f();
        let mut out = Vec::new();
        let r = check::check(
            &registry(Fake::default()),
            &check_opts(d.path(), false),
            &mut out,
        );
        let e = match r {
            Err(e) => e,
            Ok(o) => panic!("{what}: check returned {o:?}, not an error"),
        };
        assert!(
            matches!(
                e,
                ExperimentError::BadBaseline { .. } | ExperimentError::BadJson { .. }
            ),
            "{what}: {e}"
        );
    }
    restore();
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
}

// ------------------------------------------------------------------ fit budget and progress

#[test]
fn fit_honours_its_sample_budget_and_reports_progress_on_large_data() {
    let d = tempfile::tempdir().unwrap();
    let big = rows_csv(d.path(), 1200, false);
    let b = big.to_str().unwrap();
    // Above the budget: refused, naming the budget and the ways out.
    fails_with_one_line(
        d.path(),
        &["fit", b, "--inputs", "x", "--outputs", "y"],
        &["1200 rows", "--max-samples", "--subsample"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--max-samples",
            "100000",
        ],
        &["--max-samples", "MAX_MODEL_SAMPLES"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--restarts",
            "5000",
        ],
        &["--restarts", "MAX_FIT_RESTARTS"],
    );
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            b,
            "--inputs",
            "x",
            "--outputs",
            "y",
            "--max-iters",
            "10000000",
        ],
        &["--max-iters", "MAX_FIT_ITERS"],
    );
    // --subsample: a seeded subset of the budget, the same file twice, and progress on stderr.
    let fit = |out: &str| {
        bin()
            .current_dir(d.path())
            .args(["fit", b, "--inputs", "x", "--outputs", "y", "--subsample"])
            .args(["--max-samples", "600", "--max-iters", "10", "--out", out])
            .output()
            .unwrap()
    };
    let o1 = fit("m1.json");
    assert!(o1.status.success(), "{o1:?}");
    let err = String::from_utf8_lossy(&o1.stderr);
    assert!(err.contains("600 of the 1200 rows"), "{err}");
    assert!(err.contains("fit: output y done"), "progress: {err}");
    let o2 = fit("m2.json");
    assert!(o2.status.success());
    let model = |p: &str| {
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(p)).unwrap()).unwrap();
        (j["model"].clone(), j["outputs"][0]["n_samples"].clone())
    };
    assert_eq!(model("m1.json"), model("m2.json"));
    assert_eq!(model("m1.json").1, serde_json::json!(600));
}

// ------------------------------------------------------------------ exit codes

#[test]
fn sweep_and_merge_exit_1_when_a_claim_fails_in_some_cell() {
    let d = tempfile::tempdir().unwrap();
    // gain 10: err = 1.0 + 0.01 seed, above C1's 0.5 in every cell.
    let o = SweepOptions {
        axes: vec!["gain=10".into()],
        ..gain_sweep_opts(&d.path().join("sw"))
    };
    let mut out = Vec::new();
    let oc = sweep::sweep_command(
        "fake",
        &common::data("specs"),
        &registry(Fake::default()),
        &o,
        &mut out,
    )
    .unwrap();
    assert_eq!(oc, Outcome::Fail);
    let text = String::from_utf8(out).unwrap();
    assert!(text.contains("claims failing: C1 in 2/2"), "{text}");
    let mut out = Vec::new();
    assert_eq!(
        sweep::merge_command(&[d.path().join("sw")], &d.path().join("m"), &mut out).unwrap(),
        Outcome::Fail
    );
    // Every claim passing: exit 0.
    let mut out = Vec::new();
    let pass = sweep::sweep_command(
        "fake",
        &common::data("specs"),
        &registry(Fake::default()),
        &SweepOptions {
            axes: vec!["gain=1".into()],
            ..gain_sweep_opts(&d.path().join("sw2"))
        },
        &mut out,
    )
    .unwrap();
    assert_eq!(pass, Outcome::Pass);
}

#[test]
fn the_binary_exits_2_with_one_line_on_bad_input_files() {
    let d = tempfile::tempdir().unwrap();
    let crlf = rows_csv(d.path(), 5, true);
    let mut text = std::fs::read_to_string(&crlf).unwrap();
    text.push_str("zz,1\r\n");
    std::fs::write(&crlf, text).unwrap();
    // The CRLF file's bad row is data row 6, on line 7 (the issue: one too low).
    fails_with_one_line(
        d.path(),
        &[
            "fit",
            crlf.to_str().unwrap(),
            "--inputs",
            "x",
            "--outputs",
            "y",
        ],
        &["row 6 (line 7)", "`zz` is not a number"],
    );
    // A header-only trajectory draws no empty figure: nothing to draw is exit 2.
    let run = d.path().join("run");
    std::fs::create_dir_all(run.join("seed-0")).unwrap();
    std::fs::write(
        run.join("seed-0/trajectory.csv"),
        "time,phase,q.j1,target.j1,tau.j1\n",
    )
    .unwrap();
    fails_with_one_line(
        d.path(),
        &["plot", run.to_str().unwrap()],
        &["no figure drawn"],
    );
    assert!(!run.join("seed-0/figures/fig3.svg").exists());
}

// ------------------------------------------------------------------ minor: merge of reruns

#[test]
fn merge_takes_two_runs_of_one_shard_that_differ_only_in_timings() {
    let d = tempfile::tempdir().unwrap();
    let a = d.path().join("a");
    let b = d.path().join("b");
    for dir in [&a, &b] {
        sweep::sweep(
            &fake_spec(),
            &registry(Fake::default()),
            &gain_sweep_opts(dir),
        )
        .unwrap();
    }
    // The second run's wall clock differs: duration and the spec's skipped metric `wall_s`.
    for p in cell_files(&b) {
        let mut rec: CellRecord =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        rec.duration_s += 1.0;
        rec.metrics.insert("wall_s".into(), Some(123.0));
        std::fs::write(&p, serde_json::to_string(&rec).unwrap()).unwrap();
    }
    let r = sweep::merge(&[a.clone(), b.clone()], &d.path().join("m")).unwrap();
    assert_eq!((r.records.len(), r.duplicates), (4, 4));
    // A metric that is not wall-clock differing is still a conflict.
    let p = &cell_files(&b)[0];
    let mut rec: CellRecord = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    rec.metrics.insert("err".into(), Some(9.0));
    std::fs::write(p, serde_json::to_string(&rec).unwrap()).unwrap();
    let e = sweep::merge(&[a, b], &d.path().join("m2")).unwrap_err();
    assert!(matches!(e, ExperimentError::MergeConflict { .. }), "{e}");
}
