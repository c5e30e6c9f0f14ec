//! `hst`: simulation and robust control of hydrostatic drive trains.
//!
//! The binary is thin: [`cli`] parses the command line, [`commands`] hands
//! each command to the library crates and prints what they return. Exit
//! status: 0 success (also when stdout is closed early, as by `| head`),
//! 1 a run that failed (diverged, could not write), 2 bad input (file, key,
//! value), 130 an interrupted campaign.

mod cli;
mod commands;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let result = match cli.command {
        cli::Command::Run(args) => commands::run::run(&args),
        cli::Command::List => commands::list(),
        cli::Command::Show(args) => commands::show(&args),
        cli::Command::Tune(args) => commands::tune::tune(&args),
        cli::Command::Compare(args) => commands::compare::compare(&args),
        cli::Command::Sweep(args) => commands::sweep::sweep(&args),
        cli::Command::Merge(args) => commands::sweep::merge(&args),
        cli::Command::Replay(args) => commands::measured::replay(&args),
        cli::Command::Fit(args) => commands::measured::fit(&args),
        cli::Command::Fmu(args) => commands::fmu::fmu(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if commands::is_closed_stdout(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::from(commands::exit_status(&e))
        }
    }
}

/// The error and its causes, joined by `: `; a cause that the text before
/// already says (an error that prints its source) is not repeated.
fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let m = cause.to_string();
        if text.contains(&m) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&m);
    }
    text
}
