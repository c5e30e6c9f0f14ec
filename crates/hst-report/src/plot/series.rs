//! The signals of a run as the points of lines, in memory that does not grow
//! with the run: [`TraceSeries`] takes the rows as they come and keeps, for
//! every [`Quantity`] a figure draws, at most [`MAX_POINTS_PER_SERIES`]
//! points. Non-finite samples are skipped; a quantity with more finite
//! samples than that keeps the minimum and the maximum of each of
//! `MAX_POINTS_PER_SERIES / 2` time buckets of equal length (in samples,
//! known up front from the run's sample count), which keeps the envelope of
//! chattering signals visible.

use hst_sim::trace::{TraceRow, TraceSink};

use super::axes::time_range;
use super::style::LineStyle;

/// Upper bound on the points drawn per series after min/max decimation.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// Cubic metres per second to litres per minute.
const M3_S_TO_L_MIN: f64 = 60_000.0;

/// A quantity of a trace that a figure draws, and how it is read from a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Quantity {
    OmegaRef,
    /// The plan before re-timing, rad/s.
    OmegaPlan,
    OmegaRefDot,
    OmegaRefDdot,
    DpRef,
    DpRefDot,
    DpRefDdot,
    Omega,
    Dp,
    /// e_ω = ω_Md − ω_M, rad/s.
    SpeedError,
    /// e_Δp = Δp_d − Δp, bar.
    PressureError,
    TauUTrue,
    TauUHat,
    /// q_U as the nominal model sees it, L/min.
    QUTrueLMin,
    /// The observer's q̂_U, L/min.
    QUHatLMin,
    AlphaP,
    AlphaM,
    UP,
    UM,
    /// True vehicle speed, km/h.
    VehicleSpeedKmH,
    /// True engine speed, rpm.
    EngineSpeedRpm,
    /// True line pressures, bar.
    PA,
    PB,
    /// The cap on |Δp_d|, bar.
    DpCap,
    /// The operator's pedals and lever.
    Pedal,
    Direction,
    Inching,
}

impl Quantity {
    /// Every quantity, in the order of [`TraceSeries`]'s lines.
    const ALL: [Quantity; 27] = [
        Quantity::OmegaRef,
        Quantity::OmegaPlan,
        Quantity::OmegaRefDot,
        Quantity::OmegaRefDdot,
        Quantity::DpRef,
        Quantity::DpRefDot,
        Quantity::DpRefDdot,
        Quantity::Omega,
        Quantity::Dp,
        Quantity::SpeedError,
        Quantity::PressureError,
        Quantity::TauUTrue,
        Quantity::TauUHat,
        Quantity::QUTrueLMin,
        Quantity::QUHatLMin,
        Quantity::AlphaP,
        Quantity::AlphaM,
        Quantity::UP,
        Quantity::UM,
        Quantity::VehicleSpeedKmH,
        Quantity::EngineSpeedRpm,
        Quantity::PA,
        Quantity::PB,
        Quantity::DpCap,
        Quantity::Pedal,
        Quantity::Direction,
        Quantity::Inching,
    ];

    /// Its value in `r`.
    fn value(self, r: &TraceRow) -> f64 {
        match self {
            Quantity::OmegaRef => r.omega_ref_rad_s,
            Quantity::OmegaPlan => r.omega_plan_rad_s,
            Quantity::OmegaRefDot => r.omega_ref_dot_rad_s2,
            Quantity::OmegaRefDdot => r.omega_ref_ddot_rad_s3,
            Quantity::DpRef => r.dp_ref_bar,
            Quantity::DpRefDot => r.dp_ref_dot_bar_s,
            Quantity::DpRefDdot => r.dp_ref_ddot_bar_s2,
            Quantity::Omega => r.omega_rad_s,
            Quantity::Dp => r.dp_bar,
            Quantity::SpeedError => r.omega_ref_rad_s - r.omega_rad_s,
            Quantity::PressureError => r.dp_ref_bar - r.dp_bar,
            Quantity::TauUTrue => r.tau_u_true_nm,
            Quantity::TauUHat => r.tau_u_hat_nm,
            Quantity::QUTrueLMin => r.q_u_true_m3_s * M3_S_TO_L_MIN,
            Quantity::QUHatLMin => r.q_u_hat_m3_s * M3_S_TO_L_MIN,
            Quantity::AlphaP => r.alpha_p,
            Quantity::AlphaM => r.alpha_m,
            Quantity::UP => r.u_p,
            Quantity::UM => r.u_m,
            Quantity::VehicleSpeedKmH => r.vehicle_speed_km_h,
            Quantity::EngineSpeedRpm => r.engine_speed_rpm,
            Quantity::PA => r.p_a_bar,
            Quantity::PB => r.p_b_bar,
            Quantity::DpCap => r.dp_cap_bar,
            Quantity::Pedal => r.pedal,
            Quantity::Direction => r.direction,
            Quantity::Inching => r.inching,
        }
    }
}

/// One line of a panel.
#[derive(Debug)]
pub(crate) struct Series {
    /// Its legend entry.
    pub(crate) label: String,
    pub(crate) style: LineStyle,
    /// (t in s, y), in time order.
    pub(crate) points: Vec<(f64, f64)>,
}

/// The line of `quantity` in `trace`.
pub(crate) fn series(
    trace: &TraceSeries,
    label: &str,
    style: LineStyle,
    quantity: Quantity,
) -> Series {
    Series {
        label: label.to_string(),
        style,
        points: trace.signals.points(quantity as usize),
    }
}

/// What the figures draw of one run, taken row by row: the time span, the
/// row count, and each quantity a figure draws, with at most
/// [`MAX_POINTS_PER_SERIES`] points. Its memory is bounded whatever the
/// run's length, as long as the run has the rows it was created for.
#[derive(Clone, Debug)]
pub struct TraceSeries {
    /// Whether the reference was re-timed (a row with a delay).
    retimed: bool,
    signals: SignalSeries,
}

impl TraceSeries {
    /// For a run of `rows` rows (`Scenario::samples`); it decides the length
    /// of the time buckets.
    pub fn new(rows: u64) -> Self {
        Self {
            retimed: false,
            signals: SignalSeries::new(Quantity::ALL.len(), rows),
        }
    }

    /// The series of rows held in memory.
    pub fn from_rows(rows: &[TraceRow]) -> Self {
        let mut trace = Self::new(rows.len() as u64);
        rows.iter().for_each(|r| trace.push(r));
        trace
    }

    /// Rows taken.
    pub fn rows(&self) -> u64 {
        self.signals.rows
    }

    /// Whether the reference of a row taken was re-timed, so that it differs
    /// from the plan.
    pub fn retimed(&self) -> bool {
        self.retimed
    }
}

/// Signals taken row by row, each decimated as [`TraceSeries`]'s (module
/// docs): for figures of anything that streams (a replayed log).
#[derive(Clone, Debug)]
pub struct SignalSeries {
    rows: u64,
    /// Rows per time bucket.
    bucket_rows: u64,
    t_bounds: Option<(f64, f64)>,
    lines: Vec<Line>,
}

impl SignalSeries {
    /// `signals` signals over `rows` rows (which decides the buckets).
    pub fn new(signals: usize, rows: u64) -> Self {
        let buckets = (MAX_POINTS_PER_SERIES / 2) as u64;
        Self {
            rows: 0,
            bucket_rows: rows.div_ceil(buckets).max(1),
            t_bounds: None,
            lines: vec![Line::default(); signals],
        }
    }

    /// The row at `t_s` with each signal's value (non-finite: skipped).
    pub fn push(&mut self, t_s: f64, values: impl IntoIterator<Item = f64>) {
        let k = self.rows;
        self.rows += 1;
        if !t_s.is_finite() {
            return;
        }
        self.t_bounds = Some(match self.t_bounds {
            None => (t_s, t_s),
            Some((lo, hi)) => (lo.min(t_s), hi.max(t_s)),
        });
        let bucket = k / self.bucket_rows;
        for (line, y) in self.lines.iter_mut().zip(values) {
            if y.is_finite() {
                line.push(bucket, k, (t_s, y));
            }
        }
    }

    /// The points of signal `i` (none for a signal it does not have).
    pub(crate) fn points(&self, i: usize) -> Vec<(f64, f64)> {
        self.lines.get(i).map(Line::points).unwrap_or_default()
    }

    /// The time axis of its rows.
    pub(crate) fn time_range(&self) -> (f64, f64) {
        time_range(self.t_bounds.into_iter().flat_map(|(lo, hi)| [lo, hi]))
    }
}

/// The time axis over the finite times of all `traces`; `0..1` when there
/// is nothing to show.
pub(crate) fn time_range_of<'a>(traces: impl IntoIterator<Item = &'a TraceSeries>) -> (f64, f64) {
    time_range(
        traces
            .into_iter()
            .filter_map(|t| t.signals.t_bounds)
            .flat_map(|(lo, hi)| [lo, hi]),
    )
}

impl TraceSink for TraceSeries {
    fn push(&mut self, r: &TraceRow) {
        self.retimed |= r.reference_delay_s > 0.0;
        self.signals
            .push(r.t_s, Quantity::ALL.iter().map(|q| q.value(r)));
    }
}

/// The points of one quantity: every finite one as long as there are at
/// most [`MAX_POINTS_PER_SERIES`], and the min/max of each bucket.
#[derive(Clone, Debug, Default)]
struct Line {
    finite: usize,
    /// Every finite point, until there are more than the maximum.
    all: Vec<(f64, f64)>,
    /// The min and max of each closed bucket, in time order.
    decimated: Vec<(f64, f64)>,
    open: Option<Bucket>,
}

/// The bucket being filled: its index, and its first minimum and first
/// maximum with their row numbers.
#[derive(Clone, Copy, Debug)]
struct Bucket {
    index: u64,
    min: (u64, (f64, f64)),
    max: (u64, (f64, f64)),
}

impl Bucket {
    /// The min and max in time order, once if they are the same point.
    fn extremes(&self) -> impl Iterator<Item = (f64, f64)> {
        let (first, second) = if self.min.0 <= self.max.0 {
            (self.min, self.max)
        } else {
            (self.max, self.min)
        };
        std::iter::once(first.1).chain((second.0 != first.0).then_some(second.1))
    }
}

impl Line {
    /// Adds the finite point `p` of row `k`, in time bucket `bucket`.
    fn push(&mut self, bucket: u64, k: u64, p: (f64, f64)) {
        self.finite += 1;
        if self.finite <= MAX_POINTS_PER_SERIES {
            self.all.push(p);
        } else if !self.all.is_empty() {
            self.all = Vec::new();
        }
        match &mut self.open {
            Some(b) if b.index == bucket => {
                if p.1 < b.min.1 .1 {
                    b.min = (k, p);
                }
                if p.1 > b.max.1 .1 {
                    b.max = (k, p);
                }
            }
            open => {
                if let Some(done) = open.take() {
                    self.decimated.extend(done.extremes());
                }
                *open = Some(Bucket {
                    index: bucket,
                    min: (k, p),
                    max: (k, p),
                });
            }
        }
    }

    /// Its points: all of them, or the decimated ones.
    fn points(&self) -> Vec<(f64, f64)> {
        if self.finite <= MAX_POINTS_PER_SERIES {
            return self.all.clone();
        }
        let mut points = self.decimated.clone();
        points.extend(self.open.iter().flat_map(Bucket::extremes));
        points
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(ys: impl Iterator<Item = f64>) -> Vec<TraceRow> {
        ys.enumerate()
            .map(|(i, y)| TraceRow {
                t_s: i as f64,
                dp_bar: y,
                ..TraceRow::default()
            })
            .collect()
    }

    #[test]
    fn decimation_keeps_extremes_and_bounds_the_count() {
        let alternating = (0..10_001).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 } * i as f64);
        let trace = TraceSeries::from_rows(&rows(alternating));
        let reduced = trace.signals.points(Quantity::Dp as usize);
        assert!(reduced.len() <= MAX_POINTS_PER_SERIES);
        assert!(reduced.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        let max = reduced.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = reduced.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((min, max), (-9999.0, 10_000.0));
        let short = TraceSeries::from_rows(&rows((0..50).map(f64::from)));
        let kept = short.signals.points(Quantity::Dp as usize);
        assert_eq!(
            kept,
            (0..50).map(|i| (i as f64, i as f64)).collect::<Vec<_>>()
        );
    }

    #[test]
    fn buckets_are_equal_runs_of_samples_with_the_first_extremes() {
        // 4000 rows: buckets of 4; in each, a flat start, the maximum twice
        // and the minimum last.
        let ys = (0..4000).map(|i| [0.0, 2.0, 2.0, -1.0][i % 4]);
        let trace = TraceSeries::from_rows(&rows(ys));
        let points = trace.signals.points(Quantity::Dp as usize);
        assert_eq!(points.len(), 2000);
        assert_eq!(
            &points[..4],
            [(1.0, 2.0), (3.0, -1.0), (5.0, 2.0), (7.0, -1.0)]
        );
    }

    #[test]
    fn memory_does_not_grow_with_the_run() {
        let mut trace = TraceSeries::new(1_000_000);
        for i in 0..1_000_000 {
            trace.push(&TraceRow {
                t_s: i as f64 * 1e-3,
                u_p: (i % 7) as f64,
                ..TraceRow::default()
            });
        }
        assert_eq!(trace.rows(), 1_000_000);
        assert_eq!(trace.signals.t_bounds, Some((0.0, 999.999)));
        for line in &trace.signals.lines {
            assert!(line.all.capacity() <= MAX_POINTS_PER_SERIES);
            assert!(line.decimated.len() <= MAX_POINTS_PER_SERIES);
        }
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
        let style = LineStyle::new(crate::plot::style::BLUE, 1);
        let trace = TraceSeries::from_rows(&rows);
        let s = series(&trace, "Δp", style, Quantity::Dp);
        assert_eq!(s.points, [(0.0, 0.0), (3.0, 3.0)]);
        assert_eq!(
            (trace.rows(), trace.signals.t_bounds),
            (4, Some((0.0, 3.0)))
        );
    }
}
