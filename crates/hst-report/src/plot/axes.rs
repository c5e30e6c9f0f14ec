//! Axes: ranges that are never empty or non-finite, whatever the data, tick
//! labels, and the mesh (tick labels, axis descriptions, grid) as the
//! figures share it.

use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::prelude::{DrawingBackend, BLACK, TRANSPARENT};
use plotters::style::Color;

use super::font::{AXIS_DESC_FONT_PX, FONT, TICK_FONT_PX};

/// Finite min and max of `values`, or `None` if there is none.
pub(crate) fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.fold(None, extend_bounds)
}

/// `bounds` (finite min and max so far) with `v` taken in if it is finite:
/// [`finite_bounds`] one value at a time, for data read in passes.
pub(crate) fn extend_bounds(bounds: Option<(f64, f64)>, v: f64) -> Option<(f64, f64)> {
    if !v.is_finite() {
        return bounds;
    }
    match bounds {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    }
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

/// `lo..hi` when it is not empty; around a single value ±5 % of it (±0.5
/// about zero).
pub(crate) fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo {
        (lo, hi)
    } else {
        let pad = if lo != 0.0 { 0.05 * lo.abs() } else { 0.5 };
        (lo - pad, hi + pad)
    }
}

/// How a panel chooses its y-range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum YRange {
    /// Data min … max, padded by 10 %.
    Padded,
    /// Symmetric about zero, ±(1.1 · max |y|): for tracking errors.
    Symmetric,
}

/// The y-range for data within `bounds` (`None`: no finite data): never
/// empty, never non-finite.
pub(crate) fn y_range(mode: YRange, bounds: Option<(f64, f64)>) -> (f64, f64) {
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

/// Tick label formatting with as many decimals as the tick spacing needs.
pub(crate) struct TickFormat {
    decimals: usize,
    scientific: bool,
}

impl TickFormat {
    /// For at most `n_ticks` ticks over `lo..hi`. Plotters spaces ticks at a
    /// 1-2-5 step of at least about `(hi − lo) / (n_ticks + 1)`; the smallest
    /// such step sets the decimals.
    pub(crate) fn new(lo: f64, hi: f64, n_ticks: usize) -> Self {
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

    /// The label of the tick at `v`.
    pub(crate) fn format(&self, v: f64) -> String {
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

/// The lines of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Grid {
    /// A faint line at each labelled tick, none between.
    Faint,
    /// No grid lines, only the axes.
    Off,
}

/// Tick labels and axis descriptions in the bundled font at the shared
/// sizes, and the `grid`.
pub(crate) fn style_mesh<'a, 'b, 'm, X, Y, XT, YT, DB>(
    mesh: &'m mut MeshStyle<'a, 'b, X, Y, DB>,
    grid: Grid,
) -> &'m mut MeshStyle<'a, 'b, X, Y, DB>
where
    X: Ranged<ValueType = XT> + ValueFormatter<XT>,
    Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
    DB: DrawingBackend,
{
    mesh.label_style((FONT, TICK_FONT_PX))
        .axis_desc_style((FONT, AXIS_DESC_FONT_PX));
    match grid {
        Grid::Faint => mesh
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(TRANSPARENT),
        Grid::Off => mesh.disable_mesh(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_the_decimals_their_spacing_needs() {
        let t = TickFormat::new(0.0, 10.0, 11);
        assert_eq!(
            (t.format(0.0), t.format(3.0), t.format(10.0)),
            ("0".into(), "3".into(), "10".into())
        );
        let e = TickFormat::new(-0.0143, 0.0143, 6);
        assert_eq!(
            (e.format(0.005), e.format(-0.01)),
            ("0.005".into(), "-0.010".into())
        );
        assert_eq!(e.format(-1e-12), "0.000");
        let w = TickFormat::new(-0.29, 0.29, 6);
        assert_eq!(w.format(0.1), "0.1");
        let big = TickFormat::new(0.0, 2.0e6, 6);
        assert_eq!(big.format(1.5e6), "1.50e6");
        let degenerate = TickFormat::new(1.0, 1.0, 6);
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

    #[test]
    fn other_ranges_are_never_empty() {
        let nan = [f64::NAN, f64::INFINITY];
        assert_eq!(finite_bounds(nan.into_iter()), None);
        assert_eq!(
            finite_bounds([2.0, f64::NAN, -1.0].into_iter()),
            Some((-1.0, 2.0))
        );
        assert_eq!(time_range(nan.into_iter()), (0.0, 1.0));
        assert_eq!(time_range([3.0].into_iter()), (3.0, 4.0));
        assert_eq!(widen(2.0, 2.0), (1.9, 2.1));
        assert_eq!(widen(0.0, 0.0), (-0.5, 0.5));
        assert_eq!(widen(0.0, 3.0), (0.0, 3.0));
    }
}
