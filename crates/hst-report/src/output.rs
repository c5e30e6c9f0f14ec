//! The files of a run: `trace.csv`, `metrics.json`, `scenario.toml` (the
//! resolved scenario, every key, to rerun it exactly), the paper's figures,
//! and the summary table for the terminal. Every file is written atomically.

use crate::paper_figures::{write_paper_figures, PAPER_FIGURE_STEMS};
use crate::plot::FigureError;
use crate::report::{compared_metrics, RunRecord, N_COMPARED};
use hst_sim::atomic::write_atomic;
use hst_sim::metrics::{MetricInfo, Metrics, TerminalColumn, METRIC_TABLE};
use hst_sim::scenario::{Disturbance, Scenario};
use hst_sim::trace::{TraceRow, TRACE_COLUMNS};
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
}

/// `trace.csv` as bytes: a header with units, one row per sample.
pub fn trace_csv(rows: &[TraceRow]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::with_capacity(rows.len() * 300));
    // Writing into a Vec cannot fail.
    let _ = w.write_record(TRACE_COLUMNS);
    let mut buf: Vec<String> = Vec::with_capacity(TRACE_COLUMNS.len());
    for r in rows {
        buf.clear();
        for v in r.values() {
            buf.push(v.to_string());
        }
        let _ = w.write_record(&buf);
    }
    w.into_inner().unwrap_or_default()
}

/// `metrics.json` as text.
pub fn metrics_json(m: &Metrics) -> String {
    serde_json::to_string_pretty(m).unwrap_or_default() + "\n"
}

fn write(path: PathBuf, bytes: &[u8]) -> Result<PathBuf, OutputError> {
    write_atomic(&path, bytes).map_err(|source| OutputError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Writes every output of a run into `dir` (created if missing); returns the paths.
pub fn write_run(
    dir: &Path,
    name: &str,
    scenario: &Scenario,
    rows: &[TraceRow],
    m: &Metrics,
) -> Result<Vec<PathBuf>, OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut written = vec![
        write(dir.join("trace.csv"), &trace_csv(rows))?,
        write(dir.join("metrics.json"), metrics_json(m).as_bytes())?,
        write(dir.join("scenario.toml"), scenario.to_toml().as_bytes())?,
    ];
    let leak_at = scenario.disturbance.iter().find_map(|d| match d {
        Disturbance::ExtraLeakage { at_s, .. } => Some(*at_s),
        _ => None,
    });
    let figures = write_paper_figures(dir, rows, leak_at)?;
    // report.html inlines the SVGs just written
    let mut svgs: Vec<(&str, String)> = Vec::new();
    for path in figures
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
    {
        let svg = std::fs::read_to_string(path).map_err(|source| OutputError::Io {
            path: path.clone(),
            source,
        })?;
        let stem = PAPER_FIGURE_STEMS
            .iter()
            .find(|s| path.file_stem().is_some_and(|f| f == **s))
            .copied()
            .unwrap_or("figure");
        svgs.push((stem, svg));
    }
    written.extend(figures);
    let toml = scenario.to_toml();
    let record = RunRecord {
        scenario: name,
        controller: scenario.controller.kind.name(),
        rows,
        metrics: m,
        scenario_toml: &toml,
        failure: None,
    };
    written.push(write(
        dir.join("report.html"),
        crate::html::run_report_html(name, &record, &svgs).as_bytes(),
    )?);
    Ok(written)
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

/// The short summary table printed at the end of a run.
pub fn summary_table(name: &str, m: &Metrics) -> String {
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
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_csv_has_the_header_and_one_line_per_row() {
        let rows = vec![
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
        let text = String::from_utf8(trace_csv(&rows)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[0].starts_with("t_s,omega_ref_rad_s,"));
        assert_eq!(lines[0].split(',').count(), TRACE_COLUMNS.len());
        assert_eq!(lines[1].split(',').nth(10), Some("1.5"));
    }

    #[test]
    fn comparison_files_have_one_row_per_run_and_the_issue_columns() {
        let m = Metrics {
            omega_iae: 0.5,
            ..Default::default()
        };
        let rows = [TraceRow::default()];
        let runs = [
            RunRecord {
                scenario: "paper",
                controller: "smc",
                rows: &rows,
                metrics: &m,
                scenario_toml: "",
                failure: None,
            },
            RunRecord {
                scenario: "paper",
                controller: "pi-scheduled",
                rows: &rows,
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
            rows: &[],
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
