//! No silent overwrite: inputs, earlier sweeps and merges, the baseline (atomic as a whole),
//! stale `.partial` directories.

use std::path::PathBuf;

use sensorimotor::experiment::check;
use sensorimotor::experiment::runner::{self, Outcome, RunOptions};
use sensorimotor::experiment::sweep::{self, SweepOptions};
use sensorimotor::experiment::ExperimentError;

use crate::common::{check_opts, fake_spec, gain_sweep_opts, read_all, registry, spec_with_input};
use crate::fake_study::Fake;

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
    // Onto an input, or inside one.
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
    // The spec's `input` is relative to the spec's folder.
    spec_with_input(&specs, "fake", "arm.xml");
    std::fs::write(specs.join("arm.xml"), "<mujoco model='a'/>").unwrap();
    let opts = |update| {
        let mut o = check_opts(d.path(), update);
        o.run.experiments_dir = specs.clone();
        o
    };
    let mut out = Vec::new();
    check::check(&registry(Fake::default()), &opts(true), &mut out).unwrap();
    let mut out = Vec::new();
    check::check(&registry(Fake::default()), &opts(false), &mut out).unwrap();
    assert!(!String::from_utf8(out).unwrap().contains("computed on"));
    std::fs::write(specs.join("arm.xml"), "<mujoco model='b'/>").unwrap();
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
