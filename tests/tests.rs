//! One integration-test binary (every test binary links MuJoCo). One module per area.

/// The closed loop of Algorithm 1 on the PR2 model.
mod agent;
/// The control studies' baselines: the simulator as a model, the PR2's stock PID.
mod baselines;
/// The `model info` / `babble` / `fit` / `predict` commands.
mod cli;
/// Shared helpers: paths to fixtures and the built binary.
mod common;
/// Action selection, planning and the closed loop.
mod control;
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
/// The references made cheap without changing them: the true model's memory, the secant
/// search's exact costs, a typed reason for a reference that cannot run.
mod references;
/// Nothing lost, nothing silently wrong (issue 13): result identity, no silent overwrite,
/// checked and bounded numbers, validated models, `check` failing closed, exit codes.
mod robustness;
/// Closed-form dynamics for the control tests (also used by `benches/control.rs`).
mod systems;
