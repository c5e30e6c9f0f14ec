//! Multi-panel line figures over time: the layout and drawing behind the
//! paper's figures ([`crate::paper_figures`]) and the comparison overlays
//! ([`crate::overlay`]).
//!
//! A [`LineFigure`] is a title, an optional legend shared by all panels (one
//! row under the title), and a grid of [`Panel`]s over a common time axis. Each
//! panel has a header strip with its caption on the left and, when it has
//! two or more lines and the figure no shared legend, its own legend on the
//! right: above the data, so that a legend never hides a curve. Lines are
//! drawn in order, the last on top; a panel may carry a vertical dashed
//! marker at one instant. Axis labels say the unit (`t in s`, `e_ω in
//! rad/s`); tick labels have the decimals their spacing needs.

use std::borrow::Cow;

use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::plot::axes::{finite_bounds, style_mesh, y_range, Grid, TickFormat, YRange};
use crate::plot::font::FONT;
use crate::plot::series::{Quantity, Series};
use crate::plot::style::LineStyle;
use crate::plot::target::Target;
use crate::plot::{Area, Content, Figure, Frame};

/// A figure of panels over time; plain data, independent of the backend.
pub(crate) type LineFigure = Figure<Panels>;

/// The content of a [`LineFigure`].
#[derive(Debug)]
pub(crate) struct Panels {
    /// The time axis of every panel.
    pub(crate) t_range_s: (f64, f64),
    pub(crate) rows: usize,
    pub(crate) cols: usize,
    /// Row-major, `rows * cols` of them.
    pub(crate) panels: Vec<Panel>,
    /// A legend shared by all panels, in one row under the title. When it is
    /// not empty the panels draw no legends of their own.
    pub(crate) legend: Vec<(String, LineStyle)>,
}

/// A figure named `name` with `panels` (row-major) on a `(rows, cols)` grid
/// and no shared legend.
pub(crate) fn line_figure(
    name: &'static str,
    title: String,
    size_px: (u32, u32),
    t_range_s: (f64, f64),
    (rows, cols): (usize, usize),
    panels: Vec<Panel>,
) -> LineFigure {
    Figure {
        frame: Frame {
            name,
            size_px,
            title,
            title_font_px: TITLE_FONT_PX,
        },
        content: Panels {
            t_range_s,
            rows,
            cols,
            panels,
            legend: Vec::new(),
        },
    }
}

/// One plot of a [`LineFigure`].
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

/// A quantity of a trace as a panel shows it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Signal {
    pub(crate) caption: &'static str,
    /// The y-axis description, with the unit.
    pub(crate) y_desc: &'static str,
    pub(crate) y_range: YRange,
    pub(crate) quantity: Quantity,
}

/// The speed tracking error, true against reference.
pub(crate) const SPEED_ERROR: Signal = Signal {
    caption: "speed tracking error e_ω = ω_Md − ω_M",
    y_desc: "e_ω in rad/s",
    y_range: YRange::Symmetric,
    quantity: Quantity::SpeedError,
};

/// The pressure tracking error, true against reference.
pub(crate) const PRESSURE_ERROR: Signal = Signal {
    caption: "pressure tracking error e_Δp = Δp_d − Δp",
    y_desc: "e_Δp in bar",
    y_range: YRange::Symmetric,
    quantity: Quantity::PressureError,
};

/// A panel without a marker.
pub(crate) fn panel(caption: &str, y_desc: &str, y_range: YRange, series: Vec<Series>) -> Panel {
    Panel {
        caption: caption.to_string(),
        y_desc: y_desc.to_string(),
        y_range,
        series,
        marker: None,
    }
}

/// The panel of `signal` with these lines.
pub(crate) fn signal_panel(signal: &Signal, series: Vec<Series>) -> Panel {
    panel(signal.caption, signal.y_desc, signal.y_range, series)
}

/// The y-range of a panel: all its lines in full, never empty.
pub(crate) fn panel_y_range(panel: &Panel) -> (f64, f64) {
    let bounds = finite_bounds(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|&(_, y)| y)),
    );
    y_range(panel.y_range, bounds)
}

const TITLE_FONT_PX: u32 = 22;
const CAPTION_FONT_PX: u32 = 16;
const LEGEND_FONT_PX: u32 = 13;
const MARKER_COLOR: RGBColor = RGBColor(40, 40, 40);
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

impl Content for Panels {
    fn draw<DB: DrawingBackend>(&self, body: &Area<DB>, target: Target) -> Result<(), String> {
        let below_legend;
        let plots = if self.legend.is_empty() {
            body
        } else {
            let (strip, rest) = body.split_vertically(LEGEND_STRIP_PX);
            let entries: Vec<LegendEntry> = self
                .legend
                .iter()
                .map(|(label, style)| LegendEntry {
                    label: target.text(label),
                    style: style.color.stroke_width(LEGEND_SAMPLE_WIDTH_PX),
                    dashed: false,
                })
                .collect();
            draw_legend_row(&strip, &entries).map_err(|e| e.to_string())?;
            below_legend = rest;
            &below_legend
        };
        let panel_legends = self.legend.is_empty();
        let areas = plots.split_evenly((self.rows, self.cols));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, panel, self.t_range_s, target, panel_legends)?;
        }
        Ok(())
    }
}

/// A figure-wide legend: entries in one row, centred over the plots (or
/// flush left when they are wider than the strip).
fn draw_legend_row<DB: DrawingBackend>(
    strip: &Area<DB>,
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
    area: &Area<DB>,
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
    style_mesh(&mut chart.configure_mesh(), Grid::Faint)
        .x_desc(target.text("t in s"))
        .y_desc(target.text(&panel.y_desc))
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&|v| x_fmt.format(*v))
        .y_label_formatter(&|v| y_fmt.format(*v))
        .draw()
        .map_err(err)?;

    for s in &panel.series {
        let style = s.style.shape();
        if target.wide_lines_as_segments() && s.style.width_px > 1 {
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
    header: &Area<DB>,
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
