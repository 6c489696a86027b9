//! Cell files: one finished (cell, seed) as JSON, written atomically, so a rerun of the sweep
//! resumes where it stopped.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use serde::{Deserialize, Serialize};

/// How a (cell, seed) ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CellStatus {
    /// The study returned its output.
    Ok,
    /// The study returned an error or panicked (the message is in [`CellRecord::error`]).
    Error,
}

impl CellStatus {
    /// The word written in cell files and `summary.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            CellStatus::Ok => "ok",
            CellStatus::Error => "error",
        }
    }
}

/// One claim's value in one cell and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellClaim {
    /// Measured value (None: not measured or not finite).
    pub value: Option<f64>,
    /// Whether it passed.
    pub passed: bool,
    /// The value is censored (the measure's "never" value, e.g. a target that never settled):
    /// a bound, not a measurement. Absent (false) in files of uncensored values.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub censored: bool,
}

/// A finished (cell, seed): the JSON cell file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// Experiment name.
    pub experiment: String,
    /// Index of the cell in the grid (cell-major order).
    pub cell_index: usize,
    /// Canonical cell key: `key=value` pairs (TOML literals), `,`-joined, keys sorted.
    pub cell: String,
    /// The cell's parameters (key → TOML literal).
    pub params: BTreeMap<String, String>,
    /// The seed.
    pub seed: u64,
    /// Hash of the cell's resolved spec ([`crate::experiment::spec::ResolvedSpec::hash`]).
    pub spec_hash: String,
    /// Hash of the cell's identity (experiment, resolved spec, `--model`, the input files'
    /// SHA-256, crate version: [`crate::experiment::identity::Identity`]); a rerun reuses the
    /// record only if it matches. Absent in files written before it was recorded (never reused).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub identity: Option<String>,
    /// What the cell was computed on, beyond its spec: every input file by content
    /// (`sha256:<12 hex digits>`, `;`-joined), `--model`, and the crate version. `merge` refuses
    /// to join cells computed on other inputs. Absent in files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<String>,
    /// How it ended (`"ok"` or `"error"` in the file).
    pub status: CellStatus,
    /// The error or panic message, for a failed cell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Metrics (non-finite values are stored as null).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Claims.
    pub claims: BTreeMap<String, CellClaim>,
    /// Wall time of this cell, seconds.
    pub duration_s: f64,
}

impl CellRecord {
    /// Whether two records carry the same result: the same item and identity, status and error,
    /// and equal metrics and claims, except those measured by the wall clock (`wall_clock`: the
    /// metrics the spec's `[check]` skips, e.g. `decide_p99_s`, and any claim whose value is one
    /// of them in both records), which two runs of one item never reproduce.
    pub fn same_result(&self, other: &CellRecord, wall_clock: &BTreeSet<String>) -> bool {
        let timed_claim = |id: &str| {
            let is_wall = |r: &CellRecord| {
                let v = r.claims.get(id).and_then(|c| c.value);
                v.is_some()
                    && wall_clock
                        .iter()
                        .any(|m| r.metrics.get(m).copied().flatten() == v)
            };
            is_wall(self) && is_wall(other)
        };
        let metrics_agree = self
            .metrics
            .keys()
            .chain(other.metrics.keys())
            .filter(|m| !wall_clock.contains(*m))
            .all(|m| self.metrics.get(m) == other.metrics.get(m));
        let claims_agree = self
            .claims
            .keys()
            .chain(other.claims.keys())
            .filter(|id| !timed_claim(id))
            .all(|id| self.claims.get(id) == other.claims.get(id));
        self.cell == other.cell
            && self.seed == other.seed
            && self.experiment == other.experiment
            && self.status == other.status
            && self.error == other.error
            && self.spec_hash == other.spec_hash
            && self.identity == other.identity
            && metrics_agree
            && claims_agree
    }
}

/// The cell file name: a readable, sanitised key, a hash of the experiment and the exact key,
/// and the seed (so sweeps of two experiments over the same axis never share a file name).
pub fn cell_file_name(experiment: &str, key: &str, seed: u64) -> String {
    let mut readable: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' || c == '=' {
                c
            } else {
                '_'
            }
        })
        .collect();
    readable.truncate(80);
    if readable.is_empty() {
        readable.push_str("base");
    }
    let h = crate::util::short_hash(format!("{experiment}\n{key}").as_bytes());
    format!("{readable}-{}-seed{seed}.json", &h[..8])
}

/// The record in a cell file, if it is one (a missing or unreadable file is no record: the item
/// runs again).
pub(crate) fn read_record(path: &Path) -> Option<CellRecord> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_file_names_are_safe_and_distinct() {
        let a = cell_file_name("e", "m=\"a/b\"", 1);
        assert!(!a.contains('/') && a.ends_with("-seed1.json"));
        assert_ne!(
            cell_file_name("e", "x=1", 0),
            cell_file_name("e", "x=1.0", 0)
        );
        assert_ne!(cell_file_name("a", "x=1", 0), cell_file_name("b", "x=1", 0));
    }

    #[test]
    fn status_is_written_as_before() {
        assert_eq!(serde_json::to_string(&CellStatus::Ok).unwrap(), "\"ok\"");
        assert_eq!(
            serde_json::from_str::<CellStatus>("\"error\"").unwrap(),
            CellStatus::Error
        );
    }
}
