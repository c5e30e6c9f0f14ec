//! The folders of `hst replay` and `hst fit`, each written whole
//! ([`write_folder`]).
//!
//! `hst replay`: `trace.csv` (t_s, then `<channel>_meas`, `<channel>_sim`
//! per channel, then the simulated `alpha_p_sim`, `alpha_m_sim`,
//! `pump_speed_sim_rad_s`), `replay.json` (NRMSE, RMS and largest error per
//! channel, the log's rows and unused columns), `scenario.toml` (the
//! scenario whose plant was replayed) and one figure per channel,
//! `replay_<channel>.png`/`.svg`: measured and simulated over each other,
//! and the residual y − ŷ.
//!
//! `hst fit`: `fit.toml` (a `[plant]` fragment with the fitted values, each
//! with its 95 % interval as a comment, for `include`), `fit.json` (values,
//! standard errors, intervals, correlations, NRMSE before and after,
//! warnings), `scenario.toml` (the scenario with the fitted values), and per
//! channel `fit_<channel>.png`/`.svg`: measured, before and after, and the
//! residual after.

use crate::line_figure::{line_figure, panel, LineFigure, Panel};
use crate::output::OutputError;
use crate::plot::axes::YRange;
use crate::plot::files::write_png_and_svg;
use crate::plot::series::{Series, SignalSeries};
use crate::plot::style::{LineStyle, BLUE, VERMILLION};
use hst_io::atomic::{write_folder, FolderKind, StagingFolder};
use hst_measured::channels::Channel;
use hst_measured::fit::FitReport;
use hst_measured::replay::{replay, LogScan, LogSpec, ReplayError, ReplayReport};
use hst_scenario::Scenario;
use serde_json::json;
use std::path::{Path, PathBuf};

/// The data files of a replay, beside its figures.
const REPLAY_FILES: [&str; 3] = ["trace.csv", "replay.json", "scenario.toml"];

/// The data files of a fit, beside its figures.
const FIT_FILES: [&str; 3] = ["fit.toml", "fit.json", "scenario.toml"];

/// Every channel, for the figures' names.
const CHANNELS: [Channel; 6] = [
    Channel::Dp,
    Channel::PA,
    Channel::PB,
    Channel::Omega,
    Channel::AlphaP,
    Channel::AlphaM,
];

/// The figure stem of a channel, `prefix_<channel>`.
fn stem(prefix: &str, c: Channel) -> &'static str {
    match (prefix, c) {
        ("replay", Channel::Dp) => "replay_dp_bar",
        ("replay", Channel::PA) => "replay_p_a_bar",
        ("replay", Channel::PB) => "replay_p_b_bar",
        ("replay", Channel::Omega) => "replay_omega_m_rad_s",
        ("replay", Channel::AlphaP) => "replay_alpha_p",
        ("replay", Channel::AlphaM) => "replay_alpha_m",
        (_, Channel::Dp) => "fit_dp_bar",
        (_, Channel::PA) => "fit_p_a_bar",
        (_, Channel::PB) => "fit_p_b_bar",
        (_, Channel::Omega) => "fit_omega_m_rad_s",
        (_, Channel::AlphaP) => "fit_alpha_p",
        (_, Channel::AlphaM) => "fit_alpha_m",
    }
}

fn owns(prefix: &'static str, files: &[&str], name: &str) -> bool {
    files.contains(&name)
        || name.rsplit_once('.').is_some_and(|(s, ext)| {
            matches!(ext, "png" | "svg") && CHANNELS.iter().any(|&c| stem(prefix, c) == s)
        })
}

/// A replay's folder: replaced only if empty or holding nothing but what a
/// replay writes.
pub const REPLAY_FOLDER: FolderKind = FolderKind {
    writer: "hst replay",
    owns: |name| owns("replay", &REPLAY_FILES, name),
};

/// A fit's folder, likewise.
pub const FIT_FOLDER: FolderKind = FolderKind {
    writer: "hst fit",
    owns: |name| owns("fit", &FIT_FILES, name),
};

/// Writes `bytes` to `name` in the folder being filled; returns its path.
fn write(dir: &StagingFolder, name: &str, bytes: &[u8]) -> Result<PathBuf, OutputError> {
    let path = dir.path().join(name);
    dir.write(name, bytes).map_err(|source| OutputError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Why a replay or fit folder was not written.
#[derive(Debug, thiserror::Error)]
pub enum MeasuredOutputError {
    /// The replay did not run.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The files.
    #[error(transparent)]
    Output(#[from] OutputError),
}

impl MeasuredOutputError {
    /// Whether the user's input is at fault (exit status 2).
    pub fn is_input(&self) -> bool {
        match self {
            Self::Replay(e) => e.is_input(),
            Self::Output(e) => e.is_input(),
        }
    }
}

impl From<hst_io::atomic::FolderError> for MeasuredOutputError {
    fn from(e: hst_io::atomic::FolderError) -> Self {
        Self::Output(e.into())
    }
}

/// Replays `spec` (scanned as `scan`) into the folder `dir`; returns the
/// report and the files written.
pub fn write_replay(
    dir: &Path,
    spec: &LogSpec,
    scan: &LogScan,
) -> Result<(ReplayReport, Vec<PathBuf>), MeasuredOutputError> {
    write_folder(dir, &REPLAY_FOLDER, |tmp| {
        let path = tmp.path().join(REPLAY_FILES[0]);
        let io = |source: std::io::Error| OutputError::Io {
            path: path.clone(),
            source,
        };
        let file = tmp.create(REPLAY_FILES[0]).map_err(io)?;
        let mut csv = csv::Writer::from_writer(std::io::BufWriter::new(file));
        let channels = hst_measured::channels::channels(&scan.columns, scan.drive);
        let mut header = vec!["t_s".to_string()];
        for c in &channels {
            header.push(format!("{}_meas", c.name()));
            header.push(format!("{}_sim", c.name()));
        }
        header.extend(["alpha_p_sim", "alpha_m_sim", "pump_speed_sim_rad_s"].map(String::from));
        let mut error = csv.write_record(&header).err();
        // per channel: measured, simulated, residual
        let mut series = SignalSeries::new(3 * channels.len(), scan.rows);
        let mut fields: Vec<String> = Vec::with_capacity(header.len());
        let report = replay(spec, scan, |r| {
            series.push(
                r.row.t_s,
                r.values
                    .iter()
                    .take(channels.len())
                    .flat_map(|&(m, s)| [m, s, m - s]),
            );
            if error.is_some() {
                return;
            }
            fields.clear();
            fields.push(r.row.t_s.to_string());
            for (m, s) in r.values.iter().take(channels.len()) {
                fields.push(number(*m));
                fields.push(number(*s));
            }
            fields.extend(
                [r.sim.alpha_p, r.sim.alpha_m, r.sim.pump_speed_rad_s].map(|v| v.to_string()),
            );
            error = csv.write_record(&fields).err();
        })?;
        if let Some(e) = error {
            return Err(io(e.into()).into());
        }
        csv.flush()
            .map_err(io)
            .and_then(|()| csv.into_inner().map_err(|e| io(e.into_error())))
            .and_then(|w| w.into_inner().map_err(|e| io(e.into_error())))
            .and_then(|f| f.finish().map_err(io))?;
        let mut files = vec![path.clone()];
        files.push(write(
            tmp,
            REPLAY_FILES[1],
            replay_json(&report).as_bytes(),
        )?);
        files.push(write(
            tmp,
            REPLAY_FILES[2],
            spec.scenario.to_toml().as_bytes(),
        )?);
        for (i, c) in channels.iter().enumerate() {
            let lines = [
                ("measured", 3 * i, BLUE, 2),
                ("simulated", 3 * i + 1, VERMILLION, 1),
            ]
            .map(|(label, k, color, width)| line(label, series.points(k), color, width));
            let residual = line("measured − simulated", series.points(3 * i + 2), BLUE, 1);
            let figure = channel_figure(
                stem("replay", *c),
                format!("Replay of {}: {}", scan.log, c.caption()),
                series.time_range(),
                *c,
                lines.into(),
                residual,
            );
            files.extend(
                write_png_and_svg(tmp.path(), stem("replay", *c), &figure)
                    .map_err(OutputError::from)?,
            );
        }
        Ok::<_, MeasuredOutputError>((report, files))
    })
    .map(|(report, files)| {
        let files = files
            .iter()
            .filter_map(|p| p.file_name())
            .map(|n| dir.join(n))
            .collect();
        (report, files)
    })
}

/// A value for the CSV: empty where there is none.
fn number(v: f64) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

fn line(
    label: &str,
    points: Vec<(f64, f64)>,
    color: plotters::style::RGBColor,
    width: u32,
) -> Series {
    Series {
        label: label.to_string(),
        style: LineStyle::new(color, width),
        points,
    }
}

/// Two panels: the channel's lines, and the residual.
fn channel_figure(
    name: &'static str,
    title: String,
    t_range_s: (f64, f64),
    c: Channel,
    lines: Vec<Series>,
    residual: Series,
) -> LineFigure {
    let unit = if c.unit().is_empty() {
        String::new()
    } else {
        format!(" in {}", c.unit())
    };
    let panels: Vec<Panel> = vec![
        panel(
            c.caption(),
            &format!("{}{unit}", c.name()),
            YRange::Padded,
            lines,
        ),
        panel(
            "residual: measured − simulated",
            &format!("residual{unit}"),
            YRange::Symmetric,
            vec![residual],
        ),
    ];
    line_figure(name, title, (1200, 700), t_range_s, (2, 1), panels)
}

/// `replay.json`.
pub fn replay_json(report: &ReplayReport) -> String {
    let s = &report.scan;
    let channels: serde_json::Map<String, serde_json::Value> = report
        .channels
        .iter()
        .map(|(c, st)| {
            (
                c.name().to_string(),
                json!({
                    "unit": c.unit(),
                    "nrmse": st.nrmse(),
                    "rms_error": st.rms_error(),
                    "max_error": st.max_error(),
                    "rows": st.rows,
                }),
            )
        })
        .collect();
    let v = json!({
        "log": s.log,
        "drive": s.drive.name(),
        "rows": s.rows,
        "t_first_s": s.t_range_s.0,
        "t_last_s": s.t_range_s.1,
        "unused_columns": s.unused,
        "plant_evaluations": s.evaluations,
        "channels": channels,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// `fit.toml`: the fitted values as a `[plant]` fragment; `command` says how
/// it was made.
pub fn fit_toml(report: &FitReport, command: &str) -> String {
    let mut out = format!(
        "# Fitted by `hst fit`:\n# {command}\n# {} rows of {}, driven by the {}; {} simulations, {}.\n",
        report.scan.rows,
        report.scan.log,
        report.scan.drive.name(),
        report.simulations,
        report.termination
    );
    out.push_str("# NRMSE before -> after:");
    for (c, (b, a)) in report
        .channels
        .iter()
        .zip(report.nrmse_before.iter().zip(&report.nrmse_after))
    {
        out.push_str(&format!(" {} {} -> {};", c.name(), opt(*b), opt(*a)));
    }
    out.pop();
    for w in &report.warnings {
        out.push_str(&format!("\n# WARNING: {w}"));
    }
    out.push_str("\n# Include it in a scenario: include = [\"fit.toml\"]\n[plant]\n");
    for p in &report.params {
        let key = p.param.key.trim_start_matches("plant.");
        out.push_str(&format!(
            "{key} = {:e}  # 95 % interval [{:.4e}, {:.4e}]{}\n",
            p.value,
            p.interval_95.0,
            p.interval_95.1,
            if p.warnings.is_empty() {
                String::new()
            } else {
                format!("; WARNING: {}", p.warnings.join("; "))
            }
        ));
    }
    out
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

/// `fit.json`.
pub fn fit_json(report: &FitReport, seconds: f64) -> String {
    let params: Vec<serde_json::Value> = report
        .params
        .iter()
        .map(|p| {
            json!({
                "key": p.param.key,
                "start": p.param.start,
                "lower": p.param.lower,
                "upper": p.param.upper,
                "value": p.value,
                "standard_error": p.standard_error,
                "interval_95": [p.interval_95.0, p.interval_95.1],
                "warnings": p.warnings,
            })
        })
        .collect();
    let nrmse = |v: &[Option<f64>]| -> serde_json::Map<String, serde_json::Value> {
        report
            .channels
            .iter()
            .zip(v)
            .map(|(c, n)| (c.name().to_string(), json!(n)))
            .collect()
    };
    let v = json!({
        "log": report.scan.log,
        "drive": report.scan.drive.name(),
        "rows": report.scan.rows,
        "unused_columns": report.scan.unused,
        "params": params,
        "correlation": report.correlation,
        "nrmse_before": nrmse(&report.nrmse_before),
        "nrmse_after": nrmse(&report.nrmse_after),
        "simulations": report.simulations,
        "termination": report.termination,
        "newey_west_lag_rows": report.lag_rows,
        "residuals": report.residuals,
        "warnings": report.warnings,
        "fit_time_s": seconds,
    });
    serde_json::to_string_pretty(&v).unwrap_or_default() + "\n"
}

/// Writes a fit's folder: `fit.toml`, `fit.json`, the fitted scenario and
/// the before/after figures.
pub fn write_fit(
    dir: &Path,
    report: &FitReport,
    fitted: &Scenario,
    command: &str,
    seconds: f64,
) -> Result<Vec<PathBuf>, OutputError> {
    let names = write_folder(dir, &FIT_FOLDER, |tmp| {
        let mut files = vec![
            write(tmp, FIT_FILES[0], fit_toml(report, command).as_bytes())?,
            write(tmp, FIT_FILES[1], fit_json(report, seconds).as_bytes())?,
            write(tmp, FIT_FILES[2], fitted.to_toml().as_bytes())?,
        ];
        let s = &report.series;
        for (i, c) in report.channels.iter().enumerate() {
            let mut series = SignalSeries::new(4, s.t_s.len() as u64);
            for (k, &t) in s.t_s.iter().enumerate() {
                let (m, b, a) = (s.measured[i][k], s.before[i][k], s.after[i][k]);
                series.push(t, [m, b, a, m - a]);
            }
            let lines = vec![
                line("measured", series.points(0), BLUE, 2),
                line(
                    "before",
                    series.points(1),
                    plotters::style::RGBColor(150, 150, 150),
                    1,
                ),
                line("after", series.points(2), VERMILLION, 1),
            ];
            let figure = channel_figure(
                stem("fit", *c),
                format!("Fit to {}: {}", report.scan.log, c.caption()),
                series.time_range(),
                *c,
                lines,
                line("measured − after", series.points(3), BLUE, 1),
            );
            files.extend(write_png_and_svg(tmp.path(), stem("fit", *c), &figure)?);
        }
        Ok::<_, OutputError>(files)
    })?;
    Ok(names
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| dir.join(n))
        .collect())
}
