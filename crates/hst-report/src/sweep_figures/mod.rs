//! The figures of a campaign (`hst sweep`, `hst merge`), as PNG and SVG.
//!
//! | file stem | content |
//! |---|---|
//! | `sweep_histograms` | six panels: the distribution over the `ok` runs of max \|e_ω\|, max \|e_Δp\|, IAE_ω, IAE_Δp and the chattering of u_P and u_M, with the spec's bound as a dashed line where it has one and the median and p95 in the caption |
//! | `sweep_worst_omega_err_max_rad_s`, `sweep_worst_dp_err_max_bar` | one heat map per pair of varied keys: each key binned (a grid key by its values, a log-uniform key in 10 logarithmic bins, any other in 10 linear bins over the values drawn), the colour of a cell the worst (largest) value of the metric over the runs in it, on one colour bar per figure; a cell with a failed run is dark grey, a cell without runs white. Only with two or more varied keys |
//!
//! Both are drawn from the rows of `runs.csv` ([`RowSource`]: in memory or
//! a finished file), so a merged campaign gets the same figures as an
//! unsharded one, byte for byte. The rows are read twice (the ranges, then
//! the bins and cells), never held, so the figures of a campaign of any
//! size take the same memory.
//! Empty, constant or all-failed data give valid figures, never a panic.
//! Rendering and files through [`crate::plot`]: in memory, bundled font,
//! written atomically. Axis and colour-bar descriptions name each metric as
//! [`METRIC_TABLE`] labels it.

use std::path::{Path, PathBuf};

use hst_campaign::sweep::{metric_index, RowSource, Summary, SweepError};
use hst_sim::metrics::METRIC_TABLE;
use plotters::prelude::*;

use crate::plot::files::write_figures;
use crate::plot::target::{figures_svg, Target};
use crate::plot::{Area, Content, Figure, FigureError, Frame};

mod heat_map;
mod histogram;

/// The metrics of the histogram panels, in order.
pub const HISTOGRAM_METRICS: [&str; 6] = [
    "omega_err_max_rad_s",
    "dp_err_max_bar",
    "omega_iae",
    "dp_iae",
    "chatter_u_p_per_s",
    "chatter_u_m_per_s",
];

/// The metrics that get a heat map of their worst case, in order.
pub const HEATMAP_METRICS: [&str; 2] = ["omega_err_max_rad_s", "dp_err_max_bar"];

/// File stem of the histograms.
pub const HISTOGRAM_STEM: &str = "sweep_histograms";

/// File stems of the heat maps, one per [`HEATMAP_METRICS`].
pub const HEATMAP_STEMS: [&str; 2] = [
    "sweep_worst_omega_err_max_rad_s",
    "sweep_worst_dp_err_max_bar",
];

/// Bins per random key on a heat map.
pub const HEATMAP_BINS: usize = 10;

/// Writes the histograms and, with two or more varied keys, the heat maps
/// into `dir` (created if missing) as PNG and SVG; returns the paths, PNG
/// then SVG per figure.
pub fn write_sweep_figures(
    dir: &Path,
    runs: &dyn RowSource,
    summary: &Summary,
) -> Result<Vec<PathBuf>, FigureError> {
    write_figures(dir, &figures(runs, summary)?)
}

/// The same figures as SVG markup, `(stem, svg)`, without writing files.
pub fn sweep_figures_svg(
    runs: &dyn RowSource,
    summary: &Summary,
) -> Result<Vec<(&'static str, String)>, FigureError> {
    figures_svg(&figures(runs, summary)?)
}

/// What a figure shows.
enum Body {
    Histograms(Vec<histogram::Histogram>),
    HeatMap(heat_map::HeatMap),
}

/// One figure of a campaign: plain data, independent of the backend.
type SweepFigure = Figure<Body>;

const TITLE_FONT_PX: u32 = 20;

/// A figure named `stem`, with the campaign figures' title font.
fn sweep_figure(stem: &'static str, title: String, size_px: (u32, u32), body: Body) -> SweepFigure {
    Figure {
        frame: Frame {
            name: stem,
            size_px,
            title,
            title_font_px: TITLE_FONT_PX,
        },
        content: body,
    }
}

impl Content for Body {
    fn draw<DB: DrawingBackend>(&self, body: &Area<DB>, target: Target) -> Result<(), String> {
        match self {
            Body::Histograms(panels) => histogram::draw_histograms(body, panels, target),
            Body::HeatMap(map) => heat_map::draw_heat_map(body, map, target),
        }
    }
}

/// The figures of `runs`, of which `summary` is the summary.
fn figures(runs: &dyn RowSource, summary: &Summary) -> Result<Vec<SweepFigure>, SweepError> {
    let layout = runs.layout();
    let maps = layout.keys.len() >= 2;
    // First pass: the ranges of the histograms and of the heat maps' axes.
    let mut ranges = histogram::Ranges::new();
    let mut axes = heat_map::AxisRanges::new(layout);
    runs.for_each_row(&mut |r| {
        ranges.add(r);
        if maps {
            axes.add(r);
        }
        Ok(())
    })?;
    // Second pass: the bins and the cells.
    let mut bins = ranges.bins(layout, summary);
    let axes = axes.binnings(layout);
    let mut cells: Vec<heat_map::Cells> = if maps {
        HEATMAP_METRICS
            .iter()
            .map(|m| heat_map::Cells::new(&axes, m))
            .collect()
    } else {
        Vec::new()
    };
    runs.for_each_row(&mut |r| {
        bins.add(r);
        cells.iter_mut().for_each(|c| c.add(r));
        Ok(())
    })?;
    let mut figs = vec![bins.figure(summary)];
    for (c, stem) in cells.into_iter().zip(HEATMAP_STEMS) {
        figs.push(c.figure(stem, summary.runs));
    }
    Ok(figs)
}

/// The column of metric `name` in the rows of `runs.csv` and its axis
/// description (`max |e_ω| in rad/s`).
fn metric_column(name: &str) -> (usize, String) {
    let j = metric_index(name).unwrap_or(0);
    let metric = &METRIC_TABLE[j];
    (j, format!("{} in {}", metric.axis_label, metric.unit))
}

/// Three significant digits, in exponent form when far from 1.
fn sig(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.2e}")
    } else {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::files::tests::file_names as names;
    use hst_campaign::sweep::{
        AxisScale, KeyAxis, Layout, RunRow, RunStatus, SweepRuns, N_METRICS,
    };

    fn runs(keys: Vec<KeyAxis>, n: usize, with_failed: bool) -> SweepRuns {
        let rows = (0..n)
            .map(|i| {
                let failed = with_failed && i % 5 == 0;
                RunRow {
                    index: i as u64,
                    seed: i as u64,
                    values: keys
                        .iter()
                        .enumerate()
                        .map(|(k, key)| match &key.scale {
                            AxisScale::Categories(l) => l[i % l.len()].clone(),
                            AxisScale::Log => {
                                format!("{}", 0.5 * 1.01f64.powi((i * (k + 1)) as i32 % 100))
                            }
                            AxisScale::Linear => {
                                format!("{}", ((i * 7 + k * 3) % 13) as f64 / 10.0)
                            }
                        })
                        .collect(),
                    status: if failed {
                        RunStatus::Diverged
                    } else {
                        RunStatus::Ok
                    },
                    metrics: (!failed).then(|| {
                        let mut m = [0.0; N_METRICS];
                        for (j, v) in m.iter_mut().enumerate() {
                            *v = (i as f64 * 0.37 + j as f64).sin().abs() + 0.01;
                        }
                        m
                    }),
                    error: if failed {
                        "diverged".into()
                    } else {
                        String::new()
                    },
                }
            })
            .collect();
        SweepRuns {
            layout: Layout {
                keys,
                bounds: vec![("omega_err_max_rad_s".into(), 0.5), ("dp_iae".into(), 1e9)],
            },
            rows,
        }
    }

    /// Writes the figures of `r` into a new folder: the folder and the paths.
    fn write(r: &SweepRuns) -> (tempfile::TempDir, Vec<PathBuf>) {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_sweep_figures(dir.path(), r, &Summary::of(r).unwrap()).unwrap();
        (dir, paths)
    }

    fn keys(n: usize) -> Vec<KeyAxis> {
        [
            KeyAxis {
                name: "truth.scale.vehicle_mass_kg".into(),
                scale: AxisScale::Linear,
            },
            KeyAxis {
                name: "truth.scale.pump_time_constant_s".into(),
                scale: AxisScale::Log,
            },
            KeyAxis {
                name: "controller.sample_time_s".into(),
                scale: AxisScale::Categories(vec!["0.001".into(), "0.002".into()]),
            },
        ]
        .into_iter()
        .take(n)
        .collect()
    }

    #[test]
    fn writes_histograms_and_a_heat_map_per_metric() {
        let r = runs(keys(3), 300, true);
        let (dir, paths) = write(&r);
        assert_eq!(
            names(&paths),
            [
                "sweep_histograms.png",
                "sweep_histograms.svg",
                "sweep_worst_omega_err_max_rad_s.png",
                "sweep_worst_omega_err_max_rad_s.svg",
                "sweep_worst_dp_err_max_bar.png",
                "sweep_worst_dp_err_max_bar.svg",
            ]
        );
        for p in &paths {
            assert!(
                std::fs::metadata(p).unwrap().len() > 1000,
                "{}",
                p.display()
            );
        }
        let svg =
            std::fs::read_to_string(dir.path().join("sweep_worst_dp_err_max_bar.svg")).unwrap();
        for label in [
            "truth.scale.vehicle_mass_kg",
            "controller.sample_time_s",
            "max |e_Δp| in bar",
        ] {
            assert!(svg.contains(label), "{label} missing");
        }
        // the same rows give the same bytes
        let (_again, again) = write(&r);
        for (p, q) in paths.iter().zip(&again) {
            assert_eq!(std::fs::read(p).unwrap(), std::fs::read(q).unwrap());
        }
    }

    #[test]
    fn one_varied_key_gives_no_heat_map_and_degenerate_data_no_panic() {
        let (_dir, paths) = write(&runs(keys(1), 50, false));
        assert_eq!(
            names(&paths),
            ["sweep_histograms.png", "sweep_histograms.svg"]
        );
        // no rows at all, every run failed, no varied key
        let mut all_failed = runs(keys(2), 5, true);
        for row in &mut all_failed.rows {
            row.metrics = None;
            row.status = RunStatus::Failed;
        }
        for r in [
            runs(keys(3), 0, false),
            all_failed,
            runs(keys(0), 10, false),
        ] {
            write(&r);
        }
        // constant values
        let mut constant = runs(keys(3), 20, false);
        for row in &mut constant.rows {
            row.values = vec!["1".into(), "2".into(), "0.001".into()];
            row.metrics = Some([0.0; N_METRICS]);
        }
        write(&constant);
    }

    #[test]
    fn the_figures_name_metrics_of_the_table() {
        for name in HISTOGRAM_METRICS.iter().chain(&HEATMAP_METRICS) {
            assert!(metric_index(name).is_some(), "{name}");
        }
        assert_eq!(metric_column("dp_iae").1, "IAE_Δp in bar·s");
        assert_eq!(
            metric_column("chatter_u_m_per_s").1,
            "chattering of u_M in 1/s"
        );
    }

    #[test]
    fn svg_strings_are_the_files_contents() {
        let r = runs(keys(2), 40, true);
        let (_dir, paths) = write(&r);
        let svgs = sweep_figures_svg(&r, &Summary::of(&r).unwrap()).unwrap();
        let stems: Vec<&str> = svgs.iter().map(|(stem, _)| *stem).collect();
        assert_eq!(stems, [HISTOGRAM_STEM, HEATMAP_STEMS[0], HEATMAP_STEMS[1]]);
        for ((_, svg), path) in svgs.iter().zip(paths.iter().skip(1).step_by(2)) {
            assert_eq!(*svg, std::fs::read_to_string(path).unwrap());
        }
    }

    #[test]
    fn significant_digits() {
        assert_eq!(sig(0.08234), "0.0823");
        assert_eq!(sig(1.5), "1.50");
        assert_eq!(sig(123.4), "123");
        assert_eq!(sig(2e-6), "2.00e-6");
        assert_eq!(sig(0.0), "0");
    }
}
