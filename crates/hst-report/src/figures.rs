//! The paper's Fig. 5–9 drawn from an hst run, as PNG and SVG.
//!
//! [`write_paper_figures`] takes the [`TraceRow`]s of one run and writes one
//! PNG (1200×800 px) and one SVG per figure into a directory:
//!
//! | file stem | paper | panels |
//! |---|---|---|
//! | `fig5_references` | Fig. 5 | desired motor speed ω_Md and its first two time derivatives (left column, rad/s, rad/s², rad/s³); desired pressure difference Δp_d (eq. 43) and its first two derivatives (eq. 44–45) (right column, bar, bar/s, bar/s²) |
//! | `fig6_disturbances` | Fig. 6 | lumped disturbance torque τ_U, true vs observer estimate (N·m, upper); lumped leakage flow q_U, true vs estimate (L/min, lower) |
//! | `fig7_tracking` | Fig. 7 | Δp with Δp_d (bar); ω_M with ω_Md (rad/s); tracking errors e_Δp = Δp_d − Δp (bar) and e_ω = ω_Md − ω_M (rad/s) |
//! | `fig8_tilt_angles` | Fig. 8 | normalised tilt angles α̃_P and α̃_M of pump and motor, each with its valve command u_P, u_M drawn thin and light behind it |
//! | `fig9_extra_leakage` | Fig. 9 | q_U true vs estimate with a dashed marker at the onset of the extra leakage (L/min); e_ω (rad/s); e_Δp (bar) — only when the run had an extra leakage |
//!
//! [`paper_figures_svg`] gives the same figures as SVG strings, without
//! writing files (for the HTML report of [`crate::html`]). The comparison
//! figures of several controllers on one scenario are in [`crate::overlay`];
//! both share this module's drawing code.
//!
//! The plant side is the simulated *true* state (`omega_rad_s`, `dp_bar`),
//! not the noisy measurements. Leakage flows are converted from m³/s to
//! L/min (1 m³/s = 60 000 L/min) for plotting only; the axis label says so.
//!
//! Rendering happens in memory (`BitMapBackend::with_buffer`, encoded with the
//! `png` crate; `SVGBackend::with_string`), and each file is written with
//! [`write_atomic`], so a crash never leaves a half-written figure. Text uses
//! the bundled DejaVu Sans (`assets/DejaVuSans.ttf`, registered once as the
//! `"sans-serif"` family), so no system fonts are needed.
//!
//! Labels spell derivatives as d/dt (dω_Md/dt rather than a dot) and write
//! the normalised tilt angles α̃_P, α̃_M as α_P, α_M: plotters' bitmap text
//! renderer cannot place combining accents over a letter.
//!
//! Long series are reduced to at most [`MAX_POINTS_PER_SERIES`] points by
//! keeping the minimum and the maximum of each time bucket, which keeps the
//! envelope of chattering signals visible. Non-finite samples are skipped.

use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use hst_sim::trace::TraceRow;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

use hst_sim::atomic::write_atomic;

/// File stems of the paper's figures, in order (Fig. 5 … Fig. 9).
pub const PAPER_FIGURE_STEMS: [&str; 5] = [
    "fig5_references",
    "fig6_disturbances",
    "fig7_tracking",
    "fig8_tilt_angles",
    "fig9_extra_leakage",
];

/// Size of the PNG figures in pixels (the SVGs use the same user units).
pub const FIGURE_SIZE_PX: (u32, u32) = (1200, 800);

/// Upper bound on the points drawn per series after min/max decimation.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// Cubic metres per second to litres per minute.
const M3_S_TO_L_MIN: f64 = 60_000.0;

/// Font family used for all text; registered from the bundled TTF.
pub(crate) const FONT: &str = "sans-serif";

const TITLE_FONT_PX: u32 = 22;
const CAPTION_FONT_PX: u32 = 16;
const AXIS_DESC_FONT_PX: u32 = 14;
const TICK_FONT_PX: u32 = 12;
const LEGEND_FONT_PX: u32 = 13;

// A colour-blind-safe pair (blue / vermillion) plus neutrals.
const TRUE_COLOR: RGBColor = RGBColor(0, 90, 181);
const ESTIMATE_COLOR: RGBColor = RGBColor(220, 50, 32);
const REFERENCE_COLOR: RGBColor = RGBColor(230, 159, 0);
const COMMAND_COLOR: RGBColor = RGBColor(170, 170, 170);
const MARKER_COLOR: RGBColor = RGBColor(40, 40, 40);

/// What can go wrong while writing figures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// Creating the output directory or writing a figure file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Plotters failed while drawing a figure.
    #[error("cannot draw figure {figure}: {message}")]
    Draw {
        figure: &'static str,
        message: String,
    },
    /// The rendered bitmap could not be encoded as PNG.
    #[error("cannot encode figure {figure} as PNG: {message}")]
    PngEncode {
        figure: &'static str,
        message: String,
    },
    /// The bundled font could not be registered with plotters.
    #[error("cannot register the bundled font: {message}")]
    Font { message: String },
}

/// Writes the paper's Fig. 5–8, and Fig. 9 when `extra_leakage_at_s` is
/// `Some`, as `{stem}.png` and `{stem}.svg` into `dir` (created if missing).
///
/// `extra_leakage_at_s` is the onset of the additional leakage in seconds;
/// Fig. 9 marks it with a vertical dashed line. Returns the paths written, PNG
/// then SVG for each figure in order. Empty, constant or partly non-finite
/// data give valid (if uninformative) figures rather than a panic.
pub fn write_paper_figures(
    dir: &Path,
    rows: &[TraceRow],
    extra_leakage_at_s: Option<f64>,
) -> Result<Vec<PathBuf>, FigureError> {
    ensure_font()?;
    create_dir(dir)?;
    let figures = paper_figures(rows, extra_leakage_at_s);
    let t_range = time_range(rows.iter().map(|r| r.t_s));

    let mut written = Vec::with_capacity(2 * figures.len());
    for figure in &figures {
        written.extend(write_png_and_svg(dir, figure.stem, figure, t_range)?);
    }
    Ok(written)
}

/// The same figures as [`write_paper_figures`], as `(stem, SVG markup)` in
/// the same order, without touching the file system: for embedding in an
/// HTML report. The markup is exactly what `{stem}.svg` would contain (it
/// starts with `<svg`, no XML prolog).
pub fn paper_figures_svg(
    rows: &[TraceRow],
    extra_leakage_at_s: Option<f64>,
) -> Result<Vec<(&'static str, String)>, FigureError> {
    ensure_font()?;
    let t_range = time_range(rows.iter().map(|r| r.t_s));
    paper_figures(rows, extra_leakage_at_s)
        .iter()
        .map(|figure| Ok((figure.stem, render_svg(figure, t_range)?)))
        .collect()
}

/// Fig. 5–8, and Fig. 9 when `extra_leakage_at_s` is `Some`.
fn paper_figures(rows: &[TraceRow], extra_leakage_at_s: Option<f64>) -> Vec<Figure> {
    let mut figures = vec![fig5(rows), fig6(rows), fig7(rows), fig8(rows)];
    if let Some(t_s) = extra_leakage_at_s {
        figures.push(fig9(rows, t_s));
    }
    figures
}

/// Creates `dir` and its parents if missing.
pub(crate) fn create_dir(dir: &Path) -> Result<(), FigureError> {
    std::fs::create_dir_all(dir).map_err(|source| FigureError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Renders `figure` and writes `{file_stem}.png` and `{file_stem}.svg` into
/// `dir` (which must exist); returns the two paths, PNG first.
pub(crate) fn write_png_and_svg(
    dir: &Path,
    file_stem: &str,
    figure: &Figure,
    t_range: (f64, f64),
) -> Result<[PathBuf; 2], FigureError> {
    let png = render_png(figure, t_range)?;
    let png_path = write_file(dir, file_stem, "png", &png)?;
    let svg = render_svg(figure, t_range)?;
    let svg_path = write_file(dir, file_stem, "svg", svg.as_bytes())?;
    Ok([png_path, svg_path])
}

fn write_file(dir: &Path, stem: &str, ext: &str, bytes: &[u8]) -> Result<PathBuf, FigureError> {
    let path = dir.join(format!("{stem}.{ext}"));
    write_atomic(&path, bytes).map_err(|source| FigureError::Io {
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Registers the bundled DejaVu Sans as `"sans-serif"` once per process.
pub(crate) fn ensure_font() -> Result<(), FigureError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(
                FONT,
                FontStyle::Normal,
                include_bytes!("../assets/DejaVuSans.ttf"),
            )
            .map_err(|_| "assets/DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|message| FigureError::Font { message })
}

// ---------------------------------------------------------------------------
// Figure descriptions: plain data, independent of the backend.

/// How a panel chooses its y-range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum YRange {
    /// Data min … max, padded by 10 %.
    Padded,
    /// Symmetric about zero, ±(1.1 · max |y|): for tracking errors.
    Symmetric,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct LineStyle {
    pub(crate) color: RGBColor,
    pub(crate) width: u32,
}

impl LineStyle {
    fn shape(self) -> ShapeStyle {
        self.color.stroke_width(self.width)
    }
}

/// Desired trajectory: wide and light, drawn underneath what tracks it.
const REFERENCE: LineStyle = LineStyle {
    color: REFERENCE_COLOR,
    width: 3,
};
/// True (simulated) signal.
const TRUE: LineStyle = LineStyle {
    color: TRUE_COLOR,
    width: 2,
};
/// Measured-against-reference or error signal: thin, so chattering stays
/// readable.
const ACTUAL: LineStyle = LineStyle {
    color: TRUE_COLOR,
    width: 1,
};
/// Observer estimate, drawn on top of the true signal.
const ESTIMATE: LineStyle = LineStyle {
    color: ESTIMATE_COLOR,
    width: 1,
};
/// Valve command, thin and light behind the tilt angle.
const COMMAND: LineStyle = LineStyle {
    color: COMMAND_COLOR,
    width: 1,
};

#[derive(Debug)]
pub(crate) struct Series {
    pub(crate) label: String,
    pub(crate) style: LineStyle,
    pub(crate) points: Vec<(f64, f64)>,
}

#[derive(Debug)]
pub(crate) struct Panel {
    pub(crate) caption: String,
    pub(crate) y_desc: String,
    pub(crate) y_range: YRange,
    /// Drawn in order: the last one is on top.
    pub(crate) series: Vec<Series>,
    /// A vertical dashed line at this time, with its legend label.
    pub(crate) marker: Option<(f64, String)>,
}

#[derive(Debug)]
pub(crate) struct Figure {
    /// Names the figure in errors (and is the file stem of the paper's).
    pub(crate) stem: &'static str,
    pub(crate) title: String,
    /// Pixels of the PNG, user units of the SVG.
    pub(crate) size: (u32, u32),
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    /// Row-major, `rows * cols` of them.
    pub(crate) panels: Vec<Panel>,
    /// A legend shared by all panels, in one row under the title. When it is
    /// not empty the panels draw no legends of their own.
    pub(crate) legend: Vec<(String, LineStyle)>,
}

/// The samples of `y` against time, non-finite ones skipped, min/max
/// decimated to at most [`MAX_POINTS_PER_SERIES`] points.
pub(crate) fn series(
    rows: &[TraceRow],
    label: &str,
    style: LineStyle,
    y: impl Fn(&TraceRow) -> f64,
) -> Series {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.t_s, y(r)))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    Series {
        label: label.to_string(),
        style,
        points: decimate_min_max(points, MAX_POINTS_PER_SERIES),
    }
}

pub(crate) fn panel(caption: &str, y_desc: &str, y_range: YRange, series: Vec<Series>) -> Panel {
    Panel {
        caption: caption.to_string(),
        y_desc: y_desc.to_string(),
        y_range,
        series,
        marker: None,
    }
}

fn fig5(rows: &[TraceRow]) -> Figure {
    let one = |caption: &str, y_desc: &str, label: &str, y: fn(&TraceRow) -> f64| {
        panel(
            caption,
            y_desc,
            YRange::Padded,
            vec![series(rows, label, TRUE, y)],
        )
    };
    Figure {
        stem: PAPER_FIGURE_STEMS[0],
        title: "Fig. 5 – Desired trajectories and their time derivatives".into(),
        size: FIGURE_SIZE_PX,
        legend: Vec::new(),
        rows: 3,
        cols: 2,
        panels: vec![
            one(
                "desired motor speed ω_Md",
                "ω_Md in rad/s",
                "ω_Md",
                |r| r.omega_ref_rad_s,
            ),
            one(
                "desired pressure difference Δp_d",
                "Δp_d in bar",
                "Δp_d",
                |r| r.dp_ref_bar,
            ),
            one(
                "first derivative of ω_Md",
                "dω_Md/dt in rad/s²",
                "dω_Md/dt",
                |r| r.omega_ref_dot_rad_s2,
            ),
            one(
                "first derivative of Δp_d",
                "dΔp_d/dt in bar/s",
                "dΔp_d/dt",
                |r| r.dp_ref_dot_bar_s,
            ),
            one(
                "second derivative of ω_Md",
                "d²ω_Md/dt² in rad/s³",
                "d²ω_Md/dt²",
                |r| r.omega_ref_ddot_rad_s3,
            ),
            one(
                "second derivative of Δp_d",
                "d²Δp_d/dt² in bar/s²",
                "d²Δp_d/dt²",
                |r| r.dp_ref_ddot_bar_s2,
            ),
        ],
    }
}

fn leakage_panel(rows: &[TraceRow]) -> Panel {
    panel(
        "leakage volume flow q_U",
        "q_U in L/min",
        YRange::Padded,
        vec![
            series(rows, "true q_U", TRUE, |r| r.q_u_true_m3_s * M3_S_TO_L_MIN),
            series(rows, "estimated q_U", ESTIMATE, |r| {
                r.q_u_hat_m3_s * M3_S_TO_L_MIN
            }),
        ],
    )
}

fn fig6(rows: &[TraceRow]) -> Figure {
    Figure {
        stem: PAPER_FIGURE_STEMS[1],
        title: "Fig. 6 – Disturbance estimation".into(),
        size: FIGURE_SIZE_PX,
        legend: Vec::new(),
        rows: 2,
        cols: 1,
        panels: vec![
            panel(
                "disturbance torque τ_U",
                "τ_U in N·m",
                YRange::Padded,
                vec![
                    series(rows, "true τ_U", TRUE, |r| r.tau_u_true_nm),
                    series(rows, "estimated τ_U", ESTIMATE, |r| r.tau_u_hat_nm),
                ],
            ),
            leakage_panel(rows),
        ],
    }
}

fn speed_error_panel(rows: &[TraceRow]) -> Panel {
    panel(
        "speed tracking error e_ω = ω_Md − ω_M",
        "e_ω in rad/s",
        YRange::Symmetric,
        vec![series(rows, "e_ω", ACTUAL, |r| {
            r.omega_ref_rad_s - r.omega_rad_s
        })],
    )
}

fn pressure_error_panel(rows: &[TraceRow]) -> Panel {
    panel(
        "pressure tracking error e_Δp = Δp_d − Δp",
        "e_Δp in bar",
        YRange::Symmetric,
        vec![series(rows, "e_Δp", ACTUAL, |r| r.dp_ref_bar - r.dp_bar)],
    )
}

fn fig7(rows: &[TraceRow]) -> Figure {
    Figure {
        stem: PAPER_FIGURE_STEMS[2],
        title: "Fig. 7 – Tracking of pressure difference and motor speed".into(),
        size: FIGURE_SIZE_PX,
        legend: Vec::new(),
        rows: 2,
        cols: 2,
        panels: vec![
            panel(
                "pressure difference Δp",
                "Δp in bar",
                YRange::Padded,
                vec![
                    series(rows, "desired Δp_d", REFERENCE, |r| r.dp_ref_bar),
                    series(rows, "Δp", ACTUAL, |r| r.dp_bar),
                ],
            ),
            panel(
                "motor speed ω_M",
                "ω_M in rad/s",
                YRange::Padded,
                vec![
                    series(rows, "desired ω_Md", REFERENCE, |r| r.omega_ref_rad_s),
                    series(rows, "ω_M", ACTUAL, |r| r.omega_rad_s),
                ],
            ),
            pressure_error_panel(rows),
            speed_error_panel(rows),
        ],
    }
}

fn fig8(rows: &[TraceRow]) -> Figure {
    Figure {
        stem: PAPER_FIGURE_STEMS[3],
        title: "Fig. 8 – Normalised tilt angles of pump and motor".into(),
        size: FIGURE_SIZE_PX,
        legend: Vec::new(),
        rows: 2,
        cols: 1,
        panels: vec![
            panel(
                "pump: normalised tilt angle α_P and valve command u_P",
                "α_P, u_P in –",
                YRange::Padded,
                vec![
                    series(rows, "command u_P", COMMAND, |r| r.u_p),
                    series(rows, "tilt angle α_P", TRUE, |r| r.alpha_p),
                ],
            ),
            panel(
                "motor: normalised tilt angle α_M and valve command u_M",
                "α_M, u_M in –",
                YRange::Padded,
                vec![
                    series(rows, "command u_M", COMMAND, |r| r.u_m),
                    series(rows, "tilt angle α_M", TRUE, |r| r.alpha_m),
                ],
            ),
        ],
    }
}

fn fig9(rows: &[TraceRow], extra_leakage_at_s: f64) -> Figure {
    let marker = extra_leakage_at_s.is_finite().then(|| {
        (
            extra_leakage_at_s,
            format!("extra leakage from {extra_leakage_at_s} s"),
        )
    });
    let mut panels = vec![
        leakage_panel(rows),
        speed_error_panel(rows),
        pressure_error_panel(rows),
    ];
    for p in &mut panels {
        p.marker = marker.clone();
    }
    Figure {
        stem: PAPER_FIGURE_STEMS[4],
        title: match marker {
            Some(_) => format!(
                "Fig. 9 – Leakage estimation and tracking errors with an extra leakage from {extra_leakage_at_s} s"
            ),
            None => "Fig. 9 – Leakage estimation and tracking errors with an extra leakage".into(),
        },
        size: FIGURE_SIZE_PX,
        legend: Vec::new(),
        rows: 3,
        cols: 1,
        panels,
    }
}

// ---------------------------------------------------------------------------
// Data reduction and ranges.

/// Keeps at most `max_points` points: the minimum and the maximum of each of
/// `max_points / 2` equal-count buckets, in time order.
fn decimate_min_max(points: Vec<(f64, f64)>, max_points: usize) -> Vec<(f64, f64)> {
    let buckets = max_points / 2;
    if points.len() <= max_points || buckets == 0 {
        return points;
    }
    let bucket_len = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in points.chunks(bucket_len) {
        let (mut i_min, mut i_max) = (0, 0);
        for (i, &(_, y)) in chunk.iter().enumerate() {
            if y < chunk[i_min].1 {
                i_min = i;
            }
            if y > chunk[i_max].1 {
                i_max = i;
            }
        }
        let (first, second) = if i_min <= i_max {
            (i_min, i_max)
        } else {
            (i_max, i_min)
        };
        out.push(chunk[first]);
        if second != first {
            out.push(chunk[second]);
        }
    }
    out
}

/// Finite min and max of `values`, or `None` if there is none.
fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Time axis spanning all finite `times`; `0..1` when there is nothing to
/// show.
pub(crate) fn time_range(times: impl Iterator<Item = f64>) -> (f64, f64) {
    match finite_bounds(times) {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi > lo => (lo, hi),
        Some((lo, _)) => (lo, lo + 1.0),
    }
}

/// The y-range of a panel: never empty, never non-finite.
fn y_range(mode: YRange, bounds: Option<(f64, f64)>) -> (f64, f64) {
    const PAD: f64 = 0.1;
    let Some((lo, hi)) = bounds else {
        return (-1.0, 1.0);
    };
    let range = match mode {
        YRange::Symmetric => {
            let m = lo.abs().max(hi.abs());
            let m = if m > 0.0 { m * (1.0 + PAD) } else { 1.0 };
            (-m, m)
        }
        YRange::Padded => {
            let scale = lo.abs().max(hi.abs());
            let span = hi - lo;
            // A constant (or numerically constant) signal gets a band around it.
            let pad = if span > 1e-9 * scale {
                PAD * span
            } else if scale > 0.0 {
                PAD * scale
            } else {
                1.0
            };
            (lo - pad, hi + pad)
        }
    };
    if range.0.is_finite() && range.1.is_finite() && range.1 > range.0 {
        range
    } else if hi > lo {
        (lo, hi)
    } else {
        (-1.0, 1.0)
    }
}

pub(crate) fn panel_y_range(panel: &Panel) -> (f64, f64) {
    let bounds = finite_bounds(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(_, y)| y)),
    );
    y_range(panel.y_range, bounds)
}

// ---------------------------------------------------------------------------
// Rendering.

/// Height of the strip above each plot that holds its caption and legend.
const HEADER_PX: u32 = 26;
/// Width of the area left of each plot for tick labels and the y description.
const Y_LABEL_AREA_PX: u32 = 80;
const X_LABEL_AREA_PX: u32 = 40;
const PANEL_MARGIN_LEFT_PX: u32 = 8;
const PANEL_MARGIN_RIGHT_PX: u32 = 18;
const LEGEND_SAMPLE_PX: i32 = 26;
/// Height of the figure-wide legend strip under the title.
const LEGEND_STRIP_PX: u32 = 28;
/// Line width of the samples in a figure-wide legend, so that the colour of
/// a thin series is easy to tell.
const LEGEND_SAMPLE_WIDTH_PX: u32 = 3;
const X_TICKS: usize = 11;
const Y_TICKS: usize = 6;

/// What the output format needs from the drawing code.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Target {
    /// Rasterised by plotters itself.
    Png,
    /// Rasterised later by the viewer.
    Svg,
}

impl Target {
    /// Whether wide lines go out one element per segment. Plotters' bitmap
    /// backend fills a wide polyline as one polygon, which throws spikes on
    /// zig-zagging (chattering) data; an SVG viewer joins segments properly.
    fn wide_lines_as_segments(self) -> bool {
        self == Target::Png
    }

    /// Text as handed to the backend. Plotters' ab_glyph renderer drops each
    /// glyph's left side bearing, which makes word gaps uneven ("t in s" reads
    /// "tin s"); an en space (U+2002) keeps every gap visible in the PNG.
    fn text(self, text: &str) -> Cow<'_, str> {
        match self {
            Target::Png if text.contains(' ') => Cow::Owned(text.replace(' ', "\u{2002}")),
            _ => Cow::Borrowed(text),
        }
    }
}

pub(crate) fn render_png(figure: &Figure, t_range: (f64, f64)) -> Result<Vec<u8>, FigureError> {
    let (w, h) = figure.size;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_figure(&root, figure, t_range, Target::Png)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|message| FigureError::Draw {
                figure: figure.stem,
                message,
            })?;
    }
    encode_png(&rgb, w, h).map_err(|e| FigureError::PngEncode {
        figure: figure.stem,
        message: e.to_string(),
    })
}

pub(crate) fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

pub(crate) fn render_svg(figure: &Figure, t_range: (f64, f64)) -> Result<String, FigureError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure.size).into_drawing_area();
        draw_figure(&root, figure, t_range, Target::Svg)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|message| FigureError::Draw {
                figure: figure.stem,
                message,
            })?;
    }
    Ok(svg)
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
    t_range: (f64, f64),
    target: Target,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root
        .titled(
            &target.text(&figure.title),
            (FONT, TITLE_FONT_PX).into_font().color(&BLACK),
        )
        .map_err(|e| e.to_string())?;
    let body = if figure.legend.is_empty() {
        body
    } else {
        let (strip, rest) = body.split_vertically(LEGEND_STRIP_PX);
        let entries: Vec<LegendEntry> = figure
            .legend
            .iter()
            .map(|(label, style)| LegendEntry {
                label: target.text(label),
                style: style.color.stroke_width(LEGEND_SAMPLE_WIDTH_PX),
                dashed: false,
            })
            .collect();
        draw_legend_row(&strip, &entries).map_err(|e| e.to_string())?;
        rest
    };
    let panel_legends = figure.legend.is_empty();
    let areas = body.split_evenly((figure.rows, figure.cols));
    for (area, panel) in areas.iter().zip(&figure.panels) {
        draw_panel(area, panel, t_range, target, panel_legends)?;
    }
    Ok(())
}

/// A figure-wide legend: entries in one row, centred over the plots (or
/// flush left when they are wider than the strip).
fn draw_legend_row<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    const GAP_SAMPLE_TEXT: i32 = 6;
    const GAP_ENTRIES: i32 = 28;
    let (w, h) = strip.dim_in_pixel();
    let y_mid = h as i32 / 2;
    let label_style = (FONT, LEGEND_FONT_PX + 1)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut widths = Vec::with_capacity(entries.len());
    for entry in entries {
        widths.push(strip.estimate_text_size(&entry.label, &label_style)?.0 as i32);
    }
    let total: i32 = widths
        .iter()
        .map(|w| LEGEND_SAMPLE_PX + GAP_SAMPLE_TEXT + w)
        .sum::<i32>()
        + GAP_ENTRIES * (entries.len() as i32 - 1).max(0);
    let mut x = ((w as i32 - total) / 2).max(PANEL_MARGIN_LEFT_PX as i32);
    for (entry, text_w) in entries.iter().zip(widths) {
        let sample = vec![(x, y_mid), (x + LEGEND_SAMPLE_PX, y_mid)];
        strip.draw(&PathElement::new(sample, entry.style))?;
        x += LEGEND_SAMPLE_PX + GAP_SAMPLE_TEXT;
        strip.draw(&Text::new(&*entry.label, (x, y_mid), label_style.clone()))?;
        x += text_w + GAP_ENTRIES;
    }
    Ok(())
}

/// One legend entry: a line sample and its label.
struct LegendEntry<'a> {
    label: Cow<'a, str>,
    style: ShapeStyle,
    dashed: bool,
}

fn marker_style() -> ShapeStyle {
    MARKER_COLOR.stroke_width(1)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (t0, t1): (f64, f64),
    target: Target,
    legend: bool,
) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (y0, y1) = panel_y_range(panel);
    let (header, plot) = area.split_vertically(HEADER_PX);

    let mut entries: Vec<LegendEntry> = panel
        .series
        .iter()
        .map(|s| LegendEntry {
            label: target.text(&s.label),
            style: s.style.shape(),
            dashed: false,
        })
        .collect();
    if let Some((_, label)) = &panel.marker {
        entries.push(LegendEntry {
            label: target.text(label),
            style: marker_style(),
            dashed: true,
        });
    }
    if entries.len() < 2 || !legend {
        entries.clear();
    }
    draw_header(&header, &target.text(&panel.caption), &entries).map_err(err)?;

    let mut chart = ChartBuilder::on(&plot)
        .margin_left(PANEL_MARGIN_LEFT_PX)
        .margin_right(PANEL_MARGIN_RIGHT_PX)
        .margin_top(2)
        .margin_bottom(4)
        .x_label_area_size(X_LABEL_AREA_PX)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(err)?;

    let x_fmt = TickFormat::new(t0, t1, X_TICKS);
    let y_fmt = TickFormat::new(y0, y1, Y_TICKS);
    chart
        .configure_mesh()
        .x_desc(target.text("t in s"))
        .y_desc(target.text(&panel.y_desc))
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&|v| x_fmt.format(*v))
        .y_label_formatter(&|v| y_fmt.format(*v))
        .label_style((FONT, TICK_FONT_PX))
        .axis_desc_style((FONT, AXIS_DESC_FONT_PX))
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)?;

    for s in &panel.series {
        let style = s.style.shape();
        if target.wide_lines_as_segments() && s.style.width > 1 {
            chart
                .draw_series(
                    s.points
                        .windows(2)
                        .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                )
                .map_err(err)?;
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(err)?;
        }
    }

    if let Some((t_marker, _)) = &panel.marker {
        if (t0..=t1).contains(t_marker) {
            chart
                .draw_series(DashedLineSeries::new(
                    [(*t_marker, y0), (*t_marker, y1)],
                    8,
                    5,
                    marker_style(),
                ))
                .map_err(err)?;
        }
    }
    Ok(())
}

/// Caption at the left edge of the plot, legend entries in a row flush with
/// its right edge: above the data, so a legend never hides a curve.
fn draw_header<DB: DrawingBackend>(
    header: &DrawingArea<DB, Shift>,
    caption: &str,
    entries: &[LegendEntry],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, h) = header.dim_in_pixel();
    let y_mid = h as i32 / 2;
    let left = (PANEL_MARGIN_LEFT_PX + Y_LABEL_AREA_PX) as i32;
    let caption_style = (FONT, CAPTION_FONT_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    header.draw(&Text::new(caption, (left, y_mid), caption_style))?;

    let label_style = (FONT, LEGEND_FONT_PX)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let mut x = w as i32 - PANEL_MARGIN_RIGHT_PX as i32;
    for entry in entries.iter().rev() {
        let (text_w, _) = header.estimate_text_size(&entry.label, &label_style)?;
        x -= text_w as i32;
        header.draw(&Text::new(&*entry.label, (x, y_mid), label_style.clone()))?;
        x -= 6 + LEGEND_SAMPLE_PX;
        let sample = vec![(x, y_mid), (x + LEGEND_SAMPLE_PX, y_mid)];
        if entry.dashed {
            header.draw(&DashedPathElement::new(sample, 6, 4, entry.style))?;
        } else {
            header.draw(&PathElement::new(sample, entry.style))?;
        }
        x -= 20;
    }
    Ok(())
}

/// Tick label formatting with as many decimals as the tick spacing needs.
struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// For at most `n_ticks` ticks over `lo..hi`. Plotters spaces ticks at a
    /// 1-2-5 step of at least about `(hi − lo) / (n_ticks + 1)`; the smallest
    /// such step sets the decimals.
    fn new(lo: f64, hi: f64, n_ticks: usize) -> Self {
        let min_step = (hi - lo) / (n_ticks + 1) as f64;
        let decimals = if min_step > 0.0 && min_step.is_finite() {
            let exponent = min_step.log10().floor();
            let mantissa = min_step / 10f64.powf(exponent);
            let nice = if mantissa <= 1.0 + 1e-9 {
                1.0
            } else if mantissa <= 2.0 + 1e-9 {
                2.0
            } else if mantissa <= 5.0 + 1e-9 {
                5.0
            } else {
                10.0
            } * 10f64.powf(exponent);
            (-(nice.log10() + 1e-9).floor()).clamp(0.0, 12.0) as usize
        } else {
            1
        };
        let scale = lo.abs().max(hi.abs());
        Self {
            decimals,
            scientific: !(1e-3..1e5).contains(&scale),
        }
    }

    fn format(&self, v: f64) -> String {
        let s = if self.scientific {
            format!("{v:.2e}")
        } else {
            format!("{v:.*}", self.decimals)
        };
        // No "-0.00" on the zero line.
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;
    use std::f64::consts::TAU;

    /// 2001 rows over 2 s with smooth signals, a small chattering error and
    /// switching valve commands.
    fn synthetic_rows(n: usize) -> Vec<TraceRow> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 1e-3;
                let w = TAU * 0.5;
                let chatter = if i % 2 == 0 { 1.0 } else { -1.0 };
                let omega_ref = 100.0 * (w * t).sin();
                let dp_ref = 50.0 + 20.0 * (w * t).cos();
                TraceRow {
                    t_s: t,
                    omega_ref_rad_s: omega_ref,
                    omega_ref_dot_rad_s2: 100.0 * w * (w * t).cos(),
                    omega_ref_ddot_rad_s3: -100.0 * w * w * (w * t).sin(),
                    omega_ref_dddot_rad_s4: -100.0 * w * w * w * (w * t).cos(),
                    omega_rad_s: omega_ref - 0.2 * (3.0 * w * t).sin() - 0.05 * chatter,
                    omega_meas_rad_s: omega_ref,
                    dp_ref_bar: dp_ref,
                    dp_ref_dot_bar_s: -20.0 * w * (w * t).sin(),
                    dp_ref_ddot_bar_s2: -20.0 * w * w * (w * t).cos(),
                    dp_bar: dp_ref - 0.01 * (5.0 * w * t).sin() - 0.003 * chatter,
                    dp_meas_bar: dp_ref,
                    alpha_p: 0.5 + 0.3 * (w * t).sin(),
                    alpha_m: 0.8 - 0.1 * (w * t).cos(),
                    u_p: 0.5 + 0.3 * (w * t).sin() + 0.2 * chatter,
                    u_m: 0.8 - 0.1 * (w * t).cos() + 0.1 * chatter,
                    s_p: 0.0,
                    s_m: 0.0,
                    q_u_true_m3_s: 1e-5 * (1.0 + 0.5 * (w * t).sin())
                        + if t >= 1.0 { 5e-6 } else { 0.0 },
                    q_u_hat_m3_s: 1e-5 * (1.0 + 0.5 * (w * t - 0.1).sin())
                        + if t >= 1.05 { 5e-6 } else { 0.0 },
                    tau_u_true_nm: 200.0 + 50.0 * (w * t).cos(),
                    tau_u_hat_nm: 200.0 + 50.0 * (w * t - 0.05).cos() + chatter,
                    ..Default::default()
                }
            })
            .collect()
    }

    fn file_names(paths: &[PathBuf]) -> Vec<String> {
        paths
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect()
    }

    /// Decodes a PNG and returns (width, height, number of distinct colours).
    fn decode_png(path: &Path) -> (u32, u32, usize) {
        let file = std::fs::File::open(path).unwrap();
        let decoder = png::Decoder::new(file);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        let bytes = &buf[..info.buffer_size()];
        let colors: HashSet<&[u8]> = bytes.chunks_exact(3).collect();
        (info.width, info.height, colors.len())
    }

    fn check_outputs(paths: &[PathBuf]) {
        for path in paths {
            assert!(path.is_file(), "{} missing", path.display());
            match path.extension().and_then(|e| e.to_str()) {
                Some("png") => {
                    let (w, h, colors) = decode_png(path);
                    assert_eq!((w, h), FIGURE_SIZE_PX, "{}", path.display());
                    assert!(colors > 8, "{} has only {colors} colours", path.display());
                }
                Some("svg") => {
                    let text = std::fs::read_to_string(path).unwrap();
                    assert!(text.trim_start().starts_with("<svg"), "{}", path.display());
                    assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
                    assert!(text.contains("t in s"), "{} lacks x label", path.display());
                }
                other => panic!("unexpected extension {other:?}"),
            }
        }
    }

    #[test]
    fn writes_png_and_svg_of_fig5_to_fig8_without_extra_leakage() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic_rows(2001), None).unwrap();
        assert_eq!(
            file_names(&paths),
            [
                "fig5_references.png",
                "fig5_references.svg",
                "fig6_disturbances.png",
                "fig6_disturbances.svg",
                "fig7_tracking.png",
                "fig7_tracking.svg",
                "fig8_tilt_angles.png",
                "fig8_tilt_angles.svg",
            ]
        );
        check_outputs(&paths);
        // Only the figures, no temporary files left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 8);
    }

    #[test]
    fn writes_fig9_with_marker_when_extra_leakage_is_given() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic_rows(2001), Some(1.0)).unwrap();
        assert_eq!(paths.len(), 10);
        assert_eq!(
            file_names(&paths[8..]),
            ["fig9_extra_leakage.png", "fig9_extra_leakage.svg"]
        );
        check_outputs(&paths);
        let svg = std::fs::read_to_string(&paths[9]).unwrap();
        assert!(svg.contains("extra leakage from 1 s"));
        assert!(svg.contains("q_U in L/min"));
    }

    #[test]
    fn svg_strings_are_the_files_contents() {
        let rows = synthetic_rows(501);
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &rows, Some(0.3)).unwrap();
        let svgs = paper_figures_svg(&rows, Some(0.3)).unwrap();
        let stems: Vec<&str> = svgs.iter().map(|(stem, _)| *stem).collect();
        assert_eq!(stems, PAPER_FIGURE_STEMS);
        for ((_, svg), path) in svgs.iter().zip(paths.iter().skip(1).step_by(2)) {
            assert_eq!(*svg, std::fs::read_to_string(path).unwrap());
        }
        assert_eq!(paper_figures_svg(&[], None).unwrap().len(), 4);
    }

    #[test]
    fn svg_labels_carry_units() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_paper_figures(dir.path(), &synthetic_rows(201), None).unwrap();
        let fig7 = std::fs::read_to_string(&paths[5]).unwrap();
        for label in ["Δp in bar", "ω_M in rad/s", "e_Δp in bar", "e_ω in rad/s"] {
            assert!(fig7.contains(label), "fig7 lacks {label}");
        }
    }

    #[test]
    fn all_zero_data_does_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        let rows: Vec<TraceRow> = (0..2001)
            .map(|i| TraceRow {
                t_s: i as f64 * 1e-3,
                ..TraceRow::default()
            })
            .collect();
        let paths = write_paper_figures(dir.path(), &rows, Some(0.5)).unwrap();
        check_outputs(&paths);
    }

    #[test]
    fn empty_single_and_non_finite_data_do_not_panic() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(write_paper_figures(dir.path(), &[], None).unwrap().len(), 8);
        let one = [TraceRow::default()];
        assert_eq!(
            write_paper_figures(dir.path(), &one, Some(f64::NAN))
                .unwrap()
                .len(),
            10
        );
        let mut rows = synthetic_rows(101);
        rows[10].dp_bar = f64::NAN;
        rows[20].omega_rad_s = f64::INFINITY;
        rows[30].t_s = f64::NAN;
        rows[40].q_u_hat_m3_s = f64::NEG_INFINITY;
        let paths = write_paper_figures(dir.path(), &rows, Some(50.0)).unwrap();
        check_outputs(&paths);
    }

    #[test]
    fn decimation_keeps_extremes_and_bounds_the_count() {
        let points: Vec<(f64, f64)> = (0..10_001)
            .map(|i| (i as f64, if i % 2 == 0 { 1.0 } else { -1.0 } * i as f64))
            .collect();
        let reduced = decimate_min_max(points.clone(), MAX_POINTS_PER_SERIES);
        assert!(reduced.len() <= MAX_POINTS_PER_SERIES);
        assert!(reduced.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        let max = reduced.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = reduced.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min, max), (-9999.0, 10_000.0));
        let short = points[..50].to_vec();
        assert_eq!(
            decimate_min_max(short.clone(), MAX_POINTS_PER_SERIES),
            short
        );
    }

    #[test]
    fn tick_labels_have_the_decimals_their_spacing_needs() {
        let t = TickFormat::new(0.0, 10.0, X_TICKS);
        assert_eq!(
            (t.format(0.0), t.format(3.0), t.format(10.0)),
            ("0".into(), "3".into(), "10".into())
        );
        let e = TickFormat::new(-0.0143, 0.0143, Y_TICKS);
        assert_eq!(
            (e.format(0.005), e.format(-0.01)),
            ("0.005".into(), "-0.010".into())
        );
        assert_eq!(e.format(-1e-12), "0.000");
        let w = TickFormat::new(-0.29, 0.29, Y_TICKS);
        assert_eq!(w.format(0.1), "0.1");
        let big = TickFormat::new(0.0, 2.0e6, Y_TICKS);
        assert_eq!(big.format(1.5e6), "1.50e6");
        let degenerate = TickFormat::new(1.0, 1.0, Y_TICKS);
        assert_eq!(degenerate.format(1.0), "1.0");
    }

    #[test]
    fn y_ranges_are_padded_symmetric_and_never_empty() {
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12;
        assert!(close(
            y_range(YRange::Padded, Some((0.0, 10.0))),
            (-1.0, 11.0)
        ));
        assert!(close(
            y_range(YRange::Symmetric, Some((-0.2, 0.1))),
            (-0.22, 0.22)
        ));
        assert!(close(y_range(YRange::Padded, Some((5.0, 5.0))), (4.5, 5.5)));
        assert!(close(
            y_range(YRange::Padded, Some((0.0, 0.0))),
            (-1.0, 1.0)
        ));
        assert!(close(
            y_range(YRange::Symmetric, Some((0.0, 0.0))),
            (-1.0, 1.0)
        ));
        assert!(close(y_range(YRange::Padded, None), (-1.0, 1.0)));
        let (lo, hi) = y_range(YRange::Padded, Some((-f64::MAX, f64::MAX)));
        assert!(lo.is_finite() && hi.is_finite() && hi > lo);
    }
}
