//! Cell files: one finished (cell, seed) as JSON, written atomically, so a rerun of the sweep
//! resumes where it stopped.

use std::collections::BTreeMap;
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
    /// FNV-1a hash of the cell's resolved spec (a rerun reuses the record only if it matches).
    pub spec_hash: String,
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
    /// Whether two records carry the same result (ignoring the wall time).
    pub fn same_result(&self, other: &CellRecord) -> bool {
        self.cell == other.cell
            && self.seed == other.seed
            && self.status == other.status
            && self.error == other.error
            && self.metrics == other.metrics
            && self.claims == other.claims
            && self.spec_hash == other.spec_hash
    }
}

/// The cell file name: a readable, sanitised key, a hash of the exact key, and the seed.
pub fn cell_file_name(key: &str, seed: u64) -> String {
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
    let h = crate::experiment::provenance::fnv1a_hex(key.as_bytes());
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
        let a = cell_file_name("m=\"a/b\"", 1);
        assert!(!a.contains('/') && a.ends_with("-seed1.json"));
        assert_ne!(cell_file_name("x=1", 0), cell_file_name("x=1.0", 0));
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
