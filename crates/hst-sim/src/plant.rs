//! A scenario's truth plant stepped by its caller, one interval at a time:
//! [`PlantStepper`]. The closed loop ([`crate::closed_loop::ClosedLoop`],
//! which the runner loops over) steps one every `controller.sample_time_s`
//! under hst's controller; the Python package's `Plant` and the FMUs step
//! one under a controller that is not hst's.
//!
//! The pieces: the truth and its initial state ([`TruthSetup`]), the
//! sensors and the scenario's sensor faults, the disturbance events, the
//! actuators in closed form under the held command ([`SampleSystem`]), and
//! the interval itself ([`crate::step`]: RK4 or DP5 within `limits`, the
//! projection and the divergence checks).
//!
//! A reading is taken once per instant: at t = 0 by [`PlantStepper::new`],
//! then after each [`PlantStepper::step`] (the noise streams advance once
//! per reading).

use crate::error::RunError;
use crate::sensors::{FaultInjector, Sensors, TrueOutputs};
use crate::step::{settle, Integrator, RunStats};
use crate::truth::{
    engine_torque_nm, extra_disturbance, stage_decays, true_disturbances, with_load,
    ControlOriented, Outputs, SampleSystem, Truth, TwoLine, Wheels,
};
use hst_core::actuator::ActuatorPath;
use hst_core::controller::Measurements;
use hst_core::engine::EngineParams;
use hst_core::model::{self, line_pressures};
use hst_core::params::DriveParams;
use hst_core::trajectory::{pressure_reference, SpeedPlan};
use hst_scenario::vehicle::{PlantModel, VehicleParams};
use hst_scenario::{Disturbance, EngineModel, Scenario};

/// What the plant is at an instant, and what its sensors read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// The instant, s.
    pub t_s: f64,
    /// The true line pressures, speeds and shaft angle.
    pub outputs: Outputs,
    /// The true normalised tilt angles α̃_P, α̃_M.
    pub alpha_p: f64,
    /// See `alpha_p`.
    pub alpha_m: f64,
    /// What the sensors give the controller (noise, encoder, faults).
    pub measurements: Measurements,
}

/// A scenario's truth with its state at t = 0 and the absolute tolerances
/// of DP5 per state.
enum TruthSetup {
    /// [`ControlOriented`], state [Δp, ω_M, θ_M, ω_P].
    ControlOriented(ControlOriented, [f64; 4], [f64; 4]),
    /// [`TwoLine`], state [p_A, p_B, ω_M, θ_M, ω_P].
    TwoLine(TwoLine, [f64; 5], [f64; 5]),
}

impl TruthSetup {
    /// The truth of `scenario` (`plant.model`, `[truth]`, `[engine]`) and
    /// its initial state (`[initial]`, Δp from the reference of `plan`).
    fn of(scenario: &Scenario, plan: &dyn SpeedPlan) -> Self {
        let truth_v = scenario.truth_params();
        let engine = match scenario.engine.model {
            EngineModel::Constant => None,
            EngineModel::Governed => Some(scenario.engine.to_engine_params()),
        };
        let init = &scenario.initial;
        let dp0 = initial_dp(scenario, plan);
        let it = &scenario.integrator;
        let (tol_p, tol_w) = (it.abs_tol_dp_bar * 1e5, it.abs_tol_omega_rad_s);
        let wheels = Wheels::of(&truth_v);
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

/// ω_P at the start: the constant pump speed, or the governed engine's
/// steady speed under the initial pump torque and the events' load on the
/// engine then (`extra`: the working hydraulics, if on).
pub fn initial_pump_speed(
    vehicle: &VehicleParams,
    engine: Option<&EngineParams>,
    pump_torque_nm: f64,
    extra: &model::ExtraDisturbance,
) -> f64 {
    engine.map_or(vehicle.pump_speed_rad_s(), |e| {
        e.steady_speed(pump_torque_nm + extra.engine_load_torque_nm)
    })
}

/// How time is kept: as k T_s while every step is one sample (the run's
/// clock), else summed.
#[derive(Clone, Copy, Debug)]
enum Clock {
    Samples(u64),
    Free(f64),
}

/// One truth model stepped ([`PlantStepper`] holds one of the two).
#[derive(Clone)]
struct Stepped<const N: usize, T: Truth<N>> {
    truth: T,
    x: [f64; N],
    integrator: Integrator<N>,
    /// ẋ now, under the current angles, events and caller's inputs: the
    /// next interval's first stage, and the trace's true disturbances.
    rate: [f64; N],
}

/// The truth model and its state.
#[derive(Clone)]
enum Model {
    ControlOriented(Stepped<4, ControlOriented>),
    TwoLine(Stepped<5, TwoLine>),
}

/// `$body` with `$m` the stepped model, whichever it is.
macro_rules! with_model {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            Model::ControlOriented($m) => $body,
            Model::TwoLine($m) => $body,
        }
    };
}

/// What one interval is stepped with besides the model.
struct Interval<'a> {
    events: &'a [Disturbance],
    load_torque_nm: f64,
    t_s: f64,
    dt_s: f64,
    pump: ActuatorPath,
    motor: ActuatorPath,
    decays: [(f64, f64, f64); 2],
}

impl<const N: usize, T: Truth<N>> Stepped<N, T> {
    fn new(truth: T, x: [f64; N], abs_tol: [f64; N], scenario: &Scenario) -> Self {
        Self {
            integrator: Integrator::new(
                &scenario.integrator,
                scenario.limits.max_plant_evaluations,
                abs_tol,
            ),
            truth,
            x,
            rate: [0.0; N],
        }
    }

    /// The rate now ([`Stepped::rate`]).
    fn refresh_rate(&mut self, events: &[Disturbance], t_s: f64, angles: (f64, f64), load: f64) {
        let extra = with_load(
            extra_disturbance(events, t_s, self.truth.travel(&self.x)),
            load,
        );
        self.rate = self.truth.rate(&self.x, angles.0, angles.1, &extra);
    }

    /// The interval ([`crate::step`]); the angles at its end.
    fn advance(
        &mut self,
        i: &Interval,
        angles: (f64, f64),
        stats: &mut RunStats,
    ) -> Result<(f64, f64), RunError> {
        let mut sys = SampleSystem::new(&self.truth, i.events, i.t_s, i.pump, i.motor, i.decays);
        sys.load_torque_nm = i.load_torque_nm;
        match self
            .integrator
            .advance(&sys, i.t_s, &self.x, &self.rate, i.dt_s, stats)
        {
            Ok(x) => self.x = x,
            Err(reason) => {
                let y = self.truth.outputs(&self.x);
                return Err(RunError::diverged(i.t_s, &y, angles, reason));
            }
        }
        Ok(sys.angles(i.dt_s))
    }
}

/// The scenario's truth as the caller steps it. Plain data: a clone is a
/// snapshot.
#[derive(Clone)]
pub struct PlantStepper {
    model: Model,
    events: Vec<Disturbance>,
    truth_params: DriveParams,
    alpha_p: f64,
    alpha_m: f64,
    sensors: Sensors,
    faults: FaultInjector,
    sample_time_s: f64,
    /// The actuators' decays at the stages of one sample.
    decays: [(f64, f64, f64); 2],
    stats: RunStats,
    clock: Clock,
    /// The caller's load torque at the motor shaft beyond the events', N·m.
    load_torque_nm: f64,
}

impl PlantStepper {
    /// The truth of a validated scenario at t = 0, and its first reading.
    pub fn new(scenario: &Scenario) -> Result<(Self, Reading), RunError> {
        Self::starting(scenario, None)
    }

    /// [`PlantStepper::new`] with the pump held at `pump_speed_rad_s`
    /// instead of the scenario's constant speed (then
    /// [`PlantStepper::set_pump_speed_rad_s`] moves it); an error with the
    /// governed engine, which drives the pump itself.
    pub fn with_pump_speed(
        scenario: &Scenario,
        pump_speed_rad_s: f64,
    ) -> Result<(Self, Reading), RunError> {
        Self::starting(scenario, Some(pump_speed_rad_s))
    }

    fn starting(
        scenario: &Scenario,
        pump_speed_rad_s: Option<f64>,
    ) -> Result<(Self, Reading), RunError> {
        let segments = scenario.reference.core_segments();
        let plan = scenario
            .reference
            .plan(&segments)
            .map_err(RunError::NotLoaded)?;
        let model = match TruthSetup::of(scenario, &plan) {
            TruthSetup::ControlOriented(truth, x0, tol) => {
                Model::ControlOriented(Stepped::new(truth, x0, tol, scenario))
            }
            TruthSetup::TwoLine(truth, x0, tol) => {
                Model::TwoLine(Stepped::new(truth, x0, tol, scenario))
            }
        };
        let truth_params = scenario.truth_params().to_drive_params();
        let sample_time_s = scenario.controller.sample_time_s;
        let substeps = scenario.integrator.substeps.max(1);
        let mut plant = Self {
            model,
            events: scenario.disturbance.clone(),
            truth_params,
            alpha_p: scenario.initial.alpha_p,
            alpha_m: scenario.initial.alpha_m,
            sensors: Sensors::new(&scenario.sensors),
            faults: FaultInjector::new(&scenario.fault),
            sample_time_s,
            decays: stage_decays(
                sample_time_s / f64::from(substeps),
                truth_params.pump_time_constant_s,
                truth_params.motor_time_constant_s,
            ),
            stats: RunStats::default(),
            clock: Clock::Samples(0),
            load_torque_nm: 0.0,
        };
        if let Some(w) = pump_speed_rad_s {
            plant.set_pump_speed_rad_s(w)?;
        }
        let first = plant.read()?;
        Ok((plant, first))
    }

    /// The current time, s.
    pub fn t_s(&self) -> f64 {
        match self.clock {
            Clock::Samples(k) => k as f64 * self.sample_time_s,
            Clock::Free(t) => t,
        }
    }

    /// The scenario's sample time T_s, s: the step a run takes.
    pub fn sample_time_s(&self) -> f64 {
        self.sample_time_s
    }

    /// The counters so far: `samples` counts the intervals stepped, with
    /// the plant evaluations and DP5's rejected steps.
    pub fn stats(&self) -> RunStats {
        self.stats
    }

    /// The names of the state's components, SI units in the names.
    pub fn state_names(&self) -> &'static [&'static str] {
        match self.model {
            Model::ControlOriented(_) => {
                &["dp_pa", "omega_m_rad_s", "theta_m_rad", "omega_p_rad_s"]
            }
            Model::TwoLine(_) => &[
                "p_a_pa",
                "p_b_pa",
                "omega_m_rad_s",
                "theta_m_rad",
                "omega_p_rad_s",
            ],
        }
    }

    /// A load torque at the motor shaft beyond the scenario's events, N·m,
    /// held over the following steps (finite: the caller's to check).
    pub fn set_load_torque_nm(&mut self, load_torque_nm: f64) {
        self.load_torque_nm = load_torque_nm;
        self.refresh_rate();
    }

    /// Whether the pump's speed is the governed engine's (a state of the
    /// plant) rather than held where the scenario or the caller puts it.
    pub fn has_engine(&self) -> bool {
        with_model!(&self.model, m => m.truth.engine.is_some())
    }

    /// Holds the pump at `pump_speed_rad_s` (> 0, finite) from now on:
    /// the speed of a pump driven by a caller's engine model. An error with
    /// the governed engine of the scenario, which drives the pump itself.
    pub fn set_pump_speed_rad_s(&mut self, pump_speed_rad_s: f64) -> Result<(), RunError> {
        if self.has_engine() {
            let (t, angles) = (self.t_s(), (self.alpha_p, self.alpha_m));
            let reason = "the pump speed is the governed engine's (engine.model = \
                          \"governed\"): it cannot be set from outside";
            return Err(RunError::diverged(
                t,
                &self.outputs(),
                angles,
                reason.into(),
            ));
        }
        with_model!(&mut self.model, m => m.x[m.x.len() - 1] = pump_speed_rad_s);
        self.refresh_rate();
        Ok(())
    }

    /// The lumped disturbances (q_U, τ_U) of the truth now, as the nominal
    /// model `nominal` sees them ([`true_disturbances`]):
    /// what the trace's `q_u_true_m3_s`, `tau_u_true_nm` hold.
    pub fn true_disturbances(&self, nominal: &DriveParams) -> (f64, f64) {
        let angles = (self.alpha_p, self.alpha_m);
        let rates = with_model!(&self.model, m => m.truth.dp_and_omega_rate(&m.rate));
        true_disturbances(nominal, &self.outputs(), angles, rates)
    }

    /// The torque the engine delivers now: the pump's and the working
    /// hydraulics' ([`crate::truth::engine_torque_nm`]), N·m.
    pub fn engine_torque_nm(&self) -> f64 {
        let t = self.t_s();
        with_model!(&self.model, m => {
            let extra = extra_disturbance(&self.events, t, m.truth.travel(&m.x));
            engine_torque_nm(&m.truth, &m.x, self.alpha_p, &extra)
        })
    }

    /// The integrated state, in the order of [`PlantStepper::state_names`].
    pub fn state(&self) -> Vec<f64> {
        with_model!(&self.model, m => m.x.to_vec())
    }

    /// Holds `u_p`, `u_m` over `dt_s` (> 0, finite: the caller's to check),
    /// integrates, and reads the plant at the end. A non-finite command or
    /// a state that leaves physics is [`RunError::Diverged`]; the plant is
    /// then not to be stepped further.
    pub fn step(&mut self, u_p: f64, u_m: f64, dt_s: f64) -> Result<Reading, RunError> {
        let t = self.t_s();
        let angles = (self.alpha_p, self.alpha_m);
        if !(u_p.is_finite() && u_m.is_finite()) {
            let reason = "the command is not finite".into();
            return Err(RunError::diverged(t, &self.outputs(), angles, reason));
        }
        let one_sample = dt_s == self.sample_time_s;
        let tp = &self.truth_params;
        let interval = Interval {
            events: &self.events,
            load_torque_nm: self.load_torque_nm,
            t_s: t,
            dt_s,
            pump: ActuatorPath::new(self.alpha_p, u_p, tp.pump_time_constant_s, tp.pump_limits()),
            motor: ActuatorPath::new(
                self.alpha_m,
                u_m,
                tp.motor_time_constant_s,
                tp.motor_limits(),
            ),
            decays: if one_sample {
                self.decays
            } else {
                let substeps = with_model!(&self.model, m => m.integrator.substeps());
                stage_decays(
                    dt_s / f64::from(substeps.max(1)),
                    tp.pump_time_constant_s,
                    tp.motor_time_constant_s,
                )
            },
        };
        let stats = &mut self.stats;
        (self.alpha_p, self.alpha_m) =
            with_model!(&mut self.model, m => m.advance(&interval, angles, stats))?;
        self.stats.samples += 1;
        self.clock = match self.clock {
            Clock::Samples(k) if one_sample => Clock::Samples(k + 1),
            _ => Clock::Free(t + dt_s),
        };
        self.read()
    }

    /// The outputs of the current state.
    fn outputs(&self) -> Outputs {
        with_model!(&self.model, m => m.truth.outputs(&m.x))
    }

    fn refresh_rate(&mut self) {
        let (t, angles, load) = (
            self.t_s(),
            (self.alpha_p, self.alpha_m),
            self.load_torque_nm,
        );
        with_model!(&mut self.model, m => m.refresh_rate(&self.events, t, angles, load));
    }

    /// At the current time: the interval's end settled ([`settle`]), the
    /// rate now, the sensors (once per instant).
    fn read(&mut self) -> Result<Reading, RunError> {
        let t = self.t_s();
        let angles = (self.alpha_p, self.alpha_m);
        with_model!(&mut self.model, m => settle(&m.truth, &self.events, t, &mut m.x)
            .map_err(|reason| RunError::diverged(t, &m.truth.outputs(&m.x), angles, reason)))?;
        self.refresh_rate();
        let y = self.outputs();
        let measurements = self.faults.apply(
            t,
            self.sensors.measure(&TrueOutputs {
                p_a_pa: y.p_a_pa,
                p_b_pa: y.p_b_pa,
                theta_m_rad: y.theta_m_rad,
                alpha_p: self.alpha_p,
                alpha_m: self.alpha_m,
                pump_speed_rad_s: y.pump_speed_rad_s,
            }),
        );
        Ok(Reading {
            t_s: t,
            outputs: y,
            alpha_p: self.alpha_p,
            alpha_m: self.alpha_m,
            measurements,
        })
    }
}
