//! Colours and line styles shared by the figures.

use plotters::style::{Color, RGBColor, ShapeStyle};

/// Blue: true signals, histogram bars. With [`VERMILLION`] a pair that the
/// common colour-vision deficiencies tell apart.
pub(crate) const BLUE: RGBColor = RGBColor(0, 90, 181);

/// Vermillion: estimates, bounds.
pub(crate) const VERMILLION: RGBColor = RGBColor(220, 50, 32);

/// A line's colour and width.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LineStyle {
    pub(crate) color: RGBColor,
    pub(crate) width_px: u32,
}

impl LineStyle {
    /// A line of `color`, `width_px` wide.
    pub(crate) const fn new(color: RGBColor, width_px: u32) -> Self {
        Self { color, width_px }
    }

    /// The plotters stroke of this style.
    pub(crate) fn shape(self) -> ShapeStyle {
        self.color.stroke_width(self.width_px)
    }
}
