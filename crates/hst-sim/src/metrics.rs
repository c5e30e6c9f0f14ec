//! Figures of merit of a run, accumulated sample by sample (no trace needed).
//!
//! Tracking errors are true against reference: e_ω = ω_Md − ω_M and
//! e_Δp = Δp_d − Δp, over t ≥ `from_s`. IAE = ∫|e| dt. The chattering index
//! of a command is Σ|u_k − u_{k−1}| / T (total variation per second). The
//! effort of a command is its RMS value. Observer errors are RMS of
//! q̂_U − q_U and τ̂_U − τ_U (both as the nominal model sees them).

use crate::trace::TraceRow;
use serde::{Deserialize, Serialize};

/// The metrics of one run, as written to `metrics.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Start of the evaluation window, s.
    pub from_s: f64,
    /// max |e_ω|, rad/s.
    pub omega_err_max_rad_s: f64,
    /// RMS e_ω, rad/s.
    pub omega_err_rms_rad_s: f64,
    /// ∫|e_ω| dt, rad.
    pub omega_iae: f64,
    /// max |e_Δp|, bar.
    pub dp_err_max_bar: f64,
    /// RMS e_Δp, bar.
    pub dp_err_rms_bar: f64,
    /// ∫|e_Δp| dt, bar·s.
    pub dp_iae: f64,
    /// Σ|Δu_P|/T, 1/s.
    pub chatter_u_p_per_s: f64,
    /// Σ|Δu_M|/T, 1/s.
    pub chatter_u_m_per_s: f64,
    /// RMS u_P.
    pub effort_u_p: f64,
    /// RMS u_M.
    pub effort_u_m: f64,
    /// RMS of q̂_U − q_U, m³/s.
    pub q_u_err_rms_m3_s: f64,
    /// RMS of τ̂_U − τ_U, N·m.
    pub tau_u_err_rms_nm: f64,
}

/// The metrics of a run as `runs.csv` and `summary.json` name them: the
/// fields of [`Metrics`] except `from_s`, in its order.
pub const METRIC_NAMES: [&str; 12] = [
    "omega_err_max_rad_s",
    "omega_err_rms_rad_s",
    "omega_iae",
    "dp_err_max_bar",
    "dp_err_rms_bar",
    "dp_iae",
    "chatter_u_p_per_s",
    "chatter_u_m_per_s",
    "effort_u_p",
    "effort_u_m",
    "q_u_err_rms_m3_s",
    "tau_u_err_rms_nm",
];

/// Number of metrics per run.
pub const N_METRICS: usize = METRIC_NAMES.len();

/// The values of [`METRIC_NAMES`], in that order.
pub fn metric_values(m: &Metrics) -> [f64; N_METRICS] {
    [
        m.omega_err_max_rad_s,
        m.omega_err_rms_rad_s,
        m.omega_iae,
        m.dp_err_max_bar,
        m.dp_err_rms_bar,
        m.dp_iae,
        m.chatter_u_p_per_s,
        m.chatter_u_m_per_s,
        m.effort_u_p,
        m.effort_u_m,
        m.q_u_err_rms_m3_s,
        m.tau_u_err_rms_nm,
    ]
}

/// Streaming accumulator of [`Metrics`].
#[derive(Clone, Debug, Default)]
pub struct MetricsAccumulator {
    from_s: f64,
    n: u64,
    t_first: f64,
    t_last: f64,
    m: Metrics,
    sq_omega: f64,
    sq_dp: f64,
    sq_up: f64,
    sq_um: f64,
    sq_q: f64,
    sq_tau: f64,
    prev: Option<(f64, f64, f64)>,
}

impl MetricsAccumulator {
    /// Evaluates rows with t ≥ `from_s`.
    pub fn new(from_s: f64) -> Self {
        Self {
            from_s,
            ..Default::default()
        }
    }

    /// Adds one sample.
    pub fn push(&mut self, r: &TraceRow) {
        if r.t_s < self.from_s {
            return;
        }
        let e_w = (r.omega_ref_rad_s - r.omega_rad_s).abs();
        let e_p = (r.dp_ref_bar - r.dp_bar).abs();
        if let Some((t, up, um)) = self.prev {
            let dt = r.t_s - t;
            self.m.omega_iae += e_w * dt;
            self.m.dp_iae += e_p * dt;
            self.m.chatter_u_p_per_s += (r.u_p - up).abs();
            self.m.chatter_u_m_per_s += (r.u_m - um).abs();
        } else {
            self.t_first = r.t_s;
        }
        self.t_last = r.t_s;
        self.prev = Some((r.t_s, r.u_p, r.u_m));
        self.n += 1;
        self.m.omega_err_max_rad_s = self.m.omega_err_max_rad_s.max(e_w);
        self.m.dp_err_max_bar = self.m.dp_err_max_bar.max(e_p);
        self.sq_omega += e_w * e_w;
        self.sq_dp += e_p * e_p;
        self.sq_up += r.u_p * r.u_p;
        self.sq_um += r.u_m * r.u_m;
        let eq = r.q_u_hat_m3_s - r.q_u_true_m3_s;
        let et = r.tau_u_hat_nm - r.tau_u_true_nm;
        self.sq_q += eq * eq;
        self.sq_tau += et * et;
    }

    /// The metrics of the samples pushed so far.
    pub fn finish(&self) -> Metrics {
        let mut m = self.m;
        m.from_s = self.from_s;
        if self.n == 0 {
            return m;
        }
        let n = self.n as f64;
        let span = self.t_last - self.t_first;
        if span > 0.0 {
            m.chatter_u_p_per_s /= span;
            m.chatter_u_m_per_s /= span;
        }
        m.omega_err_rms_rad_s = (self.sq_omega / n).sqrt();
        m.dp_err_rms_bar = (self.sq_dp / n).sqrt();
        m.effort_u_p = (self.sq_up / n).sqrt();
        m.effort_u_m = (self.sq_um / n).sqrt();
        m.q_u_err_rms_m3_s = (self.sq_q / n).sqrt();
        m.tau_u_err_rms_nm = (self.sq_tau / n).sqrt();
        m
    }
}

/// The metrics of a whole trace.
pub fn metrics(rows: &[TraceRow], from_s: f64) -> Metrics {
    let mut acc = MetricsAccumulator::new(from_s);
    rows.iter().for_each(|r| acc.push(r));
    acc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn metrics_of_a_known_signal() {
        // e_ω = 1 rad/s constant, e_Δp alternating ±2 bar, u_P switching 0/1 each sample
        let rows: Vec<TraceRow> = (0..=1000)
            .map(|k| TraceRow {
                t_s: k as f64 * 1e-3,
                omega_ref_rad_s: 11.0,
                omega_rad_s: 10.0,
                dp_ref_bar: if k % 2 == 0 { 2.0 } else { -2.0 },
                u_p: (k % 2) as f64,
                u_m: 0.8,
                ..Default::default()
            })
            .collect();
        let m = metrics(&rows, 0.0);
        assert_relative_eq!(m.omega_err_max_rad_s, 1.0);
        assert_relative_eq!(m.omega_err_rms_rad_s, 1.0);
        assert_relative_eq!(m.omega_iae, 1.0, epsilon = 1e-12);
        assert_relative_eq!(m.dp_err_max_bar, 2.0);
        assert_relative_eq!(m.dp_iae, 2.0, epsilon = 1e-12);
        assert_relative_eq!(m.chatter_u_p_per_s, 1000.0, epsilon = 1e-9);
        assert_relative_eq!(m.chatter_u_m_per_s, 0.0);
        assert_relative_eq!(m.effort_u_m, 0.8, epsilon = 1e-12);
        let late = metrics(&rows, 0.5);
        assert_relative_eq!(late.omega_iae, 0.5, epsilon = 1e-9);
    }
}
