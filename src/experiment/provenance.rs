//! Provenance of a run (OMPL's `CompleteExperiment`): seeds, git revision and dirty flag,
//! MuJoCo version, crate version, host, start time (RFC 3339, UTC), duration, spec hash.
//! A result without its provenance is not a result.

use std::path::Path;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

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
    /// FNV-1a 64 hash of the resolved spec body.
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
    /// The files the run read (the model), by absolute path and SHA-256.
    #[serde(default)]
    pub inputs: Vec<super::identity::InputFile>,
}

/// The MuJoCo version (`mj_versionString()`), in one place.
pub fn mujoco_version() -> String {
    crate::mujoco::version_string().unwrap_or_else(|e| format!("unknown ({e})"))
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

/// Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

fn parts(t: SystemTime) -> (i64, u32, u32, u64, u64, u64) {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .unwrap_or(Duration::ZERO)
        .as_secs();
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let s = secs % 86_400;
    (y, m, d, s / 3600, (s / 60) % 60, s % 60)
}

/// RFC 3339 UTC with second precision: `2026-12-14T19:50:00Z`.
pub fn rfc3339(t: SystemTime) -> String {
    let (y, mo, d, h, mi, s) = parts(t);
    format!("{y:04}-{mo:02}-{d:02}T{h:02}:{mi:02}:{s:02}Z")
}

/// Compact sortable UTC stamp for run ids: `20261214T195000Z`.
pub fn compact_stamp(t: SystemTime) -> String {
    let (y, mo, d, h, mi, s) = parts(t);
    format!("{y:04}{mo:02}{d:02}T{h:02}{mi:02}{s:02}Z")
}

/// FNV-1a 64 of `bytes`, as 16 hex digits (stable across Rust versions, unlike `DefaultHasher`).
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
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
    fn fnv_is_stable() {
        assert_eq!(fnv1a_hex(b""), "cbf29ce484222325");
        assert_eq!(fnv1a_hex(b"a"), "af63dc4c8601ec8c");
    }

    #[test]
    fn host_and_git_do_not_fail() {
        assert!(!host().is_empty());
        let (rev, _) = git_revision(Path::new("/"));
        assert!(!rev.is_empty());
    }
}
