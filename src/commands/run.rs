//! `hst run`: one scenario, its folder and its summary table.

use super::out;
use crate::cli::RunArgs;
use hst_scenario::ScenarioSource;
use std::path::PathBuf;

/// Runs the scenario into its folder, prints the summary.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let (name, src) = ScenarioSource::from_arg(&args.scenario)?;
    let sc = src.build(&args.overrides.set)?;
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&name));
    let started = std::time::Instant::now();
    let run = hst_report::output::write_run(&dir, &name, &sc)?;
    let elapsed = started.elapsed();
    out!(
        "{}",
        hst_report::output::summary_table(&name, &run.metrics, sc.operator.is_some())
    );
    out!(
        "simulated {} s in {} samples ({} plant evaluations); wrote {} files to {} in {:.1} ms\n",
        sc.duration_s,
        run.stats.samples,
        run.stats.rate_evaluations,
        run.files.len(),
        dir.display(),
        elapsed.as_secs_f64() * 1e3,
    );
    Ok(())
}
