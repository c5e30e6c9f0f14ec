//! The folder of a comparison (`hst compare`): `comparison.csv`,
//! `comparison.json`, one overlay figure per scenario (PNG and SVG) and a
//! self-contained `report.html`, every file written atomically.

use crate::output::OutputError;
use crate::report::RunRecord;
use hst_sim::atomic::write_atomic;
use hst_sim::compare::ComparedRun;
use hst_sim::scenario::{tuned_gains, ControllerKind};
use std::path::{Path, PathBuf};

/// The run as the reports take it.
pub fn record(run: &ComparedRun) -> RunRecord<'_> {
    RunRecord {
        scenario: &run.scenario,
        controller: run.kind.name(),
        rows: &run.rows,
        metrics: &run.metrics,
        scenario_toml: &run.scenario_toml,
        failure: run.failure.as_deref(),
    }
}

/// Writes the comparison of `runs` (the controllers `kinds`, in order) into
/// `dir` (created if missing); returns the paths written.
pub fn write_comparison(
    dir: &Path,
    runs: &[ComparedRun],
    kinds: &[ControllerKind],
) -> Result<Vec<PathBuf>, OutputError> {
    let records: Vec<RunRecord> = runs.iter().map(record).collect();
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let mut write = |file: &str, bytes: &[u8]| {
        let path = dir.join(file);
        write_atomic(&path, bytes).map_err(|source| OutputError::Io {
            path: path.clone(),
            source,
        })?;
        written.push(path);
        Ok::<_, OutputError>(())
    };
    write("comparison.csv", &crate::output::comparison_csv(&records))?;
    write(
        "comparison.json",
        crate::output::comparison_json(&records).as_bytes(),
    )?;
    let mut overlays = Vec::new();
    let mut figures = Vec::new();
    for (scenario, group) in crate::overlay::group_by_scenario(&records) {
        figures.extend(crate::overlay::write_overlay_figures(
            dir, scenario, &group,
        )?);
        overlays.push((
            scenario.to_string(),
            crate::overlay::overlay_svg(scenario, &group)?,
        ));
    }
    let gains: Vec<(String, String)> = kinds
        .iter()
        .map(|k| {
            let text = tuned_gains(k.name()).unwrap_or("# no shipped gains: the defaults\n");
            (k.name().to_string(), text.to_string())
        })
        .collect();
    let html = crate::html::comparison_report_html("hst compare", &records, &overlays, &gains);
    write("report.html", html.as_bytes())?;
    written.extend(figures);
    Ok(written)
}
