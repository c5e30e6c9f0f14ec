//! `hst run`: one scenario, its files and its summary table.

use super::out;
use crate::cli::RunArgs;
use anyhow::Context;
use hst_sim::metrics::metrics;
use hst_sim::scenario::ScenarioSource;
use std::path::PathBuf;

/// Runs the scenario, writes its outputs, prints the summary.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let (name, src) = ScenarioSource::from_arg(&args.scenario)?;
    let sc = src.build(&args.overrides.set)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&name));
    let started = std::time::Instant::now();
    let (rows, stats) = hst_sim::runner::run(&sc).with_context(|| format!("scenario {name}"))?;
    let elapsed = started.elapsed();
    let m = metrics(&rows, sc.metrics.from_s);
    let files = hst_report::output::write_run(&dir, &name, &sc, &rows, &m)?;
    out!("{}", hst_report::output::summary_table(&name, &m));
    out!(
        "simulated {} s in {} samples ({} plant evaluations) in {:.1} ms; wrote {} files to {}\n",
        sc.duration_s,
        stats.samples,
        stats.rate_evaluations,
        elapsed.as_secs_f64() * 1e3,
        files.len(),
        dir.display()
    );
    Ok(())
}
