//! The harness's commands through the binary: `list`, `run`, `--print-spec`, their output and
//! exit codes.

use std::path::Path;

use crate::common::{self, specs_dir};

#[test]
fn binary_list_shows_experiments_and_claims() {
    let out = common::bin()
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
fn list_fills_the_threshold_and_names_the_other_placeholders() {
    let out = common::bin()
        .args(["list", "--experiments"])
        .arg(common::root().join("experiments"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(
        !s.contains('{') && !s.contains('}'),
        "a raw placeholder: {s}"
    );
    assert!(
        s.contains("take under 12 s") && s.contains("within `tolerance` rad"),
        "{s}"
    );
}

#[test]
fn a_report_that_cannot_be_written_is_an_error_and_a_closed_pipe_is_not() {
    let list = || {
        let mut c = std::process::Command::new(assert_cmd::cargo::cargo_bin("sensorimotor"));
        c.args(["list", "--experiments"]).arg(specs_dir());
        c
    };
    // A full device: the write fails with ENOSPC, one error line, exit 2.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = list().stdout(full).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: writing the output: "), "{err}");
    // The reader goes away before the program writes: EPIPE, silent, exit 0.
    let o = common::output_with_closed_stdout(list());
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn binary_run_errors_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        common::bin()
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
            ["params.agent.model.retest_on_change", "a whole number >= 0"],
        ),
        // The arm's environment is checked before a seed starts, with its full key.
        (
            "arm.env.control_period_s=-1",
            ["params.arm.env.control_period_s", "positive"],
        ),
        // A moved key: an error naming where the setting is now.
        (
            "agent.model.rprop.max_iters=5",
            [
                "`params.agent.model.rprop.max_iters` has moved",
                "set `params.agent.model.fit.rprop.max_iters` instead",
            ],
        ),
    ] {
        let o = common::bin()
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
        let mut c = common::bin();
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
