//! The contract between the experiment harness and the studies that run the paper's experiments.
//!
//! The harness (specs, overrides, run directories, claims, sweeps, checks, plots) knows nothing
//! about arms or GPs; a [`Study`] knows nothing about files. A spec's `[params]` table is the
//! study's typed configuration: the harness merges defaults < spec file < `--set` on a
//! `toml::Value`, the study deserialises it (`deny_unknown_fields`) and validates ranges, so a
//! typo or an out-of-range value is an error that names the key.

use std::collections::BTreeMap;
use std::path::PathBuf;

/// One cell of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number (written with full precision; NaN is written as `NaN`).
    F(f64),
    /// An integer (counts, ids, iterations).
    I(i64),
    /// Text (the `phase` column, names).
    S(String),
}

/// A table of named columns, written as CSV (`trajectory.csv`, `ard.csv`, ...).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names, in order.
    pub columns: Vec<String>,
    /// Rows; each has `columns.len()` cells.
    pub rows: Vec<Vec<Cell>>,
}

/// What a study is given for one run.
#[derive(Debug, Clone)]
pub struct StudyInput {
    /// Experiment name (from the spec).
    pub experiment: String,
    /// The resolved `[params]` table (defaults < spec < `--set`).
    pub params: toml::Value,
    /// The run's seed.
    pub seed: u64,
    /// `--model other.xml`: run the same study on another MJCF arm.
    pub model_override: Option<PathBuf>,
    /// Directory that relative paths in `params` (e.g. the model) are resolved against.
    pub base_dir: PathBuf,
}

/// What a study returns from one run. Claim *values* come from the study; thresholds and
/// comparisons live in the spec and are applied by the harness.
#[derive(Debug, Clone, Default)]
pub struct RunOutput {
    /// One row per loop iteration; columns at least `time`, `phase`, per controlled joint
    /// `q.<j>`, `qd.<j>`, `tau.<j>`, `target.<j>`, and `decide_s`.
    pub trajectory: Table,
    /// Further tables written as `<name>.csv` next to `trajectory.csv` (see `docs/FORMATS.md`).
    pub tables: BTreeMap<String, Table>,
    /// One row of summary metrics (`metrics.csv`).
    pub metrics: BTreeMap<String, f64>,
    /// Measured value per claim id (`"C1"` ...). A claim the study could not measure is absent
    /// (the harness reports it as failed, "not measured").
    pub claim_values: BTreeMap<String, f64>,
    /// Extra per-claim notes (e.g. "greedy overshoot recorded: 0.12 rad").
    pub claim_notes: BTreeMap<String, String>,
}

/// A runnable study: one of the paper's experiments.
pub trait Study: Send + Sync {
    /// The study's default `[params]` (the paper's settings).
    fn default_params(&self) -> toml::Value;
    /// Checks a resolved `[params]` table: unknown keys and out-of-range values are errors naming
    /// the key and the valid values.
    fn validate(&self, params: &toml::Value) -> Result<(), String>;
    /// Runs once with the given seed.
    fn run(&self, input: &StudyInput) -> crate::Result<RunOutput>;
}
