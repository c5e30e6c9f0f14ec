//! The histograms of a campaign: six panels, one per [`HISTOGRAM_METRICS`].

use hst_campaign::sweep::{Layout, RunRow, Summary};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    metric_column, sig, sweep_figure, Body, SweepFigure, HISTOGRAM_METRICS, HISTOGRAM_STEM,
};
use crate::plot::axes::{extend_bounds, style_mesh, widen, Grid};
use crate::plot::font::FONT;
use crate::plot::style::{BLUE, VERMILLION};
use crate::plot::target::Target;
use crate::plot::Area;

const HIST_SIZE_PX: (u32, u32) = (1200, 800);

/// One panel: the distribution of one metric over the `ok` runs.
pub(super) struct Histogram {
    caption: String,
    x_desc: String,
    /// Bin edges lo, hi and the counts.
    lo: f64,
    hi: f64,
    counts: Vec<u64>,
    bound: Option<f64>,
}

/// The first pass over the rows: per panel of [`HISTOGRAM_METRICS`] the
/// number and the range of the finite values.
pub(super) struct Ranges {
    columns: Vec<usize>,
    seen: Vec<(usize, Option<(f64, f64)>)>,
}

impl Ranges {
    pub(super) fn new() -> Self {
        Ranges {
            columns: HISTOGRAM_METRICS.map(|m| metric_column(m).0).to_vec(),
            seen: vec![(0, None); HISTOGRAM_METRICS.len()],
        }
    }

    /// Takes a row in.
    pub(super) fn add(&mut self, r: &RunRow) {
        let Some(m) = &r.metrics else {
            return;
        };
        for (&j, (n, bounds)) in self.columns.iter().zip(&mut self.seen) {
            if m[j].is_finite() {
                *n += 1;
                *bounds = extend_bounds(*bounds, m[j]);
            }
        }
    }

    /// The panels, their bins empty, with their bounds and quantiles.
    pub(super) fn bins(self, layout: &Layout, summary: &Summary) -> Bins {
        let panels = HISTOGRAM_METRICS
            .iter()
            .zip(self.seen)
            .map(|(name, (n_values, range))| {
                let x_desc = metric_column(name).1;
                let bound = layout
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
                let (mut lo, mut hi) = range.unwrap_or((0.0, 1.0));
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
                let n_bins = ((n_values as f64).sqrt().ceil() as usize).clamp(5, 40);
                Histogram {
                    caption,
                    x_desc,
                    lo,
                    hi,
                    counts: vec![0u64; n_bins],
                    bound: shown,
                }
            })
            .collect();
        Bins {
            columns: self.columns,
            panels,
        }
    }
}

/// The second pass: the panels' bins counted.
pub(super) struct Bins {
    columns: Vec<usize>,
    panels: Vec<Histogram>,
}

impl Bins {
    /// Counts a row.
    pub(super) fn add(&mut self, r: &RunRow) {
        let Some(m) = &r.metrics else {
            return;
        };
        for (&j, h) in self.columns.iter().zip(&mut self.panels) {
            let v = m[j];
            if v.is_finite() {
                let n_bins = h.counts.len();
                let w = (h.hi - h.lo) / n_bins as f64;
                let i = (((v - h.lo) / w).floor().max(0.0) as usize).min(n_bins - 1);
                h.counts[i] += 1;
            }
        }
    }

    /// The figure of the histograms.
    pub(super) fn figure(self, summary: &Summary) -> SweepFigure {
        sweep_figure(
            HISTOGRAM_STEM,
            format!(
                "hst sweep: {} runs, {} ok, {} failed; distributions over the ok runs",
                summary.runs, summary.ok, summary.failed
            ),
            HIST_SIZE_PX,
            Body::Histograms(self.panels),
        )
    }
}

/// The panels in two rows of three.
pub(super) fn draw_histograms<DB: DrawingBackend>(
    body: &Area<DB>,
    panels: &[Histogram],
    target: Target,
) -> Result<(), String> {
    let areas = body.split_evenly((2, 3));
    for (area, h) in areas.iter().zip(panels) {
        draw_histogram(area, h, target)?;
    }
    Ok(())
}

fn draw_histogram<DB: DrawingBackend>(
    area: &Area<DB>,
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
    style_mesh(&mut chart.configure_mesh(), Grid::Faint)
        .x_desc(target.text(&h.x_desc))
        .y_desc(target.text("runs"))
        .x_labels(6)
        .y_labels(5)
        .x_label_formatter(&|v| sig(*v))
        .y_label_formatter(&|v| format!("{v:.0}"))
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
                    Rectangle::new([(x0, 0.0), (x0 + w, *c as f64)], BLUE.mix(0.8).filled())
                }),
        )
        .map_err(err)?;
    if let Some(b) = h.bound {
        chart
            .draw_series(DashedLineSeries::new(
                [(b, 0.0), (b, top)],
                8,
                5,
                VERMILLION.stroke_width(2),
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
