//! Command-line definition (clap derive) and dispatch. Each area's subcommands live in their own
//! file: `model_cmd.rs` (model info, babble), `fit_cmd.rs` (fit, predict), `exp_cmd.rs` (list, run,
//! sweep, merge, check, plot, compare). The binary is where the studies meet the harness: `exp_cmd.rs`
//! fills the [`sensorimotor::experiment::Registry`] with [`sensorimotor::studies`].
//!
//! Output to stdout goes through this module's `println!`, which returns the write error instead
//! of panicking: a closed pipe (`sensorimotor fit ... | head`) is then an `io::Error` of kind
//! `BrokenPipe` in the error's chain, and ends the program with 0 (ripgrep's convention).

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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
mod shipped;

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
    let parsed = Cli::command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m).map(|c| (c, Given::of(&m))));
    let (cli, given) = match parsed {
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
            // One line: what is wrong, what it names, and where the flags are described.
            eprintln!("{}", printable(&clap_error_line(&e.to_string())));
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
    match std::panic::catch_unwind(|| dispatch(cli.command, &given)) {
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

/// clap's error as one line: its first line, the arguments it lists below it (the missing
/// `<TARGET>`, say), its tip, and the command's `--help` (from its usage line):
/// `error: the following required arguments were not provided: <TARGET> (see sensorimotor run --help)`.
fn clap_error_line(msg: &str) -> String {
    let mut lines = msg.lines();
    let mut line = lines
        .next()
        .unwrap_or("error: invalid arguments")
        .trim_end()
        .to_string();
    let mut listed = Vec::new();
    let mut tips = Vec::new();
    let mut command = String::from("sensorimotor");
    let mut in_first_paragraph = true;
    for l in lines {
        let t = l.trim();
        if t.is_empty() {
            in_first_paragraph = false;
        } else if let Some(tip) = t.strip_prefix("tip:") {
            tips.push(tip.trim().to_string());
        } else if let Some(usage) = t.strip_prefix("Usage:") {
            // `Usage: sensorimotor run [OPTIONS] <TARGET>`: the words before the first argument.
            let words: Vec<&str> = usage
                .split_whitespace()
                .take_while(|w| !w.starts_with(['<', '[', '-']))
                .collect();
            if !words.is_empty() {
                command = words.join(" ");
            }
        } else if in_first_paragraph {
            listed.push(t.to_string());
        }
    }
    if !listed.is_empty() {
        line = format!("{line} {}", listed.join(", "));
    }
    for tip in tips {
        line = format!("{line}; {tip}");
    }
    format!("{line} (see {command} --help)")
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

/// The flags given on the command line (not taken from their defaults), by clap's id
/// (`relevance_threshold`): a flag that has no effect where it is given is an error, which a
/// default value is not.
#[derive(Debug, Default)]
pub(crate) struct Given(Vec<String>);

impl Given {
    fn of(m: &clap::ArgMatches) -> Self {
        let Some((_, sub)) = m.subcommand() else {
            return Given::default();
        };
        Given(
            sub.ids()
                .filter(|id| {
                    sub.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine)
                })
                .map(|id| id.as_str().to_string())
                .collect(),
        )
    }

    /// Whether the flag with clap id `id` was given.
    pub(crate) fn has(&self, id: &str) -> bool {
        self.0.iter().any(|g| g == id)
    }

    /// The first of `flags` (`(clap id, flag as typed)`) that was given: an error saying it has
    /// no effect `context` (`on a run directory: ...`), so the user drops it.
    pub(crate) fn refuse(&self, flags: &[(&str, &str)], context: &str) -> anyhow::Result<()> {
        match flags.iter().find(|(id, _)| self.has(id)) {
            Some((_, flag)) => anyhow::bail!("{flag} has no effect {context}: drop it"),
            None => Ok(()),
        }
    }
}

fn dispatch(command: Command, given: &Given) -> ExitCode {
    let result = match command {
        Command::Model { command } => model_cmd::run_model(command),
        Command::Babble(a) => model_cmd::run_babble(a),
        Command::Fit(a) => fit_cmd::run_fit(a, given),
        Command::Predict(a) => fit_cmd::run_predict(a),
        Command::List(a) => exp_cmd::run_list(a),
        Command::Run(a) => exp_cmd::run_run(a),
        Command::Sweep(a) => exp_cmd::run_sweep(a),
        Command::Merge(a) => exp_cmd::run_merge(a),
        Command::Check(a) => exp_cmd::run_check(a),
        Command::Plot(a) => exp_cmd::run_plot(a, given),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clap_errors_keep_the_arguments_they_list() {
        let missing = "error: the following required arguments were not provided:\n  <TARGET>\n\nUsage: sensorimotor run <TARGET>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            clap_error_line(missing),
            "error: the following required arguments were not provided: <TARGET> (see sensorimotor run --help)"
        );
        let unknown = "error: unexpected argument '--sed' found\n\n  tip: a similar argument exists: '--seed'\n\nUsage: sensorimotor run --seed <SEED> <TARGET>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            clap_error_line(unknown),
            "error: unexpected argument '--sed' found; a similar argument exists: '--seed' (see sensorimotor run --help)"
        );
    }
}
