//! Progress off a terminal: `run`, `sweep` and `check` print a plain line on stderr per finished
//! seed or (cell, seed), with the time elapsed (the tests' stderr is a pipe, not a terminal), and
//! nothing of it with `--quiet`; the results are printed either way.

use std::path::Path;

use crate::common::{bin, scratch};

/// The optimisation experiment made cheap (one target, a coarse grid: under a second a seed), as
/// `<dir>/opt2.toml`, on the repository's PR2 model (by absolute path: `dir` is no experiment root
/// with `models/` in it).
fn cheap_spec(dir: &Path) {
    let text = std::fs::read_to_string(crate::common::root().join("experiments/optimisation.toml"))
        .unwrap()
        .replace("name = \"optimisation\"", "name = \"opt2\"")
        .replace("grid_points = 101", "grid_points = 21")
        .replace("count = 2\n", "count = 1\n")
        .replace(
            "\"models/pr2_right_arm.xml\"",
            &format!("{:?}", crate::common::pr2().display().to_string()),
        );
    assert!(
        text.contains("grid_points = 21") && text.contains("count = 1\n"),
        "{text}"
    );
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("opt2.toml"), text).unwrap();
}

/// Runs the binary in `dir`; returns (exit code, stdout, the stderr lines that report progress).
fn progress_of(dir: &Path, args: &[&str]) -> (Option<i32>, String, Vec<String>) {
    let out = bin().current_dir(dir).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("error:"), "{args:?}: {stderr}");
    let lines = stderr
        .lines()
        .filter(|l| l.contains(" done (") || l.contains(" FAILED ("))
        .map(str::to_string)
        .collect();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).to_string(),
        lines,
    )
}

#[test]
fn run_prints_a_line_per_seed_off_a_terminal_and_none_when_quiet() {
    let d = scratch();
    cheap_spec(&d.path().join("exp"));
    let args = [
        "run",
        "opt2",
        "--experiments",
        "exp",
        "--true-model",
        "false",
        "--jobs",
        "2",
        "--out",
        "runs",
    ];
    let (code, stdout, lines) = progress_of(d.path(), &args);
    assert_eq!(code, Some(0), "{stdout}");
    assert_eq!(lines.len(), 5, "{lines:?}");
    for seed in 0..5 {
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with(&format!("opt2: seed {seed} done ("))),
            "{lines:?}"
        );
    }
    // Counted up, each with the time elapsed; the first with the time left, the last without.
    assert!(
        lines[0].contains("(1/5 seeds, ") && lines[0].contains(" left)"),
        "{lines:?}"
    );
    assert!(
        lines[4].contains("(5/5 seeds, ") && lines[4].ends_with(" elapsed)"),
        "{lines:?}"
    );
    assert!(stdout.contains("C4a"), "the claims table: {stdout}");
    let mut quiet = args.to_vec();
    quiet.push("--quiet");
    let (code, stdout, lines) = progress_of(d.path(), &quiet);
    assert_eq!(code, Some(0), "{stdout}");
    assert!(lines.is_empty(), "{lines:?}");
    assert!(stdout.contains("C4a"), "the claims table stays: {stdout}");
}

#[test]
fn sweep_prints_a_line_per_cell_and_seed_and_none_when_quiet() {
    let d = scratch();
    cheap_spec(&d.path().join("exp"));
    let args = |out: &'static str| {
        vec![
            "sweep",
            "opt2",
            "--experiments",
            "exp",
            "--set",
            "agent.select.starts=1,2",
            "--seeds",
            "0..2",
            "--jobs",
            "2",
            "--out",
            out,
        ]
    };
    let (code, stdout, lines) = progress_of(d.path(), &args("sw"));
    assert_eq!(code, Some(0), "{stdout}");
    assert_eq!(lines.len(), 4, "{lines:?}");
    for starts in [1, 2] {
        for seed in [0, 1] {
            let item = format!("opt2: agent.select.starts={starts} seed {seed} done (");
            assert!(lines.iter().any(|l| l.starts_with(&item)), "{lines:?}");
        }
    }
    assert!(lines[3].contains("(4/4 items, "), "{lines:?}");
    // Resumed: nothing runs, nothing is reported.
    let (_, _, lines) = progress_of(d.path(), &args("sw"));
    assert!(lines.is_empty(), "{lines:?}");
    let mut quiet = args("sw_quiet");
    quiet.push("-q");
    let (code, stdout, lines) = progress_of(d.path(), &quiet);
    assert_eq!(code, Some(0), "{stdout}");
    assert!(lines.is_empty(), "{lines:?}");
    assert!(stdout.contains("4 items (4 run now"), "{stdout}");
}

#[test]
fn check_prints_a_line_per_seed_and_none_when_quiet() {
    let d = scratch();
    cheap_spec(&d.path().join("exp"));
    let args = |extra: &[&'static str]| {
        let mut a = vec![
            "check",
            "--experiments",
            "exp",
            "--baseline",
            "base",
            "--out",
            "runs",
            "--jobs",
            "2",
        ];
        a.extend_from_slice(extra);
        a
    };
    let (code, _, lines) = progress_of(d.path(), &args(&["--update"]));
    assert_eq!(code, Some(0));
    assert_eq!(lines.len(), 5, "{lines:?}");
    assert!(
        lines.iter().all(|l| l.starts_with("opt2: seed ")),
        "{lines:?}"
    );
    let (code, stdout, lines) = progress_of(d.path(), &args(&["--quiet"]));
    assert_eq!(code, Some(0), "{stdout}");
    assert!(lines.is_empty(), "{lines:?}");
    assert!(stdout.contains("opt2: claims 2/2 pass"), "{stdout}");
}

/// Runs the binary in `dir` with `SENSORIMOTOR_PROGRESS_S` set (or not); returns (exit code,
/// stdout, stderr). The cheap runs below fail C3 (two iterations per target): exit 1 is theirs.
fn run_with_interval(
    dir: &Path,
    args: &[&str],
    interval: Option<&str>,
) -> (Option<i32>, String, String) {
    let mut cmd = bin();
    cmd.current_dir(dir).args(args);
    match interval {
        Some(s) => cmd.env("SENSORIMOTOR_PROGRESS_S", s),
        None => cmd.env_remove("SENSORIMOTOR_PROGRESS_S"),
    };
    let out = cmd.output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// The stderr lines of a seed's work (`<experiment>: <item>: <step> (<time> into it)`).
fn work_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.ends_with(" into it)"))
        .collect()
}

#[test]
fn a_seed_reports_its_babbling_iterations_and_planner_within_its_work_and_not_when_quiet() {
    let d = scratch();
    let p = d.path();
    let learning = [
        "run",
        "learning",
        "--seed",
        "0",
        "--true-model",
        "false",
        "--set",
        "agent.babble_samples=5",
        "--set",
        "targets.count=2",
        "--set",
        "targets.iterations=2",
        "--out",
        "r",
    ];
    // Every step shown (interval 0): babbling sample by sample, the first fit, each target's
    // iterations, all before the seed's own line.
    let (code, out, err) = run_with_interval(p, &learning, Some("0"));
    assert!(matches!(code, Some(0 | 1)), "{out}{err}");
    let lines = work_lines(&err);
    for want in [
        "learning: seed 0: babbling, sample 1/5 (",
        "learning: seed 0: babbling, sample 5/5 (",
        "learning: seed 0: fitting the forward model on 5 samples (",
        "learning: seed 0: target 1, iteration 1/2 (",
        "learning: seed 0: target 2, iteration 2/2 (",
    ] {
        assert!(lines.iter().any(|l| l.starts_with(want)), "{want}: {err}");
    }
    let done = err
        .find("learning: seed 0 done (")
        .expect("the seed's line");
    assert!(err.find("target 2, iteration 2/2").unwrap() < done, "{err}");
    // At the default interval (10 s) a short seed prints none of them.
    let (code, _, err) = run_with_interval(p, &learning, None);
    assert!(matches!(code, Some(0 | 1)), "{err}");
    assert!(work_lines(&err).is_empty(), "{err}");
    assert!(err.contains("learning: seed 0 done ("), "{err}");
    // --quiet: none, whatever the interval.
    let mut quiet = learning.to_vec();
    quiet.push("--quiet");
    let (code, out, err) = run_with_interval(p, &quiet, Some("0"));
    assert!(matches!(code, Some(0 | 1)), "{out}{err}");
    assert!(
        work_lines(&err).is_empty() && !err.contains(" done ("),
        "{err}"
    );
    assert!(out.contains("C3"), "the results stay: {out}");
    // The planner reports its iterations; a sweep's items report theirs under their name.
    let planning = [
        "run",
        "planning_light",
        "--seed",
        "0",
        "--true-model",
        "false",
        "--set",
        "agent.babble_samples=5",
        "--set",
        "targets.count=2",
        "--set",
        "targets.iterations=2",
        "--set",
        "agent.planner.max_iterations=20",
        "--out",
        "r",
    ];
    let (code, out, err) = run_with_interval(p, &planning, Some("0"));
    assert!(matches!(code, Some(0 | 1)), "{out}{err}");
    assert!(
        work_lines(&err)
            .iter()
            .any(|l| l.starts_with("planning_light: seed 0: planning, RRT* iteration 1/20 (")),
        "{err}"
    );
    let sweep = [
        "sweep",
        "learning",
        "--seeds",
        "0..1",
        "--set",
        "agent.babble_samples=4,5",
        "--set",
        "targets.count=1",
        "--set",
        "targets.iterations=2",
        "--out",
        "sw",
    ];
    let (code, out, err) = run_with_interval(p, &sweep, Some("0"));
    assert!(matches!(code, Some(0 | 1)), "{out}{err}");
    assert!(
        work_lines(&err)
            .iter()
            .any(|l| l.starts_with("learning: agent.babble_samples=4,targets.count=1,targets.iterations=2 seed 0: babbling, sample 4/4 (")),
        "{err}"
    );
}

#[test]
fn a_bad_progress_interval_is_said_once_and_the_default_used() {
    let d = scratch();
    let args = [
        "run",
        "learning",
        "--seed",
        "0",
        "--true-model",
        "false",
        "--set",
        "agent.babble_samples=5",
        "--set",
        "targets.count=1",
        "--set",
        "targets.iterations=2",
        "--out",
        "r",
    ];
    let (code, _, err) = run_with_interval(d.path(), &args, Some("soon"));
    assert!(matches!(code, Some(0 | 1)), "{err}");
    assert_eq!(
        err.matches("note: SENSORIMOTOR_PROGRESS_S=`soon` is not a number of seconds >= 0")
            .count(),
        1,
        "{err}"
    );
    assert!(work_lines(&err).is_empty(), "{err}");
}

#[test]
fn babble_reports_its_samples_as_it_goes() {
    let d = scratch();
    let model = crate::common::pr2().display().to_string();
    let args = [
        "babble",
        "--model",
        &model,
        "--samples",
        "3",
        "--out",
        "b.csv",
    ];
    let (code, out, err) = run_with_interval(d.path(), &args, Some("0"));
    assert_eq!(code, Some(0), "{out}{err}");
    for k in 1..=3 {
        let want = format!("babble: babbling, sample {k}/3 (");
        assert!(
            work_lines(&err).iter().any(|l| l.starts_with(&want)),
            "{want}: {err}"
        );
    }
    let (code, _, err) = run_with_interval(d.path(), &args, None);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        work_lines(&err).is_empty(),
        "a short babble prints none: {err}"
    );
}
