//! The `sensorimotor` command-line program: a thin layer over the library.
//! Exit codes (ripgrep's convention): 0 success / all claims pass, 1 a claim failed or a
//! regression was found, 2 an error (bad input, bad flag, MuJoCo failure).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
