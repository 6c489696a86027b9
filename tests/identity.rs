//! A result's identity: a result computed on another model, another or an edited input file,
//! another experiment or an older layout is never reused.

use std::path::Path;
use std::sync::atomic::Ordering;

use sensorimotor::experiment::runner::{self, RunOptions};
use sensorimotor::experiment::sweep::{self, CellRecord, SweepOptions};
use sensorimotor::experiment::ExperimentError;

use crate::common::{
    self, bin, cell_files, fake_spec, gain_sweep_opts, read_all, registry, scratch, spec_with_input,
};
use crate::fake_study::Fake;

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

/// A copy of the tree a sweep needs (`experiments/`, `models/`) at `dir`, real files (not links).
fn copy_tree(dir: &Path) {
    for sub in ["experiments", "models"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for e in std::fs::read_dir(common::root().join(sub)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, dir.join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// `sweep optimisation` made cheap, shard `k` of 2, run in the tree at `dir` into `dir/sw`.
fn shard_in(dir: &Path, k: usize) {
    let shard = format!("{k}/2");
    let out = bin()
        .current_dir(dir)
        .args([
            "sweep",
            "optimisation",
            "--set",
            "grid_points=21",
            "--set",
            "targets.count=1",
            "--seeds",
            "0..2",
            "--shard",
            &shard,
            "--jobs",
            "1",
            "--quiet",
            "--out",
            "sw",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn shards_run_from_two_copies_of_the_tree_merge_and_a_copy_with_another_model_does_not() {
    let d = tempfile::tempdir().unwrap();
    let (a, b, c) = (d.path().join("a"), d.path().join("b"), d.path().join("c"));
    for t in [&a, &b, &c] {
        copy_tree(t);
    }
    // The third copy's model differs by one comment: another input.
    let model = c.join("models/pr2_right_arm.xml");
    let mut text = std::fs::read_to_string(&model).unwrap();
    text.push_str("<!-- edited -->\n");
    std::fs::write(&model, text).unwrap();
    shard_in(&a, 1);
    shard_in(&b, 2);
    shard_in(&c, 2);
    // The recorded input is the model by its path in the tree and its contents.
    let meta = std::fs::read_to_string(a.join("sw/sweep.toml")).unwrap();
    assert!(
        meta.contains("path = \"models/pr2_right_arm.xml\"")
            && !meta.contains(&*a.to_string_lossy()),
        "{meta}"
    );
    let merge = |x: &Path, y: &Path, out: &str| {
        bin()
            .current_dir(d.path())
            .arg("merge")
            .arg(x.join("sw"))
            .arg(y.join("sw"))
            .args(["--out", out])
            .output()
            .unwrap()
    };
    let out = merge(&a, &b, "merged");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let summary = std::fs::read_to_string(d.path().join("merged/summary.csv")).unwrap();
    assert_eq!(
        summary.lines().count(),
        3,
        "a header and both seeds: {summary}"
    );
    let out = merge(&a, &c, "refused");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("models/pr2_right_arm.xml"), "{err}");
    assert!(!d.path().join("refused/summary.csv").exists());
}
