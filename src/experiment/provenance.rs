//! Provenance of a run (OMPL's `CompleteExperiment`): seeds, git revision and dirty flag,
//! MuJoCo version, crate version, host, start time (RFC 3339, UTC), duration, spec hash.
//! A result without its provenance is not a result.

use std::path::Path;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};
use time::macros::format_description;
use time::OffsetDateTime;

/// `provenance.toml` of a run directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Experiment name.
    pub experiment: String,
    /// The run id (the directory name).
    pub run_id: String,
    /// Seeds run.
    pub seeds: Vec<u64>,
    /// `git rev-parse HEAD`, or `"unknown"`.
    pub git_revision: String,
    /// Whether tracked files differed from `HEAD` (false when git is unavailable).
    pub git_dirty: bool,
    /// MuJoCo version string.
    pub mujoco_version: String,
    /// This crate's version.
    pub crate_version: String,
    /// Host name.
    pub host: String,
    /// Start time, RFC 3339 UTC (`2026-12-14T19:50:00Z`).
    pub start_time: String,
    /// Wall time of the whole run (all seeds), seconds.
    pub duration_s: f64,
    /// Hash of the resolved spec body ([`super::spec::ResolvedSpec::hash`]).
    pub spec_hash: String,
    /// Spec file the run was resolved from.
    pub spec_source: String,
    /// `--set` arguments applied.
    pub overrides: Vec<String>,
    /// `--model` given, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model_override: Option<String>,
    /// Hash of the result's identity ([`super::identity::Identity::hash`]); empty in files
    /// written before it was recorded.
    #[serde(default)]
    pub identity: String,
    /// The files the run read (the model), by path (relative to the experiment root inside
    /// it) and SHA-256.
    #[serde(default)]
    pub inputs: Vec<super::identity::InputFile>,
    /// `--label`, if given (the run id carries it too).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// The crate version (`CARGO_PKG_VERSION`).
pub fn crate_version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// `(revision, dirty)` of the git work tree containing `dir`; `("unknown", false)` without git.
pub fn git_revision(dir: &Path) -> (String, bool) {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .current_dir(dir)
            .stderr(std::process::Stdio::null())
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match run(&["rev-parse", "HEAD"]) {
        Some(rev) if !rev.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
                .map(|s| !s.is_empty())
                .unwrap_or(false);
            (rev, dirty)
        }
        _ => ("unknown".to_string(), false),
    }
}

/// The host name (`/proc/sys/kernel/hostname`, `/etc/hostname`, `$HOSTNAME`), or `"unknown"`.
pub fn host() -> String {
    for p in ["/proc/sys/kernel/hostname", "/etc/hostname"] {
        if let Ok(s) = std::fs::read_to_string(p) {
            let s = s.trim();
            if !s.is_empty() {
                return s.to_string();
            }
        }
    }
    std::env::var("HOSTNAME")
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}

/// `t` in UTC, whole seconds (a time before 1970 or past the year 9999, which `time` does not
/// represent, reads as the epoch: no run starts then).
fn utc(t: SystemTime) -> OffsetDateTime {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO)
        .as_secs();
    i64::try_from(secs)
        .ok()
        .and_then(|s| OffsetDateTime::from_unix_timestamp(s).ok())
        .unwrap_or(OffsetDateTime::UNIX_EPOCH)
}

/// RFC 3339 UTC with second precision: `2026-12-14T19:50:00Z`.
pub fn rfc3339(t: SystemTime) -> String {
    let f = format_description!("[year]-[month]-[day]T[hour]:[minute]:[second]Z");
    utc(t)
        .format(&f)
        .expect("every component of the description is in an OffsetDateTime")
}

/// Compact sortable UTC stamp for run ids: `20261214T195000Z`.
pub fn compact_stamp(t: SystemTime) -> String {
    let f = format_description!("[year][month][day]T[hour][minute][second]Z");
    utc(t)
        .format(&f)
        .expect("every component of the description is in an OffsetDateTime")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_formats() {
        let t = UNIX_EPOCH + Duration::from_secs(1_797_277_800); // 2026-12-14T19:50:00Z
        assert_eq!(rfc3339(t), "2026-12-14T19:50:00Z");
        assert_eq!(compact_stamp(t), "20261214T195000Z");
        assert_eq!(rfc3339(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        let leap = UNIX_EPOCH + Duration::from_secs(951_782_400); // 2000-02-29
        assert_eq!(&rfc3339(leap)[..10], "2000-02-29");
    }

    #[test]
    fn git_revision_names_the_commit_and_sees_a_changed_tracked_file() {
        let d = tempfile::tempdir().unwrap();
        assert_eq!(git_revision(d.path()), ("unknown".to_string(), false));
        let git = |args: &[&str]| {
            let o = std::process::Command::new("git")
                .args([
                    "-c",
                    "user.name=t",
                    "-c",
                    "user.email=t@t",
                    "-c",
                    "commit.gpgsign=false",
                ])
                .args(args)
                .current_dir(d.path())
                .output()
                .expect("git runs");
            assert!(o.status.success(), "git {args:?}: {o:?}");
            String::from_utf8(o.stdout).unwrap().trim().to_string()
        };
        git(&["init", "-q"]);
        std::fs::write(d.path().join("a.txt"), "one").unwrap();
        git(&["add", "a.txt"]);
        git(&["commit", "-q", "-m", "one"]);
        let head = git(&["rev-parse", "HEAD"]);
        assert_eq!(head.len(), 40);
        assert_eq!(git_revision(d.path()), (head.clone(), false));
        // An untracked file leaves the tree clean; a changed tracked file makes it dirty.
        std::fs::write(d.path().join("b.txt"), "new").unwrap();
        assert_eq!(git_revision(d.path()), (head.clone(), false));
        std::fs::write(d.path().join("a.txt"), "two").unwrap();
        assert_eq!(git_revision(d.path()), (head, true));
    }
}
