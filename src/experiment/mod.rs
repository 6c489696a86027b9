//! The experiment harness: named experiments (spec files), runs with claims, sweeps over
//! parameter grids, regression checks against a committed baseline, and the paper's figures.
//!
//! The harness knows nothing about arms or GPs: it talks to studies through the
//! [`study::Study`] contract and finds them in a [`Registry`] that the program fills (it never
//! names a study itself). File formats and the run directory layout are documented in
//! `docs/FORMATS.md`.
//!
//! | file | job |
//! |---|---|
//! | [`study`] | the [`study::Study`] contract: typed params, checked once; what a run returns |
//! | [`registry`] | name → study |
//! | [`spec`] | `experiments/<name>.toml` as a serde type, the checks serde cannot make |
//! | [`overrides`] | defaults < file < `--set`, on TOML values |
//! | [`claims`] | thresholds and comparisons from the spec applied to the studies' values |
//! | [`table`] | CSV writing ([`study::Table`]) and reading (for `plot`, `check`, `merge`) |
//! | [`provenance`] | git revision, MuJoCo version, host, time stamps, spec hash |
//! | [`identity`] | what determines a result: experiment, spec, input files (SHA-256), version |
//! | [`runner`] | `list` and `run`: prepare (resolve + check), run the seeds, the claims table |
//! | [`progress`] | progress on stderr: the bar on a terminal, a line per finished seed or item elsewhere |
//! | [`run_dir`] | run directories: reserve an id, write a seed's files, publish atomically |
//! | [`sweep`] | `sweep` and `merge`: grids, shards, resumable cell files, summaries |
//! | [`check`] | `check`: compare with `results/baseline/`, `--update` to refresh it |
//! | [`compare`] | `compare`: arms (runs, sweep cells) side by side: intervals over seeds, paired differences and tests |
//! | [`plot`] | `plot`: Figs. 3-8 as SVG and PNG, one file per figure; a sweep's and a comparison's interval figures |

pub mod check;
pub mod claims;
pub mod compare;
pub mod identity;
pub mod inputs;
pub mod overrides;
pub mod plot;
pub mod profile;
pub mod progress;
pub mod provenance;
pub mod registry;
pub mod run_dir;
pub mod runner;
pub mod spec;
pub mod study;
pub mod sweep;
pub mod table;

pub use claims::{ClaimResult, ClaimSpec, Comparison};
pub use registry::{MovedKey, Registry};
pub use runner::{Outcome, Prepared, RunOptions, RunReport};
pub use spec::{ResolvedSpec, Spec};

use std::path::PathBuf;

/// Errors of the experiment harness. Each message names what is wrong and how to fix it; the
/// cause, where there is one, is the error's `source()` (the CLI prints the chain on one line).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// A `--set` names a key that does not exist.
    #[error("{origin}: unknown key `{key}`; valid keys here: {}", valid.join(", "))]
    UnknownKey {
        /// Where the key was given (`--set`).
        origin: String,
        /// The full dotted key.
        key: String,
        /// The keys that are valid at that level.
        valid: Vec<String>,
    },
    /// A spec file or `--set` uses a key that has moved ([`MovedKey`]).
    #[error("{origin}: `{key}` has moved: set `{new}` instead")]
    MovedKey {
        /// Where the old key was given (the spec file, or `--set`).
        origin: String,
        /// The old key, `params.`-prefixed.
        key: String,
        /// The key that holds the setting now, `params.`-prefixed.
        new: String,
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
    /// A spec file does not have the spec's shape (an unknown key, a wrong type, a missing key).
    #[error("{origin}: `{key}`")]
    SpecSchema {
        /// The spec file.
        origin: String,
        /// Where (dotted; `.` for the top level).
        key: String,
        /// The deserialiser's error (names the valid keys or the expected type).
        #[source]
        source: TomlError,
    },
    /// A profile name (`--profile`, or an `@profile=` entry among the overrides) that is none of
    /// the profiles.
    #[error("unknown profile `{name}`: the profiles are {known}")]
    UnknownProfile {
        /// The name as given.
        name: String,
        /// The profiles, quoted and joined.
        known: String,
    },
    /// `--set` is not of the form `key=value`.
    #[error("--set `{arg}`: expected KEY=VALUE (e.g. `--set agent.select.starts=5`)")]
    BadOverride {
        /// The argument as given.
        arg: String,
    },
    /// A sweep axis has no values.
    #[error("--set `{arg}`: no values (expected KEY=V1,V2,...)")]
    EmptyAxis {
        /// The argument as given.
        arg: String,
    },
    /// `--seeds` is not a range or list of distinct seeds.
    #[error("--seeds `{arg}`: {reason}")]
    BadSeeds {
        /// The argument as given.
        arg: String,
        /// What is wrong.
        reason: String,
    },
    /// `--label` is not a name a directory can carry.
    #[error("--label `{label}`: a label is 1 to {MAX_LABEL_CHARS} letters, digits, `_`, `.` or `-`, starting with a letter or digit (it becomes part of a directory name), e.g. `--label tuned-starts`")]
    BadLabel {
        /// The label as given.
        label: String,
    },
    /// `--shard` is not `K/N` with `1 <= K <= N`.
    #[error("--shard `{arg}`: expected K/N with 1 <= K <= N, e.g. `2/8`")]
    BadShard {
        /// The argument as given.
        arg: String,
    },
    /// `--jobs 0`.
    #[error("--jobs must be at least 1")]
    NoJobs,
    /// A number above the bound that keeps the work it scales finite (`util::limits`).
    #[error(
        "{what} = {value} is above {bound_name} = {bound}: {reason}; see docs/FORMATS.md (Bounds)"
    )]
    OverBound {
        /// The flag or key (`--jobs`, `--seeds`).
        what: String,
        /// The value given.
        value: String,
        /// The bound's name in `util::limits` (`MAX_JOBS`).
        bound_name: &'static str,
        /// The bound.
        bound: String,
        /// Why there is one.
        reason: &'static str,
    },
    /// A file the study reads (its model) could not be read to hash it.
    #[error("experiment `{experiment}`: input file {}: {error}; check that path in the spec's [params] (e.g. the model) or --model", path.display())]
    Input {
        /// The experiment.
        experiment: String,
        /// The file.
        path: PathBuf,
        /// Why it could not be read.
        error: std::io::Error,
    },
    /// The sweep directory holds another sweep (experiment, grid, spec, model or version differ).
    #[error("{} holds another sweep ({what}): running this one there would mix or replace its results; give a fresh --out (or remove that directory)", dir.display())]
    OtherSweep {
        /// The sweep directory.
        dir: PathBuf,
        /// What differs.
        what: String,
    },
    /// The output directory of a sweep or merge holds files of something else.
    #[error("{} holds {what}, which this command would replace: give a new or empty --out", dir.display())]
    OccupiedOut {
        /// The directory.
        dir: PathBuf,
        /// What it holds.
        what: String,
    },
    /// An output path is (or is inside) one of the command's inputs.
    #[error("{flag} {}: is the input {}; writing there would replace it: choose another path", out.display(), input.display())]
    OutputIsInput {
        /// The flag (`merge --out`).
        flag: &'static str,
        /// The output.
        out: PathBuf,
        /// The input it overlaps.
        input: PathBuf,
    },
    /// An output directory is, contains or lies inside an input directory of the command.
    #[error("{flag} {}: overlaps {what} {} (one is inside the other); the run directories written there could replace or be replaced with it: choose an output directory outside it", out.display(), input.display())]
    OutputOverlaps {
        /// The output flag (`check --out`).
        flag: &'static str,
        /// The output directory.
        out: PathBuf,
        /// The input directory.
        input: PathBuf,
        /// The input's flag (`--baseline`).
        what: &'static str,
    },
    /// `merge --out` holds an earlier merge with results the new one lacks.
    #[error("{}: holds an earlier merge whose cell {cell} seed {seed} is {how} this one; merging into it would lose that result: give a new --out", dir.display())]
    MergeWouldLose {
        /// The output directory.
        dir: PathBuf,
        /// The cell key.
        cell: String,
        /// The seed.
        seed: u64,
        /// `missing from` or `different in`.
        how: &'static str,
    },
    /// Two cells of a sweep grid resolve to the same spec (an axis lists one value twice).
    #[error("sweep: cells `{first}` and `{second}` resolve to the same spec: an axis lists the same value twice; list each value once")]
    DuplicateCell {
        /// One cell key.
        first: String,
        /// The other.
        second: String,
    },
    /// A sweep axis chooses an input file that `--model` replaces in every cell.
    #[error("sweep: the axis {axes} chooses the model file, and --model {} replaces it in every cell, so its cells would all run one model: drop --model, or the axis", model.display())]
    AxisOverriddenByModel {
        /// The axes (`` `arm.model` ``).
        axes: String,
        /// `--model`.
        model: PathBuf,
    },
    /// A baseline file is missing, empty or unreadable (`check` fails closed).
    #[error("baseline {}: {reason}; restore it (e.g. `git checkout results/baseline`) or rewrite the baseline with `sensorimotor check --update`", path.display())]
    BadBaseline {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The worker threads could not be started.
    #[error("could not start {jobs:?} worker threads")]
    ThreadPool {
        /// `--jobs` (None: all cores).
        jobs: Option<usize>,
        /// Rayon's error.
        #[source]
        source: rayon::ThreadPoolBuildError,
    },
    /// `check` was given per-run options.
    #[error("check runs the specs' seeds on their models: no --seed or --model; and `check --update` writes the specs' defaults (under a `--profile`, if given): no --set (try a change with `check --set KEY=VALUE`, without --update)")]
    CheckTakesDefaults,
    /// The experiments directory does not exist (or is not a directory).
    #[error("the experiments folder {} does not exist: give the folder of the spec files with `--experiments DIR` (without the flag: `experiments/` in the working directory, else the experiments shipped in the binary)", dir.display())]
    NoExperimentsDir {
        /// The directory asked for.
        dir: PathBuf,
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
    /// A study's defaults do not serialise to TOML (a bug in the study's params type).
    #[error("study `{study}`: its default params do not serialise to TOML")]
    DefaultParams {
        /// The study.
        study: String,
        /// The serialiser's error.
        #[source]
        source: toml::ser::Error,
    },
    /// The resolved `[params]` do not deserialise, or the study's check rejected them.
    #[error("experiment `{experiment}`: `params.{key}`")]
    InvalidParams {
        /// The experiment.
        experiment: String,
        /// The dotted key, relative to `[params]`.
        key: String,
        /// What is wrong (names the valid keys or values).
        #[source]
        source: study::ParamsCause,
    },
    /// A claim on a metric (`[claims.<ID>] metric = "..."`) names a metric the study did not
    /// write on any seed.
    #[error("experiment `{experiment}`: `claims.{claim}.metric` = \"{metric}\" names no metric the study writes (it wrote {count}); closest: {}; see a run's metrics.csv for every name", close.join(", "))]
    UnknownClaimMetric {
        /// The experiment.
        experiment: String,
        /// The claim's id.
        claim: String,
        /// The metric it names.
        metric: String,
        /// The written names closest to it.
        close: Vec<String>,
        /// How many metrics the study wrote.
        count: usize,
    },
    /// A study failed (returned an error or panicked) on one seed.
    #[error("experiment `{experiment}`, seed {seed}")]
    StudyFailed {
        /// The experiment.
        experiment: String,
        /// The seed.
        seed: u64,
        /// The error or the panic.
        #[source]
        source: Box<study::SeedFailure>,
    },
    /// The params do not fit the run's inputs (e.g. a target outside the arm's joint range),
    /// found before any seed runs ([`study::Study::preflight`]).
    #[error("experiment `{experiment}`")]
    Unfit {
        /// The experiment.
        experiment: String,
        /// What does not fit.
        #[source]
        source: Box<study::StudyError>,
    },
    /// A study returned a table whose name cannot be a file name.
    #[error("experiment `{experiment}`, seed {seed}: table name `{name}` is not a plain file name (letters, digits, `_`, `-`; not `trajectory` or `metrics`)")]
    BadTableName {
        /// The experiment.
        experiment: String,
        /// The seed.
        seed: u64,
        /// The table's name.
        name: String,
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
    /// A JSON file written by the harness (a cell file, `claims.json`) could not be read back.
    #[error("{}: not {what}", path.display())]
    BadJson {
        /// The file.
        path: PathBuf,
        /// What it should be (`a cell file`, `a claims.json written by `run``).
        what: &'static str,
        /// The parser's error.
        #[source]
        source: serde_json::Error,
    },
    /// A `claims.json` parses but contradicts itself (a seed twice, `passed` against the value
    /// and threshold): its results cannot be trusted.
    #[error("{}: inconsistent claims: {reason}; it was not written by `run` as it is (rerun the experiment to get a consistent one)", path.display())]
    InconsistentClaims {
        /// The file.
        path: PathBuf,
        /// What contradicts what.
        reason: String,
    },
    /// A CSV file could not be parsed.
    #[error("{}: not a CSV table", path.display())]
    BadCsv {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: csv::Error,
    },
    /// A result could not be serialised (a bug: every record type serialises).
    #[error("serialising {what}")]
    Serialise {
        /// What (`claims.json`, a cell file, ...).
        what: &'static str,
        /// The serialiser's error.
        #[source]
        source: SerialiseError,
    },
    /// `merge` was given shards of different experiments.
    #[error("merge: {} holds experiment `{first_experiment}` but {} holds `{second_experiment}`", first.display(), second.display())]
    MixedExperiments {
        /// One shard directory.
        first: PathBuf,
        /// Its experiment.
        first_experiment: String,
        /// The other.
        second: PathBuf,
        /// Its experiment.
        second_experiment: String,
    },
    /// `merge` was given shares of different sweeps of one experiment.
    #[error("merge: {} and {} are shares of different sweeps ({what}); merge the shards of one sweep", first.display(), second.display())]
    MixedShards {
        /// One shard directory.
        first: PathBuf,
        /// The other.
        second: PathBuf,
        /// What differs.
        what: String,
    },
    /// A `merge` input is no sweep directory.
    #[error("merge: {}: {reason}; give the directories `sweep --out` wrote (one per `--shard`)", input.display())]
    NotAShard {
        /// The input as given.
        input: PathBuf,
        /// What it is instead.
        reason: &'static str,
    },
    /// A shard's `sweep.toml` cannot be read as one.
    #[error("merge: {}: {reason}; it is not a sweep.toml that `sweep` wrote, so the grid it declares is unknown: rerun that shard's sweep", path.display())]
    BadShardMeta {
        /// The `sweep.toml`.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A shard holds a result for a (cell, seed) that the grid its `sweep.toml` declares does
    /// not have.
    #[error("merge: {}: cell `{cell}` seed {seed} is not an item of the grid the shards declare ({grid}; seeds {seeds}): a cell file of another sweep? remove it, or merge it with its own sweep's shards", path.display())]
    MergeOutsideGrid {
        /// The cell file.
        path: PathBuf,
        /// The cell key.
        cell: String,
        /// The seed.
        seed: u64,
        /// The declared grid.
        grid: String,
        /// The declared seeds.
        seeds: String,
    },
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
    #[error("plot {figure}")]
    Plot {
        /// The figure (`fig3` ...).
        figure: String,
        /// The drawing backend's error.
        #[source]
        source: plot::DrawError,
    },
    /// Writing a command's report (to stdout) failed; a closed pipe is told by this source's
    /// `io::ErrorKind::BrokenPipe`.
    #[error("writing the output")]
    Output(#[source] std::io::Error),
    /// A flag's value is out of its range (below a minimum; above a bound is `OverBound`).
    #[error("{flag}: {reason}")]
    BadFlag {
        /// The flag and its value (`--resamples 10`).
        flag: String,
        /// What is wrong and the valid range.
        reason: String,
    },
    /// A `compare` argument (or `plot`'s sweep directory) is not something to compare.
    #[error("compare {arg}: {reason}")]
    BadArm {
        /// The argument as given.
        arg: String,
        /// What is wrong and what to give instead.
        reason: String,
    },
    /// `compare` was asked for something its arms do not allow.
    #[error("compare: {reason}")]
    CompareRefused {
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// A `--metric` pattern is invalid or matches nothing.
    #[error("{command} --metric `{pattern}`: {reason}")]
    BadMetric {
        /// `compare` or `plot`.
        command: String,
        /// The pattern as given.
        pattern: String,
        /// What is wrong (the metrics there are).
        reason: String,
    },
    /// No TrueType font to draw text with.
    #[error("plot")]
    NoFont(#[source] plot::NoFontError),
}

/// A TOML deserialiser's error, shown as its one-line message (its `Display` adds the key path
/// on further lines, which the harness's error already names).
#[derive(Debug)]
pub struct TomlError(pub Box<toml::de::Error>);

impl std::fmt::Display for TomlError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&crate::util::plain_serde_message(self.0.message().trim()))
    }
}

impl std::error::Error for TomlError {}

/// A serialiser's error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SerialiseError {
    /// JSON.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    /// TOML.
    #[error(transparent)]
    Toml(#[from] toml::ser::Error),
    /// CSV.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    /// Writing into memory.
    #[error(transparent)]
    Io(#[from] std::io::Error),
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

/// [`ExperimentError::OverBound`] unless `value <= bound`.
pub(crate) fn check_bound(
    what: &str,
    value: u128,
    bound_name: &'static str,
    bound: u128,
    reason: &'static str,
) -> Result<()> {
    if value <= bound {
        return Ok(());
    }
    Err(ExperimentError::OverBound {
        what: what.to_string(),
        value: value.to_string(),
        bound_name,
        bound: bound.to_string(),
        reason,
    })
}

/// Checks `--jobs`: at least 1, at most [`crate::util::limits::MAX_JOBS`].
pub fn check_jobs(jobs: Option<usize>) -> Result<()> {
    match jobs {
        Some(0) => Err(ExperimentError::NoJobs),
        Some(j) => check_bound(
            "--jobs",
            j as u128,
            "MAX_JOBS",
            crate::util::limits::MAX_JOBS as u128,
            "more threads than cores only slow a run down",
        ),
        None => Ok(()),
    }
}

/// Checks a seed: at most [`crate::util::limits::MAX_SEED`] (2^63 - 1, what TOML can record).
/// The longest `--label`: the label goes into directory names, with a time stamp and a hash.
pub const MAX_LABEL_CHARS: usize = 64;

/// `--label NAME` of `run` and `sweep`: 1 to [`MAX_LABEL_CHARS`] ASCII letters, digits, `_`,
/// `.` or `-`, the first a letter or digit (no hidden `.` directories, nothing a shell or a path
/// would read otherwise).
pub fn check_label(label: &str) -> Result<()> {
    let ok = (1..=MAX_LABEL_CHARS).contains(&label.len())
        && label.starts_with(|c: char| c.is_ascii_alphanumeric())
        && label
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'));
    if ok {
        Ok(())
    } else {
        Err(ExperimentError::BadLabel {
            label: label.to_string(),
        })
    }
}

pub fn check_seed(what: &str, seed: u64) -> Result<()> {
    check_bound(
        what,
        seed as u128,
        "MAX_SEED",
        crate::util::limits::MAX_SEED as u128,
        "seeds are recorded in TOML files, whose integers are signed 64-bit",
    )
}

/// Writes `bytes` to `path` atomically ([`crate::util::write_atomic`]), with the path in the error.
pub(crate) fn write_file(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    crate::util::write_atomic(path, bytes).map_err(|e| ExperimentError::io("writing", path, e))
}

/// Reads a file to a string, with the path in the error. Every file the harness reads (specs,
/// baselines, cell files, a run's CSVs for `plot`) goes through here, so the bound on its size
/// ([`crate::util::limits::MAX_CSV_BYTES`], it is read whole) holds for all of them.
pub(crate) fn read_file(path: &std::path::Path) -> Result<String> {
    let max = crate::util::limits::MAX_CSV_BYTES;
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_file() && meta.len() > max {
            return Err(ExperimentError::io(
                "reading",
                path,
                std::io::Error::other(format!(
                    "{} bytes is above MAX_CSV_BYTES = {max} (the file is read into memory whole)",
                    meta.len()
                )),
            ));
        }
    }
    std::fs::read_to_string(path).map_err(|e| ExperimentError::io("reading", path, e))
}

/// JSON of a record, or [`ExperimentError::Serialise`].
pub(crate) fn to_json<T: serde::Serialize>(what: &'static str, value: &T) -> Result<Vec<u8>> {
    serde_json::to_vec_pretty(value).map_err(|e| ExperimentError::Serialise {
        what,
        source: e.into(),
    })
}

/// TOML of a record, or [`ExperimentError::Serialise`].
pub(crate) fn to_toml<T: serde::Serialize>(what: &'static str, value: &T) -> Result<String> {
    toml::to_string(value).map_err(|e| ExperimentError::Serialise {
        what,
        source: e.into(),
    })
}

/// The error and its sources on one line, `: `-joined (the `error` of a failed sweep cell). A
/// source whose message the line already ends with is not repeated (some errors show their
/// source in their own message too).
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut messages = vec![e.to_string()];
    let mut cur = e.source();
    while let Some(c) = cur {
        messages.push(c.to_string());
        cur = c.source();
    }
    join_causes(messages)
}

/// `: `-joins messages, each cause once ([`error_chain`]).
pub fn join_causes(messages: impl IntoIterator<Item = String>) -> String {
    let mut line = String::new();
    for m in messages {
        if m.is_empty() || line.ends_with(&m) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&m);
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_shown_in_its_error_is_not_repeated() {
        let e = crate::Error::Io {
            context: "writing x".into(),
            source: std::io::Error::other("disk full"),
        };
        assert_eq!(error_chain(&e), "writing x: disk full");
        assert_eq!(
            join_causes(["a".to_string(), "b".into(), "c".into()]),
            "a: b: c"
        );
    }
}
