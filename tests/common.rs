//! What the test modules share: paths to fixtures, the built binary, one-line error checks, and
//! the harness's fake study set up for runs, sweeps and checks.
#![allow(dead_code)]
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use sensorimotor::experiment::check::CheckOptions;
use sensorimotor::experiment::runner::RunOptions;
use sensorimotor::experiment::sweep::SweepOptions;
use sensorimotor::experiment::{Registry, Spec};

use crate::fake_study::Fake;

/// The crate root (where `models/`, `experiments/`, `tests/data/` live).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fixture under `tests/data/`.
pub fn data(name: &str) -> PathBuf {
    root().join("tests/data").join(name)
}

/// The PR2 model.
pub fn pr2() -> PathBuf {
    root().join("models/pr2_right_arm.xml")
}

pub fn bin() -> Command {
    Command::cargo_bin("sensorimotor").expect("binary built")
}

/// Runs the binary in `dir`; expects exit code 2 and one error line naming every needle, no
/// panic text and no MuJoCo log file left in `dir`. Returns the line.
pub fn fails_with_one_line(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let out = bin().current_dir(dir).args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| !l.starts_with("For more information"))
        .collect();
    assert_eq!(lines.len(), 1, "{args:?}: stderr was {err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    for bad in ["panicked", "RUST_BACKTRACE", "stack backtrace"] {
        assert!(!err.contains(bad), "{args:?}: {err}");
    }
    assert!(!dir.join("MUJOCO_LOG.TXT").exists(), "{args:?}");
    err
}

/// A scratch directory with `experiments/` and `models/` of the crate linked in, so the real
/// specs resolve as they do from the crate root.
pub fn scratch() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for sub in ["experiments", "models", "tests"] {
        std::os::unix::fs::symlink(root().join(sub), d.path().join(sub)).unwrap();
    }
    d
}

pub fn registry(f: Fake) -> Registry {
    Registry::new().with(f)
}

/// The fake study's specs (`tests/data/specs/`).
pub fn specs_dir() -> PathBuf {
    data("specs")
}

/// The fake study's spec.
pub fn fake_spec() -> Spec {
    Spec::load(&data("specs/fake.toml")).unwrap()
}

/// How the harness tests run: the fake specs, into `out`, two jobs.
pub fn run_opts(out: &Path) -> RunOptions {
    RunOptions {
        experiments_dir: specs_dir(),
        out: out.to_path_buf(),
        jobs: Some(2),
        ..RunOptions::default()
    }
}

/// A sweep of the fake study over `gain=1,2`, seeds 0 and 1, into `out`.
pub fn gain_sweep_opts(out: &Path) -> SweepOptions {
    SweepOptions {
        axes: vec!["gain=1,2".into()],
        seeds: vec![0, 1],
        jobs: Some(2),
        out: Some(out.to_path_buf()),
        progress: sensorimotor::experiment::progress::ProgressMode::Quiet,
        ..SweepOptions::default()
    }
}

/// `check` of the fake specs against `<root>/baseline`, runs into `<root>/runs`.
pub fn check_opts(root: &Path, update: bool) -> CheckOptions {
    CheckOptions {
        baseline: root.join("baseline"),
        update,
        only: vec![],
        verbose: false,
        run: RunOptions {
            experiments_dir: data("specs"),
            out: root.join("runs"),
            jobs: Some(2),
            ..RunOptions::default()
        },
        report: None,
        junit: None,
    }
}

/// A sweep directory's cell files, sorted.
pub fn cell_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("cells"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

/// Every file below `dir` with its bytes, sorted by path.
pub fn read_all(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    for e in walk(dir) {
        out.push((e.clone(), std::fs::read(&e).unwrap()));
    }
    out
}

/// Every file below `dir`, sorted.
pub fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// A spec file for the fake study whose `params.input` names `input` (relative to the base dir).
pub fn spec_with_input(dir: &Path, name: &str, input: &str) -> Spec {
    let text = std::fs::read_to_string(data("specs/fake.toml"))
        .unwrap()
        .replace("name = \"fake\"", &format!("name = \"{name}\""))
        .replace("gain = 2.0", &format!("gain = 2.0\ninput = \"{input}\""));
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    Spec::load(&p).unwrap()
}

/// A spec file `<dir>/<name>.toml` with `body`.
pub fn write_spec(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(&p, body).unwrap();
    p
}

/// `<dir>/rows<n>.csv`: columns `x,y`, `n` rows of `y = sin(x)`, CRLF line ends if `crlf`.
pub fn rows_csv(dir: &Path, n: usize, crlf: bool) -> PathBuf {
    let nl = if crlf { "\r\n" } else { "\n" };
    let mut text = format!("x,y{nl}");
    for i in 0..n {
        let x = (i as f64 * 0.618).fract() * 4.0 - 2.0;
        text.push_str(&format!("{x},{}{nl}", x.sin()));
    }
    let p = dir.join(format!("rows{n}.csv"));
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `cmd` with its stdout closed before it writes (the reader gone away) and returns how it
/// ended, stderr captured.
pub fn output_with_closed_stdout(mut cmd: std::process::Command) -> std::process::Output {
    use std::process::Stdio;
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    child.wait_with_output().unwrap()
}

/// Every `.rs` file under `dir`.
pub fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}
