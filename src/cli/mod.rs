//! Command-line definition (clap derive) and dispatch. Each area's subcommands live in their own
//! file: `model_cmd.rs` (model info, babble), `fit_cmd.rs` (fit, predict), `exp_cmd.rs` (list, run,
//! sweep, merge, check, plot).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod exp_cmd;
mod fit_cmd;
mod model_cmd;

/// Self-learning sensorimotor framework on a simulated MuJoCo arm: learn, adapt, plan, benchmark.
#[derive(Debug, Parser)]
#[command(name = "sensorimotor", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Inspect an MJCF model.
    Model {
        #[command(subcommand)]
        command: model_cmd::ModelCommand,
    },
    /// Motor babbling: random actions within bounds, recorded as (S, A, dS) samples in CSV.
    Babble(model_cmd::BabbleArgs),
    /// Fit the GP forward model to logged data (CSV).
    Fit(fit_cmd::FitArgs),
    /// Predict with a fitted forward model (JSON) on a CSV of inputs.
    Predict(fit_cmd::PredictArgs),
    /// List the named experiments and their claims.
    List(exp_cmd::ListArgs),
    /// Run an experiment (by name, `all`, or a spec file) and check its claims.
    Run(exp_cmd::RunArgs),
    /// Run an experiment over a grid of parameters and seeds.
    Sweep(exp_cmd::SweepArgs),
    /// Join the summary CSVs of sweep shards.
    Merge(exp_cmd::MergeArgs),
    /// Run the default experiments and compare their metrics with a committed baseline.
    Check(exp_cmd::CheckArgs),
    /// Draw the paper's figures from a run directory.
    Plot(exp_cmd::PlotArgs),
}

/// Parses the command line, runs the command and maps the outcome to an exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // --help and --version are not errors.
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let msg = e.to_string();
            let first = msg.lines().next().unwrap_or("invalid arguments");
            eprintln!("{first}");
            eprintln!("For more information, try '--help'.");
            return ExitCode::from(2);
        }
    };
    // A closed pipe (`sensorimotor fit ... | head`) is not an error (ripgrep's convention): the
    // panic that `println!` raises on EPIPE is silenced here and ends the program with 0.
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(info.payload()) {
            previous(info);
        }
    }));
    match std::panic::catch_unwind(move || dispatch(cli.command)) {
        Ok(code) => code,
        Err(payload) if is_broken_pipe(&*payload) => ExitCode::SUCCESS,
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// Whether a panic payload is the standard library's "failed printing to stdout: Broken pipe".
fn is_broken_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    msg.contains("Broken pipe")
}

fn dispatch(command: Command) -> ExitCode {
    let result = match command {
        Command::Model { command } => model_cmd::run_model(command),
        Command::Babble(a) => model_cmd::run_babble(a),
        Command::Fit(a) => fit_cmd::run_fit(a),
        Command::Predict(a) => fit_cmd::run_predict(a),
        Command::List(a) => exp_cmd::run_list(a),
        Command::Run(a) => exp_cmd::run_run(a),
        Command::Sweep(a) => exp_cmd::run_sweep(a),
        Command::Merge(a) => exp_cmd::run_merge(a),
        Command::Check(a) => exp_cmd::run_check(a),
        Command::Plot(a) => exp_cmd::run_plot(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
