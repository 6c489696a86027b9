//! Running the binary as a hostile user would, for the tests by class (bounds, meaningful
//! results, data loss, messages).

use std::path::Path;

use assert_cmd::Command;

use crate::common;

/// The binary, run from `dir`.
pub fn bin_in(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("sensorimotor").expect("binary built");
    c.current_dir(dir);
    c
}

/// Runs the binary in `dir`; returns (exit code, stdout, stderr).
pub fn run_in(dir: &Path, args: &[&str]) -> (Option<i32>, String, String) {
    let out = bin_in(dir).args(args).output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Expects exit 2 and one error line (no panic text) holding every needle; returns the line.
pub fn fails_in(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let (code, _, err) = run_in(dir, args);
    assert_eq!(code, Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: stderr was {err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
    for bad in ["panicked", "RUST_BACKTRACE", "For more information"] {
        assert!(!err.contains(bad), "{args:?}: {err}");
    }
    err
}

/// A scratch directory with the crate's `experiments/` and `models/` linked in, so the named
/// experiments resolve as from the crate root.
pub fn scratch() -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for sub in ["experiments", "models"] {
        std::os::unix::fs::symlink(common::root().join(sub), d.path().join(sub)).unwrap();
    }
    d
}

/// The `--set` flags of a run that takes about a second (few samples, one short target).
pub const TINY: &[&str] = &[
    "--set",
    "agent.babble_samples=5",
    "--set",
    "targets.count=1",
    "--set",
    "targets.iterations=2",
];

/// Writes `text` to `dir/name`; returns the path as a string.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}
