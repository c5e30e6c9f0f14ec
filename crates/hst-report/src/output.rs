//! The files of a run: `trace.csv`, `metrics.json`, `scenario.toml` (the
//! resolved scenario, every key, to rerun it exactly), the paper's figures,
//! `report.html`, and the summary table for the terminal. [`write_run`]
//! runs the scenario and writes them as it goes, into a folder that appears
//! whole ([`hst_io::atomic::write_folder`]).

use crate::driving_figure::{write_driving_figure, EngineThresholds, DRIVING_FIGURE_STEM};
use crate::paper_figures::{write_paper_figures, PAPER_FIGURE_STEMS};
use crate::plot::{FigureError, TraceSeries};
use crate::report::{compared_metrics, RunRecord, N_COMPARED};
use hst_io::atomic::{write_folder, FolderError, FolderKind, StagedFile, StagingFolder};
use hst_scenario::{Disturbance, Scenario};
use hst_sim::error::RunError;
use hst_sim::metrics::{MetricInfo, Metrics, MetricsAccumulator, TerminalColumn, METRIC_TABLE};
use hst_sim::runner::run_with;
use hst_sim::step::RunStats;
use hst_sim::trace::{TraceRow, TraceSink, TRACE_COLUMNS};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Why output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Figure(#[from] FigureError),
    /// The output folder is not one that may be replaced, or cannot be.
    #[error(transparent)]
    Folder(#[from] FolderError),
    /// The run stopped (it diverged, say): nothing was written.
    #[error("scenario {scenario}: {source}")]
    Run {
        /// The scenario's name.
        scenario: String,
        /// Why it stopped.
        source: RunError,
    },
}

impl OutputError {
    /// Whether the error is the user's input (exit status 2): an output
    /// folder that is not to be replaced.
    pub fn is_input(&self) -> bool {
        matches!(self, Self::Folder(e) if e.is_input())
    }
}

/// `trace.csv` as the rows come: a header with units, one line per row.
///
/// Write errors are kept, and the first is returned by [`TraceCsv::finish`];
/// rows after it are dropped.
pub struct TraceCsv<W: Write> {
    csv: csv::Writer<W>,
    fields: Vec<String>,
    error: Option<csv::Error>,
}

impl<W: Write> TraceCsv<W> {
    /// Writes the header to `out`.
    pub fn new(out: W) -> Self {
        let mut csv = csv::Writer::from_writer(out);
        let error = csv.write_record(TRACE_COLUMNS).err();
        Self {
            csv,
            fields: Vec::with_capacity(TRACE_COLUMNS.len()),
            error,
        }
    }

    /// Flushes every row; the writer, or the first write error.
    pub fn finish(mut self) -> std::io::Result<W> {
        if let Some(e) = self.error {
            return Err(e.into());
        }
        self.csv.flush()?;
        self.csv.into_inner().map_err(|e| e.into_error())
    }
}

impl<W: Write> TraceSink for TraceCsv<W> {
    fn push(&mut self, r: &TraceRow) {
        if self.error.is_some() {
            return;
        }
        self.fields.clear();
        self.fields.extend(r.values().iter().map(f64::to_string));
        self.error = self.csv.write_record(&self.fields).err();
    }
}

/// `metrics.json` as text.
pub fn metrics_json(m: &Metrics) -> String {
    serde_json::to_string_pretty(m).unwrap_or_default() + "\n"
}

/// Writes `bytes` to `name` in the folder being filled; returns the name.
fn write(
    dir: &StagingFolder,
    name: &'static str,
    bytes: &[u8],
) -> Result<&'static str, OutputError> {
    dir.write(name, bytes).map_err(|source| OutputError::Io {
        path: dir.path().join(name),
        source,
    })?;
    Ok(name)
}

/// The data files of a run, beside the figures.
const RUN_FILES: [&str; 4] = ["trace.csv", "metrics.json", "scenario.toml", "report.html"];

/// A run's folder: [`write_run`] replaces only one that is empty or holds
/// nothing but the files a run writes.
pub const RUN_FOLDER: FolderKind = FolderKind {
    writer: "an hst run",
    owns: |name| {
        RUN_FILES.contains(&name)
            || name.rsplit_once('.').is_some_and(|(stem, ext)| {
                matches!(ext, "png" | "svg")
                    && (PAPER_FIGURE_STEMS.contains(&stem) || stem == DRIVING_FIGURE_STEM)
            })
    },
};

/// What [`write_run`] did.
#[derive(Debug)]
pub struct WrittenRun {
    /// The run's counters.
    pub stats: RunStats,
    /// Its metrics.
    pub metrics: Metrics,
    /// The files of the folder.
    pub files: Vec<PathBuf>,
}

/// Runs the validated `scenario` (named `name`) and writes every output of
/// the run into the folder `dir`, which appears whole: `trace.csv` is
/// written row by row as the run goes, the metrics are accumulated and the
/// figures keep their decimated series ([`TraceSeries`]), so that memory
/// does not grow with the run. The folder's rules (what it may replace,
/// what an error leaves) are [`write_folder`]'s, with [`RUN_FOLDER`]; a run
/// that stops ([`OutputError::Run`]) leaves `dir` as it was.
pub fn write_run(dir: &Path, name: &str, scenario: &Scenario) -> Result<WrittenRun, OutputError> {
    let (stats, metrics, names) = write_folder(dir, &RUN_FOLDER, |tmp| {
        let path = tmp.path().join(RUN_FILES[0]);
        let io = |source| OutputError::Io {
            path: path.clone(),
            source,
        };
        let mut csv = TraceCsv::new(tmp.create(RUN_FILES[0]).map_err(io)?);
        let mut acc = MetricsAccumulator::for_scenario(scenario);
        let mut trace = TraceSeries::new(scenario.samples());
        let stats = run_with(scenario, |r| {
            csv.push(r);
            acc.push(r);
            trace.push(r);
        })
        .map_err(|source| OutputError::Run {
            scenario: name.to_string(),
            source,
        })?;
        csv.finish().and_then(StagedFile::finish).map_err(io)?;
        let m = acc.finish();
        let toml = scenario.to_toml();
        let mut names = vec![
            RUN_FILES[0].to_string(),
            write(tmp, RUN_FILES[1], metrics_json(&m).as_bytes())?.to_string(),
            write(tmp, RUN_FILES[2], toml.as_bytes())?.to_string(),
        ];
        let leak_at = scenario.disturbance.iter().find_map(|d| match d {
            Disturbance::ExtraLeakage { at_s, .. } => Some(*at_s),
            _ => None,
        });
        let mut figures = write_paper_figures(tmp.path(), &trace, leak_at)?;
        let mut stems = PAPER_FIGURE_STEMS[..figures.len() / 2].to_vec();
        if let Some(op) = &scenario.operator {
            let marks = EngineThresholds {
                anti_stall_rpm: op.stall_speed_rpm,
                stall_rpm: scenario.engine.stall_rpm,
            };
            figures.extend(write_driving_figure(tmp.path(), &trace, marks)?);
            stems.push(DRIVING_FIGURE_STEM);
        }
        // report.html inlines the SVGs just written: PNG then SVG per figure
        let mut svgs: Vec<(&str, String)> = Vec::new();
        for (pair, stem) in figures.chunks_exact(2).zip(stems) {
            let svg = std::fs::read_to_string(&pair[1]).map_err(|source| OutputError::Io {
                path: pair[1].clone(),
                source,
            })?;
            svgs.push((stem, svg));
        }
        names.extend(
            figures
                .iter()
                .filter_map(|p| p.file_name())
                .map(|n| n.to_string_lossy().into_owned()),
        );
        let record = RunRecord {
            scenario: name,
            controller: scenario.controller.kind.name(),
            trace: &trace,
            metrics: &m,
            scenario_toml: &toml,
            failure: None,
        };
        let html = crate::html::run_report_html(name, &record, &svgs);
        names.push(write(tmp, RUN_FILES[3], html.as_bytes())?.to_string());
        Ok::<_, OutputError>((stats, m, names))
    })?;
    Ok(WrittenRun {
        stats,
        metrics,
        files: names.iter().map(|n| dir.join(n)).collect(),
    })
}

/// The columns of `comparison.csv` (and the keys of each `comparison.json`
/// row): `scenario`, `controller`, the names of the compared metrics of
/// [`METRIC_TABLE`] in its order, `status`. `status` is `ok`, or the error
/// of a run that failed; its metric fields are then empty (CSV) or null
/// (JSON).
pub const COMPARISON_COLUMNS: [&str; N_COMPARED + 3] = {
    let mut columns = [""; N_COMPARED + 3];
    columns[0] = "scenario";
    columns[1] = "controller";
    let (mut i, mut k) = (0, 2);
    while i < METRIC_TABLE.len() {
        if METRIC_TABLE[i].compared {
            columns[k] = METRIC_TABLE[i].name;
            k += 1;
        }
        i += 1;
    }
    columns[k] = "status";
    columns
};

/// `comparison.csv`: one row per (scenario, controller).
pub fn comparison_csv(runs: &[RunRecord]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let _ = w.write_record(COMPARISON_COLUMNS);
    for r in runs {
        let mut rec = vec![r.scenario.to_string(), r.controller.to_string()];
        match r.failure {
            None => {
                rec.extend(compared_metrics().map(|m| (m.value)(r.metrics).to_string()));
                rec.push("ok".into());
            }
            Some(e) => {
                rec.extend(std::iter::repeat_n(String::new(), N_COMPARED));
                rec.push(e.to_string());
            }
        }
        let _ = w.write_record(&rec);
    }
    w.into_inner().unwrap_or_default()
}

/// `comparison.json`: a list of objects with the keys of [`COMPARISON_COLUMNS`].
pub fn comparison_json(runs: &[RunRecord]) -> String {
    let rows: Vec<serde_json::Value> = runs
        .iter()
        .map(|r| {
            let mut obj = serde_json::Map::new();
            obj.insert("scenario".into(), r.scenario.into());
            obj.insert("controller".into(), r.controller.into());
            for m in compared_metrics() {
                let value = match r.failure {
                    None => serde_json::Value::from((m.value)(r.metrics)),
                    Some(_) => serde_json::Value::Null,
                };
                obj.insert(m.name.to_string(), value);
            }
            obj.insert("status".into(), r.failure.unwrap_or("ok").into());
            serde_json::Value::Object(obj)
        })
        .collect();
    serde_json::to_string_pretty(&rows).unwrap_or_default() + "\n"
}

/// The comparison as a table for the terminal: scenario, controller and
/// the metrics of [`METRIC_TABLE`] that have a terminal column.
pub fn comparison_table(runs: &[RunRecord]) -> String {
    let columns: Vec<(&MetricInfo, TerminalColumn)> = METRIC_TABLE
        .iter()
        .filter_map(|m| Some((m, m.terminal?)))
        .collect();
    let mut s = format!("{:<12} {:<17}", "scenario", "controller");
    for (_, c) in &columns {
        s.push_str(&format!(" {:>w$}", c.heading, w = c.width));
    }
    s.push_str(&format!("\n{:<12} {:<17}", "", ""));
    for (_, c) in &columns {
        s.push_str(&format!(" {:>w$}", c.unit, w = c.width));
    }
    s.push('\n');
    for r in runs {
        s.push_str(&format!("{:<12} {:<17}", r.scenario, r.controller));
        if let Some(e) = r.failure {
            s.push_str(&format!(" FAILED: {e}\n"));
            continue;
        }
        for (m, c) in &columns {
            let v = (m.value)(r.metrics);
            s.push_str(&format!(" {v:>w$.d$}", w = c.width, d = c.decimals));
        }
        s.push('\n');
    }
    s
}

/// The short summary table printed at the end of a run; `driving` adds the
/// driving metrics (a scenario with `[operator]`).
pub fn summary_table(name: &str, m: &Metrics, driving: bool) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "scenario {name}: errors over t >= {} s (true against reference)\n",
        m.from_s
    ));
    s.push_str("  quantity          max        RMS        IAE\n");
    s.push_str(&format!(
        "  e_omega [rad/s]  {:<10.4} {:<10.4} {:.4} rad\n",
        m.omega_err_max_rad_s, m.omega_err_rms_rad_s, m.omega_iae
    ));
    s.push_str(&format!(
        "  e_dp    [bar]    {:<10.4} {:<10.4} {:.4} bar*s\n",
        m.dp_err_max_bar, m.dp_err_rms_bar, m.dp_iae
    ));
    s.push_str(&format!(
        "  chattering [1/s] u_P {:.3}, u_M {:.3};  observer RMS error: q_U {:.3e} m3/s, tau_U {:.3} N*m\n",
        m.chatter_u_p_per_s, m.chatter_u_m_per_s, m.q_u_err_rms_m3_s, m.tau_u_err_rms_nm
    ));
    if m.arrival_delay_s > 0.0 {
        s.push_str(&format!(
            "  reference re-timed: the plan's end reached {:.3} s later than planned\n",
            m.arrival_delay_s
        ));
    }
    if driving {
        s.push_str(&format!(
            "  driving: cycle {:.3} s, top speed {:.2} km/h, peak |dp| {:.1} bar, jerk RMS {:.2} m/s^3, \
             engine min {:.0} rpm{}, engine energy {:.1} kJ, hold creep {:.4} m\n",
            m.cycle_time_s,
            m.vehicle_speed_max_km_h,
            m.dp_peak_bar,
            m.vehicle_jerk_rms_m_s3,
            m.engine_speed_min_rpm,
            if m.stalled { " (stalled)" } else { "" },
            m.engine_energy_kj,
            m.hold_creep_m
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_csv_has_the_header_and_one_line_per_row() {
        let rows = [
            TraceRow {
                t_s: 0.0,
                dp_bar: 1.5,
                ..Default::default()
            },
            TraceRow {
                t_s: 0.001,
                ..Default::default()
            },
        ];
        let mut csv = TraceCsv::new(Vec::new());
        rows.iter().for_each(|r| csv.push(r));
        let text = String::from_utf8(csv.finish().unwrap()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("t_s,omega_ref_rad_s,"));
        assert_eq!(lines[0].split(',').count(), TRACE_COLUMNS.len());
        let dp = TRACE_COLUMNS.iter().position(|&c| c == "dp_bar").unwrap();
        assert_eq!(lines[1].split(',').nth(dp), Some("1.5"));
        assert_eq!(lines[2].split(',').next(), Some("0.001"));
    }

    #[test]
    fn a_write_error_of_the_trace_is_kept_and_returned() {
        /// Takes 100 bytes, then fails.
        struct Full(usize);
        impl Write for Full {
            fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
                if self.0 + buf.len() > 100 {
                    return Err(std::io::Error::other("disk full"));
                }
                self.0 += buf.len();
                Ok(buf.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut csv = TraceCsv::new(Full(0));
        (0..1000).for_each(|_| csv.push(&TraceRow::default()));
        let e = csv.finish().err().unwrap();
        assert!(e.to_string().contains("disk full"), "{e}");
    }

    #[test]
    fn comparison_files_have_one_row_per_run_and_the_issue_columns() {
        let m = Metrics {
            omega_iae: 0.5,
            ..Default::default()
        };
        let trace = TraceSeries::from_rows(&[TraceRow::default()]);
        let runs = [
            RunRecord {
                scenario: "paper",
                controller: "smc",
                trace: &trace,
                metrics: &m,
                scenario_toml: "",
                failure: None,
            },
            RunRecord {
                scenario: "paper",
                controller: "pi-scheduled",
                trace: &trace,
                metrics: &m,
                scenario_toml: "",
                failure: None,
            },
        ];
        let csv = String::from_utf8(comparison_csv(&runs)).unwrap();
        assert_eq!(csv.lines().count(), 3);
        assert_eq!(csv.lines().next().unwrap(), COMPARISON_COLUMNS.join(","));
        let json: serde_json::Value = serde_json::from_str(&comparison_json(&runs)).unwrap();
        assert_eq!(json.as_array().unwrap().len(), 2);
        assert_eq!(json[1]["controller"], "pi-scheduled");
        assert_eq!(json[0]["omega_iae"], 0.5);
        assert_eq!(json[0]["status"], "ok");
        let failed = [RunRecord {
            failure: Some("diverged at t = 1 s"),
            ..runs[0]
        }];
        let csv = String::from_utf8(comparison_csv(&failed)).unwrap();
        assert!(csv
            .lines()
            .nth(1)
            .unwrap()
            .ends_with(",,diverged at t = 1 s"));
        let json: serde_json::Value = serde_json::from_str(&comparison_json(&failed)).unwrap();
        assert!(json[0]["omega_iae"].is_null());
        assert!(comparison_table(&runs).contains("pi-scheduled"));
    }

    #[test]
    fn the_terminal_table_keeps_its_columns() {
        let m = Metrics {
            omega_err_max_rad_s: 0.07281,
            omega_err_rms_rad_s: 0.01262,
            omega_iae: 0.06081,
            dp_err_max_bar: 0.4274,
            dp_err_rms_bar: 0.0681,
            dp_iae: 0.4812,
            chatter_u_p_per_s: 63.31,
            chatter_u_m_per_s: 31.44,
            effort_u_p: 0.5,
            ..Default::default()
        };
        let ok = RunRecord {
            scenario: "paper-two-line",
            controller: "smc-observer",
            trace: &TraceSeries::new(0),
            metrics: &m,
            scenario_toml: "",
            failure: None,
        };
        let failed = RunRecord {
            scenario: "paper",
            failure: Some("diverged at t = 1 s"),
            ..ok
        };
        assert_eq!(
            comparison_table(&[ok, failed]),
            "scenario     controller          max|e_w|    RMS e_w     IAE_w max|e_dp|  RMS e_dp    IAE_dp  chat u_P  chat u_M\n\
             \x20                                   rad/s      rad/s       rad       bar       bar     bar*s       1/s       1/s\n\
             paper-two-line smc-observer          0.0728     0.0126    0.0608     0.427     0.068     0.481      63.3      31.4\n\
             paper        smc-observer      FAILED: diverged at t = 1 s\n"
        );
    }

    #[test]
    fn metrics_json_names_the_metrics_with_units() {
        let text = metrics_json(&Metrics {
            dp_err_max_bar: 0.25,
            ..Default::default()
        });
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["dp_err_max_bar"], 0.25);
        assert!(v.get("omega_err_max_rad_s").is_some());
    }
}
