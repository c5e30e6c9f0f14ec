//! Figures of merit of a run, accumulated sample by sample (no trace needed).
//!
//! Tracking errors are true against reference: e_ω = ω_Md − ω_M and
//! e_Δp = Δp_d − Δp, over t ≥ `from_s`. IAE = ∫|e| dt. The chattering index
//! of a command is Σ|u_k − u_{k−1}| / T (total variation per second). The
//! effort of a command is its RMS value. Observer errors are RMS of
//! q̂_U − q_U and τ̂_U − τ_U (both as the nominal model sees them). The
//! reference is what the controller tracks: re-timed where the plan is
//! infeasible (`reference.retime`); `arrival_delay_s` says how much later
//! than planned it reaches the end of the plan's last segment (over the
//! whole run: the delay when the re-timed plan gets there, or, if the run
//! ends first, the delay at the end, a lower bound).
//!
//! [`METRIC_TABLE`] is the one list of the metrics: per metric its key, its
//! labels and unit, how it compares and how it is read from [`Metrics`].
//! [`METRIC_NAMES`] and [`metric_values`] are derived from it.

use crate::scenario::Scenario;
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
    /// How much later than planned the reference reaches the end of the
    /// plan's last segment, s (0 without re-timing).
    pub arrival_delay_s: f64,
}

/// One metric of a run as every output names, labels and reads it.
///
/// [`METRIC_TABLE`] holds one per metric; `runs.csv`, `summary.json`, the
/// comparison files, the HTML reports, the terminal table and the campaign
/// figures all take their names, labels and units from it.
#[derive(Clone, Copy, Debug)]
pub struct MetricInfo {
    /// Key in `metrics.json`, `runs.csv` and `comparison.csv`: the field of
    /// [`Metrics`].
    pub name: &'static str,
    /// What it is, in symbols (`IAE ∫|e_ω| dt`): the metrics table of the
    /// run report, the tooltip of the comparison report's column.
    pub label: &'static str,
    /// The heading of its column in the comparison report (`∫|e_ω| dt`).
    pub short_label: &'static str,
    /// The quantity as a figure axis names it (`IAE_ω`); the axis reads
    /// `{axis_label} in {unit}`.
    pub axis_label: &'static str,
    /// Unit, `–` for a dimensionless one.
    pub unit: &'static str,
    /// Whether a smaller value is better (the comparison report marks the
    /// best value of each column).
    pub smaller_is_better: bool,
    /// Whether the comparison (`comparison.csv`, `.json`, the report's
    /// table) shows it.
    pub compared: bool,
    /// Its column in the terminal table of a comparison, if it has one.
    pub terminal: Option<TerminalColumn>,
    /// Its value in a run's metrics.
    pub value: fn(&Metrics) -> f64,
}

/// A metric's column in a plain-text (ASCII) terminal table.
#[derive(Clone, Copy, Debug)]
pub struct TerminalColumn {
    /// Heading (`max|e_w|`).
    pub heading: &'static str,
    /// Unit (`bar*s`).
    pub unit: &'static str,
    /// Width in characters, values right-aligned.
    pub width: usize,
    /// Decimals of the value.
    pub decimals: usize,
}

/// Every metric of a run: the fields of [`Metrics`] except `from_s` (the
/// evaluation window, not a figure of merit), in its order.
pub const METRIC_TABLE: [MetricInfo; 13] = [
    MetricInfo {
        name: "omega_err_max_rad_s",
        label: "max |e_ω|",
        short_label: "max |e_ω|",
        axis_label: "max |e_ω|",
        unit: "rad/s",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "max|e_w|",
            unit: "rad/s",
            width: 10,
            decimals: 4,
        }),
        value: |m| m.omega_err_max_rad_s,
    },
    MetricInfo {
        name: "omega_err_rms_rad_s",
        label: "RMS e_ω",
        short_label: "RMS e_ω",
        axis_label: "RMS e_ω",
        unit: "rad/s",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "RMS e_w",
            unit: "rad/s",
            width: 10,
            decimals: 4,
        }),
        value: |m| m.omega_err_rms_rad_s,
    },
    MetricInfo {
        name: "omega_iae",
        label: "IAE ∫|e_ω| dt",
        short_label: "∫|e_ω| dt",
        axis_label: "IAE_ω",
        unit: "rad",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "IAE_w",
            unit: "rad",
            width: 9,
            decimals: 4,
        }),
        value: |m| m.omega_iae,
    },
    MetricInfo {
        name: "dp_err_max_bar",
        label: "max |e_Δp|",
        short_label: "max |e_Δp|",
        axis_label: "max |e_Δp|",
        unit: "bar",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "max|e_dp|",
            unit: "bar",
            width: 9,
            decimals: 3,
        }),
        value: |m| m.dp_err_max_bar,
    },
    MetricInfo {
        name: "dp_err_rms_bar",
        label: "RMS e_Δp",
        short_label: "RMS e_Δp",
        axis_label: "RMS e_Δp",
        unit: "bar",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "RMS e_dp",
            unit: "bar",
            width: 9,
            decimals: 3,
        }),
        value: |m| m.dp_err_rms_bar,
    },
    MetricInfo {
        name: "dp_iae",
        label: "IAE ∫|e_Δp| dt",
        short_label: "∫|e_Δp| dt",
        axis_label: "IAE_Δp",
        unit: "bar·s",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "IAE_dp",
            unit: "bar*s",
            width: 9,
            decimals: 3,
        }),
        value: |m| m.dp_iae,
    },
    MetricInfo {
        name: "chatter_u_p_per_s",
        label: "chattering Σ|Δu_P|/T",
        short_label: "chatter u_P",
        axis_label: "chattering of u_P",
        unit: "1/s",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "chat u_P",
            unit: "1/s",
            width: 9,
            decimals: 1,
        }),
        value: |m| m.chatter_u_p_per_s,
    },
    MetricInfo {
        name: "chatter_u_m_per_s",
        label: "chattering Σ|Δu_M|/T",
        short_label: "chatter u_M",
        axis_label: "chattering of u_M",
        unit: "1/s",
        smaller_is_better: true,
        compared: true,
        terminal: Some(TerminalColumn {
            heading: "chat u_M",
            unit: "1/s",
            width: 9,
            decimals: 1,
        }),
        value: |m| m.chatter_u_m_per_s,
    },
    MetricInfo {
        name: "effort_u_p",
        label: "effort RMS u_P",
        short_label: "RMS u_P",
        axis_label: "RMS u_P",
        unit: "–",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.effort_u_p,
    },
    MetricInfo {
        name: "effort_u_m",
        label: "effort RMS u_M",
        short_label: "RMS u_M",
        axis_label: "RMS u_M",
        unit: "–",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.effort_u_m,
    },
    MetricInfo {
        name: "q_u_err_rms_m3_s",
        label: "RMS q̂_U − q_U",
        short_label: "RMS q̂_U − q_U",
        axis_label: "RMS error of q_U",
        unit: "m³/s",
        smaller_is_better: true,
        compared: false,
        terminal: None,
        value: |m| m.q_u_err_rms_m3_s,
    },
    MetricInfo {
        name: "tau_u_err_rms_nm",
        label: "RMS τ̂_U − τ_U",
        short_label: "RMS τ̂_U − τ_U",
        axis_label: "RMS error of τ_U",
        unit: "N·m",
        smaller_is_better: true,
        compared: false,
        terminal: None,
        value: |m| m.tau_u_err_rms_nm,
    },
    MetricInfo {
        name: "arrival_delay_s",
        label: "arrival delay of the re-timed reference",
        short_label: "arrival delay",
        axis_label: "arrival delay",
        unit: "s",
        smaller_is_better: true,
        compared: false,
        terminal: None,
        value: |m| m.arrival_delay_s,
    },
];

/// Number of metrics per run.
pub const N_METRICS: usize = METRIC_TABLE.len();

/// The metrics of a run as `runs.csv` and `summary.json` name them: the
/// names of [`METRIC_TABLE`], in its order.
pub const METRIC_NAMES: [&str; N_METRICS] = {
    let mut names = [""; N_METRICS];
    let mut i = 0;
    while i < N_METRICS {
        names[i] = METRIC_TABLE[i].name;
        i += 1;
    }
    names
};

/// The values of [`METRIC_TABLE`] (and [`METRIC_NAMES`]), in that order.
pub fn metric_values(m: &Metrics) -> [f64; N_METRICS] {
    core::array::from_fn(|i| (METRIC_TABLE[i].value)(m))
}

/// Streaming accumulator of [`Metrics`].
#[derive(Clone, Debug, Default)]
pub struct MetricsAccumulator {
    from_s: f64,
    plan_end_s: f64,
    /// The delay when the re-timed plan reached its end, once it has.
    arrival_delay_s: Option<f64>,
    last_delay_s: f64,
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
    /// Evaluates rows with t ≥ `from_s`, and the delay at `plan_end_s`, the
    /// end of the plan's last segment (`Reference::end_s`).
    pub fn new(from_s: f64, plan_end_s: f64) -> Self {
        Self {
            from_s,
            plan_end_s,
            ..Default::default()
        }
    }

    /// The accumulator of a run of `scenario`: its `metrics.from_s` and the
    /// end of its plan.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        Self::new(scenario.metrics.from_s, scenario.reference.end_s())
    }

    /// Adds one sample.
    pub fn push(&mut self, r: &TraceRow) {
        self.last_delay_s = r.reference_delay_s;
        if self.arrival_delay_s.is_none() && r.t_s - r.reference_delay_s >= self.plan_end_s {
            self.arrival_delay_s = Some(r.reference_delay_s);
        }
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
        m.arrival_delay_s = self.arrival_delay_s.unwrap_or(self.last_delay_s);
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

/// The metrics of a whole trace ([`MetricsAccumulator::new`]).
pub fn metrics(rows: &[TraceRow], from_s: f64, plan_end_s: f64) -> Metrics {
    let mut acc = MetricsAccumulator::new(from_s, plan_end_s);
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
        let m = metrics(&rows, 0.0, 0.0);
        assert_relative_eq!(m.omega_err_max_rad_s, 1.0);
        assert_relative_eq!(m.omega_err_rms_rad_s, 1.0);
        assert_relative_eq!(m.omega_iae, 1.0, epsilon = 1e-12);
        assert_relative_eq!(m.dp_err_max_bar, 2.0);
        assert_relative_eq!(m.dp_iae, 2.0, epsilon = 1e-12);
        assert_relative_eq!(m.chatter_u_p_per_s, 1000.0, epsilon = 1e-9);
        assert_relative_eq!(m.chatter_u_m_per_s, 0.0);
        assert_relative_eq!(m.effort_u_m, 0.8, epsilon = 1e-12);
        let late = metrics(&rows, 0.5, 0.0);
        assert_relative_eq!(late.omega_iae, 0.5, epsilon = 1e-9);
    }

    #[test]
    fn the_table_names_the_fields_of_metrics_json_but_from_s_in_order() {
        // Every field a different value, so that each accessor is checked.
        let mut fields = serde_json::to_value(Metrics::default()).unwrap();
        for (k, v) in fields.as_object_mut().unwrap().values_mut().enumerate() {
            *v = serde_json::Value::from(k as f64 + 0.5);
        }
        let m: Metrics = serde_json::from_value(fields.clone()).unwrap();
        // The keys in the order serde writes them (`Map` sorts its keys).
        let text = serde_json::to_string(&m).unwrap();
        let keys: Vec<&str> = text.split('"').skip(1).step_by(2).collect();
        assert_eq!(keys[0], "from_s");
        assert_eq!(keys[1..], METRIC_NAMES);
        for info in &METRIC_TABLE {
            assert_eq!(
                fields[info.name].as_f64(),
                Some((info.value)(&m)),
                "{}",
                info.name
            );
        }
        assert_eq!(metric_values(&m)[2], m.omega_iae);
    }
}
