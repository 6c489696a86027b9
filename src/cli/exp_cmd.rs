//! `list`, `run`, `sweep`, `merge`, `check`, `plot`. (Skeleton: owned by the harness work.)

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

#[derive(Debug, Args)]
pub struct ListArgs {}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Experiment name, `all`, or a path to a spec file (`.toml`).
    pub target: String,
    /// Seed (overrides the spec's seeds: one run with this seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a spec key: `--set control.starts=5` (repeatable; last one wins).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Run the study on another MJCF arm (random targets inside its joint ranges).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
}

#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Experiment name or spec path.
    pub target: String,
    /// Grid axis: `--set key=v1,v2` (repeatable).
    #[arg(long = "set", value_name = "KEY=V1,V2,...")]
    pub set: Vec<String>,
    /// Seeds, as a half-open range `0..8` or a list `1,2,5`.
    #[arg(long, default_value = "0..5")]
    pub seeds: String,
    /// Parallel jobs (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "sweeps")]
    pub out: PathBuf,
    /// Take the K-th of N deterministic shares of the grid (`--shard 2/8`, K from 1).
    #[arg(long)]
    pub shard: Option<String>,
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
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// A run directory written by `sensorimotor run`.
    pub run_dir: PathBuf,
}

pub fn run_list(_a: ListArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`list` is not built yet")
}
pub fn run_run(_a: RunArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`run` is not built yet")
}
pub fn run_sweep(_a: SweepArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`sweep` is not built yet")
}
pub fn run_merge(_a: MergeArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`merge` is not built yet")
}
pub fn run_check(_a: CheckArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`check` is not built yet")
}
pub fn run_plot(_a: PlotArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`plot` is not built yet")
}
