//! The worst-case heat maps of a campaign: one panel per pair of varied
//! keys, each key binned, a cell coloured by the worst value of the metric
//! over its runs.

use hst_campaign::sweep::{AxisScale, Layout, RunRow};
use plotters::prelude::*;

use super::{metric_column, sig, sweep_figure, Body, SweepFigure, HEATMAP_BINS};
use crate::plot::axes::{extend_bounds, finite_bounds, style_mesh, widen, Grid};
use crate::plot::target::Target;
use crate::plot::Area;

/// A cell with a failed run.
const FAILED_COLOR: RGBColor = RGBColor(70, 70, 70);

/// One binned axis of a heat map.
#[derive(Clone)]
pub(super) struct Binning {
    name: String,
    /// Cells; a category axis has one per value.
    n: usize,
    kind: BinKind,
}

/// How an axis is binned.
#[derive(Clone)]
enum BinKind {
    Categories(Vec<String>),
    Linear { lo: f64, hi: f64 },
    Log { lo: f64, hi: f64 },
}

/// The cells of one pair of keys.
struct HeatPanel {
    x: usize,
    y: usize,
    /// Row-major over (iy, ix): worst value, a failed run in the cell.
    cells: Vec<(Option<f64>, bool)>,
}

/// The heat maps of one metric, one panel per pair of varied keys.
pub(super) struct HeatMap {
    colour_desc: String,
    /// Colours by log10 of the value (worst cases spanning more than a decade).
    log_colour: bool,
    axes: Vec<Binning>,
    panels: Vec<HeatPanel>,
    range: (f64, f64),
}

/// The first pass over the rows: the range of the values of each varied
/// key (of the positive ones for a log-uniform key), for its bins.
pub(super) struct AxisRanges {
    log: Vec<bool>,
    bounds: Vec<Option<(f64, f64)>>,
}

impl AxisRanges {
    pub(super) fn new(layout: &Layout) -> Self {
        AxisRanges {
            log: layout
                .keys
                .iter()
                .map(|k| k.scale == AxisScale::Log)
                .collect(),
            bounds: vec![None; layout.keys.len()],
        }
    }

    /// Takes a row in (of any status).
    pub(super) fn add(&mut self, r: &RunRow) {
        for ((log, bounds), text) in self.log.iter().zip(&mut self.bounds).zip(&r.values) {
            if let Ok(v) = text.parse::<f64>() {
                if !log || v > 0.0 {
                    *bounds = extend_bounds(*bounds, v);
                }
            }
        }
    }

    /// The bins of every varied key.
    pub(super) fn binnings(self, layout: &Layout) -> Vec<Binning> {
        layout
            .keys
            .iter()
            .zip(self.bounds)
            .map(|(key, bounds)| {
                let kind = match &key.scale {
                    AxisScale::Categories(labels) => BinKind::Categories(labels.clone()),
                    AxisScale::Log => match bounds {
                        Some((lo, hi)) if hi > lo => BinKind::Log { lo, hi },
                        Some((lo, _)) => BinKind::Log {
                            lo: lo / 1.05,
                            hi: lo * 1.05,
                        },
                        None => BinKind::Linear { lo: 0.0, hi: 1.0 },
                    },
                    AxisScale::Linear => {
                        let (lo, hi) = bounds.unwrap_or((0.0, 1.0));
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
            })
            .collect()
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

/// The second pass: the worst case of one metric in every cell of each
/// pair of varied keys.
pub(super) struct Cells {
    metric: &'static str,
    column: usize,
    colour_desc: String,
    axes: Vec<Binning>,
    panels: Vec<HeatPanel>,
}

impl Cells {
    /// The empty cells of `metric` over `axes`.
    pub(super) fn new(axes: &[Binning], metric: &'static str) -> Self {
        let (column, colour_desc) = metric_column(metric);
        let mut panels = Vec::new();
        for x in 0..axes.len() {
            for y in x + 1..axes.len() {
                let cells = vec![(None::<f64>, false); axes[x].n * axes[y].n];
                panels.push(HeatPanel { x, y, cells });
            }
        }
        Cells {
            metric,
            column,
            colour_desc,
            axes: axes.to_vec(),
            panels,
        }
    }

    /// Takes a row in.
    pub(super) fn add(&mut self, r: &RunRow) {
        for p in &mut self.panels {
            let (ax, ay) = (&self.axes[p.x], &self.axes[p.y]);
            let (Some(ix), Some(iy)) = (
                r.values.get(p.x).and_then(|v| ax.cell(v)),
                r.values.get(p.y).and_then(|v| ay.cell(v)),
            ) else {
                continue;
            };
            let cell = &mut p.cells[iy * ax.n + ix];
            match r.metrics.map(|m| m[self.column]).filter(|v| v.is_finite()) {
                Some(v) => cell.0 = Some(cell.0.map_or(v, |w: f64| w.max(v))),
                None => cell.1 = true,
            }
        }
    }

    /// The heat map of a campaign of `runs` runs.
    pub(super) fn figure(self, stem: &'static str, runs: u64) -> SweepFigure {
        let range = finite_bounds(
            self.panels
                .iter()
                .flat_map(|p| p.cells.iter().filter_map(|c| c.0)),
        )
        .map(|(lo, hi)| widen(lo, hi))
        .unwrap_or((0.0, 1.0));
        let log_colour = range.0 > 0.0 && range.1 / range.0 > 10.0;
        let cols = (self.panels.len() as f64).sqrt().ceil().max(1.0) as u32;
        let rows = (self.panels.len() as u32).div_ceil(cols).max(1);
        sweep_figure(
            stem,
            format!(
                "Worst case of {} over each pair of varied keys ({runs} runs; dark grey: a run failed)",
                self.metric
            ),
            ((cols * 400 + 140).max(900), rows * 360 + 70),
            Body::HeatMap(HeatMap {
                colour_desc: self.colour_desc,
                axes: self.axes,
                panels: self.panels,
                range,
                log_colour,
            }),
        )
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

/// The panels on a grid, and one colour bar at the right.
pub(super) fn draw_heat_map<DB: DrawingBackend>(
    body: &Area<DB>,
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
        style_mesh(&mut chart.configure_mesh(), Grid::Off)
            .x_desc(target.text(&ax.name))
            .y_desc(target.text(&ay.name))
            .x_labels(ax.ticks() + 1)
            .y_labels(ay.ticks() + 1)
            .x_label_formatter(&|v| ax.label(*v))
            .y_label_formatter(&|v| ay.label(*v))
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
    style_mesh(&mut chart.configure_mesh(), Grid::Off)
        .disable_x_axis()
        .y_desc(target.text(&format!(
            "worst {}{}",
            map.colour_desc,
            if map.log_colour { " (log scale)" } else { "" }
        )))
        .y_labels(8)
        .y_label_formatter(&|v| sig(if map.log_colour { 10f64.powf(*v) } else { *v }))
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

    #[test]
    fn viridis_ends_and_non_finite() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }
}
