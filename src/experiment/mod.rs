//! The experiment harness: named experiments (spec files), runs with claims, sweeps over
//! parameter grids, regression checks against a committed baseline, and the paper's figures.
//!
//! The harness knows nothing about arms or GPs: it talks to the paper's studies through the
//! [`study::Study`] contract and finds them through a [`Registry`]. File formats and the run
//! directory layout are documented in `docs/FORMATS.md`.
//!
//! | file | job |
//! |---|---|
//! | [`spec`] | `experiments/<name>.toml`: parse, validate, merge defaults < file < `--set` |
//! | [`claims`] | thresholds and comparisons from the spec applied to the studies' values |
//! | [`table`] | CSV writing ([`study::Table`]) and reading (for `plot`, `check`, `merge`) |
//! | [`provenance`] | git revision, MuJoCo version, host, time stamps, spec hash |
//! | [`runner`] | `list` and `run`: run directories, atomic publication, the claims table |
//! | [`sweep`] | `sweep` and `merge`: grids, shards, resumable cell files, summaries |
//! | [`check`] | `check`: compare with `results/baseline/`, `--update` to refresh it |
//! | [`plot`] | `plot`: Figs. 3-8 as SVG and PNG |

pub mod check;
pub mod claims;
pub mod plot;
pub mod provenance;
pub mod registry;
pub mod runner;
pub mod spec;
pub mod study;
pub mod sweep;
pub mod table;

pub use claims::{ClaimResult, ClaimSpec, Comparison};
pub use registry::Registry;
pub use runner::{Outcome, RunOptions, RunReport};
pub use spec::{ResolvedSpec, Spec};

use std::path::PathBuf;

/// Errors of the experiment harness. Each message names what is wrong and how to fix it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A spec file (or `--set`) has a key that does not exist.
    #[error("{origin}: unknown key `{key}`; valid keys here: {}", valid.join(", "))]
    UnknownKey {
        /// Where the key was found (spec file, `--set`).
        origin: String,
        /// The full dotted key.
        key: String,
        /// The keys that are valid at that level.
        valid: Vec<String>,
    },
    /// A spec key has a wrong type or an invalid value.
    #[error("{origin}: key `{key}`: {reason}")]
    InvalidKey {
        /// Where the key was found.
        origin: String,
        /// The full dotted key.
        key: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// A spec file is not valid TOML.
    #[error("{origin}: not valid TOML: {message}")]
    Toml {
        /// The spec file.
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// `--set` is not of the form `key=value`.
    #[error("--set `{arg}`: expected KEY=VALUE (e.g. `--set control.starts=5`)")]
    BadOverride {
        /// The argument as given.
        arg: String,
    },
    /// No experiment of that name in the experiments directory.
    #[error("unknown experiment `{name}` in {dir}; available: {}; or give a path to a .toml spec", if available.is_empty() { "(none)".to_string() } else { available.join(", ") })]
    UnknownExperiment {
        /// The name asked for.
        name: String,
        /// The experiments directory searched.
        dir: PathBuf,
        /// The experiments found there.
        available: Vec<String>,
    },
    /// The spec names a study that is not registered.
    #[error("experiment `{experiment}`: unknown study `{study}`; registered studies: {}", if available.is_empty() { "(none)".to_string() } else { available.join(", ") })]
    UnknownStudy {
        /// The experiment.
        experiment: String,
        /// The study it names.
        study: String,
        /// The registered studies.
        available: Vec<String>,
    },
    /// The study rejected the resolved `[params]`.
    #[error("experiment `{experiment}`: invalid [params]: {message}")]
    InvalidParams {
        /// The experiment.
        experiment: String,
        /// The study's message (names the key and the valid values).
        message: String,
    },
    /// A study failed (returned an error or panicked) on one seed.
    #[error("experiment `{experiment}`, seed {seed}: {message}")]
    StudyFailed {
        /// The experiment.
        experiment: String,
        /// The seed.
        seed: u64,
        /// The error or panic message.
        message: String,
    },
    /// File I/O failed.
    #[error("{context} {}: {error}", path.display())]
    Io {
        /// What was being done.
        context: String,
        /// The file or directory.
        path: PathBuf,
        /// The underlying error (in the message, not as `source()`, so `{:#}` does not repeat it).
        error: std::io::Error,
    },
    /// A CSV/JSON/TOML file written by the harness could not be read back.
    #[error("{}: {message}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A sweep argument (`--seeds`, `--shard`, an axis) is invalid.
    #[error("{0}")]
    Sweep(String),
    /// Merging shards found two different results for the same cell and seed.
    #[error("merge conflict: cell {cell} seed {seed} differs between {} and {} (were the shards run from different code or specs?)", first.display(), second.display())]
    MergeConflict {
        /// The cell key.
        cell: String,
        /// The seed.
        seed: u64,
        /// One shard directory.
        first: PathBuf,
        /// The other.
        second: PathBuf,
    },
    /// `check` found no baseline for an experiment.
    #[error("no baseline for experiment `{experiment}` in {}; write one explicitly with `sensorimotor check --update` (or UPDATE_BASELINES=1)", dir.display())]
    NoBaseline {
        /// The experiment.
        experiment: String,
        /// The baseline directory.
        dir: PathBuf,
    },
    /// Drawing a figure failed.
    #[error("plot {figure}: {message}")]
    Plot {
        /// The figure (`fig3` ...).
        figure: String,
        /// What went wrong.
        message: String,
    },
}

impl ExperimentError {
    /// An [`ExperimentError::Io`] with context.
    pub fn io(context: &str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ExperimentError::Io {
            context: context.to_string(),
            path: path.into(),
            error: source,
        }
    }
}

/// The harness's result type.
pub type Result<T, E = ExperimentError> = std::result::Result<T, E>;

/// Writes `bytes` to `path` atomically ([`crate::util::write_atomic`]), with the path in the error.
pub(crate) fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    crate::util::write_atomic(path, bytes).map_err(|e| ExperimentError::io("writing", path, e))
}

/// Reads a file to a string, with the path in the error.
pub(crate) fn read_file(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| ExperimentError::io("reading", path, e))
}

/// Turns a caught panic payload into a message.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        format!("panicked: {s}")
    } else if let Some(s) = payload.downcast_ref::<String>() {
        format!("panicked: {s}")
    } else {
        "panicked (no message)".to_string()
    }
}
