//! A signal of a trace as the points of one line: non-finite samples
//! skipped, long series reduced to at most [`MAX_POINTS_PER_SERIES`] points
//! by keeping the minimum and the maximum of each time bucket, which keeps
//! the envelope of chattering signals visible.

use hst_sim::trace::TraceRow;

use super::style::LineStyle;

/// Upper bound on the points drawn per series after min/max decimation.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// One line of a panel.
#[derive(Debug)]
pub(crate) struct Series {
    /// Its legend entry.
    pub(crate) label: String,
    pub(crate) style: LineStyle,
    /// (t in s, y), in time order.
    pub(crate) points: Vec<(f64, f64)>,
}

/// The samples of `y` against time, non-finite ones skipped, min/max
/// decimated to at most [`MAX_POINTS_PER_SERIES`] points.
pub(crate) fn series(
    rows: &[TraceRow],
    label: &str,
    style: LineStyle,
    y: impl Fn(&TraceRow) -> f64,
) -> Series {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.t_s, y(r)))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    Series {
        label: label.to_string(),
        style,
        points: decimate_min_max(points, MAX_POINTS_PER_SERIES),
    }
}

/// Keeps at most `max_points` points: the minimum and the maximum of each of
/// `max_points / 2` equal-count buckets, in time order.
fn decimate_min_max(points: Vec<(f64, f64)>, max_points: usize) -> Vec<(f64, f64)> {
    let buckets = max_points / 2;
    if points.len() <= max_points || buckets == 0 {
        return points;
    }
    let bucket_len = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in points.chunks(bucket_len) {
        let (mut i_min, mut i_max) = (0, 0);
        for (i, &(_, y)) in chunk.iter().enumerate() {
            if y < chunk[i_min].1 {
                i_min = i;
            }
            if y > chunk[i_max].1 {
                i_max = i;
            }
        }
        let (first, second) = if i_min <= i_max {
            (i_min, i_max)
        } else {
            (i_max, i_min)
        };
        out.push(chunk[first]);
        if second != first {
            out.push(chunk[second]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_bounds_the_count() {
        let points: Vec<(f64, f64)> = (0..10_001)
            .map(|i| (i as f64, if i % 2 == 0 { 1.0 } else { -1.0 } * i as f64))
            .collect();
        let reduced = decimate_min_max(points.clone(), MAX_POINTS_PER_SERIES);
        assert!(reduced.len() <= MAX_POINTS_PER_SERIES);
        assert!(reduced.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        let max = reduced.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = reduced.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min, max), (-9999.0, 10_000.0));
        let short = points[..50].to_vec();
        assert_eq!(
            decimate_min_max(short.clone(), MAX_POINTS_PER_SERIES),
            short
        );
    }

    #[test]
    fn non_finite_samples_are_skipped() {
        let rows: Vec<TraceRow> = [0.0, f64::NAN, 2.0, 3.0]
            .iter()
            .enumerate()
            .map(|(i, &t)| TraceRow {
                t_s: t,
                dp_bar: if i == 2 { f64::INFINITY } else { i as f64 },
                ..TraceRow::default()
            })
            .collect();
        let style = LineStyle {
            color: crate::plot::style::BLUE,
            width_px: 1,
        };
        let s = series(&rows, "Δp", style, |r| r.dp_bar);
        assert_eq!(s.points, [(0.0, 0.0), (3.0, 3.0)]);
    }
}
