//! Command-line definition (clap derive) and dispatch. Each area's subcommands live in their own
//! file: `model_cmd.rs` (model info, babble), `fit_cmd.rs` (fit, predict), `exp_cmd.rs` (list, run,
//! sweep, merge, check, plot, compare). The binary is where the studies meet the harness: `exp_cmd.rs`
//! fills the [`sensorimotor::experiment::Registry`] with [`sensorimotor::studies`].
//!
//! Output to stdout goes through this module's `println!`, which returns the write error instead
//! of panicking: a closed pipe (`sensorimotor fit ... | head`) is then an `io::Error` of kind
//! `BrokenPipe` in the error's chain, and ends the program with 0 (ripgrep's convention).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` for the commands: writes a line to stdout and returns (`?`) the write error, in a
/// function that returns `anyhow::Result` (std's `println!` panics on a closed pipe).
macro_rules! println {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)?;
    }};
}

/// `print!`, likewise.
macro_rules! print {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)?;
    }};
}

mod args;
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
    /// Draw the paper's figures from a run directory, or a sweep's claims and metrics against its
    /// axes.
    Plot(exp_cmd::PlotArgs),
    /// Compare arms (run directories, sweep cells) over seeds: intervals, paired differences,
    /// signed-rank and sign tests.
    Compare(exp_cmd::CompareArgs),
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
            // One line: what is wrong, and where the flags are described.
            eprintln!("{} (see --help)", printable(first));
            return ExitCode::from(2);
        }
    };
    // No panic text reaches a user: the default hook's message is replaced by one error line.
    // Panics inside a study's seed are caught there and reported as that seed's error; one
    // anywhere else ends the command here, exit 2, as a bug to report.
    std::panic::set_hook(Box::new(|info| {
        let location = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(location);
        }
    }));
    match std::panic::catch_unwind(|| dispatch(cli.command)) {
        Ok(code) => code,
        Err(payload) => {
            let msg = sensorimotor::experiment::study::SeedFailure::from_panic(payload.as_ref());
            let location = LAST_PANIC
                .lock()
                .ok()
                .and_then(|mut l| l.take())
                .unwrap_or_default();
            eprintln!(
                "error: internal error ({msg}{location}); this is a bug in sensorimotor: please report it with the command that caused it"
            );
            ExitCode::from(2)
        }
    }
}

/// Where the last panic happened (set by the panic hook, read when one reaches `main`).
static LAST_PANIC: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// Whether an error is a write to a closed pipe (anywhere in its chain).
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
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
        Command::Compare(a) => exp_cmd::run_compare(a),
    };
    match result {
        Ok(code) => code,
        // A closed pipe is not an error (ripgrep's convention).
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            let line = sensorimotor::experiment::join_causes(e.chain().map(|c| c.to_string()));
            eprintln!("error: {}", printable(&line));
            ExitCode::from(2)
        }
    }
}

/// An error line as the terminal shows it: control characters in a path or name the user gave
/// (a tab, an escape sequence, a newline) are written escaped (`\t`, `\u{1b}`, `\n`), so the
/// message stays one readable line and cannot drive the terminal.
fn printable(line: &str) -> String {
    line.chars()
        .flat_map(|c| {
            let escaped: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            escaped
        })
        .collect()
}
