//! The figures of a campaign (`hst sweep`, `hst merge`), as PNG and SVG.
//!
//! | file stem | content |
//! |---|---|
//! | `sweep_histograms` | six panels: the distribution over the `ok` runs of max \|e_ω\|, max \|e_Δp\|, IAE_ω, IAE_Δp and the chattering of u_P and u_M, with the spec's bound as a dashed line where it has one and the median and p95 in the caption |
//! | `sweep_worst_omega_err_max_rad_s`, `sweep_worst_dp_err_max_bar` | one heat map per pair of varied keys: each key binned (a grid key by its values, a log-uniform key in 10 logarithmic bins, any other in 10 linear bins over the values drawn), the colour of a cell the worst (largest) value of the metric over the runs in it, on one colour bar per figure; a cell with a failed run is dark grey, a cell without runs white. Only with two or more varied keys |
//!
//! Both are drawn from the rows of `runs.csv` ([`SweepRuns`]), so a merged
//! campaign gets the same figures as an unsharded one, byte for byte.
//! Empty, constant or all-failed data give valid figures, never a panic.
//! Rendering and files as in [`crate::figures`]: in memory, bundled font,
//! written atomically.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use hst_sim::sweep::{metric_index, AxisScale, KeyAxis, Summary, SweepRuns};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::figures::{create_dir, encode_png, ensure_font, FigureError, FONT};
use hst_sim::atomic::write_atomic;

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

const HIST_SIZE_PX: (u32, u32) = (1200, 800);
const BAR_COLOR: RGBColor = RGBColor(0, 90, 181);
const BOUND_COLOR: RGBColor = RGBColor(220, 50, 32);
const FAILED_COLOR: RGBColor = RGBColor(70, 70, 70);

/// An axis label and unit for a metric.
fn metric_label(name: &str) -> &'static str {
    match name {
        "omega_err_max_rad_s" => "max |e_ω| in rad/s",
        "omega_err_rms_rad_s" => "RMS e_ω in rad/s",
        "omega_iae" => "IAE_ω in rad",
        "dp_err_max_bar" => "max |e_Δp| in bar",
        "dp_err_rms_bar" => "RMS e_Δp in bar",
        "dp_iae" => "IAE_Δp in bar·s",
        "chatter_u_p_per_s" => "chattering of u_P in 1/s",
        "chatter_u_m_per_s" => "chattering of u_M in 1/s",
        "effort_u_p" => "RMS u_P",
        "effort_u_m" => "RMS u_M",
        "q_u_err_rms_m3_s" => "RMS error of q_U in m³/s",
        "tau_u_err_rms_nm" => "RMS error of τ_U in N·m",
        _ => "value",
    }
}

/// Writes the histograms and, with two or more varied keys, the heat maps
/// into `dir` (created if missing) as PNG and SVG; returns the paths, PNG
/// then SVG per figure.
pub fn write_sweep_figures(
    dir: &Path,
    runs: &SweepRuns,
    summary: &Summary,
) -> Result<Vec<PathBuf>, FigureError> {
    ensure_font()?;
    create_dir(dir)?;
    let mut written = Vec::new();
    for fig in figures(runs, summary) {
        let png = render(&fig, Target::Png)?;
        written.push(write_file(dir, fig.stem, "png", &png)?);
        let svg = render(&fig, Target::Svg)?;
        written.push(write_file(dir, fig.stem, "svg", &svg)?);
    }
    Ok(written)
}

/// The same figures as SVG markup, `(stem, svg)`, without writing files.
pub fn sweep_figures_svg(
    runs: &SweepRuns,
    summary: &Summary,
) -> Result<Vec<(&'static str, String)>, FigureError> {
    ensure_font()?;
    figures(runs, summary)
        .iter()
        .map(|fig| {
            let svg = render(fig, Target::Svg)?;
            Ok((fig.stem, String::from_utf8_lossy(&svg).into_owned()))
        })
        .collect()
}

fn write_file(dir: &Path, stem: &str, ext: &str, bytes: &[u8]) -> Result<PathBuf, FigureError> {
    let path = dir.join(format!("{stem}.{ext}"));
    write_atomic(&path, bytes).map_err(|source| FigureError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

// ---------------------------------------------------------------------------
// Figure descriptions: plain data.

struct Histogram {
    caption: String,
    x_desc: &'static str,
    /// Bin edges lo, hi and the counts.
    lo: f64,
    hi: f64,
    counts: Vec<u64>,
    bound: Option<f64>,
}

/// One binned axis of a heat map.
struct Binning {
    name: String,
    /// Cells; a category axis has one per value.
    n: usize,
    kind: BinKind,
}

enum BinKind {
    Categories(Vec<String>),
    Linear { lo: f64, hi: f64 },
    Log { lo: f64, hi: f64 },
}

struct HeatPanel {
    x: usize,
    y: usize,
    /// Row-major over (iy, ix): worst value, a failed run in the cell.
    cells: Vec<(Option<f64>, bool)>,
}

struct HeatMap {
    colour_desc: &'static str,
    /// Colours by log10 of the value (worst cases spanning more than a decade).
    log_colour: bool,
    axes: Vec<Binning>,
    panels: Vec<HeatPanel>,
    range: (f64, f64),
}

enum Body {
    Histograms(Vec<Histogram>),
    HeatMap(HeatMap),
}

struct Fig {
    stem: &'static str,
    title: String,
    size: (u32, u32),
    body: Body,
}

fn figures(runs: &SweepRuns, summary: &Summary) -> Vec<Fig> {
    let mut figs = vec![histograms(runs, summary)];
    if runs.layout.keys.len() >= 2 {
        for (metric, stem) in HEATMAP_METRICS.iter().zip(HEATMAP_STEMS) {
            figs.push(heat_map(runs, metric, stem));
        }
    }
    figs
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A range that is never empty.
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo != 0.0 { 0.05 * lo.abs() } else { 0.5 };
        (lo - pad, hi + pad)
    }
}

fn histograms(runs: &SweepRuns, summary: &Summary) -> Fig {
    let panels = HISTOGRAM_METRICS
        .iter()
        .map(|name| {
            let j = metric_index(name).unwrap_or(0);
            let values: Vec<f64> = runs
                .rows
                .iter()
                .filter_map(|r| r.metrics.map(|m| m[j]))
                .filter(|v| v.is_finite())
                .collect();
            let bound = runs
                .layout
                .bounds
                .iter()
                .find(|(m, _)| m == name)
                .map(|(_, b)| *b);
            let stats = summary
                .metrics
                .0
                .iter()
                .find(|(m, _)| m == name)
                .and_then(|(_, s)| s.as_ref());
            let mut caption = match stats {
                Some(s) => format!("median {}, p95 {}", sig(s.median), sig(s.p95)),
                None => String::new(),
            };
            let (mut lo, mut hi) = finite_range(values.iter().copied()).unwrap_or((0.0, 1.0));
            // Show the bound when it is near the data (within one more span).
            let bound = bound.filter(|b| b.is_finite());
            let shown = bound.filter(|b| {
                let span = (hi - lo).max(hi.abs() * 0.1).max(1e-12);
                *b >= lo - span && *b <= hi + span
            });
            if let Some(b) = bound {
                let k = summary
                    .bounds
                    .0
                    .iter()
                    .find(|(m, _)| m == name)
                    .and_then(|(_, s)| s.fraction);
                caption.push_str(&format!(
                    "; {} ≤ {}",
                    k.map(|f| format!("{:.1} %", 100.0 * f))
                        .unwrap_or_else(|| "-".into()),
                    sig(b)
                ));
            }
            if let Some(b) = shown {
                lo = lo.min(b);
                hi = hi.max(b);
            }
            let (lo, hi) = widen(lo, hi);
            let n_bins = ((values.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
            let mut counts = vec![0u64; n_bins];
            let w = (hi - lo) / n_bins as f64;
            for v in &values {
                let i = (((v - lo) / w).floor().max(0.0) as usize).min(n_bins - 1);
                counts[i] += 1;
            }
            Histogram {
                caption,
                x_desc: metric_label(name),
                lo,
                hi,
                counts,
                bound: shown,
            }
        })
        .collect();
    Fig {
        stem: HISTOGRAM_STEM,
        title: format!(
            "hst sweep: {} runs, {} ok, {} failed; distributions over the ok runs",
            summary.runs, summary.ok, summary.failed
        ),
        size: HIST_SIZE_PX,
        body: Body::Histograms(panels),
    }
}

fn binning(runs: &SweepRuns, j: usize, key: &KeyAxis) -> Binning {
    let values = || {
        runs.rows
            .iter()
            .filter_map(|r| r.values.get(j)?.parse::<f64>().ok())
    };
    let kind = match &key.scale {
        AxisScale::Categories(labels) => BinKind::Categories(labels.clone()),
        AxisScale::Log => match finite_range(values().filter(|v| *v > 0.0)) {
            Some((lo, hi)) if hi > lo => BinKind::Log { lo, hi },
            Some((lo, _)) => BinKind::Log {
                lo: lo / 1.05,
                hi: lo * 1.05,
            },
            None => BinKind::Linear { lo: 0.0, hi: 1.0 },
        },
        AxisScale::Linear => {
            let (lo, hi) = finite_range(values()).unwrap_or((0.0, 1.0));
            let (lo, hi) = widen(lo, hi);
            BinKind::Linear { lo, hi }
        }
    };
    let n = match &kind {
        BinKind::Categories(l) => l.len().max(1),
        _ => HEATMAP_BINS,
    };
    Binning {
        name: key.name.clone(),
        n,
        kind,
    }
}

impl Binning {
    /// The cell of a value as written in `runs.csv`.
    fn cell(&self, text: &str) -> Option<usize> {
        let frac = |t: f64| ((t * self.n as f64).floor().max(0.0) as usize).min(self.n - 1);
        match &self.kind {
            BinKind::Categories(labels) => labels.iter().position(|l| l == text),
            BinKind::Linear { lo, hi } => {
                let v: f64 = text.parse().ok().filter(|v: &f64| v.is_finite())?;
                Some(frac((v - lo) / (hi - lo)))
            }
            BinKind::Log { lo, hi } => {
                let v: f64 = text
                    .parse()
                    .ok()
                    .filter(|v: &f64| *v > 0.0 && v.is_finite())?;
                Some(frac((v / lo).ln() / (hi / lo).ln()))
            }
        }
    }

    /// Cell i spans [i − offset, i + 1 − offset]: category labels sit on
    /// integer ticks at the cells' centres, bin edges on integer ticks.
    fn offset(&self) -> f64 {
        match self.kind {
            BinKind::Categories(_) => 0.5,
            _ => 0.0,
        }
    }

    fn range(&self) -> (f64, f64) {
        (-self.offset(), self.n as f64 - self.offset())
    }

    fn label(&self, p: f64) -> String {
        match &self.kind {
            BinKind::Categories(labels) => {
                let i = p.round();
                if (p - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                    labels[i as usize].clone()
                } else {
                    String::new()
                }
            }
            BinKind::Linear { lo, hi } => sig(lo + (hi - lo) * p / self.n as f64),
            BinKind::Log { lo, hi } => sig(lo * (hi / lo).powf(p / self.n as f64)),
        }
    }

    fn ticks(&self) -> usize {
        match self.kind {
            BinKind::Categories(_) => self.n.min(12),
            _ => 6,
        }
    }
}

fn heat_map(runs: &SweepRuns, metric: &str, stem: &'static str) -> Fig {
    let j = metric_index(metric).unwrap_or(0);
    let axes: Vec<Binning> = runs
        .layout
        .keys
        .iter()
        .enumerate()
        .map(|(k, key)| binning(runs, k, key))
        .collect();
    let mut panels = Vec::new();
    for x in 0..axes.len() {
        for y in x + 1..axes.len() {
            let (ax, ay) = (&axes[x], &axes[y]);
            let mut cells = vec![(None::<f64>, false); ax.n * ay.n];
            for r in &runs.rows {
                let (Some(ix), Some(iy)) = (
                    r.values.get(x).and_then(|v| ax.cell(v)),
                    r.values.get(y).and_then(|v| ay.cell(v)),
                ) else {
                    continue;
                };
                let cell = &mut cells[iy * ax.n + ix];
                match r.metrics.map(|m| m[j]).filter(|v| v.is_finite()) {
                    Some(v) => cell.0 = Some(cell.0.map_or(v, |w: f64| w.max(v))),
                    None => cell.1 = true,
                }
            }
            panels.push(HeatPanel { x, y, cells });
        }
    }
    let range = finite_range(
        panels
            .iter()
            .flat_map(|p| p.cells.iter().filter_map(|c| c.0)),
    )
    .map(|(lo, hi)| widen(lo, hi))
    .unwrap_or((0.0, 1.0));
    let log_colour = range.0 > 0.0 && range.1 / range.0 > 10.0;
    let cols = (panels.len() as f64).sqrt().ceil().max(1.0) as u32;
    let rows = (panels.len() as u32).div_ceil(cols).max(1);
    Fig {
        stem,
        title: format!(
            "Worst case of {metric} over each pair of varied keys ({} runs; dark grey: a run failed)",
            runs.rows.len()
        ),
        size: ((cols * 400 + 140).max(900), rows * 360 + 70),
        body: Body::HeatMap(HeatMap {
            colour_desc: metric_label(metric),
            axes,
            panels,
            range,
            log_colour,
        }),
    }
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

/// Viridis, sampled at nine points and interpolated linearly.
fn viridis(t: f64) -> RGBColor {
    const C: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (C.len() - 1) as f64;
    let i = (s.floor() as usize).min(C.len() - 2);
    let f = s - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (C[i], C[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

// ---------------------------------------------------------------------------
// Rendering.

#[derive(Clone, Copy, PartialEq)]
enum Target {
    Png,
    Svg,
}

impl Target {
    /// As in `figures`: plotters' bitmap text drops a glyph's left side
    /// bearing, so the PNG gets en spaces to keep word gaps visible.
    fn text(self, s: &str) -> Cow<'_, str> {
        match self {
            Target::Png if s.contains(' ') => Cow::Owned(s.replace(' ', "\u{2002}")),
            _ => Cow::Borrowed(s),
        }
    }
}

fn render(fig: &Fig, target: Target) -> Result<Vec<u8>, FigureError> {
    let (w, h) = fig.size;
    let draw_err = |message: String| FigureError::Draw {
        figure: fig.stem,
        message,
    };
    match target {
        Target::Png => {
            let mut rgb = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
                draw(&root, fig, target)
                    .and_then(|()| root.present().map_err(|e| e.to_string()))
                    .map_err(draw_err)?;
            }
            encode_png(&rgb, w, h).map_err(|e| FigureError::PngEncode {
                figure: fig.stem,
                message: e.to_string(),
            })
        }
        Target::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                draw(&root, fig, target)
                    .and_then(|()| root.present().map_err(|e| e.to_string()))
                    .map_err(draw_err)?;
            }
            Ok(svg.into_bytes())
        }
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Fig,
    target: Target,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root
        .titled(
            &target.text(&fig.title),
            (FONT, 20).into_font().color(&BLACK),
        )
        .map_err(|e| e.to_string())?;
    match &fig.body {
        Body::Histograms(panels) => {
            let areas = body.split_evenly((2, 3));
            for (area, h) in areas.iter().zip(panels) {
                draw_histogram(area, h, target)?;
            }
        }
        Body::HeatMap(map) => draw_heat_map(&body, map, target)?,
    }
    Ok(())
}

fn draw_histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    h: &Histogram,
    target: Target,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let top = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.1;
    let mut chart = ChartBuilder::on(area)
        .caption(target.text(&h.caption), (FONT, 15))
        .margin(8)
        .margin_right(18)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(h.lo..h.hi, 0.0..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(target.text(h.x_desc))
        .y_desc(target.text("runs"))
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v| sig(*v))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 14))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)?;
    let n = h.counts.len().max(1);
    let w = (h.hi - h.lo) / n as f64;
    chart
        .draw_series(
            h.counts
                .iter()
                .enumerate()
                .filter(|(_, c)| **c > 0)
                .map(|(i, c)| {
                    let x0 = h.lo + i as f64 * w;
                    Rectangle::new(
                        [(x0, 0.0), (x0 + w, *c as f64)],
                        BAR_COLOR.mix(0.8).filled(),
                    )
                }),
        )
        .map_err(err)?;
    if let Some(b) = h.bound {
        chart
            .draw_series(DashedLineSeries::new(
                [(b, 0.0), (b, top)],
                8,
                5,
                BOUND_COLOR.stroke_width(2),
            ))
            .map_err(err)?;
    }
    if h.counts.iter().all(|c| *c == 0) {
        let (w, hgt) = area.dim_in_pixel();
        area.draw(&Text::new(
            target.text("no successful run").into_owned(),
            (w as i32 / 2, hgt as i32 / 2),
            (FONT, 16)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(err)?;
    }
    Ok(())
}

fn draw_heat_map<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    map: &HeatMap,
    target: Target,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (w, _) = body.dim_in_pixel();
    let (plots, bar) = body.split_horizontally(w.saturating_sub(140));
    let n = map.panels.len().max(1);
    let cols = (n as f64).sqrt().ceil().max(1.0) as usize;
    let rows = n.div_ceil(cols);
    let areas = plots.split_evenly((rows, cols));
    // Colour coordinate: the value, or its log10.
    let c = |v: f64| if map.log_colour { v.log10() } else { v };
    let (lo, hi) = (c(map.range.0), c(map.range.1));
    for (area, p) in areas.iter().zip(&map.panels) {
        let (ax, ay) = (&map.axes[p.x], &map.axes[p.y]);
        let (x0, x1) = ax.range();
        let (y0, y1) = ay.range();
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .margin_right(16)
            .x_label_area_size(44)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(target.text(&ax.name))
            .y_desc(target.text(&ay.name))
            .x_labels(ax.ticks() + 1)
            .y_labels(ay.ticks() + 1)
            .x_label_formatter(&|v| ax.label(*v))
            .y_label_formatter(&|v| ay.label(*v))
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(err)?;
        let (ox, oy) = (ax.offset(), ay.offset());
        chart
            .draw_series(
                p.cells
                    .iter()
                    .enumerate()
                    .filter_map(|(k, (worst, failed))| {
                        let (ix, iy) = ((k % ax.n) as f64, (k / ax.n) as f64);
                        let colour = if *failed {
                            FAILED_COLOR
                        } else {
                            viridis((c((*worst)?) - lo) / (hi - lo))
                        };
                        Some(Rectangle::new(
                            [(ix - ox, iy - oy), (ix + 1.0 - ox, iy + 1.0 - oy)],
                            colour.filled(),
                        ))
                    }),
            )
            .map_err(err)?;
    }
    if map.panels.is_empty() {
        return Ok(());
    }
    // The colour bar.
    let mut chart = ChartBuilder::on(&bar)
        .margin_top(30)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(target.text(&format!(
            "worst {}{}",
            map.colour_desc,
            if map.log_colour { " (log scale)" } else { "" }
        )))
        .y_labels(8)
        .y_label_formatter(&|v| sig(if map.log_colour { 10f64.powf(*v) } else { *v }))
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(err)?;
    const STEPS: usize = 64;
    let dy = (hi - lo) / STEPS as f64;
    chart
        .draw_series((0..STEPS).map(|i| {
            let y = lo + i as f64 * dy;
            Rectangle::new(
                [(0.0, y), (1.0, y + dy)],
                viridis((i as f64 + 0.5) / STEPS as f64).filled(),
            )
        }))
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use hst_sim::sweep::{Layout, RunRow, RunStatus, N_METRICS};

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

    fn names(paths: &[PathBuf]) -> Vec<String> {
        paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    }

    #[test]
    fn writes_histograms_and_a_heat_map_per_metric() {
        let dir = tempfile::tempdir().unwrap();
        let r = runs(keys(3), 300, true);
        let paths = write_sweep_figures(dir.path(), &r, &Summary::of(&r)).unwrap();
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
        let again = tempfile::tempdir().unwrap();
        write_sweep_figures(again.path(), &r, &Summary::of(&r)).unwrap();
        for p in &paths {
            let name = p.file_name().unwrap();
            assert_eq!(
                std::fs::read(p).unwrap(),
                std::fs::read(again.path().join(name)).unwrap()
            );
        }
    }

    #[test]
    fn one_varied_key_gives_no_heat_map_and_degenerate_data_no_panic() {
        let dir = tempfile::tempdir().unwrap();
        let r = runs(keys(1), 50, false);
        let paths = write_sweep_figures(dir.path(), &r, &Summary::of(&r)).unwrap();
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
            let d = tempfile::tempdir().unwrap();
            write_sweep_figures(d.path(), &r, &Summary::of(&r)).unwrap();
        }
        // constant values
        let mut constant = runs(keys(3), 20, false);
        for row in &mut constant.rows {
            row.values = vec!["1".into(), "2".into(), "0.001".into()];
            row.metrics = Some([0.0; N_METRICS]);
        }
        let d = tempfile::tempdir().unwrap();
        write_sweep_figures(d.path(), &constant, &Summary::of(&constant)).unwrap();
    }

    #[test]
    fn significant_digits_and_colours() {
        assert_eq!(sig(0.08234), "0.0823");
        assert_eq!(sig(1.5), "1.50");
        assert_eq!(sig(123.4), "123");
        assert_eq!(sig(2e-6), "2.00e-6");
        assert_eq!(sig(0.0), "0");
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }
}
