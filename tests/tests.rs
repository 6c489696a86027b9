//! One integration-test binary (every test binary links MuJoCo). One module per area.

/// Shared helpers: paths to fixtures and the built binary.
mod common;
/// The MuJoCo wrapper, the PR2 model and the arm environment.
mod env;
/// The `model info` / `babble` / `fit` / `predict` commands.
mod cli;
/// Gaussian process, optimisers and the forward model.
mod gp;
/// Action selection, planning and the closed loop.
mod control;
/// The experiment harness: specs, runs, sweeps, checks, plots.
mod experiment;
