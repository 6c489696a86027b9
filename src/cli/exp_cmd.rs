//! `list`, `run`, `sweep`, `merge`, `check`, `plot`, `compare`: thin glue from clap to
//! [`sensorimotor::experiment`]; the studies come from [`registry`].
//! Exit codes: 0 pass, 1 a claim failed / a regression / a failed sweep cell, 2 error.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;

use sensorimotor::experiment::check::{self, CheckOptions};
use sensorimotor::experiment::compare::{self, arms, CompareOptions};
use sensorimotor::experiment::plot::{self, PlotOptions, SweepPlotOptions};
use sensorimotor::experiment::profile::Profile;
use sensorimotor::experiment::progress::ProgressMode;
use sensorimotor::experiment::runner::{self, RunOptions};
use sensorimotor::experiment::sweep::{self, SweepOptions};
use sensorimotor::experiment::Registry;
use sensorimotor::util::stats::Bootstrap;

#[derive(Debug, Args)]
pub struct ListArgs {
    /// Directory of experiment specs (default: `experiments/` in the working directory, else the
    /// experiments shipped in the binary).
    #[arg(long, value_name = "DIR")]
    pub experiments: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Experiment name, `all`, or a path to a spec file (`.toml`).
    pub target: String,
    /// Seed (overrides the spec's seeds: one run with this seed).
    #[arg(long, value_parser = super::args::seed, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Override a `[params]` key: `--set agent.select.starts=5` (repeatable; last one wins). Keys are
    /// relative to `[params]` (a leading `params.` is accepted); values are TOML literals.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Defaults to start from: `ours` (the crate's) or `paper` (every setting where ours differs
    /// from the paper's method set back to the paper's: README, "Where we differ"). Applied after
    /// the spec's [params], before --set.
    #[arg(long, default_value = "ours", value_parser = super::args::profile)]
    pub profile: Profile,
    /// Run the study on another MJCF arm (random targets inside its joint ranges; a joint subset,
    /// `arm.env.joints`, applies when it names that arm's motor-driven joints).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output directory (the run goes to DIR/<experiment>/<run-id>/).
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Directory of experiment specs (default: `experiments/` in the working directory, else the
    /// experiments shipped in the binary).
    #[arg(long, value_name = "DIR")]
    pub experiments: Option<PathBuf>,
    /// Seeds run in parallel on this many threads (default: all cores).
    #[arg(long, value_parser = super::args::jobs, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// Print the resolved spec(s) (defaults < file < --set) and exit without running.
    #[arg(long)]
    pub print_spec: bool,
    /// Run the control studies' true-model baselines (the simulator as the model: about a second
    /// per 5-joint decision). Default: true for one experiment, false for `all`.
    #[arg(long, value_name = "BOOL")]
    pub true_model: Option<bool>,
    /// No progress on stderr (by default: a bar on a terminal, elsewhere a line per finished
    /// seed with the time elapsed and left). Errors and the results are printed all the same.
    #[arg(long, short)]
    pub quiet: bool,
    /// Name this run, e.g. `--label tuned-starts`: its directory becomes
    /// `<time>-<NAME>-<seeds>-<hash>` and provenance.toml records it (ASCII letters, digits, _ . -).
    #[arg(long, value_name = "NAME")]
    pub label: Option<String>,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Experiment name or spec path.
    pub target: String,
    /// Grid axis: `--set agent.babble_samples=40,80` (repeatable; keys relative to `[params]`).
    #[arg(long = "set", value_name = "KEY=V1,V2,...")]
    pub set: Vec<String>,
    /// Defaults to start from: `ours` (the crate's) or `paper` (every setting where ours differs
    /// from the paper's method set back to the paper's: README, "Where we differ"). Applied after
    /// the spec's [params], before --set.
    #[arg(long, default_value = "ours", value_parser = super::args::profile)]
    pub profile: Profile,
    /// Seeds, as a half-open range `0..8`, `0..=7`, or a list `1,2,5`.
    #[arg(long, default_value = "0..5", allow_hyphen_values = true)]
    pub seeds: String,
    /// Parallel jobs (default: all cores).
    #[arg(long, value_parser = super::args::jobs, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// Output directory (default: sweeps/<experiment>). Rerunning into the same directory skips
    /// finished cells.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Take the K-th of N deterministic shares of the grid (`--shard 2/8`, K from 1).
    #[arg(long, allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Rerun cells recorded as failed (by default every recorded cell is skipped).
    #[arg(long)]
    pub retry_failed: bool,
    /// Run the study on another MJCF arm (a joint subset, `arm.env.joints`, applies when it names
    /// that arm's motor-driven joints).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Directory of experiment specs (default: `experiments/` in the working directory, else the
    /// experiments shipped in the binary).
    #[arg(long, value_name = "DIR")]
    pub experiments: Option<PathBuf>,
    /// No progress on stderr (by default: a bar on a terminal, elsewhere a line per finished
    /// (cell, seed) with the time elapsed and left). Errors and the results are printed all the same.
    #[arg(long, short)]
    pub quiet: bool,
    /// Name this sweep, e.g. `--label tuned-starts`: sweep.toml records it, and the default
    /// directory becomes `sweeps/<experiment>-<NAME>` (ASCII letters, digits, _ . -).
    #[arg(long, value_name = "NAME")]
    pub label: Option<String>,
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Shard output directories (or their summary CSVs).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Output directory for the merged summary.
    #[arg(long)]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct CheckArgs {
    /// Baseline directory.
    #[arg(long, default_value = "results/baseline")]
    pub baseline: PathBuf,
    /// Write (refresh) the baseline from this run instead of comparing. UPDATE_BASELINES=1 does
    /// the same.
    #[arg(long)]
    pub update: bool,
    /// Only these experiments (repeatable; default: every spec in --experiments).
    #[arg(long)]
    pub only: Vec<String>,
    /// Print every compared value, not only what moved.
    #[arg(long, short)]
    pub verbose: bool,
    /// Try a change against the baseline without editing a spec: as `run --set` (repeatable;
    /// applied to every checked experiment; not with --update).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Defaults to start from: `ours` (the crate's) or `paper` (every setting where ours differs
    /// from the paper's method set back to the paper's: README, "Where we differ"). Applied after
    /// the spec's [params], before --set; with --update it writes that profile's baseline (the
    /// paper's is committed in results/paper-profile).
    #[arg(long, default_value = "ours", value_parser = super::args::profile)]
    pub profile: Profile,
    /// Also write the outcome as JSON (every compared value, its direction and status).
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Also write the outcome as JUnit XML (a test case per claim and per regressed value).
    #[arg(long, value_name = "FILE.xml")]
    pub junit: Option<PathBuf>,
    /// Where the check's run directories go.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Directory of experiment specs (default: `experiments/` in the working directory, else the
    /// experiments shipped in the binary).
    #[arg(long, value_name = "DIR")]
    pub experiments: Option<PathBuf>,
    /// Seeds run in parallel on this many threads (default: all cores).
    #[arg(long, value_parser = super::args::jobs, allow_hyphen_values = true)]
    pub jobs: Option<usize>,
    /// No progress on stderr (by default: a bar on a terminal, elsewhere a line per finished
    /// seed with the time elapsed and left). Errors and the results are printed all the same.
    #[arg(long, short)]
    pub quiet: bool,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A run directory written by `sensorimotor run` (or one of its seed-<n>/ directories), or a
    /// sweep directory written by `sweep` or `merge` (its claims and metrics against its axes).
    pub run_dir: PathBuf,
    /// Which seed to draw (default: the lowest in the run; run directories only).
    #[arg(long, value_parser = super::args::seed, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Output directory for the figures (default: <seed dir>/figures, or <sweep dir>/figures).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Joint shown in Fig. 8 (default: the first in tree.csv; run directories only).
    #[arg(long)]
    pub joint: Option<String>,
    /// Sweep directories: a metric (or glob pattern, e.g. 'settled_fraction.*') to draw besides
    /// every claim (repeatable).
    #[arg(long = "metric", value_name = "NAME")]
    pub metric: Vec<String>,
    #[command(flatten)]
    pub bootstrap: BootstrapArgs,
}

/// The bootstrap of the intervals (`compare`, `plot` of a sweep).
#[derive(Debug, Args)]
pub struct BootstrapArgs {
    /// Bootstrap resamples per 95% interval (1000 to 1000000).
    #[arg(long, default_value_t = Bootstrap::default().resamples, value_parser = super::args::resamples, allow_hyphen_values = true)]
    pub resamples: usize,
    /// Seed of the bootstrap resampling.
    #[arg(long, default_value_t = Bootstrap::default().seed, value_parser = super::args::seed, allow_hyphen_values = true)]
    pub bootstrap_seed: u64,
}

impl BootstrapArgs {
    fn bootstrap(&self) -> Bootstrap {
        Bootstrap {
            resamples: self.resamples,
            seed: self.bootstrap_seed,
        }
    }
}

#[derive(Debug, Args)]
pub struct CompareArgs {
    /// Arms: run directories, sweep directories (every cell an arm, labelled by its axis values),
    /// or SWEEP_DIR@cell (one cell, e.g. 'sweeps/learning@agent.babble_samples=40').
    #[arg(required = true, value_name = "ARM")]
    pub arms: Vec<String>,
    /// A metric (or glob pattern, e.g. 'settled_fraction.*') to compare besides every claim
    /// (repeatable).
    #[arg(long = "metric", value_name = "NAME")]
    pub metric: Vec<String>,
    /// The reference arm, by label (default: the first arm).
    #[arg(long, value_name = "LABEL")]
    pub against: Option<String>,
    /// Write comparison.csv, comparison.md, comparison.json and one figure per claim and metric
    /// into this directory (new, empty, or an earlier comparison's).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Compare arms of different experiments.
    #[arg(long)]
    pub allow_mixed: bool,
    #[command(flatten)]
    pub bootstrap: BootstrapArgs,
}

/// The studies the program runs: the paper's ([`sensorimotor::studies`]).
fn registry() -> Registry {
    sensorimotor::studies::register(Registry::new())
}

fn code(o: runner::Outcome) -> ExitCode {
    ExitCode::from(o.exit_code())
}

/// `--quiet` as the harness's progress mode.
fn progress(quiet: bool) -> ProgressMode {
    if quiet {
        ProgressMode::Quiet
    } else {
        ProgressMode::Auto
    }
}

fn cwd() -> PathBuf {
    std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."))
}

/// The overrides of a run: the profile's entry first, so that every `--set` wins over it. A key
/// given twice keeps its last value (ripgrep's rule, so a script can append to a command), and
/// the note on stderr says which value was dropped.
fn with_profile(profile: Profile, set: Vec<String>) -> Vec<String> {
    for (i, arg) in set.iter().enumerate() {
        let Ok((key, _)) = sensorimotor::experiment::overrides::parse_override(arg) else {
            continue;
        };
        let later = set[i + 1..].iter().find(|b| {
            sensorimotor::experiment::overrides::parse_override(b).is_ok_and(|(k, _)| k == key)
        });
        if let Some(later) = later {
            eprintln!("note: `--set {arg}` is dropped: `--set {later}` sets `{key}` again and the last one wins");
        }
    }
    let mut all = profile.overrides();
    all.extend(set);
    all
}

pub fn run_list(a: ListArgs) -> anyhow::Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    runner::list(&super::shipped::experiments_dir(a.experiments)?, &mut out)?;
    Ok(ExitCode::SUCCESS)
}

pub fn run_run(a: RunArgs) -> anyhow::Result<ExitCode> {
    let registry = registry();
    let model = absolute_model(a.model)?;
    let opts = RunOptions {
        experiments_dir: super::shipped::experiments_dir_for(&a.target, a.experiments)?,
        out: a.out,
        seed: a.seed,
        overrides: with_profile(a.profile, a.set),
        model,
        base_dir: cwd(),
        jobs: a.jobs,
        true_model: a.true_model,
        inputs: Default::default(),
        progress: progress(a.quiet),
        label: a.label,
    };
    let mut out = std::io::stdout().lock();
    if a.print_spec {
        runner::print_resolved(&a.target, &registry, &opts, &mut out)?;
        return Ok(ExitCode::SUCCESS);
    }
    let o = runner::run_target(&a.target, &registry, &opts, &mut out)
        .with_context(|| format!("run {}", a.target))?;
    Ok(code(o))
}

pub fn run_sweep(a: SweepArgs) -> anyhow::Result<ExitCode> {
    let registry = registry();
    let model = absolute_model(a.model)?;
    let opts = SweepOptions {
        axes: a.set,
        seeds: sweep::parse_seeds(&a.seeds)?,
        jobs: a.jobs,
        out: a.out,
        shard: a.shard.as_deref().map(sweep::parse_shard).transpose()?,
        retry_failed: a.retry_failed,
        progress: progress(a.quiet),
        label: a.label,
        model,
        base_dir: cwd(),
        profile: a.profile,
    };
    let mut out = std::io::stdout().lock();
    let experiments = super::shipped::experiments_dir_for(&a.target, a.experiments)?;
    let o = sweep::sweep_command(&a.target, &experiments, &registry, &opts, &mut out)
        .with_context(|| format!("sweep {}", a.target))?;
    Ok(code(o))
}

pub fn run_merge(a: MergeArgs) -> anyhow::Result<ExitCode> {
    let mut out = std::io::stdout().lock();
    Ok(code(sweep::merge_command(&a.inputs, &a.out, &mut out)?))
}

pub fn run_check(a: CheckArgs) -> anyhow::Result<ExitCode> {
    let registry = registry();
    let update = a.update
        || std::env::var("UPDATE_BASELINES")
            .map(|v| v == "1")
            .unwrap_or(false);
    let opts = CheckOptions {
        baseline: a.baseline,
        update,
        only: a.only,
        verbose: a.verbose,
        run: RunOptions {
            experiments_dir: super::shipped::experiments_dir(a.experiments)?,
            out: a.out,
            jobs: a.jobs,
            base_dir: cwd(),
            overrides: with_profile(a.profile, a.set),
            progress: progress(a.quiet),
            ..RunOptions::default()
        },
        report: a.report,
        junit: a.junit,
    };
    let mut out = std::io::stdout().lock();
    Ok(code(check::check(&registry, &opts, &mut out)?))
}

pub fn run_plot(a: PlotArgs, given: &super::Given) -> anyhow::Result<ExitCode> {
    if arms::is_sweep_dir(&a.run_dir) {
        return run_plot_sweep(a);
    }
    given.refuse(
        &[
            ("resamples", "--resamples"),
            ("bootstrap_seed", "--bootstrap-seed"),
        ],
        &format!(
            "on the run directory {}: a run's figures draw no bootstrap intervals (only a sweep directory's do)",
            a.run_dir.display()
        ),
    )?;
    if !a.metric.is_empty() {
        anyhow::bail!(
            "plot --metric: {} is not a sweep directory; --metric draws a sweep's metrics (a run directory's figures are Figs. 3-8)",
            a.run_dir.display()
        );
    }
    let opts = PlotOptions {
        seed: a.seed,
        out: a.out,
        joint: a.joint,
    };
    let r = plot::plot(&a.run_dir, &opts)?;
    print_plot_report(&r)?;
    if r.drawn.is_empty() {
        anyhow::bail!(
            "no figure drawn from {}: none of the CSVs in docs/FORMATS.md is there",
            r.data_dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn print_plot_report(r: &plot::PlotReport) -> anyhow::Result<()> {
    println!("figures from {}:", r.data_dir.display());
    for f in &r.files {
        println!("  wrote {}", f.display());
    }
    for (fig, why) in &r.skipped {
        println!("  skipped {fig}: {why}");
    }
    Ok(())
}

fn run_plot_sweep(a: PlotArgs) -> anyhow::Result<ExitCode> {
    if a.seed.is_some() || a.joint.is_some() {
        anyhow::bail!(
            "plot {}: --seed and --joint choose a run's figures; a sweep directory's figures cover every cell and seed (drop them)",
            a.run_dir.display()
        );
    }
    let opts = SweepPlotOptions {
        metrics: a.metric,
        out: a.out,
        bootstrap: a.bootstrap.bootstrap(),
    };
    let r = plot::plot_sweep(&a.run_dir, &opts)?;
    print_plot_report(&r)?;
    if r.drawn.is_empty() {
        anyhow::bail!(
            "no figure drawn from {}: no cell measured any of its claims or the --metric metrics",
            r.data_dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn run_compare(a: CompareArgs) -> anyhow::Result<ExitCode> {
    let opts = CompareOptions {
        metrics: a.metric,
        against: a.against,
        out: a.out,
        allow_mixed: a.allow_mixed,
        bootstrap: a.bootstrap.bootstrap(),
    };
    let mut out = std::io::stdout().lock();
    Ok(code(compare::compare_command(&a.arms, &opts, &mut out)?))
}

/// `--model other.xml` as an absolute path (runs resolve it from other directories), or an error
/// naming the flag when the file is missing.
fn absolute_model(model: Option<PathBuf>) -> anyhow::Result<Option<PathBuf>> {
    model
        .map(|m| std::fs::canonicalize(&m).with_context(|| format!("--model {}", m.display())))
        .transpose()
}
