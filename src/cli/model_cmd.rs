//! `sensorimotor model info` and `sensorimotor babble`. (Skeleton: owned by the foundation work.)

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Subcommand};

#[derive(Debug, Subcommand)]
pub enum ModelCommand {
    /// Print the controlled joints (name, range, action bounds), the timestep and the control period.
    Info {
        /// Path to the MJCF file.
        mjcf: PathBuf,
    },
}

#[derive(Debug, Args)]
pub struct BabbleArgs {
    /// Path to the MJCF file.
    #[arg(long)]
    pub model: PathBuf,
    /// Number of (S, A, dS) samples.
    #[arg(long)]
    pub samples: usize,
    /// Seed of the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run_model(_c: ModelCommand) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`model info` is not built yet")
}

pub fn run_babble(_a: BabbleArgs) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`babble` is not built yet")
}
