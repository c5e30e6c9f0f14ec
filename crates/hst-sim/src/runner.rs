//! The closed-loop (or open-loop) runner: the sampled-data loop of a scenario.
//!
//! At each sample instant t_k = k T_s the sensors look at the simulated
//! truth, the controller ([`DriveController::step`], the deployable one)
//! computes the valve commands, and the plant is integrated to t_{k+1} with
//! the commands held (zero-order hold): the actuators in closed form
//! ([`ActuatorPath`]), Δp, ω_M and θ_M by RK4 or DP5, restarted every sample.
//!
//! The plan is a [`SpeedPlan`]: the scenario's segments, or its measured
//! cycle smoothed (`reference.csv`, [`crate::cycle`]). With
//! `reference.retime` the controller tracks the plan through the reference
//! governor ([`ReferenceGovernor`]), which takes what the ECU has at the
//! sample: the time, the previous step's τ̂_U and q̂_U, and the measured
//! pump speed. Open loop applies the scenario's input tables (inline or
//! `controller.inputs_csv`, [`table_value`]).

use crate::scenario::{
    EngineModel, InputTable, IntegratorMethod, NotLoaded, Operator, OperatorView, Scenario,
};
use crate::sensors::{FaultInjector, Sensors, TrueOutputs};
use crate::stepper::{ControllerStep, ScenarioController, Tracked};
use crate::trace::TraceRow;
use crate::truth::{
    engine_torque_nm, extra_disturbance, stage_decays, ControlOriented, Outputs, SampleSystem,
    Truth, TwoLine,
};
use crate::vehicle::{PlantModel, VehicleParams};
use hst_core::actuator::ActuatorPath;
use hst_core::controller::ConfigError;
use hst_core::engine::EngineParams;
use hst_core::governor::GovernorError;
use hst_core::integrate::{Dopri5, IntegrateError, Rk4};
use hst_core::model::{self, line_pressures};
use hst_core::params::DriveParams;
use hst_core::trajectory::{pressure_reference, SpeedPlan};
use std::ops::ControlFlow;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The controller configuration was rejected by the core.
    #[error("controller configuration: {0}")]
    Config(ConfigError),
    /// The reference governor's settings were rejected by the core.
    #[error("reference governor: {0}")]
    Governor(GovernorError),
    /// A file the scenario names was not read as it now stands.
    #[error(transparent)]
    NotLoaded(NotLoaded),
    /// The caller's sink asked the run to stop ([`run_until`]).
    #[error("the run was stopped by its caller at t = {t_s:.4} s")]
    Stopped {
        /// The time of the last row taken, s.
        t_s: f64,
    },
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
///
/// Validation has held the samples and (for RK4, exactly) the plant
/// evaluations to the scenario's `[limits]`; DP5's adaptive steps are held
/// to `limits.max_plant_evaluations` here, as they go: beyond it the run
/// stops with [`RunError::Diverged`], naming the time and the state.
pub fn run_with<F: FnMut(&TraceRow)>(
    scenario: &Scenario,
    mut sink: F,
) -> Result<RunStats, RunError> {
    run_until(scenario, |row| {
        sink(row);
        ControlFlow::Continue(())
    })
}

/// [`run_with`], with a sink that may stop the run: after a row for which
/// it returns [`ControlFlow::Break`], the run ends with
/// [`RunError::Stopped`] (an interrupted caller, say).
pub fn run_until<F: FnMut(&TraceRow) -> ControlFlow<()>>(
    scenario: &Scenario,
    sink: F,
) -> Result<RunStats, RunError> {
    let segments = scenario.reference.core_segments();
    let plan = scenario
        .reference
        .plan(&segments)
        .map_err(RunError::NotLoaded)?;
    let inputs = Inputs {
        operator: scenario
            .operator
            .as_ref()
            .map(Operator::view)
            .transpose()
            .map_err(RunError::NotLoaded)?,
        plan: &plan,
        tables: scenario
            .controller
            .input_tables()
            .map_err(RunError::NotLoaded)?,
    };
    match TruthSetup::of(scenario, &plan) {
        TruthSetup::ControlOriented(truth, x0, abs_tol) => {
            simulate(scenario, &inputs, &truth, x0, abs_tol, sink)
        }
        TruthSetup::TwoLine(truth, x0, abs_tol) => {
            simulate(scenario, &inputs, &truth, x0, abs_tol, sink)
        }
    }
}

/// A scenario's truth with its state at t = 0 and the absolute tolerances
/// of DP5 per state: what a run integrates ([`run_with`]), and what
/// [`crate::stepper`] steps.
pub(crate) enum TruthSetup {
    /// [`ControlOriented`], state [Δp, ω_M, θ_M, ω_P].
    ControlOriented(ControlOriented, [f64; 4], [f64; 4]),
    /// [`TwoLine`], state [p_A, p_B, ω_M, θ_M, ω_P].
    TwoLine(TwoLine, [f64; 5], [f64; 5]),
}

impl TruthSetup {
    /// The truth of `scenario` (`plant.model`, `[truth]`, `[engine]`) and
    /// its initial state (`[initial]`, Δp from the reference of `plan`).
    pub(crate) fn of(scenario: &Scenario, plan: &dyn SpeedPlan) -> Self {
        let truth_v = scenario.truth_params();
        let engine = match scenario.engine.model {
            EngineModel::Constant => None,
            EngineModel::Governed => Some(scenario.engine.to_engine_params()),
        };
        let init = &scenario.initial;
        let dp0 = initial_dp(scenario, plan);
        let it = &scenario.integrator;
        let (tol_p, tol_w) = (it.abs_tol_dp_bar * 1e5, it.abs_tol_omega_rad_s);
        let wheels = truth_v.wheels();
        let extra0 = extra_disturbance(
            &scenario.disturbance,
            0.0,
            wheels.travel(0.0, init.omega_rad_s),
        );
        match truth_v.model {
            PlantModel::ControlOriented => {
                let truth = ControlOriented {
                    params: truth_v.to_drive_params(),
                    engine,
                    relief_pa: truth_v.relief_pressure_pa(),
                    wheels,
                };
                let wp0 = initial_pump_speed(
                    &truth_v,
                    engine.as_ref(),
                    truth.params.pump_displacement_m3_per_rad * init.alpha_p * dp0,
                    &extra0,
                );
                Self::ControlOriented(
                    truth,
                    [dp0, init.omega_rad_s, 0.0, wp0],
                    [tol_p, tol_w, tol_w, tol_w],
                )
            }
            PlantModel::TwoLine => {
                let params = truth_v.to_two_line_params();
                let (pa, pb) = line_pressures(dp0, params.base.charge_pressure_pa);
                let wp0 = initial_pump_speed(
                    &truth_v,
                    engine.as_ref(),
                    params.pump_displacement(init.alpha_p) * dp0,
                    &extra0,
                );
                Self::TwoLine(
                    TwoLine {
                        params,
                        engine,
                        wheels,
                    },
                    [pa, pb, init.omega_rad_s, 0.0, wp0],
                    [tol_p, tol_p, tol_w, tol_w, tol_w],
                )
            }
        }
    }
}

/// Δp at t = 0: the pressure reference's first value (eq. 43 with the
/// observer's initial estimate, the nominal τ_U), or `initial.dp_bar`.
fn initial_dp(scenario: &Scenario, plan: &dyn SpeedPlan) -> f64 {
    let init = &scenario.initial;
    if !init.dp_from_reference {
        return init.dp_bar * 1e5;
    }
    let nominal = scenario.plant.to_drive_params();
    let cfg = scenario.controller_config();
    pressure_reference(
        nominal.inertia_kg_m2,
        nominal.damping_nm_s_per_rad,
        nominal.motor_displacement_m3_per_rad,
        cfg.u_md,
        model::disturbance_torque(&nominal, init.omega_rad_s),
        &plan.at(0.0),
        cfg.dp_ref_max_pa,
    )
    .dp_pa
}

/// What a run follows: the plan, and the open-loop tables (u_P, u_M).
struct Inputs<'a> {
    /// The operator's tables (`[operator]`): followed instead of the plan.
    operator: Option<OperatorView<'a>>,
    plan: &'a dyn SpeedPlan,
    tables: (&'a InputTable, &'a InputTable),
}

/// ω_P at the start: the constant pump speed, or the governed engine's
/// steady speed under the initial pump torque and the events' load on the
/// engine then (`extra`: the working hydraulics, if on).
pub(crate) fn initial_pump_speed(
    truth: &VehicleParams,
    engine: Option<&EngineParams>,
    pump_torque_nm: f64,
    extra: &model::ExtraDisturbance,
) -> f64 {
    engine.map_or(truth.pump_speed_rad_s(), |e| {
        e.steady_speed(pump_torque_nm + extra.engine_load_torque_nm)
    })
}

/// The lumped disturbances q_U (eq. 12) and τ_U (eq. 15) of the truth as the
/// nominal model sees them, m³/s and N·m: what the observer estimates. From
/// the true outputs, the tilt angles and the truth's (Δṗ, ω̇_M).
pub fn true_disturbances(
    nominal: &DriveParams,
    y: &Outputs,
    (alpha_p, alpha_m): (f64, f64),
    (dp_dot, omega_dot): (f64, f64),
) -> (f64, f64) {
    let dp = y.dp_pa();
    let q_u = 2.0
        * (nominal.pump_displacement_m3_per_rad * alpha_p * y.pump_speed_rad_s
            - nominal.motor_displacement_m3_per_rad * alpha_m * y.omega_m_rad_s)
        - nominal.capacitance_m3_per_pa * dp_dot;
    let tau_u = nominal.motor_displacement_m3_per_rad * alpha_m * dp
        - nominal.damping_nm_s_per_rad * y.omega_m_rad_s
        - nominal.inertia_kg_m2 * omega_dot;
    (q_u, tau_u)
}

/// The trace row of a sample at `t_s`: the controller's step, the truth's
/// outputs and tilt angles, and its [`true_disturbances`] (q_U, τ_U).
pub fn trace_row(
    t_s: f64,
    step: &ControllerStep,
    y: &Outputs,
    (alpha_p, alpha_m): (f64, f64),
    (q_u_true, tau_u_true): (f64, f64),
    engine_torque_nm: f64,
    km_h_per_rad_s: f64,
) -> TraceRow {
    let (out, reference, planned) = (&step.output, &step.reference, &step.planned);
    let op = step.operator;
    TraceRow {
        t_s,
        omega_ref_rad_s: reference.omega_rad_s,
        omega_ref_dot_rad_s2: reference.omega_dot,
        omega_ref_ddot_rad_s3: reference.omega_ddot,
        omega_ref_dddot_rad_s4: reference.omega_dddot,
        omega_plan_rad_s: planned.omega_rad_s,
        reference_delay_s: step.delay_s,
        omega_rad_s: y.omega_m_rad_s,
        omega_meas_rad_s: out.omega_hat_rad_s,
        dp_ref_bar: out.dp_ref.dp_pa * 1e-5,
        dp_ref_dot_bar_s: out.dp_ref.dp_dot * 1e-5,
        dp_ref_ddot_bar_s2: out.dp_ref.dp_ddot * 1e-5,
        dp_bar: y.dp_pa() * 1e-5,
        dp_meas_bar: out.dp_pa * 1e-5,
        p_a_bar: y.p_a_pa * 1e-5,
        p_b_bar: y.p_b_pa * 1e-5,
        omega_p_rad_s: y.pump_speed_rad_s,
        alpha_p,
        alpha_m,
        u_p: step.u_p,
        u_m: step.u_m,
        s_p: out.s_p * 1e-5,
        s_m: out.s_m,
        q_u_true_m3_s: q_u_true,
        q_u_hat_m3_s: out.disturbance.q_u_m3_s,
        tau_u_true_nm: tau_u_true,
        tau_u_hat_nm: out.disturbance.tau_u_nm,
        fault: f64::from(out.status.fault),
        vehicle_speed_km_h: y.omega_m_rad_s * km_h_per_rad_s,
        engine_speed_rpm: y.pump_speed_rad_s * (60.0 / std::f64::consts::TAU),
        pedal: op.map_or(0.0, |o| o.pedal),
        direction: op.map_or(0.0, |o| o.direction.sign()),
        inching: op.map_or(0.0, |o| o.inching),
        dp_cap_bar: step.dp_cap_pa * 1e-5,
        engine_power_kw: engine_torque_nm * y.pump_speed_rad_s * 1e-3,
    }
}

fn simulate<const N: usize, T: Truth<N>, F: FnMut(&TraceRow) -> ControlFlow<()>>(
    scenario: &Scenario,
    inputs: &Inputs,
    truth: &T,
    x0: [f64; N],
    abs_tol: [f64; N],
    mut sink: F,
) -> Result<RunStats, RunError> {
    let nominal = scenario.plant.to_drive_params();
    let truth_params = scenario.truth_params().to_drive_params();
    let ts = scenario.controller.sample_time_s;
    let n_samples = scenario.sample_intervals();
    let mut controller = ScenarioController::new(scenario)?;
    let mut sensors = Sensors::new(&scenario.sensors);
    let mut faults = FaultInjector::new(&scenario.fault);
    let decays = stage_decays(
        ts / f64::from(scenario.integrator.substeps.max(1)),
        truth_params.pump_time_constant_s,
        truth_params.motor_time_constant_s,
    );
    let mut x = x0;
    let mut alpha_p = scenario.initial.alpha_p;
    let mut alpha_m = scenario.initial.alpha_m;
    let it = &scenario.integrator;
    let rk4 = Rk4 {
        substeps: it.substeps,
    };
    let mut dp5 = Dopri5::new(it.rel_tol, abs_tol);
    let dp5_max_steps = dp5.max_steps;
    let max_evaluations = scenario.limits.max_plant_evaluations;
    let mut stats = RunStats::default();
    let events = &scenario.disturbance;
    let km_h_per_rad_s = scenario.truth_params().km_h_per_motor_rad_s();

    for k in 0..=n_samples {
        let t = k as f64 * ts;
        let extra = extra_disturbance(events, t, truth.travel(&x));
        truth.project(&mut x, &extra);
        let y = truth.outputs(&x);
        let diverged = |reason: String| RunError::Diverged {
            t_s: t,
            reason,
            dp_bar: y.dp_pa() * 1e-5,
            omega_rad_s: y.omega_m_rad_s,
            alpha_p,
            alpha_m,
        };
        if x.iter().any(|v| !v.is_finite()) {
            return Err(diverged("the state is not finite".into()));
        }
        if let Some(reason) = truth.check(&x) {
            return Err(diverged(reason));
        }
        let meas = faults.apply(
            t,
            sensors.measure(&TrueOutputs {
                p_a_pa: y.p_a_pa,
                p_b_pa: y.p_b_pa,
                theta_m_rad: y.theta_m_rad,
                alpha_p,
                alpha_m,
                pump_speed_rad_s: y.pump_speed_rad_s,
            }),
        );
        let tracked = match &inputs.operator {
            Some(op) => Tracked::Operator(op.at(t)),
            None => Tracked::Plan(inputs.plan),
        };
        let step = controller.step(t, &meas, tracked, inputs.tables);
        let (u_p, u_m) = (step.u_p, step.u_m);
        if !(u_p.is_finite() && u_m.is_finite()) {
            return Err(diverged(
                "the controller returned a non-finite command".into(),
            ));
        }

        // The true disturbances as the nominal model sees them: what the
        // observer estimates (this rate is also the integrator's first stage).
        let rate0 = truth.rate(&x, alpha_p, alpha_m, &extra);
        let disturbances = true_disturbances(
            &nominal,
            &y,
            (alpha_p, alpha_m),
            truth.dp_and_omega_rate(&rate0),
        );
        let flow = sink(&trace_row(
            t,
            &step,
            &y,
            (alpha_p, alpha_m),
            disturbances,
            engine_torque_nm(truth, &x, alpha_p, &extra),
            km_h_per_rad_s,
        ));
        stats.samples += 1;
        if flow.is_break() {
            return Err(RunError::Stopped { t_s: t });
        }
        if k == n_samples {
            break;
        }

        let sys = SampleSystem::new(
            truth,
            events,
            t,
            ActuatorPath::new(
                alpha_p,
                u_p,
                truth_params.pump_time_constant_s,
                truth_params.pump_limits(),
            ),
            ActuatorPath::new(
                alpha_m,
                u_m,
                truth_params.motor_time_constant_s,
                truth_params.motor_limits(),
            ),
            decays,
        );
        x = match it.method {
            IntegratorMethod::Rk4 => {
                stats.rate_evaluations += it.evaluations_per_interval();
                rk4.advance_from(&sys, t, &x, &rate0, ts)
            }
            IntegratorMethod::Dopri5 => {
                // The steps left within the limit: an interval takes one
                // evaluation for its first stage and 6 per step.
                let left = max_evaluations.saturating_sub(stats.rate_evaluations);
                let budget = u32::try_from(left.saturating_sub(1) / 6).unwrap_or(u32::MAX);
                dp5.max_steps = dp5_max_steps.min(budget);
                let (xn, s) = dp5.advance(&sys, t, &x, ts).map_err(|e| match e {
                    IntegrateError::TooManySteps { .. } if budget < dp5_max_steps => {
                        diverged(format!(
                            "DP5's adaptive steps need more plant evaluations than \
                             limits.max_plant_evaluations = {max_evaluations} (raise it \
                             for a run that takes that many)"
                        ))
                    }
                    e => diverged(format!("DP5 {e}")),
                })?;
                stats.rate_evaluations += u64::from(s.evaluations);
                stats.rejected_steps += u64::from(s.rejected);
                xn
            }
        };
        (alpha_p, alpha_m) = sys.angles(ts);
    }
    Ok(stats)
}

/// Runs a validated scenario and keeps every row: at most
/// `limits.max_samples` of them (224 B each), which validation holds it to.
/// The rows are reserved up front where the memory can be had, never at the
/// risk of aborting; a run that does not need them all in memory streams
/// them with [`run_with`].
pub fn run(scenario: &Scenario) -> Result<(Vec<TraceRow>, RunStats), RunError> {
    let mut rows = Vec::new();
    if let Ok(n) = usize::try_from(scenario.samples()) {
        // A failed reservation only means that the rows grow as they come.
        let _ = rows.try_reserve_exact(n);
    }
    let stats = run_with(scenario, |r| rows.push(*r))?;
    Ok((rows, stats))
}
