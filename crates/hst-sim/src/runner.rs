//! The closed-loop (or open-loop) runner: the sampled-data loop of a scenario.
//!
//! At each sample instant t_k = k T_s the sensors look at the simulated
//! truth, the controller ([`DriveController::step`], the deployable one)
//! computes the valve commands, and the plant is integrated to t_{k+1} with
//! the commands held (zero-order hold): the actuators in closed form
//! ([`ActuatorPath`]), Δp, ω_M and θ_M by RK4 or DP5, restarted every sample.

use crate::scenario::{ControllerKind, Disturbance, IntegratorMethod, Scenario};
use crate::sensors::{Sensors, TrueOutputs};
use crate::trace::TraceRow;
use hst_core::actuator::ActuatorPath;
use hst_core::controller::{ConfigError, DriveController};
use hst_core::integrate::{Dopri5, IntegrateError, OdeSystem, Rk4};
use hst_core::model::{self, ExtraDisturbance, HydroMechState};
use hst_core::params::DriveParams;
use hst_core::trajectory::{pressure_reference, SpeedTrajectory};

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The controller configuration was rejected by the core.
    #[error("controller configuration: {0:?}")]
    Config(ConfigError),
    /// The simulation left the physically meaningful region.
    #[error("simulation diverged at t = {t_s:.4} s: {reason} (Δp = {dp_bar:.3} bar, ω_M = {omega_rad_s:.4} rad/s, α̃_P = {alpha_p:.4}, α̃_M = {alpha_m:.4})")]
    Diverged {
        /// Time, s.
        t_s: f64,
        /// What was wrong.
        reason: String,
        /// Δp, bar.
        dp_bar: f64,
        /// ω_M, rad/s.
        omega_rad_s: f64,
        /// α̃_P.
        alpha_p: f64,
        /// α̃_M.
        alpha_m: f64,
    },
}

/// Counters of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunStats {
    /// Controller samples.
    pub samples: u64,
    /// Evaluations of the plant's right-hand side.
    pub rate_evaluations: u64,
    /// DP5 only: rejected steps.
    pub rejected_steps: u64,
}

/// The simulated plant over one sample: truth parameters, the actuator paths
/// under the held commands, the pump speed, and the disturbance events.
struct SampleSystem<'a> {
    truth: &'a DriveParams,
    events: &'a [Disturbance],
    t0: f64,
    pump: ActuatorPath,
    motor: ActuatorPath,
    pump_speed_rad_s: f64,
}

/// The sum of the events active at time `t_s`.
pub fn extra_disturbance(events: &[Disturbance], t_s: f64) -> ExtraDisturbance {
    let mut e = ExtraDisturbance::default();
    for d in events {
        match *d {
            Disturbance::ExtraLeakage {
                at_s,
                coefficient_m3_per_s_pa,
            } if t_s >= at_s => {
                e.cross_leakage_m3_per_s_pa += coefficient_m3_per_s_pa;
            }
            Disturbance::LoadTorqueStep { at_s, torque_nm } if t_s >= at_s => {
                e.load_torque_nm += torque_nm;
            }
            _ => {}
        }
    }
    e
}

impl OdeSystem<3> for SampleSystem<'_> {
    #[inline]
    fn rate(&self, t: f64, x: &[f64; 3]) -> [f64; 3] {
        let tau = t - self.t0;
        let extra = extra_disturbance(self.events, t);
        model::hydro_mech_rate(
            self.truth,
            &extra,
            self.pump.at(tau),
            self.motor.at(tau),
            self.pump_speed_rad_s,
            &HydroMechState::from_array(*x),
        )
        .to_array()
    }
}

/// Piecewise-linear table value at `t`, held beyond its ends.
pub fn table_value(table: &[[f64; 2]], t: f64) -> f64 {
    match table {
        [] => 0.0,
        [first, ..] if t <= first[0] => first[1],
        [.., last] if t >= last[0] => last[1],
        _ => {
            let i = table.partition_point(|p| p[0] <= t);
            let (a, b) = (table[i - 1], table[i]);
            a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
        }
    }
}

/// Runs a validated scenario; calls `sink` with each sample's row.
pub fn run_with<F: FnMut(&TraceRow)>(
    scenario: &Scenario,
    mut sink: F,
) -> Result<RunStats, RunError> {
    let nominal = scenario.plant.to_drive_params();
    let truth_v = scenario.truth_params();
    let truth = truth_v.to_drive_params();
    let pump_speed = truth_v.pump_speed_rad_s();
    let relief_pa = truth_v.relief_pressure_pa();
    let ts = scenario.controller.sample_time_s;
    let n_samples = (scenario.duration_s / ts).round() as u64;
    let cfg = scenario.controller_config();
    let mut controller = DriveController::new(cfg).map_err(RunError::Config)?;
    let segments = scenario.reference.core_segments();
    let trajectory = SpeedTrajectory {
        initial_omega_rad_s: scenario.reference.initial_omega_rad_s,
        segments: &segments,
    };
    let mut sensors = Sensors::new(
        scenario.sensors.pressure_noise_std_bar * 1e5,
        scenario.sensors.encoder_counts_per_rev,
        scenario.sensors.seed,
    );
    let init = &scenario.initial;
    let dp0 = if init.dp_from_reference {
        // Δp_d(0) of eq. 43 with the observer's initial estimate (the nominal τ_U).
        pressure_reference(
            nominal.inertia_kg_m2,
            nominal.damping_nm_s_per_rad,
            nominal.motor_displacement_m3_per_rad,
            cfg.u_md,
            model::disturbance_torque(&nominal, init.omega_rad_s),
            &trajectory.at(0.0),
            cfg.dp_ref_max_pa,
        )
        .dp_pa
    } else {
        init.dp_bar * 1e5
    };
    let mut x = HydroMechState {
        dp_pa: dp0,
        omega_m_rad_s: init.omega_rad_s,
        theta_m_rad: 0.0,
    };
    let mut alpha_p = init.alpha_p;
    let mut alpha_m = init.alpha_m;
    let rk4 = Rk4 {
        substeps: scenario.integrator.substeps,
    };
    let it = &scenario.integrator;
    let mut dp5 = Dopri5::new(
        it.rel_tol,
        [
            it.abs_tol_dp_bar * 1e5,
            it.abs_tol_omega_rad_s,
            it.abs_tol_omega_rad_s,
        ],
    );
    let mut stats = RunStats::default();
    let events = &scenario.disturbance;
    let open_loop = scenario.controller.kind == ControllerKind::OpenLoop;

    for k in 0..=n_samples {
        let t = k as f64 * ts;
        let diverged = |reason: String, x: &HydroMechState, ap: f64, am: f64| RunError::Diverged {
            t_s: t,
            reason,
            dp_bar: x.dp_pa * 1e-5,
            omega_rad_s: x.omega_m_rad_s,
            alpha_p: ap,
            alpha_m: am,
        };
        if !(x.dp_pa.is_finite() && x.omega_m_rad_s.is_finite() && x.theta_m_rad.is_finite()) {
            return Err(diverged(
                "the state is not finite".into(),
                &x,
                alpha_p,
                alpha_m,
            ));
        }
        if x.dp_pa.abs() > relief_pa {
            return Err(diverged(
                format!(
                    "|Δp| beyond the relief setting of {:.0} bar: the control-oriented model has no relief valve, so it no longer describes the machine",
                    relief_pa * 1e-5
                ),
                &x,
                alpha_p,
                alpha_m,
            ));
        }
        let y = TrueOutputs {
            dp_pa: x.dp_pa,
            charge_pressure_pa: truth.charge_pressure_pa,
            theta_m_rad: x.theta_m_rad,
            alpha_p,
            alpha_m,
            pump_speed_rad_s: pump_speed,
        };
        let meas = sensors.measure(&y);
        let reference = trajectory.at(t);
        let out = controller.step(&meas, &reference);
        let (u_p, u_m) = if open_loop {
            (
                table_value(&scenario.controller.u_p, t),
                table_value(&scenario.controller.u_m, t),
            )
        } else {
            (out.u_p, out.u_m)
        };
        if !(u_p.is_finite() && u_m.is_finite()) {
            return Err(diverged(
                "the controller returned a non-finite command".into(),
                &x,
                alpha_p,
                alpha_m,
            ));
        }

        // The true disturbances as the nominal model sees them: what the observer estimates.
        let extra = extra_disturbance(events, t);
        let rate = model::hydro_mech_rate(&truth, &extra, alpha_p, alpha_m, pump_speed, &x);
        let q_u_true = 2.0
            * (nominal.pump_displacement_m3_per_rad * alpha_p * pump_speed
                - nominal.motor_displacement_m3_per_rad * alpha_m * x.omega_m_rad_s)
            - nominal.capacitance_m3_per_pa * rate.dp_pa;
        let tau_u_true = nominal.motor_displacement_m3_per_rad * alpha_m * x.dp_pa
            - nominal.damping_nm_s_per_rad * x.omega_m_rad_s
            - nominal.inertia_kg_m2 * rate.omega_m_rad_s;

        sink(&TraceRow {
            t_s: t,
            omega_ref_rad_s: reference.omega_rad_s,
            omega_ref_dot_rad_s2: reference.omega_dot,
            omega_ref_ddot_rad_s3: reference.omega_ddot,
            omega_ref_dddot_rad_s4: reference.omega_dddot,
            omega_rad_s: x.omega_m_rad_s,
            omega_meas_rad_s: out.omega_hat_rad_s,
            dp_ref_bar: out.dp_ref.dp_pa * 1e-5,
            dp_ref_dot_bar_s: out.dp_ref.dp_dot * 1e-5,
            dp_ref_ddot_bar_s2: out.dp_ref.dp_ddot * 1e-5,
            dp_bar: x.dp_pa * 1e-5,
            dp_meas_bar: out.dp_pa * 1e-5,
            alpha_p,
            alpha_m,
            u_p,
            u_m,
            s_p: out.s_p * 1e-5,
            s_m: out.s_m,
            q_u_true_m3_s: q_u_true,
            q_u_hat_m3_s: out.disturbance.q_u_m3_s,
            tau_u_true_nm: tau_u_true,
            tau_u_hat_nm: out.disturbance.tau_u_nm,
        });
        stats.samples += 1;
        if k == n_samples {
            break;
        }

        let sys = SampleSystem {
            truth: &truth,
            events,
            t0: t,
            pump: ActuatorPath::new(
                alpha_p,
                u_p,
                truth.pump_time_constant_s,
                truth.pump_limits(),
            ),
            motor: ActuatorPath::new(
                alpha_m,
                u_m,
                truth.motor_time_constant_s,
                truth.motor_limits(),
            ),
            pump_speed_rad_s: pump_speed,
        };
        let x_next = match scenario.integrator.method {
            IntegratorMethod::Rk4 => {
                stats.rate_evaluations += 4 * u64::from(rk4.substeps);
                rk4.advance(&sys, t, &x.to_array(), ts)
            }
            IntegratorMethod::Dopri5 => {
                let (xn, s) = dp5.advance(&sys, t, &x.to_array(), ts).map_err(|e| {
                    let reason = match e {
                        IntegrateError::StepSizeTooSmall { t_s } => {
                            format!("DP5 step size too small at {t_s:.6} s")
                        }
                        IntegrateError::NonFinite { t_s } => {
                            format!("DP5 met a non-finite state at {t_s:.6} s")
                        }
                        IntegrateError::TooManySteps { t_s } => {
                            format!("DP5 took too many steps at {t_s:.6} s")
                        }
                        _ => "DP5 failed".to_string(),
                    };
                    diverged(reason, &x, alpha_p, alpha_m)
                })?;
                stats.rate_evaluations += u64::from(s.evaluations);
                stats.rejected_steps += u64::from(s.rejected);
                xn
            }
        };
        alpha_p = sys.pump.at(ts);
        alpha_m = sys.motor.at(ts);
        x = HydroMechState::from_array(x_next);
    }
    Ok(stats)
}

/// Runs a validated scenario and keeps every row.
pub fn run(scenario: &Scenario) -> Result<(Vec<TraceRow>, RunStats), RunError> {
    let mut rows =
        Vec::with_capacity((scenario.duration_s / scenario.controller.sample_time_s) as usize + 2);
    let stats = run_with(scenario, |r| rows.push(*r))?;
    Ok((rows, stats))
}
