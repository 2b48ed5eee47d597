//! `space-elevator`: the command line. Parse, call, map errors to an exit code
//! (0 ok, 1 run failed, 2 bad input or usage) and print them once on stderr.
mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            eprintln!("error: {}", cli::describe(&failure.error));
            ExitCode::from(failure.exit_code())
        }
    }
}
