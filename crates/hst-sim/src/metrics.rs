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
//!
//! The driving metrics read the true vehicle and engine: the lowest engine
//! speed and whether it fell below the engine's `stall_rpm` (`stalled`;
//! never with a constant-speed engine), the largest |Δp|, the largest
//! |v|, the RMS jerk of the vehicle (v from the true motor speed, its
//! second difference over the samples), the engine's energy out
//! ∫ max(P_E, 0) dt with P_E = (τ_P + τ_H) ω_P (a fuel proxy: what the
//! diesel delivers, braking energy that drives the engine back costs no
//! fuel), the cycle time (from the first to the last sample at which the
//! vehicle moves, |v| ≥ [`MOVING_KM_H`]) and the hold creep: the longest
//! distance the vehicle travels while the reference is at rest
//! (|ω_Md| ≤ [`HOLD_RAD_S`]), from where it was when the reference came
//! to rest, over every such hold.
//!
//! [`METRIC_TABLE`] is the one list of the metrics: per metric its key, its
//! labels and unit, how it compares and how it is read from [`Metrics`].
//! [`METRIC_NAMES`] and [`metric_values`] are derived from it.

use crate::trace::TraceRow;
use hst_scenario::{EngineModel, Scenario};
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
    /// The lowest engine speed, rpm.
    pub engine_speed_min_rpm: f64,
    /// Whether the engine fell below its `stall_rpm` (governed engine only).
    pub stalled: bool,
    /// max |Δp|, bar.
    pub dp_peak_bar: f64,
    /// From the first to the last sample with |v| ≥ [`MOVING_KM_H`], s.
    pub cycle_time_s: f64,
    /// max |v|, km/h.
    pub vehicle_speed_max_km_h: f64,
    /// RMS of the vehicle's jerk, m/s³.
    pub vehicle_jerk_rms_m_s3: f64,
    /// ∫ max(P_E, 0) dt, kJ.
    pub engine_energy_kj: f64,
    /// The longest travel while the reference is at rest, m.
    pub hold_creep_m: f64,
}

/// A vehicle at this speed or above moves (`cycle_time_s`), km/h.
pub const MOVING_KM_H: f64 = 0.1;

/// A reference at this motor speed or below is at rest (`hold_creep_m`),
/// rad/s (0.024 mm/s of the reference vehicle).
pub const HOLD_RAD_S: f64 = 1e-3;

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
pub const METRIC_TABLE: [MetricInfo; 21] = [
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
    MetricInfo {
        name: "engine_speed_min_rpm",
        label: "lowest engine speed",
        short_label: "min n_E",
        axis_label: "lowest engine speed",
        unit: "rpm",
        smaller_is_better: false,
        compared: true,
        terminal: None,
        value: |m| m.engine_speed_min_rpm,
    },
    MetricInfo {
        name: "stalled",
        label: "engine stalled (1: yes)",
        short_label: "stalled",
        axis_label: "stalled",
        unit: "–",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| f64::from(u8::from(m.stalled)),
    },
    MetricInfo {
        name: "dp_peak_bar",
        label: "peak |Δp|",
        short_label: "peak |Δp|",
        axis_label: "peak |Δp|",
        unit: "bar",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.dp_peak_bar,
    },
    MetricInfo {
        name: "cycle_time_s",
        label: "cycle time (first to last motion)",
        short_label: "cycle time",
        axis_label: "cycle time",
        unit: "s",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.cycle_time_s,
    },
    MetricInfo {
        name: "vehicle_speed_max_km_h",
        label: "top vehicle speed",
        short_label: "max |v|",
        axis_label: "top speed",
        unit: "km/h",
        smaller_is_better: false,
        compared: false,
        terminal: None,
        value: |m| m.vehicle_speed_max_km_h,
    },
    MetricInfo {
        name: "vehicle_jerk_rms_m_s3",
        label: "RMS jerk of the vehicle",
        short_label: "RMS jerk",
        axis_label: "RMS jerk",
        unit: "m/s³",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.vehicle_jerk_rms_m_s3,
    },
    MetricInfo {
        name: "engine_energy_kj",
        label: "engine energy ∫ max(P_E, 0) dt",
        short_label: "engine energy",
        axis_label: "engine energy",
        unit: "kJ",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.engine_energy_kj,
    },
    MetricInfo {
        name: "hold_creep_m",
        label: "creep while the reference is at rest",
        short_label: "hold creep",
        axis_label: "hold creep",
        unit: "m",
        smaller_is_better: true,
        compared: true,
        terminal: None,
        value: |m| m.hold_creep_m,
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
    /// The engine's `stall_rpm` (`None`: a constant-speed engine).
    stall_rpm: Option<f64>,
    /// The previous row's vehicle speed (m/s) and acceleration (m/s²).
    motion: Option<(f64, Option<f64>)>,
    sq_jerk: f64,
    n_jerk: u64,
    /// First and last sample at which the vehicle moved.
    moving: Option<(f64, f64)>,
    /// Travel since t = `from_s`, m, and where it was when the reference
    /// came to rest (`None` while the reference moves).
    travel_m: f64,
    hold_from_m: Option<f64>,
}

impl MetricsAccumulator {
    /// Evaluates rows with t ≥ `from_s`, and the delay at `plan_end_s`, the
    /// end of the plan's last segment (`Reference::end_s`).
    /// `stall_rpm` is the engine's (`None`: a constant-speed engine, which
    /// does not stall).
    pub fn new(from_s: f64, plan_end_s: f64, stall_rpm: Option<f64>) -> Self {
        Self {
            from_s,
            plan_end_s,
            stall_rpm,
            m: Metrics {
                engine_speed_min_rpm: f64::INFINITY,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    /// The accumulator of a run of `scenario`: its `metrics.from_s`, the
    /// end of its plan and its engine's stall speed.
    pub fn for_scenario(scenario: &Scenario) -> Self {
        let stall_rpm =
            (scenario.engine.model == EngineModel::Governed).then_some(scenario.engine.stall_rpm);
        Self::new(
            scenario.metrics.from_s,
            scenario.reference.end_s(),
            stall_rpm,
        )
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
        let v = r.vehicle_speed_km_h / 3.6;
        if let Some((t, up, um)) = self.prev {
            let dt = r.t_s - t;
            self.m.omega_iae += e_w * dt;
            self.m.dp_iae += e_p * dt;
            self.m.chatter_u_p_per_s += (r.u_p - up).abs();
            self.m.chatter_u_m_per_s += (r.u_m - um).abs();
            self.m.engine_energy_kj += r.engine_power_kw.max(0.0) * dt;
            self.travel_m += v * dt;
            if let Some((v_prev, a_prev)) = self.motion {
                let a = (v - v_prev) / dt;
                if let Some(a_prev) = a_prev {
                    let j = (a - a_prev) / dt;
                    self.sq_jerk += j * j;
                    self.n_jerk += 1;
                }
                self.motion = Some((v, Some(a)));
            }
        } else {
            self.t_first = r.t_s;
            self.motion = Some((v, None));
        }
        self.push_driving(r);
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

    /// The driving metrics of a row in the window (module docs).
    fn push_driving(&mut self, r: &TraceRow) {
        let m = &mut self.m;
        m.engine_speed_min_rpm = m.engine_speed_min_rpm.min(r.engine_speed_rpm);
        m.stalled |= self.stall_rpm.is_some_and(|s| r.engine_speed_rpm < s);
        m.dp_peak_bar = m.dp_peak_bar.max(r.dp_bar.abs());
        m.vehicle_speed_max_km_h = m.vehicle_speed_max_km_h.max(r.vehicle_speed_km_h.abs());
        if r.vehicle_speed_km_h.abs() >= MOVING_KM_H {
            let first = self.moving.map_or(r.t_s, |(f, _)| f);
            self.moving = Some((first, r.t_s));
        }
        if r.omega_ref_rad_s.abs() <= HOLD_RAD_S {
            let from = *self.hold_from_m.get_or_insert(self.travel_m);
            m.hold_creep_m = m.hold_creep_m.max((self.travel_m - from).abs());
        } else {
            self.hold_from_m = None;
        }
    }

    /// The metrics of the samples pushed so far.
    pub fn finish(&self) -> Metrics {
        let mut m = self.m;
        m.from_s = self.from_s;
        m.arrival_delay_s = self.arrival_delay_s.unwrap_or(self.last_delay_s);
        if self.n == 0 {
            m.engine_speed_min_rpm = 0.0;
            return m;
        }
        m.cycle_time_s = self.moving.map_or(0.0, |(first, last)| last - first);
        if self.n_jerk > 0 {
            m.vehicle_jerk_rms_m_s3 = (self.sq_jerk / self.n_jerk as f64).sqrt();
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

/// The metrics of a whole trace ([`MetricsAccumulator::new`]; `stalled`
/// needs the engine's stall speed: [`metrics_of_run`]).
pub fn metrics(rows: &[TraceRow], from_s: f64, plan_end_s: f64) -> Metrics {
    metrics_with_stall(rows, from_s, plan_end_s, None)
}

/// The metrics of a whole trace of a run of `scenario`
/// ([`MetricsAccumulator::for_scenario`]).
pub fn metrics_of_run(rows: &[TraceRow], scenario: &Scenario) -> Metrics {
    let mut acc = MetricsAccumulator::for_scenario(scenario);
    rows.iter().for_each(|r| acc.push(r));
    acc.finish()
}

fn metrics_with_stall(
    rows: &[TraceRow],
    from_s: f64,
    plan_end_s: f64,
    stall_rpm: Option<f64>,
) -> Metrics {
    let mut acc = MetricsAccumulator::new(from_s, plan_end_s, stall_rpm);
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
    fn driving_metrics_of_a_known_motion() {
        // v = c t² (m/s) for 2 s: jerk 2c; P_E = 10 kW, then −5 kW (braking,
        // no fuel); the reference at rest throughout: the creep is the travel
        // c t³/3; the engine dips to 400 rpm at t = 1 s.
        let c = 0.5;
        let rows: Vec<TraceRow> = (0..=2000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                TraceRow {
                    t_s: t,
                    vehicle_speed_km_h: 3.6 * c * t * t,
                    dp_bar: if k == 1500 { -320.0 } else { 100.0 },
                    engine_power_kw: if t < 1.0 { 10.0 } else { -5.0 },
                    engine_speed_rpm: if k == 1000 { 400.0 } else { 1800.0 },
                    ..Default::default()
                }
            })
            .collect();
        let m = metrics_with_stall(&rows, 0.0, 0.0, Some(500.0));
        assert_relative_eq!(m.vehicle_jerk_rms_m_s3, 2.0 * c, max_relative = 1e-6);
        // each sample counts over the interval before it: 999 of 10 kW
        assert_relative_eq!(m.engine_energy_kj, 9.99, epsilon = 1e-9);
        assert_relative_eq!(m.hold_creep_m, c * 8.0 / 3.0, max_relative = 1e-3);
        assert_relative_eq!(
            m.vehicle_speed_max_km_h,
            3.6 * c * 4.0,
            max_relative = 1e-12
        );
        assert_eq!(m.dp_peak_bar, 320.0);
        assert_eq!(m.engine_speed_min_rpm, 400.0);
        assert!(m.stalled);
        assert!(!metrics(&rows, 0.0, 0.0).stalled, "a constant engine");
        assert!(!metrics_with_stall(&rows, 0.0, 0.0, Some(300.0)).stalled);
        // it moves (≥ 0.1 km/h) from t = sqrt(0.1/(3.6 c)) to the end
        let first = (0.1 / (3.6 * c)).sqrt();
        assert_relative_eq!(m.cycle_time_s, 2.0 - first, epsilon = 1.1e-3);
        // the reference leaves rest at 1 s: the hold from 1.2 s creeps less
        let moving: Vec<TraceRow> = rows
            .iter()
            .map(|r| TraceRow {
                omega_ref_rad_s: if (1.0..1.2).contains(&r.t_s) {
                    1.0
                } else {
                    0.0
                },
                ..*r
            })
            .collect();
        let held = metrics(&moving, 0.0, 0.0);
        let late = c * (8.0 - 1.2f64.powi(3)) / 3.0;
        assert_relative_eq!(held.hold_creep_m, late, max_relative = 1e-3);
    }

    #[test]
    fn the_table_names_the_fields_of_metrics_json_but_from_s_in_order() {
        // Every field a different value, so that each accessor is checked.
        let mut fields = serde_json::to_value(Metrics::default()).unwrap();
        for (k, v) in fields.as_object_mut().unwrap().values_mut().enumerate() {
            *v = match v {
                serde_json::Value::Bool(_) => serde_json::Value::Bool(true),
                _ => serde_json::Value::from(k as f64 + 0.5),
            };
        }
        let m: Metrics = serde_json::from_value(fields.clone()).unwrap();
        // The keys in the order serde writes them (`Map` sorts its keys).
        let text = serde_json::to_string(&m).unwrap();
        let keys: Vec<&str> = text.split('"').skip(1).step_by(2).collect();
        assert_eq!(keys[0], "from_s");
        assert_eq!(keys[1..], METRIC_NAMES);
        for info in &METRIC_TABLE {
            let json = &fields[info.name];
            let expected = json
                .as_f64()
                .or(json.as_bool().map(|b| f64::from(u8::from(b))));
            assert_eq!(expected, Some((info.value)(&m)), "{}", info.name);
        }
        assert_eq!(metric_values(&m)[2], m.omega_iae);
    }
}
