//! The contract between the experiment harness and the studies that run the paper's experiments.
//!
//! The harness (specs, overrides, run directories, claims, sweeps, checks, plots) knows nothing
//! about arms or GPs; a [`Study`] knows nothing about files. A study declares its `[params]` as
//! a serde type whose `Default` is the paper's settings; the harness merges defaults < spec file
//! < `--set` once, deserialises the result (`deny_unknown_fields`, the failing key named), and
//! lets the study check it once ([`Study::check`]), before any seed runs. Every seed then gets
//! the same checked value.
//!
//! Adding a study is a params type, a `check` and a `run`:
//!
//! ```
//! use serde::{Deserialize, Serialize};
//! use sensorimotor::error::SettingError;
//! use sensorimotor::experiment::study::{RunCtx, RunOutput, Study, StudyError};
//!
//! #[derive(Debug, Clone, Default, Serialize, Deserialize)]
//! #[serde(default, deny_unknown_fields)]
//! struct Params {
//!     gain: f64,
//! }
//!
//! struct Demo;
//! impl Study for Demo {
//!     const NAME: &'static str = "demo";
//!     type Params = Params;
//!     type Ready = Params;
//!     fn check(&self, p: Params) -> Result<Params, SettingError> {
//!         if p.gain < 0.0 {
//!             return Err(SettingError::rule("gain", "must be >= 0"));
//!         }
//!         Ok(p)
//!     }
//!     fn run(&self, p: &Params, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
//!         let mut out = RunOutput::default();
//!         out.metrics.insert("err".into(), p.gain * ctx.seed as f64);
//!         Ok(out)
//!     }
//! }
//! let registry = sensorimotor::experiment::Registry::new().with(Demo);
//! assert_eq!(registry.names(), ["demo"]);
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;
use std::sync::Arc;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::SettingError;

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

/// A table of named columns that a study outputs, written as CSV (`trajectory.csv`, `ard.csv`,
/// ...) by [`super::table::table_to_csv`]: typed cells, so numbers keep full precision and NaN
/// is written as `NaN`. The harness reads such files back as [`super::table::Csv`] (text
/// cells, types unknown); outside numeric data is read by [`crate::data::Table`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names, in order.
    pub columns: Vec<String>,
    /// Rows; each has `columns.len()` cells.
    pub rows: Vec<Vec<Cell>>,
}

/// What a study is given for one seed, besides its checked params.
#[derive(Debug, Clone, Copy)]
pub struct RunCtx<'a> {
    /// Experiment name (from the spec).
    pub experiment: &'a str,
    /// The run's seed.
    pub seed: u64,
    /// `--model other.xml`: run the same study on another MJCF arm.
    pub model_override: Option<&'a Path>,
    /// The experiment root ([`super::spec::root_of`]): a relative path in the params that the
    /// spec file or the defaults gave resolves against it ([`RunCtx::resolve`]).
    pub root: &'a Path,
    /// The working directory: a relative path given on the command line (`--set`, a sweep's
    /// axis) resolves against it, as command-line paths do.
    pub cwd: &'a Path,
    /// The command line's `[params]` settings (`key=value`, as `--set` takes them): which keys
    /// the command line gave.
    pub cli_overrides: &'a [String],
    /// Run the studies' true-model baselines (the simulator as the model: exact but about a
    /// second per 5-joint decision on this project's machines). `run <experiment>` and `check`
    /// run them as the spec says; `run all` skips them unless `--true-model true`.
    pub true_model: bool,
    /// The run's input files, read once ([`super::inputs::InputFiles`]): a study reads its
    /// inputs through [`RunCtx::read_input`], so every seed uses the bytes the run hashed.
    pub inputs: Option<&'a super::inputs::InputFiles>,
    /// Where the seed's long work (babbling, each control iteration, the planner) reports its
    /// progress: the arm a study loads ([`crate::studies`]' `load_arm`) carries it. None: not
    /// reported.
    pub work: Option<&'a crate::util::work::WorkReporter>,
}

impl<'a> RunCtx<'a> {
    /// A context whose relative paths all resolve against `root` (no command-line settings, no
    /// `--model`, no true-model baselines, files read as they are now): for benches and tests.
    pub fn at(experiment: &'a str, seed: u64, root: &'a Path) -> RunCtx<'a> {
        RunCtx {
            experiment,
            seed,
            model_override: None,
            root,
            cwd: root,
            cli_overrides: &[],
            true_model: false,
            inputs: None,
            work: None,
        }
    }

    /// The path `path` of the params' key `key` (dotted, relative to `[params]`: `arm.model`),
    /// made absolute: against the working directory when the command line gave the key (a path
    /// typed there is relative to where it was typed), otherwise against the experiment root
    /// (a path in a file is relative to that file, as in Cargo's manifests).
    pub fn resolve(&self, key: &str, path: &Path) -> std::path::PathBuf {
        if path.is_absolute() {
            return path.to_path_buf();
        }
        let from_cli = self.cli_overrides.iter().any(|o| {
            let Ok((k, v)) = super::overrides::parse_override(o) else {
                return false;
            };
            match key.strip_prefix(&k) {
                Some("") => true,
                // An inline table (`--set 'arm={model="a.xml"}'`) gives the keys it holds.
                Some(rest) => match (rest.strip_prefix('.'), &v) {
                    (Some(sub), toml::Value::Table(t)) => {
                        super::overrides::get_path(t, sub).is_some()
                    }
                    _ => false,
                },
                None => false,
            }
        });
        if from_cli {
            self.cwd.join(path)
        } else {
            self.root.join(path)
        }
    }

    /// The text of the input file `path`: the run's snapshot of it, or (without one) the file
    /// as it is now.
    pub fn read_input(&self, path: &Path) -> std::io::Result<String> {
        match self.inputs {
            Some(files) => files.read_text(path),
            None => super::inputs::InputFiles::new().read_text(path),
        }
    }
}

/// What a study returns from one run. Claim *values* come from the study; thresholds and
/// comparisons live in the spec and are applied by the harness.
#[derive(Debug, Clone, Default)]
pub struct RunOutput {
    /// One row per loop iteration; columns at least `time`, `phase`, per controlled joint
    /// `q.<j>`, `qd.<j>`, `tau.<j>`, `target.<j>`, and `decide_s` (names in [`columns`]).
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
    /// Claims whose value on this seed is censored, with why: the measure hit its "never" value
    /// (e.g. a target that never settled counts as `iterations + 1`), so the number is a bound,
    /// not a measurement. The harness fails such a claim on this seed whatever its threshold.
    pub claim_censored: BTreeMap<String, String>,
    /// The settings a claim was measured with, by name (e.g. `C3` -> `tolerance` -> 0.05): the
    /// `{name}` placeholders of the claim's description are filled from them, so the printed
    /// words follow the values actually used.
    pub claim_params: BTreeMap<String, BTreeMap<String, f64>>,
    /// Reference values beside a claim, not claims themselves: claim id -> label -> value, e.g.
    /// `C3` -> `true model` -> 4 (the same measure with the simulator as the model). The harness
    /// reports each label's worst over the seeds next to the claim (`claims.json`, the table).
    pub references: BTreeMap<String, BTreeMap<String, f64>>,
}

/// The column names of `trajectory.csv` (`docs/FORMATS.md`), shared by the studies that write
/// it and the figures that read it.
pub mod columns {
    /// Robot time at the end of the iteration, s.
    pub const TIME: &str = "time";
    /// `babble`, `control` or `plan`.
    pub const PHASE: &str = "phase";
    /// The `phase` of a motor-babbling row (shaded in the figures).
    pub const BABBLE: &str = "babble";
    /// The largest absolute prediction error of the iteration.
    pub const PRED_ERR: &str = "pred_err";
    /// Mean training-set size over the outputs.
    pub const MODEL_SIZE: &str = "model_size";
    /// Samples added so far.
    pub const ADDED: &str = "added";
    /// Samples replaced so far (Algorithm 2).
    pub const REPLACED: &str = "replaced";
    /// Payload in the gripper, kg.
    pub const PAYLOAD_KG: &str = "payload_kg";
    /// Decision time (update + refit + selection), s.
    pub const DECIDE_S: &str = "decide_s";
    /// Wall time of Algorithm 2's sample update, s.
    pub const UPDATE_S: &str = "update_s";
    /// Wall time of the refit, s.
    pub const REFIT_S: &str = "refit_s";
    /// Wall time of action selection, s.
    pub const SELECT_S: &str = "select_s";
    /// Wall time of planning, s.
    pub const PLAN_S: &str = "plan_s";
    /// Per-joint columns: `<prefix>.<joint>`.
    pub const Q: &str = "q";
    /// Joint velocity.
    pub const QD: &str = "qd";
    /// Commanded torque.
    pub const TAU: &str = "tau";
    /// Target position.
    pub const TARGET: &str = "target";
    /// Predicted next position.
    pub const PRED_Q: &str = "pred_q";
    /// Predicted next velocity.
    pub const PRED_QD: &str = "pred_qd";
    /// Per-output column: inputs kept, `kept.<output>`.
    pub const KEPT: &str = "kept";

    /// The per-joint column `<prefix>.<joint>`.
    pub fn joint(prefix: &str, joint: &str) -> String {
        format!("{prefix}.{joint}")
    }
}

/// Why one seed of a study failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// The library failed (MuJoCo, the arm, the model, planning).
    #[error(transparent)]
    Library(#[from] crate::Error),
    /// The params do not fit the arm the run loaded (e.g. a 2-joint study on 5 joints).
    #[error("`params.{key}`: {reason}")]
    Unfit {
        /// The dotted key, relative to `[params]`.
        key: String,
        /// What does not fit, and what would.
        reason: String,
    },
}

/// A runnable study: one of the paper's experiments.
pub trait Study: Send + Sync + 'static {
    /// The name a spec's `study = "..."` gives.
    const NAME: &'static str;
    /// The `[params]` table as a type: `#[serde(default, deny_unknown_fields)]`, `Default` the
    /// paper's settings.
    type Params: Serialize + DeserializeOwned + Default;
    /// What every seed's `run` is given: the params after [`Study::check`] (typically with each
    /// component's settings as a [`crate::util::Checked`] value).
    type Ready: Send + Sync + std::fmt::Debug + 'static;
    /// Checks the params once, before any seed runs: each component's own check, then the rules
    /// that involve several. The error's key is relative to `[params]` (`arm.env.control_period_s`).
    fn check(&self, params: Self::Params) -> Result<Self::Ready, SettingError>;
    /// The keys of `[params]` that have no effect with these params (relative to `[params]`),
    /// each with what governs it: a key another key overrides, or one these params never read.
    /// The harness rejects a value there that differs from the study's default, naming the key
    /// and what governs it, so no setting is silently ignored. Default: none.
    fn inert(&self, _params: &Self::Params) -> Vec<crate::util::Inert> {
        Vec::new()
    }
    /// Checks the params against the run's inputs before any seed runs (e.g. explicit targets
    /// against the loaded arm's joint ranges), so what cannot run fails up front. Default: nothing.
    fn preflight(&self, _params: &Self::Ready, _ctx: &RunCtx) -> Result<(), StudyError> {
        Ok(())
    }
    /// Runs one seed.
    fn run(&self, params: &Self::Ready, ctx: &RunCtx) -> Result<RunOutput, StudyError>;
    /// The files a run with these params reads (e.g. the MJCF model), resolved as `run` resolves
    /// them. They are part of a result's identity: the harness hashes their contents into the
    /// run id, `spec.resolved.toml` and every sweep cell, so a result computed on another or an
    /// edited file is never reused. `--model` is added by the harness. Default: none.
    fn inputs(&self, _params: &Self::Ready, _ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        Vec::new()
    }
}

/// What the harness holds of a study: its defaults as TOML and a way to deserialise and check a
/// resolved `[params]` table (the type-erased side of [`Study`], so one [`super::Registry`]
/// holds studies of different params types).
pub trait AnyStudy: Send + Sync {
    /// The default `[params]`.
    fn default_params(&self) -> Result<toml::Table, toml::ser::Error>;
    /// Deserialises and checks a resolved `[params]` table.
    fn prepare(&self, params: &toml::Table) -> Result<Arc<dyn PreparedStudy>, ParamsError>;
    /// The keys that have no effect with these params ([`Study::inert`]); none when the table
    /// does not deserialise ([`AnyStudy::prepare`] reports that).
    fn inert_keys(&self, params: &toml::Table) -> Vec<String>;
}

/// A study with its checked params: what runs each seed.
pub trait PreparedStudy: Send + Sync {
    /// Runs one seed.
    fn run(&self, ctx: &RunCtx) -> Result<RunOutput, StudyError>;
    /// [`Study::preflight`].
    fn preflight(&self, ctx: &RunCtx) -> Result<(), StudyError>;
    /// The checked params every seed is given, as text (their `Debug` form): what a run of these
    /// params resolves to.
    fn describe(&self) -> String;
    /// The files a run reads ([`Study::inputs`]).
    fn inputs(&self, ctx: &RunCtx) -> Vec<std::path::PathBuf>;
}

/// Why a resolved `[params]` table was rejected, and where.
#[derive(Debug, thiserror::Error)]
#[error("`params.{key}`")]
pub struct ParamsError {
    /// The dotted key, relative to `[params]`.
    pub key: String,
    /// What is wrong.
    #[source]
    pub cause: ParamsCause,
}

/// What is wrong with a `[params]` key.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsCause {
    /// It does not deserialise (an unknown key, a wrong type): the deserialiser's message names
    /// the valid keys or the expected type.
    #[error(transparent)]
    Schema(super::TomlError),
    /// The study's check rejected it.
    #[error(transparent)]
    Check(crate::error::SettingCause),
    /// It differs from the study's default but has no effect with these params
    /// ([`Study::inert`]).
    #[error("{0}")]
    NoEffect(Box<NoEffect>),
}

/// A value given at a key that has no effect ([`ParamsCause::NoEffect`]).
#[derive(Debug)]
pub struct NoEffect {
    /// The value given, as TOML.
    pub value: String,
    /// The study's default there, as TOML (`none` where the default has no such key).
    pub default: String,
    /// The key that governs it, relative to `[params]` (empty: a fact about the study).
    pub governed_by: String,
    /// How it is governed.
    pub why: String,
}

impl fmt::Display for NoEffect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "= {} has no effect: ", self.value)?;
        if self.governed_by.is_empty() {
            f.write_str(&self.why)?;
        } else {
            write!(f, "`params.{}` governs it ({})", self.governed_by, self.why)?;
        }
        write!(f, "; remove it (the default is {})", self.default)
    }
}

/// The first leaf under the dotted `key` where `resolved` differs from `defaults` (numbers
/// compared by value, so `1` equals `1.0`): its full key, its value and the default, as TOML.
fn first_change(
    resolved: &toml::Table,
    defaults: &toml::Table,
    key: &str,
) -> Option<(String, String, String)> {
    let get = |t: &toml::Table| -> Option<toml::Value> {
        let mut parts = key.split('.');
        let mut v = t.get(parts.next()?)?;
        for p in parts {
            v = v.as_table()?.get(p)?;
        }
        Some(v.clone())
    };
    let r = get(resolved)?;
    diff(key, &r, get(defaults).as_ref())
}

/// [`first_change`] on two values at `path`.
fn diff(path: &str, r: &toml::Value, d: Option<&toml::Value>) -> Option<(String, String, String)> {
    use toml::Value;
    let show = |v: &Value| v.to_string();
    match (r, d) {
        (Value::Table(rt), Some(Value::Table(dt))) => rt
            .iter()
            .find_map(|(k, rv)| diff(&format!("{path}.{k}"), rv, dt.get(k))),
        (r, Some(d)) if same_value(r, d) => None,
        (r, d) => Some((
            path.to_string(),
            show(r),
            d.map_or_else(|| "none".to_string(), show),
        )),
    }
}

/// Whether two TOML values are equal, numbers by value.
fn same_value(a: &toml::Value, b: &toml::Value) -> bool {
    use toml::Value;
    match (a, b) {
        (Value::Integer(x), Value::Float(y)) | (Value::Float(y), Value::Integer(x)) => {
            (*x as f64) == *y
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| same_value(a, b))
        }
        (Value::Table(x), Value::Table(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| same_value(v, w)))
        }
        (a, b) => a == b,
    }
}

/// Why one seed failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SeedFailure {
    /// The study returned an error.
    #[error(transparent)]
    Error(#[from] StudyError),
    /// The study panicked (a bug); the panic's message.
    #[error("panicked: {0}")]
    Panic(String),
}

impl SeedFailure {
    /// From a caught panic's payload.
    pub fn from_panic(payload: &(dyn std::any::Any + Send)) -> Self {
        let msg = if let Some(s) = payload.downcast_ref::<&str>() {
            s.to_string()
        } else if let Some(s) = payload.downcast_ref::<String>() {
            s.clone()
        } else {
            "(no message)".to_string()
        };
        SeedFailure::Panic(msg)
    }
}

/// Runs one seed, catching a panic as [`SeedFailure::Panic`].
pub fn run_seed(study: &dyn PreparedStudy, ctx: &RunCtx) -> Result<RunOutput, SeedFailure> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| study.run(ctx))) {
        Ok(r) => r.map_err(SeedFailure::from),
        Err(p) => Err(SeedFailure::from_panic(p.as_ref())),
    }
}

/// The [`AnyStudy`] of a [`Study`].
pub(crate) struct Erased<S>(pub(crate) Arc<S>);

struct Prepared<S: Study> {
    study: Arc<S>,
    params: S::Ready,
}

impl<S: Study> PreparedStudy for Prepared<S> {
    fn run(&self, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        self.study.run(&self.params, ctx)
    }
    fn preflight(&self, ctx: &RunCtx) -> Result<(), StudyError> {
        self.study.preflight(&self.params, ctx)
    }
    fn describe(&self) -> String {
        format!("{:?}", self.params)
    }
    fn inputs(&self, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        self.study.inputs(&self.params, ctx)
    }
}

impl<S: Study> AnyStudy for Erased<S> {
    fn default_params(&self) -> Result<toml::Table, toml::ser::Error> {
        toml::Table::try_from(S::Params::default())
    }

    fn prepare(&self, params: &toml::Table) -> Result<Arc<dyn PreparedStudy>, ParamsError> {
        let value = toml::Value::Table(params.clone());
        let typed: S::Params =
            serde_path_to_error::deserialize(value).map_err(|e| ParamsError {
                key: e.path().to_string(),
                cause: ParamsCause::Schema(super::TomlError(Box::new(e.into_inner()))),
            })?;
        let inert = self.0.inert(&typed);
        if !inert.is_empty() {
            let defaults = self.default_params().unwrap_or_default();
            for i in &inert {
                if let Some((key, value, default)) = first_change(params, &defaults, &i.key) {
                    return Err(ParamsError {
                        key,
                        cause: ParamsCause::NoEffect(Box::new(NoEffect {
                            value,
                            default,
                            governed_by: i.governed_by.clone(),
                            why: i.why.clone(),
                        })),
                    });
                }
            }
        }
        let checked = self.0.check(typed).map_err(|e| ParamsError {
            key: e.key,
            cause: ParamsCause::Check(e.source),
        })?;
        Ok(Arc::new(Prepared {
            study: Arc::clone(&self.0),
            params: checked,
        }))
    }

    fn inert_keys(&self, params: &toml::Table) -> Vec<String> {
        match toml::Value::Table(params.clone()).try_into::<S::Params>() {
            Ok(typed) => self.0.inert(&typed).into_iter().map(|i| i.key).collect(),
            Err(_) => Vec::new(),
        }
    }
}

impl fmt::Debug for dyn PreparedStudy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("PreparedStudy")
    }
}
