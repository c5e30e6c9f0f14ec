//! `hst`: simulation and robust control of hydrostatic drive trains.
//!
//! The binary is thin: it parses the command line, resolves the scenario and
//! hands over to the library crates. Exit status: 0 success, 1 a run that
//! failed (diverged, could not write), 2 bad input (file, key, value).

use anyhow::Context;
use clap::{Parser, Subcommand};
use hst_sim::metrics::metrics;
use hst_sim::runner::run;
use hst_sim::scenario::{Scenario, BUILTIN};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hst",
    version,
    about = "Simulation and robust control of hydrostatic drive trains"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario (a built-in name or a TOML file) and write its outputs.
    Run {
        /// Built-in scenario name or path to a TOML file.
        #[arg(default_value = "paper")]
        scenario: String,
        /// Override a key: --set controller.sample_time_s=0.002 (value parsed as TOML).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory (default: out/<name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// List the built-in scenarios.
    List,
    /// Print a scenario as complete TOML with every key, ready to copy and edit.
    Show {
        /// Built-in scenario name or path to a TOML file.
        scenario: String,
        /// Override a key, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// An error caused by the user's input: exit status 2.
#[derive(Debug)]
struct InputError(anyhow::Error);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:#}", self.0)
    }
}

impl std::error::Error for InputError {}

fn input<E: Into<anyhow::Error>>(e: E) -> anyhow::Error {
    anyhow::Error::new(InputError(e.into()))
}

/// Resolves a scenario argument: a built-in name, else a file path.
fn load(arg: &str, set: &[String]) -> anyhow::Result<(String, Scenario)> {
    if let Some(result) = Scenario::builtin(arg, set) {
        return Ok((arg.to_string(), result.map_err(input)?));
    }
    let path = PathBuf::from(arg);
    if !path.exists() {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        return Err(input(anyhow::anyhow!(
            "`{arg}` is neither a built-in scenario ({}) nor a file",
            names.join(", ")
        )));
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))
        .map_err(input)?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scenario".into());
    let scenario = Scenario::from_toml(&text, &path.display().to_string(), set).map_err(input)?;
    Ok((name, scenario))
}

fn run_cli() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run { scenario, set, out } => {
            let (name, sc) = load(&scenario, &set)?;
            let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&name));
            let started = std::time::Instant::now();
            let (rows, stats) = run(&sc).with_context(|| format!("scenario {name}"))?;
            let elapsed = started.elapsed();
            let m = metrics(&rows, sc.metrics.from_s);
            let files = hst_report::output::write_run(&dir, &sc, &rows, &m)?;
            print!("{}", hst_report::output::summary_table(&name, &m));
            println!(
                "simulated {} s in {} samples ({} plant evaluations) in {:.1} ms; wrote {} files to {}",
                sc.duration_s,
                stats.samples,
                stats.rate_evaluations,
                elapsed.as_secs_f64() * 1e3,
                files.len(),
                dir.display()
            );
        }
        Command::List => {
            for (name, text) in BUILTIN {
                let sc = Scenario::from_toml(text, name, &[])?;
                println!("{name:<12} {}", sc.description);
            }
        }
        Command::Show { scenario, set } => {
            let (_, sc) = load(&scenario, &set)?;
            print!("{}", sc.to_toml());
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    match run_cli() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.chain().any(|c| c.is::<InputError>()) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
