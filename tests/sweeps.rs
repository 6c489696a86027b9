//! Sweeps: the grid, summaries, failing cells, resume, shards and merge.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;

use sensorimotor::experiment::runner::Outcome;
use sensorimotor::experiment::sweep::{self, CellRecord, SweepOptions};
use sensorimotor::experiment::table::Csv;
use sensorimotor::experiment::ExperimentError;

use crate::common::{cell_files, fake_spec, gain_sweep_opts, registry, specs_dir};
use crate::fake_study::Fake;

fn grid_sweep_opts(out: &Path) -> SweepOptions {
    SweepOptions {
        axes: vec!["gain=1,2".into(), "control.starts=1,3".into()],
        seeds: vec![0, 1, 2],
        jobs: Some(2),
        out: Some(out.to_path_buf()),
        progress: sensorimotor::experiment::progress::ProgressMode::Quiet,
        ..SweepOptions::default()
    }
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
        &grid_sweep_opts(d.path()),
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
    // The interval is `compare`'s and `plot`'s: the expanded percentile bootstrap at its defaults.
    let (lo, hi) = (
        a.f64s("err_ci95_lo").unwrap(),
        a.f64s("err_ci95_hi").unwrap(),
    );
    let want = sensorimotor::util::stats::Bootstrap::default().mean_ci(&[0.10, 0.11, 0.12]);
    assert!(
        (lo[0] - want.0).abs() < 1e-12 && (hi[0] - want.1).abs() < 1e-12,
        "{lo:?} {hi:?} vs {want:?}"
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
        ..grid_sweep_opts(d.path())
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
    let r = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &grid_sweep_opts(d.path()),
    )
    .unwrap();
    assert_eq!(f.calls.load(Ordering::SeqCst), 12);
    let first = summary_without_duration(d.path());
    // "Interrupt": lose two cell files, then rerun.
    let cells: Vec<PathBuf> = std::fs::read_dir(d.path().join("cells"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    std::fs::remove_file(&cells[0]).unwrap();
    std::fs::remove_file(&cells[5]).unwrap();
    let r2 = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &grid_sweep_opts(d.path()),
    )
    .unwrap();
    assert_eq!((r2.ran, r2.skipped), (2, 10));
    assert_eq!(f.calls.load(Ordering::SeqCst), 14);
    assert_eq!(summary_without_duration(d.path()), first);
    assert_eq!(r.records.len(), r2.records.len());
}

#[test]
fn sweep_shards_partition_and_merge_reproduces_the_full_sweep() {
    let d = tempfile::tempdir().unwrap();
    let full = d.path().join("full");
    sweep::sweep(
        &fake_spec(),
        &registry(Fake::default()),
        &grid_sweep_opts(&full),
    )
    .unwrap();
    let mut shard_dirs = vec![];
    let mut n = 0;
    for k in 1..=3 {
        let sd = d.path().join(format!("shard-{k}"));
        let r = sweep::sweep(
            &fake_spec(),
            &registry(Fake::default()),
            &SweepOptions {
                shard: Some((k, 3)),
                ..grid_sweep_opts(&sd)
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
            ..grid_sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("params.control.nope"), "{e}");
    let e = sweep::sweep(
        &fake_spec(),
        &registry(f.clone()),
        &SweepOptions {
            axes: vec!["control.starts=0,1".into()],
            ..grid_sweep_opts(d.path())
        },
    )
    .unwrap_err();
    assert!(matches!(e, ExperimentError::InvalidParams { .. }), "{e}");
    assert_eq!(f.calls.load(Ordering::SeqCst), 0);
}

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

#[test]
fn sweep_checks_claims_on_metrics_and_refuses_unknown_ones() {
    // The fake spec with `err_small`: `err < 0.205`, swept over gain=1,2 and seeds 0, 1.
    let sweep_with_claim = |metric: &str, out: &Path| {
        let mut spec = fake_spec();
        let mut c = spec.claims["C1"].clone();
        c.metric = Some(metric.to_string());
        c.threshold = 0.205;
        spec.claims.insert("err_small".into(), c);
        sweep::sweep(&spec, &registry(Fake::default()), &gain_sweep_opts(out))
    };
    let d = tempfile::tempdir().unwrap();
    let r = sweep_with_claim("err", d.path()).unwrap();
    // Each (cell, seed): the claim's value is the cell's `err`, passing where it is below.
    for rec in &r.records {
        let err = rec.metrics["err"].unwrap();
        let c = &rec.claims["err_small"];
        assert_eq!(c.value, Some(err), "{rec:?}");
        assert_eq!(c.passed, err < 0.205, "{rec:?}");
    }
    // err = 0.1 * gain + 0.01 * seed: 0.21 (gain 2, seed 1) fails, the others pass.
    let passed = |p: bool| {
        r.records
            .iter()
            .filter(|x| x.claims["err_small"].passed == p)
            .count()
    };
    assert_eq!((passed(true), passed(false)), (3, 1));
    let e = tempfile::tempdir().unwrap();
    let err = sweep_with_claim("er", e.path()).unwrap_err();
    assert!(
        matches!(err, ExperimentError::UnknownClaimMetric { ref metric, ref close, .. } if metric == "er" && close[0] == "err"),
        "{err}"
    );
}
