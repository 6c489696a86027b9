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
