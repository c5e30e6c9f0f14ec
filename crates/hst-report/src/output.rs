//! The files of a run: `trace.csv`, `metrics.json`, `scenario.toml` (the
//! resolved scenario, every key, to rerun it exactly), the paper's figures,
//! and the summary table for the terminal. Every file is written atomically.

use crate::atomic::write_atomic;
use crate::figures::{write_paper_figures, FigureError};
use hst_sim::metrics::Metrics;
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
    written.extend(write_paper_figures(dir, rows, leak_at)?);
    Ok(written)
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
