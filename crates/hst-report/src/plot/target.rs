//! The two outputs of a figure, both rendered in memory: PNG (plotters'
//! bitmap backend into an RGB buffer, encoded with the `png` crate) and SVG
//! (plotters' SVG backend into a string).

use std::borrow::Cow;

use plotters::prelude::*;

use super::font::{ensure_font, FONT};
use super::{Area, Content, Figure, FigureError};

/// What the output format needs from the drawing code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Target {
    /// Rasterised by plotters itself.
    Png,
    /// Rasterised later by the viewer.
    Svg,
}

impl Target {
    /// Whether wide lines go out one element per segment. Plotters' bitmap
    /// backend fills a wide polyline as one polygon, which throws spikes on
    /// zig-zagging (chattering) data; an SVG viewer joins segments properly.
    pub(crate) fn wide_lines_as_segments(self) -> bool {
        self == Target::Png
    }

    /// Text as handed to the backend. Plotters' ab_glyph renderer drops each
    /// glyph's left side bearing, which makes word gaps uneven ("t in s" reads
    /// "tin s"); an en space (U+2002) keeps every gap visible in the PNG.
    pub(crate) fn text(self, text: &str) -> Cow<'_, str> {
        match self {
            Target::Png if text.contains(' ') => Cow::Owned(text.replace(' ', "\u{2002}")),
            _ => Cow::Borrowed(text),
        }
    }
}

/// `figure` as the bytes of an 8-bit RGB PNG.
pub(crate) fn render_png(figure: &Figure<impl Content>) -> Result<Vec<u8>, FigureError> {
    ensure_font()?;
    let (w, h) = figure.frame.size_px;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw_and_present(&root, figure, Target::Png)?;
    }
    encode_png(&rgb, w, h).map_err(|e| FigureError::PngEncode {
        figure: figure.frame.name,
        message: e.to_string(),
    })
}

/// `figure` as SVG markup (starting with `<svg`, no XML prolog).
pub(crate) fn render_svg(figure: &Figure<impl Content>) -> Result<String, FigureError> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure.frame.size_px).into_drawing_area();
        draw_and_present(&root, figure, Target::Svg)?;
    }
    Ok(svg)
}

/// Each of `figures` as `(name, SVG markup)`, in order.
pub(crate) fn figures_svg<C: Content>(
    figures: &[Figure<C>],
) -> Result<Vec<(&'static str, String)>, FigureError> {
    figures
        .iter()
        .map(|figure| Ok((figure.frame.name, render_svg(figure)?)))
        .collect()
}

/// White background, the title, the figure's content, and the backend
/// flushed.
fn draw_and_present<DB: DrawingBackend>(
    root: &Area<DB>,
    figure: &Figure<impl Content>,
    target: Target,
) -> Result<(), FigureError> {
    let frame = &figure.frame;
    let title_style = (FONT, frame.title_font_px).into_font().color(&BLACK);
    root.fill(&WHITE)
        .and_then(|()| root.titled(&target.text(&frame.title), title_style))
        .map_err(|e| e.to_string())
        .and_then(|body| figure.content.draw(&body, target))
        .and_then(|()| root.present().map_err(|e| e.to_string()))
        .map_err(|message| FigureError::Draw {
            figure: frame.name,
            message,
        })
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Decodes a PNG file: (width, height, RGB bytes).
    pub(crate) fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn png_text_keeps_its_word_gaps() {
        assert_eq!(Target::Png.text("t in s"), "t\u{2002}in\u{2002}s");
        assert_eq!(Target::Svg.text("t in s"), "t in s");
        assert!(Target::Png.wide_lines_as_segments());
        assert!(!Target::Svg.wide_lines_as_segments());
    }
}
