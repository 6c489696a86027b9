//! `sensorimotor fit` and `sensorimotor predict`. (Skeleton: owned by the forward-model work.)

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

#[derive(Debug, Args)]
pub struct FitArgs {
    /// CSV of logged data with a header row.
    pub data: PathBuf,
    /// Input columns, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub inputs: Vec<String>,
    /// Output columns, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub outputs: Vec<String>,
    /// Where to write the fitted model (JSON).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep every input (no relevance determination).
    #[arg(long)]
    pub no_relevance: bool,
}

#[derive(Debug, Args)]
pub struct PredictArgs {
    /// A model written by `sensorimotor fit --out`.
    pub model: PathBuf,
    /// CSV with (at least) the model's input columns.
    pub data: PathBuf,
    /// Output CSV: `<output>.mean` and `<output>.var` per row.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run_fit(_a: FitArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`fit` is not built yet")
}

pub fn run_predict(_a: PredictArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`predict` is not built yet")
}
