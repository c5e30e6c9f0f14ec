//! The rendering layer that every figure of this crate goes through: the
//! paper's figures ([`crate::paper_figures`]), the comparison overlays
//! ([`crate::overlay`]) and a campaign's histograms and heat maps
//! ([`crate::sweep_figures`]).
//!
//! A `Figure` is plain data: a `Frame` (name, size, title) and a
//! `Content` that draws itself on any plotters backend. This module does
//! the rest, once for all of them:
//!
//! - `target`: rendering in memory, as PNG (`BitMapBackend::with_buffer`,
//!   encoded with the `png` crate) or SVG (`SVGBackend::with_string`), on a
//!   white background under the title, and what each target needs from the
//!   drawing code;
//! - `files`: the output directory and the files, each written with
//!   [`hst_io::atomic::write_atomic`], so a crash never leaves a
//!   half-written figure;
//! - `font`: the bundled DejaVu Sans (`assets/DejaVuSans.ttf`, registered
//!   once as the `"sans-serif"` family, so no system fonts are needed) and the
//!   text sizes the figures share;
//! - `axes`: axis ranges that are never empty or non-finite (padded,
//!   symmetric about zero, widened), tick labels, the shared mesh styles;
//! - `style`: the shared colours and line styles;
//! - `series`: what the figures keep of a run's rows as they come
//!   ([`TraceSeries`]), each quantity as the points of one line, non-finite
//!   samples skipped, min/max decimated.

use std::path::PathBuf;

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, DrawingBackend};

pub(crate) mod axes;
pub(crate) mod files;
pub(crate) mod font;
pub(crate) mod series;
pub(crate) mod style;
pub(crate) mod target;

pub use series::{TraceSeries, MAX_POINTS_PER_SERIES};

use target::Target;

/// What can go wrong while writing figures.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// Creating the output directory or writing a figure file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The directory or file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// Plotters failed while drawing a figure.
    #[error("cannot draw figure {figure}: {message}")]
    Draw {
        /// The figure's name.
        figure: &'static str,
        /// What plotters said.
        message: String,
    },
    /// The rendered bitmap could not be encoded as PNG.
    #[error("cannot encode figure {figure} as PNG: {message}")]
    PngEncode {
        /// The figure's name.
        figure: &'static str,
        /// What the encoder said.
        message: String,
    },
    /// The bundled font could not be registered with plotters.
    #[error("cannot register the bundled font: {message}")]
    Font {
        /// Why.
        message: String,
    },
    /// The rows of a campaign could not be read for its figures.
    #[error(transparent)]
    Rows(#[from] hst_campaign::sweep::SweepError),
}

/// What every figure has around its content: a name, a size and a title.
#[derive(Debug)]
pub(crate) struct Frame {
    /// Names the figure in errors, and is its file stem where the figure
    /// has a fixed one.
    pub(crate) name: &'static str,
    /// Pixels of the PNG, user units of the SVG.
    pub(crate) size_px: (u32, u32),
    /// Centred over the figure.
    pub(crate) title: String,
    pub(crate) title_font_px: u32,
}

/// A figure, independent of the output format: its [`Frame`] and its
/// content.
#[derive(Debug)]
pub(crate) struct Figure<C> {
    pub(crate) frame: Frame,
    pub(crate) content: C,
}

/// A drawing area of the backend `DB` (plotters', at an offset).
pub(crate) type Area<DB> = DrawingArea<DB, Shift>;

/// What a figure draws under its title.
pub(crate) trait Content {
    /// Draws on `body`, the figure's area under its title, with the text as
    /// `target` needs it.
    fn draw<DB: DrawingBackend>(&self, body: &Area<DB>, target: Target) -> Result<(), String>;
}
