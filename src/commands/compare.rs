//! `hst compare`: [`hst_campaign::compare`] runs, [`hst_report::comparison`] writes.

use super::out;
use crate::cli::CompareArgs;
use hst_campaign::compare::{default_scenarios, Comparison};
use hst_scenario::{ControllerKind, ScenarioSource};

/// Compares, writes the folder, prints the table.
pub fn compare(args: &CompareArgs) -> anyhow::Result<()> {
    let names: Vec<String> = if args.scenarios.is_empty() {
        default_scenarios().into_iter().map(String::from).collect()
    } else {
        args.scenarios.clone()
    };
    let kinds: Vec<ControllerKind> = if args.controllers.is_empty() {
        ControllerKind::CLOSED_LOOP.to_vec()
    } else {
        args.controllers
            .iter()
            .map(|c| ControllerKind::parse(c))
            .collect::<Result<_, _>>()?
    };
    let scenarios = names
        .iter()
        .map(|n| ScenarioSource::from_arg(n))
        .collect::<Result<Vec<_>, _>>()?;
    let comparison = Comparison::new(&scenarios, &kinds, &args.overrides.set)?;
    let runs = hst_report::comparison::write_comparison(&args.out, &comparison)?;
    let records: Vec<_> = runs.iter().map(hst_report::comparison::record).collect();
    out!("{}", hst_report::output::comparison_table(&records));
    out!(
        "wrote comparison.csv, comparison.json, overlay figures and report.html to {}\n",
        args.out.display()
    );
    Ok(())
}
