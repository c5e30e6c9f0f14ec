//! A measured drive cycle as the reference ω_Md: a series file
//! (`t_s, omega_ref_rad_s`, read by [`hst_io::timeseries`]) smoothed into a
//! [`SpeedPlan`] whose three derivatives are exact and continuous
//! ([`SmoothedCycle`]; the scenario's `reference.csv`).
//!
//! # The smoother
//!
//! The rows (t_i, ω_i) are joined by straight lines and held beyond the
//! first and the last row: ω_lin(t). With h the smoothing
//! (`reference.csv_smoothing_s`), ω_lin is averaged over cells of width h
//! centred on the grid g_m = t_0 + m h,
//!
//! c_m = (1/h) ∫ ω_lin(t) dt over [g_m − h/2, g_m + h/2]
//!
//! (exact: the trapezoid of each piece of line within the cell), and ω_Md is
//! the quintic B-spline of these means,
//!
//! ω_Md(t) = Σ_m c_m β₅((t − t_0)/h − m),
//!
//! β₅ the centred cardinal B-spline of degree 5 (β₅ ≥ 0 on (−3, 3), zero
//! beyond, Σ_m β₅(x − m) = 1). On each cell [g_k, g_{k+1}] ω_Md is a
//! polynomial of degree 5 in u = (t − g_k)/h of the six means c_{k−2} …
//! c_{k+3}; ω̇_Md, ω̈_Md, ω⃛_Md are its derivatives (divided by h, h², h³),
//! so each is the exact derivative of the one above. The spline is C⁴:
//! ω⃛_Md is continuous and so is ω⁗_Md; nothing happens at the rows
//! themselves (a piecewise-linear interpolant differentiated three times
//! would put impulses there).
//!
//! What it does to the cycle, for a file known in advance:
//!
//! * **no lag**: the kernel is symmetric (zero phase), and a straight line
//!   passes unchanged (the means of a line are its values at the centres,
//!   and B-splines reproduce lines): a ramp keeps its timing exactly;
//! * **attenuation**: a sinusoid of frequency f is passed with the gain
//!   ≈ sinc⁷(f h) = (sin(π f h)/(π f h))⁷ (the box sinc, the spline sinc⁶):
//!   −3 dB at f ≈ 0.17/h (1.7 Hz for the default h = 0.1 s), −20 dB at
//!   f ≈ 0.43/h; a curve is flattened by (7/24) h² ω̈ (the kernel's
//!   variance, h²/12 + h²/2 = 7h²/12): a peak of ω̈ = −20 rad/s³ comes
//!   out 0.06 rad/s lower at h = 0.1 s;
//! * **the ends**: before t_0 − 3h ω_Md is exactly the first row's ω (its
//!   derivatives 0), after t_{n−1} + 3h the last row's; in between it
//!   blends smoothly (a cycle that starts at rest gives ω_Md = ω_0 until
//!   3h before it moves).
//!
//! # Cost
//!
//! The file is streamed (one row at a time); the cycle holds one mean per
//! cell, ⌈(t_{n−1} − t_0)/h + ½⌉ of them, both the rows and the means held
//! to a [`RowLimit`]. [`SmoothedCycle::at`] is O(1): the cell by
//! division, six means, a polynomial. [`SpeedPlan::bounds`] scans the means
//! of the stretch (B-splines are convex combinations of their coefficients)
//! up to [`MAX_BOUNDS_SCAN`] of them.

use hst_core::trajectory::{PlanBounds, SpeedPlan, SpeedReference};
use hst_io::timeseries::{RowLimit, SeriesError, SeriesReader};
use std::fmt;
use std::path::Path;

/// The column of ω_Md in a cycle's file, rad/s.
pub const OMEGA_COLUMN: &str = "omega_ref_rad_s";

/// The most means [`SpeedPlan::bounds`] scans: a longer stretch is
/// [`PlanBounds::UNKNOWN`] (the governor then looks ahead point by point).
pub const MAX_BOUNDS_SCAN: usize = 256;

/// The uniform quintic B-spline on one cell: row r holds the coefficients
/// of u^r (times 120) of the weights of c_{k−2} … c_{k+3}, i.e. of
/// β₅(u + 2 − i), i = 0 … 5.
const QUINTIC: [[f64; 6]; 6] = [
    [1.0, 26.0, 66.0, 26.0, 1.0, 0.0],
    [-5.0, -50.0, 0.0, 50.0, 5.0, 0.0],
    [10.0, 20.0, -60.0, 20.0, 10.0, 0.0],
    [-10.0, 20.0, 0.0, -20.0, 10.0, 0.0],
    [5.0, -20.0, 30.0, -20.0, 5.0, 0.0],
    [-1.0, 5.0, -10.0, 10.0, -5.0, 1.0],
];

/// A measured cycle smoothed into ω_Md with three continuous derivatives
/// ([module docs](self)).
#[derive(Clone, PartialEq)]
pub struct SmoothedCycle {
    /// t_0, the first row's time, s: the grid's origin.
    start_s: f64,
    /// t_{n−1}, the last row's time, s.
    end_s: f64,
    /// h, s.
    smoothing_s: f64,
    /// ω of the first row, rad/s: the mean of every cell before the first.
    first_rad_s: f64,
    /// ω of the last row, rad/s: the mean of every cell after the last.
    last_rad_s: f64,
    /// c_0 … c_{M−1}, rad/s.
    means: Vec<f64>,
}

impl fmt::Debug for SmoothedCycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SmoothedCycle")
            .field("start_s", &self.start_s)
            .field("end_s", &self.end_s)
            .field("smoothing_s", &self.smoothing_s)
            .field("means", &self.means.len())
            .finish()
    }
}

impl SmoothedCycle {
    /// Reads the cycle of `path` (columns `t_s`, [`OMEGA_COLUMN`]; others
    /// ignored) and smooths it with `smoothing_s` = h > 0 (finite). At
    /// least 2 rows; at most `limit.max` rows and as many means.
    pub fn read(path: &Path, smoothing_s: f64, limit: RowLimit) -> Result<Self, SeriesError> {
        let reader = SeriesReader::open(path, &[OMEGA_COLUMN])?;
        Self::from_reader(reader, smoothing_s, limit)
    }

    /// As [`Self::read`], from an open reader (whose wanted columns are
    /// [`OMEGA_COLUMN`] alone).
    pub fn from_reader(
        mut reader: SeriesReader,
        smoothing_s: f64,
        limit: RowLimit,
    ) -> Result<Self, SeriesError> {
        let h = smoothing_s;
        if !reader.has(OMEGA_COLUMN) {
            return Err(reader.error(
                Some(1),
                Some(OMEGA_COLUMN),
                format!("missing: a cycle's header names `t_s` and `{OMEGA_COLUMN}`"),
            ));
        }
        let mut value = [0.0];
        let too_few = |reader: &SeriesReader, rows: &str| {
            reader.error(
                None,
                None,
                format!(
                    "{rows}: a cycle needs at least 2 (a constant speed is \
                     reference.initial_omega_rad_s with reference.segments = [])"
                ),
            )
        };
        let Some(t0) = reader.next_row(&mut value)? else {
            return Err(too_few(&reader, "no rows"));
        };
        let w0 = value[0];
        let edge = |m: usize| t0 + (m as f64 + 0.5) * h;
        // cell 0 begins h/2 before the first row, where ω_lin holds ω_0
        let mut acc = w0 * (0.5 * h);
        let mut means: Vec<f64> = Vec::new();
        let (mut ta, mut wa) = (t0, w0);
        let mut rows = 1u64;
        while let Some(tb) = reader.next_row(&mut value)? {
            rows += 1;
            limit.check(&reader, rows, "rows")?;
            let wb = value[0];
            let slope = (wb - wa) / (tb - ta);
            let (mut p, mut wp) = (ta, wa);
            loop {
                let right = edge(means.len());
                if right > tb {
                    acc += (tb - p) * 0.5 * (wp + wb);
                    break;
                }
                if right <= p {
                    return Err(reader.error(
                        None,
                        Some("t_s"),
                        format!(
                            "cells of the smoothing h = {h} s are below the rounding of \
                             times near {p} s: a larger smoothing"
                        ),
                    ));
                }
                let wr = wa + slope * (right - ta);
                acc += (right - p) * 0.5 * (wp + wr);
                push_mean(&reader, &mut means, acc / h, limit)?;
                acc = 0.0;
                (p, wp) = (right, wr);
            }
            (ta, wa) = (tb, wb);
        }
        if rows < 2 {
            return Err(too_few(&reader, "1 row"));
        }
        // the last cell ends after the last row, where ω_lin holds it
        acc += (edge(means.len()) - ta) * wa;
        push_mean(&reader, &mut means, acc / h, limit)?;
        Ok(Self {
            start_s: t0,
            end_s: ta,
            smoothing_s: h,
            first_rad_s: w0,
            last_rad_s: wa,
            means,
        })
    }

    /// The last row's time t_{n−1}, s: where the cycle ends (and its
    /// re-timed arrival is measured, `arrival_delay_s`).
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// The smoothing h, s.
    pub fn smoothing_s(&self) -> f64 {
        self.smoothing_s
    }

    /// c_m: the means, the first row's ω before them, the last's after.
    fn mean(&self, m: i64) -> f64 {
        match usize::try_from(m) {
            Err(_) => self.first_rad_s,
            Ok(i) => self.means.get(i).copied().unwrap_or(self.last_rad_s),
        }
    }

    /// The cell of `t_s` as x = (t − t_0)/h, clamped to the cells that are
    /// not wholly held (−4 before, M + 2 after: there every mean is the
    /// held value).
    fn cell(&self, t_s: f64) -> f64 {
        let x = (t_s - self.start_s) / self.smoothing_s;
        x.clamp(-4.0, self.means.len() as f64 + 2.0)
    }
}

/// One more mean: finite, and within the limit.
fn push_mean(
    reader: &SeriesReader,
    means: &mut Vec<f64>,
    mean: f64,
    limit: RowLimit,
) -> Result<(), SeriesError> {
    if !mean.is_finite() {
        return Err(reader.error(
            None,
            Some(OMEGA_COLUMN),
            format!(
                "the mean of cell {} is not finite (values or times beyond the range of \
                 a float)",
                means.len()
            ),
        ));
    }
    means.push(mean);
    limit.check(reader, means.len() as u64, "cells of the smoothing")
}

/// ω held at `omega_rad_s`: no derivative.
fn held(omega_rad_s: f64) -> SpeedReference {
    SpeedReference {
        omega_rad_s,
        ..SpeedReference::default()
    }
}

impl SpeedPlan for SmoothedCycle {
    /// ω_Md(t) on its cell k = ⌊x⌋, x = (t − t_0)/h, u = x − k: p(u) =
    /// Σ_r a_r u^r with a_r = Σ_i QUINTIC[r][i] c_{k−2+i}/120 (about c_k, so
    /// that a constant stretch is exact), and ω̇ = p′/h, ω̈ = p″/h²,
    /// ω⃛ = p‴/h³. The held value itself before t_0 − 3h and after
    /// t_{n−1} + 3h (and for a time that is not a number: the first).
    fn at(&self, t_s: f64) -> SpeedReference {
        let x = (t_s - self.start_s) / self.smoothing_s;
        if x.is_nan() || x < -3.0 {
            return held(self.first_rad_s);
        }
        if x >= self.means.len() as f64 + 2.0 {
            return held(self.last_rad_s);
        }
        let k = x.floor();
        let u = x - k;
        let k = k as i64;
        let centre = self.mean(k);
        let mut a = [0.0; 6];
        for i in 0..6 {
            let d = self.mean(k - 2 + i as i64) - centre;
            for (r, row) in QUINTIC.iter().enumerate() {
                a[r] += row[i] * d;
            }
        }
        let a = a.map(|v| v / 120.0);
        let h = self.smoothing_s;
        let p = centre + a[0] + u * (a[1] + u * (a[2] + u * (a[3] + u * (a[4] + u * a[5]))));
        let p1 = a[1] + u * (2.0 * a[2] + u * (3.0 * a[3] + u * (4.0 * a[4] + u * 5.0 * a[5])));
        let p2 = 2.0 * a[2] + u * (6.0 * a[3] + u * (12.0 * a[4] + u * 20.0 * a[5]));
        let p3 = 6.0 * a[3] + u * (24.0 * a[4] + u * 60.0 * a[5]);
        SpeedReference {
            omega_rad_s: p,
            omega_dot: p1 / h,
            omega_ddot: p2 / (h * h),
            omega_dddot: p3 / (h * h * h),
        }
    }

    /// On cell k, ω_Md is a convex combination of c_{k−2} … c_{k+3} and
    /// ω̇_Md of (c_m − c_{m−1})/h, m = k−1 … k+3 (the derivative of a
    /// B-spline is the B-spline of one degree less of the differences): the
    /// box of those over the cells of the stretch, or
    /// [`PlanBounds::UNKNOWN`] beyond [`MAX_BOUNDS_SCAN`] means.
    fn bounds(&self, from_s: f64, to_s: f64) -> PlanBounds {
        let (a, b) = (self.cell(from_s), self.cell(to_s));
        if a.is_nan() || b.is_nan() || a > b {
            return PlanBounds::UNKNOWN;
        }
        let (first, last) = (a.floor() as i64 - 2, b.floor() as i64 + 3);
        if last - first >= MAX_BOUNDS_SCAN as i64 {
            return PlanBounds::UNKNOWN;
        }
        let h = self.smoothing_s;
        let mut previous = self.mean(first);
        let mut bounds = PlanBounds {
            omega_min_rad_s: previous,
            omega_max_rad_s: previous,
            omega_dot_min_rad_s2: f64::INFINITY,
            omega_dot_max_rad_s2: f64::NEG_INFINITY,
        };
        for m in first + 1..=last {
            let c = self.mean(m);
            let rate = (c - previous) / h;
            bounds.omega_min_rad_s = bounds.omega_min_rad_s.min(c);
            bounds.omega_max_rad_s = bounds.omega_max_rad_s.max(c);
            bounds.omega_dot_min_rad_s2 = bounds.omega_dot_min_rad_s2.min(rate);
            bounds.omega_dot_max_rad_s2 = bounds.omega_dot_max_rad_s2.max(rate);
            previous = c;
        }
        bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    const LIMIT: RowLimit = RowLimit {
        max: 100_000,
        setting: "limits.max_samples",
    };

    fn cycle(text: &str, h: f64) -> Result<SmoothedCycle, SeriesError> {
        let reader = SeriesReader::from_reader(
            "cycle.csv",
            Box::new(Cursor::new(text.to_string())),
            &[OMEGA_COLUMN],
        )?;
        SmoothedCycle::from_reader(reader, h, LIMIT)
    }

    fn csv(rows: impl Iterator<Item = (f64, f64)>) -> String {
        let mut s = String::from("t_s,omega_ref_rad_s\n");
        for (t, w) in rows {
            s.push_str(&format!("{t},{w}\n"));
        }
        s
    }

    /// β₅(y) by its truncated powers: (1/120) Σ_j (−1)^j C(6, j) (y + 3 − j)₊⁵.
    fn beta5(y: f64) -> f64 {
        const C6: [f64; 7] = [1.0, 6.0, 15.0, 20.0, 15.0, 6.0, 1.0];
        let mut sum = 0.0;
        for (j, c) in C6.iter().enumerate() {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * c * (y + 3.0 - j as f64).max(0.0).powi(5);
        }
        sum / 120.0
    }

    #[test]
    fn the_cell_polynomials_are_the_quintic_b_spline() {
        for u in [0.0f64, 0.1, 0.37, 0.5, 0.81, 0.999] {
            for i in 0..6 {
                let w: f64 = QUINTIC
                    .iter()
                    .zip(0..)
                    .map(|(row, r)| row[i] * u.powi(r))
                    .sum::<f64>()
                    / 120.0;
                let want = beta5(u + 2.0 - i as f64);
                assert!((w - want).abs() < 1e-13, "u = {u}, i = {i}: {w} vs {want}");
            }
        }
    }

    #[test]
    fn a_ramp_passes_unchanged_and_the_ends_are_held() {
        // 0 until 1 s, then 10 rad/s² to 5 s (40 rad/s), held
        let text = csv((0..=600).map(|i| {
            let t = i as f64 * 0.01;
            (t, (10.0 * (t - 1.0)).clamp(0.0, 40.0))
        }));
        let c = cycle(&text, 0.1).unwrap();
        for t in [1.5, 2.0, 3.33, 4.6] {
            let r = c.at(t);
            assert!(
                (r.omega_rad_s - 10.0 * (t - 1.0)).abs() < 1e-9,
                "{t}: {r:?}"
            );
            assert!((r.omega_dot - 10.0).abs() < 1e-8, "{t}: {r:?}");
            assert!(r.omega_ddot.abs() < 1e-6 && r.omega_dddot.abs() < 1e-4);
        }
        // at rest until 3h before the ramp, exactly
        assert_eq!(c.at(0.69), held(0.0));
        assert_eq!(c.at(-5.0), held(0.0));
        assert_eq!(c.at(100.0), held(40.0));
        assert_eq!(c.end_s(), 600.0 * 0.01);
    }

    #[test]
    fn each_derivative_is_that_of_the_one_above_and_the_jerk_is_continuous() {
        // coarse, noisy-looking rows (at 0.05 s), corners everywhere
        let text = csv((0..=200).map(|i| {
            let t = i as f64 * 0.05;
            (
                t,
                50.0 * (0.7 * t).sin() + if i % 3 == 0 { 2.0 } else { -1.0 },
            )
        }));
        let c = cycle(&text, 0.1).unwrap();
        let dt = 1e-5;
        let mut worst = [0.0f64; 3];
        let mut t = 0.003;
        while t < 10.0 {
            let (lo, mid, hi) = (c.at(t - dt), c.at(t), c.at(t + dt));
            let num = [
                (hi.omega_rad_s - lo.omega_rad_s) / (2.0 * dt),
                (hi.omega_dot - lo.omega_dot) / (2.0 * dt),
                (hi.omega_ddot - lo.omega_ddot) / (2.0 * dt),
            ];
            let exact = [mid.omega_dot, mid.omega_ddot, mid.omega_dddot];
            for i in 0..3 {
                let e = (num[i] - exact[i]).abs() / (1.0 + exact[i].abs());
                worst[i] = worst[i].max(e);
            }
            t += 0.0137;
        }
        assert!(worst.iter().all(|e| *e < 1e-5), "{worst:?}");
        // ω⃛ continuous: across every cell boundary it does not jump
        let h = 0.1;
        for k in 1..100 {
            let edge = k as f64 * h;
            let (a, b) = (c.at(edge - 1e-9), c.at(edge + 1e-9));
            let scale = 1.0 + a.omega_dddot.abs();
            assert!(
                (a.omega_dddot - b.omega_dddot).abs() / scale < 1e-4,
                "{edge}: {a:?} {b:?}"
            );
        }
    }

    #[test]
    fn a_sinusoid_is_attenuated_as_documented() {
        // the gain at f = 0.17/h is about −3 dB (sinc⁷): h = 0.1 s, 1.7 Hz
        let (h, f) = (0.1, 1.7);
        let text = csv((0..=20_000).map(|i| {
            let t = i as f64 * 0.001;
            (t, (std::f64::consts::TAU * f * t).sin())
        }));
        let c = cycle(&text, h).unwrap();
        let peak = (5000..15000)
            .map(|i| c.at(i as f64 * 0.001).omega_rad_s.abs())
            .fold(0.0, f64::max);
        let x = std::f64::consts::PI * f * h;
        let sinc7 = (x.sin() / x).powi(7);
        assert!((peak - sinc7).abs() < 0.01, "{peak} vs {sinc7}");
        assert!(
            (peak - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.02,
            "{peak}"
        );
    }

    #[test]
    fn the_bounds_hold_the_plan() {
        let text = csv((0..=300).map(|i| {
            let t = i as f64 * 0.02;
            (t, 80.0 * (1.3 * t).sin() * (0.4 * t).cos())
        }));
        let c = cycle(&text, 0.1).unwrap();
        for (from, to) in [(0.0, 1.3), (-1.0, 0.2), (2.05, 2.07), (5.5, 9.0)] {
            let b = c.bounds(from, to);
            for i in 0..=1000 {
                let r = c.at(from + (to - from) * i as f64 / 1000.0);
                let tol = 1e-9;
                assert!(
                    r.omega_rad_s >= b.omega_min_rad_s - tol
                        && r.omega_rad_s <= b.omega_max_rad_s + tol
                        && r.omega_dot >= b.omega_dot_min_rad_s2 - tol
                        && r.omega_dot <= b.omega_dot_max_rad_s2 + tol,
                    "[{from}, {to}]: {r:?} outside {b:?}"
                );
            }
        }
        // a stretch of more than MAX_BOUNDS_SCAN means is not bounded
        let fine = cycle(&text, 0.01).unwrap();
        assert_ne!(fine.bounds(0.0, 2.0), PlanBounds::UNKNOWN);
        assert_eq!(fine.bounds(0.0, 3.0), PlanBounds::UNKNOWN);
        assert_eq!(c.bounds(2.0, 1.0), PlanBounds::UNKNOWN);
    }

    #[test]
    fn bad_cycles_are_errors_naming_the_file() {
        let long = csv((0..=10).map(|i| (i as f64, 1.0)));
        let cases: [(&str, f64, &str); 6] = [
            (
                "t_s,x\n0,1\n1,2\n",
                0.1,
                "cycle.csv, line 1, column `omega_ref_rad_s`: missing",
            ),
            (
                "t_s,omega_ref_rad_s\n",
                0.1,
                "cycle.csv: no rows: a cycle needs at least 2",
            ),
            (
                "t_s,omega_ref_rad_s\n0,1\n",
                0.1,
                "cycle.csv: 1 row: a cycle needs at least 2",
            ),
            (
                &long,
                0.1,
                "more than 50 cells of the smoothing, the limit of limits.max_samples",
            ),
            (
                "t_s,omega_ref_rad_s\n1e9,1\n1000000001,2\n",
                1e-9,
                "below the rounding",
            ),
            (
                "t_s,omega_ref_rad_s\n0,1e308\n1,1.7e308\n",
                1.0,
                "the mean of cell 0 is not finite",
            ),
        ];
        for (text, h, want) in cases {
            let reader = SeriesReader::from_reader(
                "cycle.csv",
                Box::new(Cursor::new(text.to_string())),
                &[OMEGA_COLUMN],
            )
            .unwrap();
            let limit = RowLimit {
                max: 50,
                setting: "limits.max_samples",
            };
            let e = SmoothedCycle::from_reader(reader, h, limit)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
