//! # hst-report
//!
//! The files of a run, a comparison and a campaign: `trace.csv`,
//! `metrics.json`, the resolved scenario, the comparison tables, the HTML
//! reports and the figures as PNG and SVG, all written atomically.
//!
//! - [`output`]: the files of a run, the comparison tables, the terminal tables;
//! - [`comparison`]: the folder of a comparison;
//! - [`report`]: a finished run as the reports take it;
//! - [`html`]: self-contained HTML pages;
//! - [`paper_figures`]: the paper's Fig. 5–9;
//! - [`overlay`]: the comparison figures, all controllers on one set of axes;
//! - [`sweep_figures`]: the histograms and heat maps of a campaign;
//! - `line_figure`: the multi-panel line figures that the paper's figures and
//!   the overlays are;
//! - [`plot`]: the rendering layer under every figure (PNG and SVG in
//!   memory, files, font, axes, styles, series).
//!
//! Metrics are named, labelled and read as [`hst_sim::metrics::METRIC_TABLE`]
//! says.

pub mod comparison;
pub mod driving_figure;
pub mod html;
mod line_figure;
pub mod measured;
pub mod output;
pub mod overlay;
pub mod paper_figures;
pub mod plot;
pub mod report;
pub mod sweep_figures;
