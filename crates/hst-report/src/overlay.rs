//! Comparison figures: the runs of several controllers on one scenario,
//! overlaid.
//!
//! [`write_overlay_figures`] writes `overlay_<scenario>.png` (see
//! [`OVERLAY_SIZE_PX`]) and `overlay_<scenario>.svg`, [`overlay_svg`] returns
//! the SVG markup only. One figure, four panels over t in s, stacked:
//!
//! | panel | signal |
//! |---|---|
//! | 1 | speed tracking error e_ω = ω_Md − ω_M (rad/s) |
//! | 2 | pressure tracking error e_Δp = Δp_d − Δp (bar) |
//! | 3 | pump valve command u_P (normalised) |
//! | 4 | motor valve command u_M (normalised) |
//!
//! Each run is one thin line in its own colour; a legend under the title
//! names the controller of each colour, in the order given. Within each
//! panel the line with the largest total variation (the most chattering) is
//! drawn first and the smoothest last, so that an envelope never hides a
//! quieter controller. The colours are the Okabe–Ito palette (distinguishable with
//! the common colour-vision deficiencies) for up to six runs and repeat from
//! the seventh on.
//!
//! Like the paper's figures, it is a multi-panel line figure (module
//! `line_figure`) drawn by [`crate::plot`]: each series keeps the minimum and maximum of each time
//! bucket, so chattering shows as its envelope; non-finite samples are
//! skipped. The y-ranges cover all runs in full (errors symmetric about
//! zero): a controller whose error is far larger than the others' still
//! shows completely, at the price of flattening the others — the metrics
//! table of the comparison report gives their numbers.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::line_figure::{
    line_figure, signal_panel, LineFigure, Panel, Signal, PRESSURE_ERROR, SPEED_ERROR,
};
use crate::plot::axes::YRange;
use crate::plot::files::{create_dir, write_png_and_svg};
use crate::plot::series::{series, time_range_of, Quantity, Series};
use crate::plot::style::LineStyle;
use crate::plot::target::render_svg;
use crate::plot::FigureError;
use crate::report::RunRecord;

/// Size of the overlay PNG in pixels (the SVG uses the same user units).
pub const OVERLAY_SIZE_PX: (u32, u32) = (1200, 1000);

/// Okabe–Ito: blue, vermillion, bluish green, reddish purple, orange, black.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(0, 0, 0),
];

/// Name of the figure in errors.
const FIGURE_NAME: &str = "overlay";

/// File stem of the overlay figure of `scenario`: `overlay_` followed by the
/// scenario name with every character outside `[A-Za-z0-9_-]` replaced by
/// `_` (an empty name gives `overlay_unnamed`).
pub fn overlay_file_stem(scenario: &str) -> String {
    let name: String = scenario
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if name.is_empty() {
        "overlay_unnamed".to_string()
    } else {
        format!("overlay_{name}")
    }
}

/// Writes the overlay figure of `runs` (the runs of one scenario, one per
/// controller) as `overlay_<scenario>.png` and `.svg` into `dir` (created if
/// missing); see [`overlay_file_stem`] for the name. Returns the two paths,
/// PNG first.
///
/// `scenario` names the figure and the files; all `runs` are drawn, whatever
/// their own `scenario` field says (the caller selects them, e.g. with
/// [`group_by_scenario`]). No runs, empty traces or non-finite samples give a
/// valid, if empty, figure.
pub fn write_overlay_figures(
    dir: &Path,
    scenario: &str,
    runs: &[RunRecord],
) -> Result<Vec<PathBuf>, FigureError> {
    create_dir(dir)?;
    let figure = overlay_figure(scenario, runs);
    let paths = write_png_and_svg(dir, &overlay_file_stem(scenario), &figure)?;
    Ok(paths.to_vec())
}

/// The overlay figure of [`write_overlay_figures`] as SVG markup (starting
/// with `<svg`, no XML prolog), without writing files.
pub fn overlay_svg(scenario: &str, runs: &[RunRecord]) -> Result<String, FigureError> {
    render_svg(&overlay_figure(scenario, runs))
}

/// The runs grouped by their `scenario` field, scenarios in order of first
/// appearance, runs in their given order within each.
pub fn group_by_scenario<'a>(runs: &[RunRecord<'a>]) -> Vec<(&'a str, Vec<RunRecord<'a>>)> {
    let mut groups: Vec<(&'a str, Vec<RunRecord<'a>>)> = Vec::new();
    for run in runs {
        match groups.iter_mut().find(|(name, _)| *name == run.scenario) {
            Some((_, group)) => group.push(*run),
            None => groups.push((run.scenario, vec![*run])),
        }
    }
    groups
}

fn run_style(index: usize) -> LineStyle {
    LineStyle::new(PALETTE[index % PALETTE.len()], 1)
}

/// Σ|Δy| of the drawn points: how much ink a series puts down.
fn total_variation(series: &Series) -> f64 {
    series
        .points
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .sum()
}

fn overlay_figure(scenario: &str, runs: &[RunRecord]) -> LineFigure {
    let overlaid = |signal: &Signal| -> Panel {
        let mut lines: Vec<Series> = runs
            .iter()
            .enumerate()
            .map(|(i, run)| series(run.trace, run.controller, run_style(i), signal.quantity))
            .collect();
        // The busiest line at the bottom, so that a chattering envelope
        // never hides a smoother controller's line.
        lines.sort_by(|a, b| total_variation(b).total_cmp(&total_variation(a)));
        signal_panel(signal, lines)
    };
    let mut figure = line_figure(
        FIGURE_NAME,
        format!("Scenario {scenario}: tracking errors and valve commands by controller"),
        OVERLAY_SIZE_PX,
        time_range_of(runs.iter().map(|run| run.trace)),
        (4, 1),
        vec![
            overlaid(&SPEED_ERROR),
            overlaid(&PRESSURE_ERROR),
            overlaid(&Signal {
                caption: "pump valve command u_P",
                y_desc: "u_P in –",
                y_range: YRange::Padded,
                quantity: Quantity::UP,
            }),
            overlaid(&Signal {
                caption: "motor valve command u_M",
                y_desc: "u_M in –",
                y_range: YRange::Padded,
                quantity: Quantity::UM,
            }),
        ],
    );
    figure.content.legend = runs
        .iter()
        .enumerate()
        .map(|(i, run)| (run.controller.to_string(), run_style(i)))
        .collect();
    figure
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::TraceSeries;
    use hst_sim::metrics::Metrics;
    use hst_sim::trace::TraceRow;
    use std::f64::consts::TAU;

    /// A run of 10 s at 1 kHz whose errors and chattering grow with `k`.
    fn rows(k: usize, n: usize) -> Vec<TraceRow> {
        let a = 1.0 + k as f64;
        (0..n)
            .map(|i| {
                let t = i as f64 * 1e-2;
                let chatter = if i % 2 == 0 { 1.0 } else { -1.0 };
                let omega_ref = 120.0 * (TAU * 0.1 * t).sin();
                let dp_ref = 100.0 + 50.0 * (TAU * 0.1 * t).cos();
                TraceRow {
                    t_s: t,
                    omega_ref_rad_s: omega_ref,
                    omega_rad_s: omega_ref - 0.05 * a * (TAU * 0.7 * t).sin() - 0.01 * a * chatter,
                    dp_ref_bar: dp_ref,
                    dp_bar: dp_ref - 0.2 * a * (TAU * 0.3 * t + a).sin() - 0.05 * chatter,
                    u_p: 0.4 + 0.2 * (TAU * 0.1 * t).sin() + 0.02 * a * chatter,
                    u_m: 0.9 - 0.1 * (TAU * 0.1 * t).cos() - 0.01 * a * chatter,
                    ..TraceRow::default()
                }
            })
            .collect()
    }

    const CONTROLLERS: [&str; 6] = [
        "smc-observer",
        "smc",
        "inverse-dynamics",
        "super-twisting",
        "pi-scheduled",
        "open-loop",
    ];

    fn traces_of(traces: &[Vec<TraceRow>]) -> Vec<TraceSeries> {
        traces.iter().map(|t| TraceSeries::from_rows(t)).collect()
    }

    fn records<'a>(traces: &'a [TraceSeries], metrics: &'a Metrics) -> Vec<RunRecord<'a>> {
        traces
            .iter()
            .enumerate()
            .map(|(i, trace)| RunRecord {
                scenario: "paper",
                controller: CONTROLLERS[i % CONTROLLERS.len()],
                trace,
                metrics,
                scenario_toml: "",
                failure: None,
            })
            .collect()
    }

    fn decode_png_size(path: &Path) -> (u32, u32) {
        let (w, h, _) = crate::plot::target::tests::decode_png(path);
        (w, h)
    }

    #[test]
    fn writes_png_and_svg_for_three_runs() {
        let traces: Vec<_> = (0..3).map(|k| rows(k, 1001)).collect();
        let traces = traces_of(&traces);
        let metrics = Metrics::default();
        let runs = records(&traces, &metrics);
        let dir = tempfile::tempdir().unwrap();
        let paths = write_overlay_figures(&dir.path().join("cmp"), "paper leak/2", &runs).unwrap();
        assert_eq!(
            crate::plot::files::tests::file_names(&paths),
            ["overlay_paper_leak_2.png", "overlay_paper_leak_2.svg"]
        );
        assert_eq!(decode_png_size(&paths[0]), OVERLAY_SIZE_PX);
        let svg = std::fs::read_to_string(&paths[1]).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for label in [
            "smc-observer",
            "inverse-dynamics",
            "e_ω in rad/s",
            "e_Δp in bar",
            "u_P in –",
            "u_M in –",
            "t in s",
        ] {
            assert!(svg.contains(label), "overlay lacks {label}");
        }
        assert_eq!(svg, overlay_svg("paper leak/2", &runs).unwrap());
        assert_eq!(
            std::fs::read_dir(dir.path().join("cmp")).unwrap().count(),
            2
        );
    }

    #[test]
    fn file_stems_are_sanitized() {
        assert_eq!(overlay_file_stem("paper-leak_2"), "overlay_paper-leak_2");
        assert_eq!(overlay_file_stem("../a b.toml"), "overlay____a_b_toml");
        assert_eq!(overlay_file_stem("Δp"), "overlay__p");
        assert_eq!(overlay_file_stem(""), "overlay_unnamed");
    }

    #[test]
    fn no_runs_empty_and_non_finite_traces_do_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(
            write_overlay_figures(dir.path(), "x", &[]).unwrap().len(),
            2
        );
        let mut bad = rows(1, 200);
        bad[3].omega_rad_s = f64::NAN;
        bad[4].dp_bar = f64::INFINITY;
        bad[5].t_s = f64::NAN;
        bad[6].u_p = f64::NEG_INFINITY;
        let all_nan = vec![
            TraceRow {
                t_s: f64::NAN,
                omega_rad_s: f64::NAN,
                dp_bar: f64::NAN,
                u_p: f64::NAN,
                u_m: f64::NAN,
                ..TraceRow::default()
            };
            10
        ];
        let traces = traces_of(&[Vec::new(), bad, all_nan, vec![TraceRow::default()]]);
        let metrics = Metrics::default();
        let runs = records(&traces, &metrics);
        let paths = write_overlay_figures(dir.path(), "x", &runs).unwrap();
        assert_eq!(decode_png_size(&paths[0]), OVERLAY_SIZE_PX);
        assert!(overlay_svg("x", &runs)
            .unwrap()
            .contains("inverse-dynamics"));
    }

    #[test]
    fn an_outlier_run_is_shown_in_full() {
        let mut traces: Vec<_> = (0..3).map(|k| rows(k, 500)).collect();
        // 1000× the others' error: the range must reach it, not clip it.
        for r in &mut traces[2] {
            r.omega_rad_s = r.omega_ref_rad_s - 100.0 * (r.t_s).sin();
        }
        let metrics = Metrics::default();
        let figure = overlay_figure("paper", &records(&traces_of(&traces), &metrics));
        let (lo, hi) = crate::line_figure::panel_y_range(&figure.content.panels[0]);
        let max = traces[2]
            .iter()
            .map(|r| (r.omega_ref_rad_s - r.omega_rad_s).abs())
            .fold(0.0, f64::max);
        assert!(hi >= max && lo <= -max && (hi + lo).abs() < 1e-9);
    }

    #[test]
    fn the_busiest_line_is_drawn_first() {
        let traces: Vec<_> = [0, 2, 1].iter().map(|&k| rows(k, 1000)).collect();
        let traces = traces_of(&traces);
        let metrics = Metrics::default();
        let runs = records(&traces, &metrics);
        let figure = overlay_figure("paper", &runs);
        let order: Vec<&str> = figure.content.panels[2]
            .series
            .iter()
            .map(|s| s.label.as_str())
            .collect();
        // Chattering of u_P grows with k: runs 1 (k = 2), 2 (k = 1), 0 (k = 0).
        assert_eq!(order, ["smc", "inverse-dynamics", "smc-observer"]);
        let legend: Vec<&str> = figure
            .content
            .legend
            .iter()
            .map(|(l, _)| l.as_str())
            .collect();
        assert_eq!(legend, ["smc-observer", "smc", "inverse-dynamics"]);
    }

    #[test]
    fn many_runs_cycle_the_palette_and_group_by_scenario() {
        assert_eq!(run_style(6).color, run_style(0).color);
        let distinct: std::collections::HashSet<_> = (0..6)
            .map(|i| {
                let c = run_style(i).color;
                (c.0, c.1, c.2)
            })
            .collect();
        assert_eq!(distinct.len(), 6);
        let metrics = Metrics::default();
        let empty = TraceSeries::new(0);
        let rec = |scenario, controller| RunRecord {
            scenario,
            controller,
            trace: &empty,
            metrics: &metrics,
            scenario_toml: "",
            failure: None,
        };
        let runs = [rec("a", "smc"), rec("b", "smc"), rec("a", "pi-scheduled")];
        let groups = group_by_scenario(&runs);
        assert_eq!(groups.len(), 2);
        assert_eq!(groups[0].0, "a");
        let a: Vec<_> = groups[0].1.iter().map(|r| r.controller).collect();
        assert_eq!(a, ["smc", "pi-scheduled"]);
        assert_eq!(groups[1].1.len(), 1);
    }
}
