//! # hst-report
//!
//! The files of a run: `trace.csv`, `metrics.json`, the resolved scenario and
//! the paper's Fig. 5–9 as PNG and SVG, all written atomically.

pub mod comparison;
pub mod figures;
pub mod html;
pub mod output;
pub mod overlay;
pub mod report;
pub mod sweep_figures;
