//! What is compared between a log and its simulation: the output channels,
//! measured and simulated on the same footing, and the figures of fit.
//!
//! * `dp_bar` always; `p_a_bar`, `p_b_bar` where the log has the lines;
//!   `omega_m_rad_s` always; `alpha_p`, `alpha_m` where the commands drive
//!   the plant and the log has the angles.
//! * A speed from `encoder_count` is the difference quotient over the last
//!   [`ENCODER_WINDOW_ROWS`] rows, (θ_k − θ_{k−M})/(t_k − t_{k−M}), of the
//!   logged count (unwrapped where the 32-bit counter wraps) and, the same
//!   way, of the simulated angle: both go through the same filter, so its
//!   lag does not count as a model error. The first M rows have no speed.
//! * NRMSE = ‖y − ŷ‖ / ‖y − ȳ‖ over the rows (y measured, ŷ simulated, ȳ the
//!   mean of y): 0 is a perfect fit, 1 no better than the mean (the measure
//!   of MATLAB's `compare` and `goodnessOfFit`, as 1 − fit).

use crate::log::{LogColumns, LogRow, PressureColumns, SpeedColumns};
use crate::plant::{Drive, Simulated};
use std::collections::VecDeque;
use std::f64::consts::TAU;

/// Rows of the encoder's difference quotient.
pub const ENCODER_WINDOW_ROWS: usize = 10;

/// The most channels a log has.
pub const MAX_CHANNELS: usize = 6;

/// An output compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    /// Δp, bar.
    Dp,
    /// p_A, bar.
    PA,
    /// p_B, bar.
    PB,
    /// ω_M, rad/s.
    Omega,
    /// α̃_P.
    AlphaP,
    /// α̃_M.
    AlphaM,
}

impl Channel {
    /// Its name (the log's column, and the key in `replay.json`).
    pub fn name(self) -> &'static str {
        match self {
            Channel::Dp => "dp_bar",
            Channel::PA => "p_a_bar",
            Channel::PB => "p_b_bar",
            Channel::Omega => "omega_m_rad_s",
            Channel::AlphaP => "alpha_p",
            Channel::AlphaM => "alpha_m",
        }
    }

    /// Its unit as a figure's axis says it (empty: dimensionless).
    pub fn unit(self) -> &'static str {
        match self {
            Channel::Dp | Channel::PA | Channel::PB => "bar",
            Channel::Omega => "rad/s",
            Channel::AlphaP | Channel::AlphaM => "",
        }
    }

    /// What it is, in words, for figure captions.
    pub fn caption(self) -> &'static str {
        match self {
            Channel::Dp => "pressure difference Δp",
            Channel::PA => "line pressure p_A",
            Channel::PB => "line pressure p_B",
            Channel::Omega => "motor speed ω_M",
            Channel::AlphaP => "pump angle α̃_P",
            Channel::AlphaM => "motor angle α̃_M",
        }
    }
}

/// The channels compared for a log with `columns` driven by `drive`.
pub fn channels(columns: &LogColumns, drive: Drive) -> Vec<Channel> {
    let mut c = vec![Channel::Dp];
    if columns.pressure == PressureColumns::Lines {
        c.extend([Channel::PA, Channel::PB]);
    }
    c.push(Channel::Omega);
    if drive == Drive::Commands && columns.angles {
        c.extend([Channel::AlphaP, Channel::AlphaM]);
    }
    c
}

/// The span of the first rows the initial state is estimated from, s.
pub const INITIAL_WINDOW_S: f64 = 0.05;

/// The most rows of that span used.
pub const INITIAL_WINDOW_ROWS: usize = 1000;

/// The state at the first row, estimated from the first rows (those within
/// [`INITIAL_WINDOW_S`] of it, at least 3, at most [`INITIAL_WINDOW_ROWS`]):
/// each measured signal by a least-squares parabola in time, taken at the
/// first row's time, so that the sensors' noise does not start the
/// lightly damped hydraulic mode; the speed from an encoder as the slope at
/// the start of the parabola through the unwrapped angle (one count in
/// 1 ms would be 1.5 rad/s). The commands, pump speed and load are the
/// first row's. `None` without rows.
pub fn initial_state(first_rows: &[LogRow], counts_per_rev: f64) -> Option<LogRow> {
    let first = *first_rows.first()?;
    let t0 = first.t_s;
    let head: Vec<&LogRow> = first_rows
        .iter()
        .enumerate()
        .take_while(|(i, r)| *i < 3 || r.t_s - t0 <= INITIAL_WINDOW_S)
        .take(INITIAL_WINDOW_ROWS)
        .map(|(_, r)| r)
        .collect();
    let at_start = |value: fn(&LogRow) -> f64| -> f64 {
        let points: Vec<(f64, f64)> = head.iter().map(|r| (r.t_s - t0, value(r))).collect();
        parabola_at_zero(&points).0
    };
    let mut x = first;
    if first.p_a_pa.is_finite() {
        x.p_a_pa = at_start(|r| r.p_a_pa);
        x.p_b_pa = at_start(|r| r.p_b_pa);
        x.dp_pa = x.p_a_pa - x.p_b_pa;
    } else {
        x.dp_pa = at_start(|r| r.dp_pa);
    }
    if first.alpha_p.is_finite() {
        x.alpha_p = at_start(|r| r.alpha_p);
        x.alpha_m = at_start(|r| r.alpha_m);
    }
    x.omega_m_rad_s = if first.omega_m_rad_s.is_finite() {
        at_start(|r| r.omega_m_rad_s)
    } else {
        let mut enc = Unwrap::new(first.encoder_count);
        let points: Vec<(f64, f64)> = head
            .iter()
            .map(|r| {
                (
                    r.t_s - t0,
                    enc.counts(r.encoder_count) * TAU / counts_per_rev,
                )
            })
            .collect();
        parabola_at_zero(&points).1
    };
    Some(x)
}

/// (value, slope) at τ = 0 of the least-squares parabola through the
/// points (τ, y); a line through two points, the value of one.
fn parabola_at_zero(points: &[(f64, f64)]) -> (f64, f64) {
    match points {
        [] => (f64::NAN, f64::NAN),
        [(_, y)] => (*y, 0.0),
        [(t0, y0), (t1, y1)] => {
            let slope = (y1 - y0) / (t1 - t0);
            (y0 - slope * t0, slope)
        }
        _ => {
            // normal equations of y ≈ a + b τ + c τ², τ scaled to [0, 1]
            let scale = points
                .iter()
                .fold(0.0f64, |m, p| m.max(p.0.abs()))
                .max(1e-12);
            let mut m = nalgebra::Matrix3::<f64>::zeros();
            let mut v = nalgebra::Vector3::<f64>::zeros();
            for &(t, y) in points {
                let s = t / scale;
                let phi = nalgebra::Vector3::new(1.0, s, s * s);
                m += phi * phi.transpose();
                v += phi * y;
            }
            match m.lu().solve(&v) {
                Some(c) => (c[0], c[1] / scale),
                None => (points[0].1, 0.0),
            }
        }
    }
}

/// A 32-bit counter's total since its first value.
struct Unwrap {
    last: f64,
    total: f64,
}

impl Unwrap {
    fn new(first: f64) -> Self {
        Self {
            last: first,
            total: 0.0,
        }
    }

    /// Counts since the first value, through wraps of the i32 register.
    fn counts(&mut self, count: f64) -> f64 {
        const SPAN: f64 = 4_294_967_296.0; // 2^32
        let mut d = count - self.last;
        if d > SPAN / 2.0 {
            d -= SPAN;
        } else if d < -SPAN / 2.0 {
            d += SPAN;
        }
        self.last = count;
        self.total += d;
        self.total
    }
}

/// Measured and simulated values of each channel, row by row.
pub struct Comparator {
    channels: Vec<Channel>,
    encoder: Option<Encoder>,
}

/// The encoder's window: (t, measured θ, simulated θ) of the last rows.
struct Encoder {
    counts_per_rev: f64,
    unwrap: Option<Unwrap>,
    window: VecDeque<(f64, f64, f64)>,
}

impl Comparator {
    /// For `channels`, with the speed logged as `speed` (an encoder of
    /// `counts_per_rev`).
    pub fn new(channels: Vec<Channel>, speed: SpeedColumns, counts_per_rev: f64) -> Self {
        Self {
            channels,
            encoder: (speed == SpeedColumns::Encoder).then(|| Encoder {
                counts_per_rev,
                unwrap: None,
                window: VecDeque::with_capacity(ENCODER_WINDOW_ROWS + 1),
            }),
        }
    }

    /// The channels, in the order of [`Self::compare`]'s values.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// (measured, simulated) of each channel at `row` with the plant at
    /// `sim`; NaN where there is nothing to compare yet (the encoder's
    /// first rows). Rows must come in order, each once.
    pub fn compare(&mut self, row: &LogRow, sim: &Simulated) -> [(f64, f64); MAX_CHANNELS] {
        let speed = match &mut self.encoder {
            None => (row.omega_m_rad_s, sim.omega_m_rad_s),
            Some(e) => e.speed(row, sim),
        };
        let mut out = [(f64::NAN, f64::NAN); MAX_CHANNELS];
        for (slot, c) in out.iter_mut().zip(&self.channels) {
            *slot = match c {
                Channel::Dp => (row.dp_pa * 1e-5, sim.dp_pa() * 1e-5),
                Channel::PA => (row.p_a_pa * 1e-5, sim.p_a_pa * 1e-5),
                Channel::PB => (row.p_b_pa * 1e-5, sim.p_b_pa * 1e-5),
                Channel::Omega => speed,
                Channel::AlphaP => (row.alpha_p, sim.alpha_p),
                Channel::AlphaM => (row.alpha_m, sim.alpha_m),
            };
        }
        out
    }
}

impl Encoder {
    fn speed(&mut self, row: &LogRow, sim: &Simulated) -> (f64, f64) {
        let unwrap = self
            .unwrap
            .get_or_insert_with(|| Unwrap::new(row.encoder_count));
        let theta = unwrap.counts(row.encoder_count) * TAU / self.counts_per_rev;
        if self.window.len() > ENCODER_WINDOW_ROWS {
            self.window.pop_front();
        }
        self.window.push_back((row.t_s, theta, sim.theta_m_rad));
        match (self.window.front(), self.window.back()) {
            (Some(a), Some(b)) if self.window.len() > ENCODER_WINDOW_ROWS => {
                let dt = b.0 - a.0;
                ((b.1 - a.1) / dt, (b.2 - a.2) / dt)
            }
            _ => (f64::NAN, f64::NAN),
        }
    }
}

/// The figures of fit of one channel, accumulated row by row in constant
/// memory (Welford's mean and sum of squares).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FitStats {
    /// Rows compared.
    pub rows: u64,
    mean: f64,
    /// Σ (y − ȳ)².
    spread: f64,
    /// Σ (y − ŷ)².
    error: f64,
    /// max |y − ŷ|.
    max_error: f64,
}

impl FitStats {
    /// Adds a row; non-finite pairs are skipped.
    pub fn push(&mut self, measured: f64, simulated: f64) {
        if !(measured.is_finite() && simulated.is_finite()) {
            return;
        }
        self.rows += 1;
        let d = measured - self.mean;
        self.mean += d / self.rows as f64;
        self.spread += d * (measured - self.mean);
        let e = measured - simulated;
        self.error += e * e;
        self.max_error = self.max_error.max(e.abs());
    }

    /// NRMSE (module docs); `None` for a constant or absent signal.
    pub fn nrmse(&self) -> Option<f64> {
        (self.spread > 0.0).then(|| (self.error / self.spread).sqrt())
    }

    /// The standard deviation of the measured values; `None` without rows.
    pub fn std_dev(&self) -> Option<f64> {
        (self.rows > 0).then(|| (self.spread / self.rows as f64).sqrt())
    }

    /// RMS of y − ŷ, in the channel's unit; `None` without rows.
    pub fn rms_error(&self) -> Option<f64> {
        (self.rows > 0).then(|| (self.error / self.rows as f64).sqrt())
    }

    /// max |y − ŷ|; `None` without rows.
    pub fn max_error(&self) -> Option<f64> {
        (self.rows > 0).then_some(self.max_error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nrmse_is_zero_for_a_perfect_fit_and_one_for_the_mean() {
        let y = [1.0, 3.0, 2.0, 6.0];
        let mean = y.iter().sum::<f64>() / 4.0;
        let (mut perfect, mut flat) = (FitStats::default(), FitStats::default());
        for v in y {
            perfect.push(v, v);
            flat.push(v, mean);
        }
        assert_eq!(perfect.nrmse(), Some(0.0));
        assert!((flat.nrmse().unwrap() - 1.0).abs() < 1e-12);
        let mut constant = FitStats::default();
        constant.push(2.0, 1.0);
        constant.push(2.0, 1.0);
        assert_eq!((constant.nrmse(), constant.rms_error()), (None, Some(1.0)));
    }

    #[test]
    fn the_counter_unwraps_through_the_i32_register() {
        let mut u = Unwrap::new(2_147_483_640.0);
        assert_eq!(u.counts(2_147_483_647.0), 7.0);
        assert_eq!(u.counts(-2_147_483_646.0), 10.0); // wrapped past MAX
        assert_eq!(u.counts(2_147_483_645.0), 5.0); // and back
    }
}
