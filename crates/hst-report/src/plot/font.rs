//! The text of every figure: the bundled DejaVu Sans and the sizes the
//! figures share.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

use super::FigureError;

/// Font family of all text; registered from the bundled TTF.
pub(crate) const FONT: &str = "sans-serif";

/// Tick labels.
pub(crate) const TICK_FONT_PX: u32 = 12;

/// Axis descriptions.
pub(crate) const AXIS_DESC_FONT_PX: u32 = 14;

/// Registers the bundled DejaVu Sans as [`FONT`] once per process.
pub(crate) fn ensure_font() -> Result<(), FigureError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(
                FONT,
                FontStyle::Normal,
                include_bytes!("../../assets/DejaVuSans.ttf"),
            )
            .map_err(|_| "assets/DejaVuSans.ttf is not a valid font".to_string())
        })
        .clone()
        .map_err(|message| FigureError::Font { message })
}
