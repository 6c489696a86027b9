//! One integration-test binary (every test binary links MuJoCo). One module per area.

/// The closed loop of Algorithm 1 on the PR2 model.
mod agent;
/// The control studies' baselines: the simulator as a model, the PR2's stock PID.
mod baselines;
/// Every number that work scales with has a documented bound (docs/FORMATS.md, Bounds), and a
/// value just above it is exit 2 naming the key.
mod bounds;
/// The `model info` / `babble` / `fit` / `predict` commands.
mod cli;
/// Shared helpers: paths to fixtures and the built binary.
mod common;
/// Action selection, planning and the closed loop.
mod control;
/// No data lost: outputs never inside the inputs or the baseline they replace.
mod data_loss;
/// The MuJoCo wrapper, the PR2 model and the arm environment.
mod env;
/// The experiment harness: specs, runs, sweeps, checks, plots.
mod experiment;
/// A study defined outside the crate (the harness's tests run it).
mod fake_study;
/// The fit's knobs on `sensorimotor fit` and the model JSON's two likelihoods (issue 10).
mod fit_flags;
/// Gaussian process, optimisers and the forward model.
mod gp;
/// A result that means nothing is refused, not reported.
mod meaningful;
/// Messages that name the flag or key, the value and the fix.
mod messages;
/// Running the binary as a hostile user would (the tests by class).
mod probe_util;
/// Nothing lost, nothing silently wrong (issue 13): result identity, no silent overwrite,
/// checked and bounded numbers, validated models, `check` failing closed, exit codes.
mod robustness;
/// No silently ignored or overwritten setting: every key of every spec changes the run or is
/// rejected naming what governs it.
mod silent_keys;
/// The keys of every study's resolved spec, walked by the bounds and silent-key tests.
mod spec_keys;
/// Closed-form dynamics for the control tests (also used by `benches/control.rs`).
mod systems;
