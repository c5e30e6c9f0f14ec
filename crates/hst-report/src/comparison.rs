//! The folder of a comparison (`hst compare`): `comparison.csv`,
//! `comparison.json`, one overlay figure per scenario (PNG and SVG) and a
//! self-contained `report.html`. [`write_comparison`] runs the comparison
//! and writes the folder, which appears whole
//! ([`hst_io::atomic::write_folder`]).

use crate::output::OutputError;
use crate::plot::TraceSeries;
use crate::report::RunRecord;
use hst_campaign::compare::{ComparedRun, Comparison};
use hst_io::atomic::{write_folder, FolderKind, StagingFolder};
use hst_scenario::tuned_gains;
use std::path::Path;

/// A comparison's folder: [`write_comparison`] replaces only one that is
/// empty or holds nothing but the files a comparison writes.
pub const COMPARISON_FOLDER: FolderKind = FolderKind {
    writer: "hst compare",
    owns: |name| {
        matches!(name, "comparison.csv" | "comparison.json" | "report.html")
            || name
                .strip_prefix("overlay_")
                .is_some_and(|n| n.ends_with(".png") || n.ends_with(".svg"))
    },
};

/// The run as the reports take it.
pub fn record(run: &ComparedRun<TraceSeries>) -> RunRecord<'_> {
    RunRecord {
        scenario: &run.scenario,
        controller: run.kind.name(),
        trace: &run.trace,
        metrics: &run.metrics,
        scenario_toml: &run.scenario_toml,
        failure: run.failure.as_deref(),
    }
}

/// Runs `comparison`, each run kept as the figures draw it (bounded
/// memory, whatever the runs' length), and writes its folder `dir`, which
/// appears whole; the folder's rules are [`write_folder`]'s, with
/// [`COMPARISON_FOLDER`]. Returns the runs.
pub fn write_comparison(
    dir: &Path,
    comparison: &Comparison,
) -> Result<Vec<ComparedRun<TraceSeries>>, OutputError> {
    write_folder(dir, &COMPARISON_FOLDER, |tmp| {
        let runs = comparison.run(|sc| TraceSeries::new(sc.samples()));
        write_files(tmp, &runs, comparison)?;
        Ok(runs)
    })
}

/// Writes the files of the comparison into the folder being filled.
fn write_files(
    staging: &StagingFolder,
    runs: &[ComparedRun<TraceSeries>],
    comparison: &Comparison,
) -> Result<(), OutputError> {
    let dir = staging.path();
    let records: Vec<RunRecord> = runs.iter().map(record).collect();
    let write = |file: &str, bytes: &[u8]| {
        staging
            .write(file, bytes)
            .map_err(|source| OutputError::Io {
                path: dir.join(file),
                source,
            })
    };
    write("comparison.csv", &crate::output::comparison_csv(&records))?;
    write(
        "comparison.json",
        crate::output::comparison_json(&records).as_bytes(),
    )?;
    let mut overlays = Vec::new();
    for (scenario, group) in crate::overlay::group_by_scenario(&records) {
        crate::overlay::write_overlay_figures(dir, scenario, &group)?;
        overlays.push((
            scenario.to_string(),
            crate::overlay::overlay_svg(scenario, &group)?,
        ));
    }
    let gains: Vec<(String, String)> = comparison
        .kinds()
        .iter()
        .map(|k| {
            let text = tuned_gains(k.name()).unwrap_or("# no shipped gains: the defaults\n");
            (k.name().to_string(), text.to_string())
        })
        .collect();
    let html = crate::html::comparison_report_html("hst compare", &records, &overlays, &gains);
    write("report.html", html.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::RUN_FOLDER;

    #[test]
    fn each_folder_kind_owns_the_files_its_writer_writes() {
        let cases = [
            (
                RUN_FOLDER,
                &[
                    "trace.csv",
                    "metrics.json",
                    "scenario.toml",
                    "report.html",
                    "fig5_references.png",
                    "fig9_extra_leakage.svg",
                ][..],
                &[
                    "notes.txt",
                    "fig5_references.pdf",
                    "trace.csv.bak",
                    "fig10.png",
                ][..],
            ),
            (
                COMPARISON_FOLDER,
                &[
                    "comparison.csv",
                    "comparison.json",
                    "report.html",
                    "overlay_paper-leak.png",
                    "overlay_x.svg",
                ][..],
                &[
                    "trace.csv",
                    "overlay_paper.pdf",
                    "notes.txt",
                    "fig5_references.png",
                ][..],
            ),
        ];
        for (kind, owned, foreign) in cases {
            for name in owned {
                assert!((kind.owns)(name), "{}: {name}", kind.writer);
            }
            for name in foreign {
                assert!(!(kind.owns)(name), "{}: {name}", kind.writer);
            }
        }
    }
}
