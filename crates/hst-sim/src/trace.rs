//! One row per controller sample: what the simulated plant did (true), what the
//! controller saw (meas) and what it computed. Boundary units (bar, rad/s) in
//! the field names; `trace.csv` has exactly these columns in this order.

/// A controller sample of a closed-loop or open-loop run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    /// Sample instant.
    pub t_s: f64,
    /// Desired motor speed ω_Md and its first three derivatives: what the
    /// controller tracks (the plan, re-timed where it is infeasible).
    pub omega_ref_rad_s: f64,
    pub omega_ref_dot_rad_s2: f64,
    pub omega_ref_ddot_rad_s3: f64,
    pub omega_ref_dddot_rad_s4: f64,
    /// The plan (`[reference] segments`) at t, as it was planned.
    pub omega_plan_rad_s: f64,
    /// How much later than planned the reference follows the plan: ω_Md(t)
    /// is the plan at t − `reference_delay_s` (0 unless re-timed).
    pub reference_delay_s: f64,
    /// True motor speed ω_M (simulated plant).
    pub omega_rad_s: f64,
    /// Motor speed as the controller estimated it from the encoder.
    pub omega_meas_rad_s: f64,
    /// Desired pressure difference Δp_d (eq. 43) and its derivatives (eq. 44–45).
    pub dp_ref_bar: f64,
    pub dp_ref_dot_bar_s: f64,
    pub dp_ref_ddot_bar_s2: f64,
    /// True pressure difference Δp = p_A − p_B.
    pub dp_bar: f64,
    /// Pressure difference from the two noisy line-pressure sensors.
    pub dp_meas_bar: f64,
    /// True line pressures p_A, p_B (gauge).
    pub p_a_bar: f64,
    pub p_b_bar: f64,
    /// True pump (engine) speed ω_P.
    pub omega_p_rad_s: f64,
    /// Normalised tilt angles α̃_P, α̃_M of the simulated plant.
    pub alpha_p: f64,
    pub alpha_m: f64,
    /// Valve commands u_P, u_M held over the following sample.
    pub u_p: f64,
    pub u_m: f64,
    /// Sliding variables s_P (bar/s) and s_M (rad/s²), eq. 21–22.
    pub s_p: f64,
    pub s_m: f64,
    /// Lumped leakage flow q_U: the true one (as the nominal model sees it) and the observer's.
    pub q_u_true_m3_s: f64,
    pub q_u_hat_m3_s: f64,
    /// Lumped disturbance torque τ_U: true (as the nominal model sees it) and the observer's.
    pub tau_u_true_nm: f64,
    pub tau_u_hat_nm: f64,
    /// The controller's latched fault mask (0: healthy; bits of `hst_core::supervisor::sensor`).
    pub fault: f64,
    /// True vehicle speed, km/h (ω_M through the truth's ratios and wheel).
    pub vehicle_speed_km_h: f64,
    /// True engine (pump) speed, rpm.
    pub engine_speed_rpm: f64,
    /// The operator's drive pedal, lever and inching pedal (`[operator]`;
    /// 0 without one).
    pub pedal: f64,
    pub direction: f64,
    pub inching: f64,
    /// The cap on |Δp_d| in effect: `dp_max_bar`, or lower by the driving
    /// functions (inching, anti-stall), bar.
    pub dp_cap_bar: f64,
    /// The engine's power out, kW: (τ_P + τ_H) ω_P, the torque of the pump
    /// and of the working hydraulics at the engine's speed (negative where
    /// the pump, braking the vehicle, drives the engine).
    pub engine_power_kw: f64,
}

/// Column names of [`TraceRow`], in field order, as written to `trace.csv`.
pub const TRACE_COLUMNS: [&str; 35] = [
    "t_s",
    "omega_ref_rad_s",
    "omega_ref_dot_rad_s2",
    "omega_ref_ddot_rad_s3",
    "omega_ref_dddot_rad_s4",
    "omega_plan_rad_s",
    "reference_delay_s",
    "omega_rad_s",
    "omega_meas_rad_s",
    "dp_ref_bar",
    "dp_ref_dot_bar_s",
    "dp_ref_ddot_bar_s2",
    "dp_bar",
    "dp_meas_bar",
    "p_a_bar",
    "p_b_bar",
    "omega_p_rad_s",
    "alpha_p",
    "alpha_m",
    "u_p",
    "u_m",
    "s_p",
    "s_m",
    "q_u_true_m3_s",
    "q_u_hat_m3_s",
    "tau_u_true_nm",
    "tau_u_hat_nm",
    "fault",
    "vehicle_speed_km_h",
    "engine_speed_rpm",
    "pedal",
    "direction",
    "inching",
    "dp_cap_bar",
    "engine_power_kw",
];

impl TraceRow {
    /// The row's values in the order of [`TRACE_COLUMNS`].
    pub fn values(&self) -> [f64; 35] {
        [
            self.t_s,
            self.omega_ref_rad_s,
            self.omega_ref_dot_rad_s2,
            self.omega_ref_ddot_rad_s3,
            self.omega_ref_dddot_rad_s4,
            self.omega_plan_rad_s,
            self.reference_delay_s,
            self.omega_rad_s,
            self.omega_meas_rad_s,
            self.dp_ref_bar,
            self.dp_ref_dot_bar_s,
            self.dp_ref_ddot_bar_s2,
            self.dp_bar,
            self.dp_meas_bar,
            self.p_a_bar,
            self.p_b_bar,
            self.omega_p_rad_s,
            self.alpha_p,
            self.alpha_m,
            self.u_p,
            self.u_m,
            self.s_p,
            self.s_m,
            self.q_u_true_m3_s,
            self.q_u_hat_m3_s,
            self.tau_u_true_nm,
            self.tau_u_hat_nm,
            self.fault,
            self.vehicle_speed_km_h,
            self.engine_speed_rpm,
            self.pedal,
            self.direction,
            self.inching,
            self.dp_cap_bar,
            self.engine_power_kw,
        ]
    }
}

/// What takes the rows of a run as they come, in time order (the figures'
/// series of a comparison's runs, in [`crate::compare::Comparison::run`]).
pub trait TraceSink {
    /// Takes the next row.
    fn push(&mut self, row: &TraceRow);
}
