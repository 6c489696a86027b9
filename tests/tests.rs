//! One integration-test binary (every test binary links MuJoCo). One module per area.

/// The closed loop of Algorithm 1 on the PR2 model.
mod agent;
/// Runs from any folder: shipped experiments and model, paths against the spec or the command line.
mod anywhere;
/// Motor babbling on arms it was not tuned for (per-joint redraws, the sensed amplitude).
mod babble;
/// The control studies' baselines: the simulator as a model, the PR2's stock PID.
mod baselines;
/// Every number checked where it is read (finite, in range, bounded).
mod bounds;
/// `check` against a baseline, failing closed.
mod checks;
/// The `model info` / `babble` / `fit` / `predict` commands.
mod cli;
/// The harness's commands through the binary (`list`, `run`, `--print-spec`).
mod commands;
/// Shared helpers: fixtures, the built binary, one-line errors, the fake study set up.
mod common;
/// `compare` (intervals over seeds, paired differences, tests) and `plot SWEEP_DIR`.
mod compare;
/// Action selection, planning and the closed loop.
mod control;
/// No data lost: outputs never inside the inputs or the baseline they replace.
mod data_loss;
/// The documentation: every command of README.md and docs/ runs, every link stays inside the
/// repository, the README's claims table agrees with the baseline.
mod docs;
/// The MuJoCo wrapper, the PR2 model and the arm environment.
mod env;
/// Exit codes and one-line errors.
mod exit_codes;
/// A study defined outside the crate (the harness's tests run it).
mod fake_study;
/// `fit` and `predict` on files: validated models, inputs never written over, sample budget.
mod fit_files;
/// The fit's knobs on `sensorimotor fit` and the model JSON's two likelihoods (issue 10).
mod fit_flags;
/// Gaussian process, optimisers and the forward model.
mod gp;
/// A result's identity: never reused on another model, input, experiment or layout.
mod identity;
/// No comment in `src/` or `tests/` reports a measurement or a date (they go to docs/results/).
mod lab_notes;
/// The crate's layers (a written table) and no circles between files.
mod layers;
/// A result that means nothing is refused, not reported.
mod meaningful;
/// Messages that name the flag or key, the value and the fix.
mod messages;
/// Moved `[params]` keys: the old spelling is an error naming the new key.
mod moved_keys;
/// No silent overwrite of inputs, sweeps, merges, the baseline.
mod overwrite;
/// Plan following keeps the plan's no-overshoot constraint.
mod plan_following;
/// `plot`: every figure as SVG and PNG.
mod plots;
/// `merge` never reports a grid complete that it cannot know.
mod probe35_merge;
/// Running the binary as a hostile user would (the tests by class).
mod probe_util;
/// `--profile paper`: the paper's method beside ours.
mod profile;
/// Progress on stderr off a terminal (`run`, `sweep`, `check`) and `--quiet`.
mod progress;
/// The references made cheap without changing them: the true model's memory, the secant
/// search's exact costs, a typed reason for a reference that cannot run.
mod references;
/// The `relevance` study's measures (C5a from the written weights, C5d's equal-work fixture).
mod relevance;
/// Runs of the fake study: run directories, claims, exit codes, atomicity.
mod runs;
/// No silently ignored or overwritten setting: every key of every spec changes the run or is
/// rejected naming what governs it.
mod silent_keys;
/// The keys of every study's resolved spec, walked by the bounds and silent-key tests.
mod spec_keys;
/// The harness's specs: defaults < file < `--set`, errors that name the key.
mod specs;
/// Sweeps: grid, summaries, failing cells, resume, shards, merge.
mod sweeps;
/// Closed-form dynamics for the control tests (also used by `benches/control.rs`).
mod systems;
/// Every number that work scales with has a documented bound (docs/FORMATS.md, Bounds), and a
/// value just above it is exit 2 naming the key.
mod work_bounds;
