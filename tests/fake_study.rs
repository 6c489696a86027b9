//! A study written outside the crate, as a user adds one: a params type, a `check` and a
//! `run`, registered with `Registry::new().with(Fake)`. Nothing in the harness (spec, overrides,
//! runner, sweep, check) names it; the harness tests in `experiment.rs` run it end to end.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use sensorimotor::error::SettingError;
use sensorimotor::experiment::study::{Cell, RunCtx, RunOutput, Study, StudyError, Table};
use serde::{Deserialize, Serialize};

/// A fake study: metric `err = 0.1 * gain + 0.01 * seed + offset`, claim C1 = err, C4 = starts.
/// `control.starts == 7` returns an error, `== 13` panics, `fail_seed` errors on that seed.
#[derive(Clone, Default)]
pub struct Fake {
    /// Added to `err`.
    pub offset: f64,
    /// This seed fails.
    pub fail_seed: Option<u64>,
    /// Seeds run so far.
    pub calls: Arc<AtomicUsize>,
    /// Checks so far (one per prepared spec, whatever the number of seeds).
    pub checks: Arc<AtomicUsize>,
    /// The first seed to run writes this text over its `input` file after reading it (a file
    /// edited while a run goes on).
    pub edit_input_to: Option<String>,
}

/// The fake study's `[params]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FakeParams {
    /// Scales `err`.
    pub gain: f64,
    /// Free text (a string key for `--set`).
    pub label: String,
    /// A nested table.
    pub control: Control,
    /// A file the study reads (part of its results' identity); empty: none.
    pub input: String,
}

/// `[params.control]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Control {
    /// At least 1; 7 fails, 13 panics.
    pub starts: i64,
    /// Unused.
    pub iters: i64,
}

impl Default for FakeParams {
    fn default() -> Self {
        FakeParams {
            gain: 1.0,
            label: "x".into(),
            control: Control::default(),
            input: String::new(),
        }
    }
}

impl Default for Control {
    fn default() -> Self {
        Control {
            starts: 1,
            iters: 20,
        }
    }
}

impl Study for Fake {
    const NAME: &'static str = "fake";
    type Params = FakeParams;
    type Ready = FakeParams;

    fn check(&self, p: FakeParams) -> Result<FakeParams, SettingError> {
        self.checks.fetch_add(1, Ordering::SeqCst);
        let starts = p.control.starts;
        if starts < 1 {
            return Err(SettingError::rule(
                "control.starts",
                format!("= {starts}: must be >= 1 (valid: 1, 2, ...)"),
            ));
        }
        Ok(p)
    }

    fn inputs(&self, p: &FakeParams, ctx: &RunCtx) -> Vec<std::path::PathBuf> {
        if p.input.is_empty() {
            Vec::new()
        } else {
            vec![ctx.resolve("input", std::path::Path::new(&p.input))]
        }
    }

    fn run(&self, p: &FakeParams, ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        self.calls.fetch_add(1, Ordering::SeqCst);
        let gain = p.gain;
        let starts = p.control.starts;
        if starts == 13 {
            panic!("unlucky starts");
        }
        if starts == 7 || self.fail_seed == Some(ctx.seed) {
            return Err(StudyError::Library(sensorimotor::Error::Io {
                context: "fake study".into(),
                source: std::io::Error::other("boom"),
            }));
        }
        // The input as the run read it, and its length as a metric (`input_bytes`).
        let input_bytes = if p.input.is_empty() {
            None
        } else {
            let path = ctx.resolve("input", std::path::Path::new(&p.input));
            let text = ctx.read_input(&path).map_err(|source| {
                StudyError::Library(sensorimotor::Error::Io {
                    context: format!("fake study reading {}", path.display()),
                    source,
                })
            })?;
            if let Some(new) = &self.edit_input_to {
                if self.calls.load(Ordering::SeqCst) == 1 {
                    std::fs::write(&path, new).unwrap();
                }
            }
            Some(text.len())
        };
        let err = 0.1 * gain + 0.01 * ctx.seed as f64 + self.offset;
        let mut out = RunOutput {
            trajectory: Table {
                columns: [
                    "time",
                    "phase",
                    "q.j1",
                    "qd.j1",
                    "tau.j1",
                    "target.j1",
                    "decide_s",
                ]
                .map(String::from)
                .to_vec(),
                rows: (0..20)
                    .map(|i| {
                        let t = i as f64 * 0.1;
                        vec![
                            Cell::F(t),
                            Cell::S(if i < 5 { "babble" } else { "control" }.into()),
                            Cell::F(t.sin()),
                            Cell::F(t.cos()),
                            Cell::F(0.5 * t),
                            Cell::F(0.8),
                            Cell::F(1e-3),
                        ]
                    })
                    .collect(),
            },
            ..RunOutput::default()
        };
        out.tables.insert(
            "ard".into(),
            Table {
                columns: ["iteration", "output", "input", "weight"]
                    .map(String::from)
                    .to_vec(),
                rows: vec![vec![
                    Cell::I(0),
                    Cell::S("dq.j1".into()),
                    Cell::S("qd.j1".into()),
                    Cell::F(1.0),
                ]],
            },
        );
        if let Some(n) = input_bytes {
            out.metrics.insert("input_bytes".into(), n as f64);
        }
        out.metrics.insert("err".into(), err);
        out.metrics.insert("starts".into(), starts as f64);
        out.metrics
            .insert("wall_s".into(), 0.001 * (ctx.seed as f64 + 1.0));
        out.claim_values.insert("C1".into(), err);
        out.claim_values.insert("C4".into(), starts as f64);
        out.claim_notes.insert("C1".into(), "fake note".into());
        Ok(out)
    }
}

/// A second study with params of another type, to share a registry with [`Fake`].
pub struct Constant;

/// `[params]` of [`Constant`].
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConstantParams {
    /// The metric `value` it reports on every seed.
    pub value: f64,
}

impl Study for Constant {
    const NAME: &'static str = "constant";
    type Params = ConstantParams;
    type Ready = f64;

    fn check(&self, p: ConstantParams) -> Result<f64, SettingError> {
        Ok(p.value)
    }

    fn run(&self, value: &f64, _ctx: &RunCtx) -> Result<RunOutput, StudyError> {
        let mut out = RunOutput::default();
        out.metrics.insert("value".into(), *value);
        Ok(out)
    }
}
