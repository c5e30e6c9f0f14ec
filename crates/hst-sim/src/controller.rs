//! The controller of a scenario with what a run puts around it at every
//! sample ([`ScenarioController`]): the deployable controller
//! ([`DriveController`]), fed the plan re-timed by the reference governor
//! (with the previous step's estimates and the measured pump speed), a
//! reference the caller gives, or the operator's pedals and lever through
//! the driving functions; and the open-loop tables
//! (`controller.kind = "open-loop"`, [`table_value`]).

use crate::error::RunError;
use hst_core::controller::{DriveController, Measurements, StepOutput};
use hst_core::driving::{DriveState, DrivingFunctions, DrivingOutput, OperatorInput};
use hst_core::governor::{GovernorInput, ReferenceGovernor};
use hst_core::trajectory::{SpeedPlan, SpeedReference};
use hst_scenario::{table_value, ControllerKind, InputTable, Scenario};

/// What the controller tracks at a sample.
#[derive(Clone, Copy)]
pub enum Tracked<'a> {
    /// The scenario's plan at the sample's time, re-timed by the governor
    /// where `reference.retime` says so.
    Plan(&'a dyn SpeedPlan),
    /// A reference the caller gives (ω_Md and three derivatives).
    Given(SpeedReference),
    /// The operator's pedals and lever through the driving functions
    /// (`[operator]`'s settings, [`hst_core::driving`]): the reference made
    /// online, with its pressure cap.
    Operator(OperatorInput),
}

/// One sample of a [`ScenarioController`].
#[derive(Clone, Copy, Debug)]
pub struct ControllerStep {
    /// The commands to hold until the next sample: the controller's, or
    /// the open-loop tables' at the sample's time.
    pub u_p: f64,
    /// See `u_p`.
    pub u_m: f64,
    /// Everything the controller returned.
    pub output: StepOutput,
    /// The reference tracked (re-timed, or the caller's).
    pub reference: SpeedReference,
    /// The plan at the sample's time before re-timing (the caller's
    /// reference where given).
    pub planned: SpeedReference,
    /// The governor's delay t − σ, s (0 without it).
    pub delay_s: f64,
    /// The driving functions' answer (with [`Tracked::Operator`]).
    pub driving: Option<DrivingOutput>,
    /// What the operator gave (with [`Tracked::Operator`]).
    pub operator: Option<OperatorInput>,
    /// The cap on |Δp_d| in effect, Pa: `dp_ref_max_pa`, or the driving
    /// functions' where lower.
    pub dp_cap_pa: f64,
}

/// The controller of a scenario as the runner steps it ([module docs](self)).
/// Plain data: a clone is a snapshot.
#[derive(Clone, Debug)]
pub struct ScenarioController {
    controller: DriveController,
    /// The reference governor (`reference.retime`).
    governor: Option<ReferenceGovernor>,
    /// q̂_U, τ̂_U and ω̂_M of the previous step (NaN before the first):
    /// what the governor and the driving functions take.
    estimates: (f64, f64, f64),
    open_loop: bool,
    /// The driving functions of `[operator]` (its defaults without one).
    driving: DrivingFunctions,
    /// Their state at t = 0: at rest at `initial.omega_rad_s`.
    omega0_rad_s: f64,
    /// The controller's own cap `dp_ref_max_pa`.
    dp_max_pa: f64,
}

impl ScenarioController {
    /// The controller of a validated scenario (`Scenario::controller_config`).
    pub fn new(scenario: &Scenario) -> Result<Self, RunError> {
        let cfg = scenario.controller_config();
        let controller = DriveController::new(cfg).map_err(RunError::Config)?;
        let governor = scenario
            .reference
            .retime
            .then(|| ReferenceGovernor::new(&cfg, scenario.reference.governor.to_core()))
            .transpose()
            .map_err(RunError::Governor)?;
        let operator = scenario.operator.clone().unwrap_or_default();
        let omega0_rad_s = scenario.initial.omega_rad_s;
        let driving = DrivingFunctions::new(
            operator.to_driving_config(&scenario.plant, &scenario.engine.full_load_torque),
            cfg.nominal,
            cfg.u_md,
            cfg.dp_ref_max_pa,
            cfg.sample_time_s,
            omega0_rad_s,
        );
        Ok(Self {
            controller,
            governor,
            estimates: (f64::NAN, f64::NAN, f64::NAN),
            open_loop: scenario.controller.kind == ControllerKind::OpenLoop,
            driving,
            omega0_rad_s,
            dp_max_pa: cfg.dp_ref_max_pa,
        })
    }

    /// The sample at `t_s` (the samples T_s apart, from 0): the
    /// measurements and what to track in, the commands out. `tables` are
    /// the scenario's open-loop inputs (`Controller::input_tables`), read
    /// for `controller.kind = "open-loop"` only.
    pub fn step(
        &mut self,
        t_s: f64,
        measurements: &Measurements,
        tracked: Tracked<'_>,
        tables: (&InputTable, &InputTable),
    ) -> ControllerStep {
        let mut driving = None;
        let mut operator = None;
        let (planned, reference, delay_s) = match tracked {
            Tracked::Given(r) => (r, r, 0.0),
            Tracked::Operator(op) => {
                let d = self.driving.step(
                    &op,
                    &DriveState {
                        pump_speed_rad_s: measurements.pump_speed_rad_s,
                        alpha_p: measurements.alpha_p,
                        omega_rad_s: self.estimates.2,
                        tau_u_hat_nm: self.estimates.1,
                    },
                );
                driving = Some(d);
                operator = Some(op);
                let demand = SpeedReference {
                    omega_rad_s: d.demand_rad_s,
                    omega_dot: 0.0,
                    omega_ddot: 0.0,
                    omega_dddot: 0.0,
                };
                (demand, d.reference, 0.0)
            }
            Tracked::Plan(plan) => {
                let planned = plan.at(t_s);
                match self.governor.as_mut() {
                    Some(g) => {
                        let r = g.step(
                            plan,
                            t_s,
                            &GovernorInput {
                                tau_u_hat_nm: self.estimates.1,
                                q_u_hat_m3_s: self.estimates.0,
                                pump_speed_rad_s: measurements.pump_speed_rad_s,
                            },
                        );
                        (planned, r.reference, r.delay_s)
                    }
                    None => (planned, planned, 0.0),
                }
            }
        };
        let output = match driving {
            Some(d) => self
                .controller
                .step_capped(measurements, &reference, d.dp_cap_pa),
            None => self.controller.step(measurements, &reference),
        };
        self.estimates = (
            output.disturbance.q_u_m3_s,
            output.disturbance.tau_u_nm,
            output.omega_hat_rad_s,
        );
        let (u_p, u_m) = if self.open_loop {
            (table_value(tables.0, t_s), table_value(tables.1, t_s))
        } else {
            (output.u_p, output.u_m)
        };
        ControllerStep {
            u_p,
            u_m,
            output,
            reference,
            planned,
            delay_s,
            driving,
            operator,
            dp_cap_pa: driving.map_or(self.dp_max_pa, |d| d.dp_cap_pa.min(self.dp_max_pa)),
        }
    }

    /// Back to the state after construction (estimators, integrals, the
    /// latched faults, the governor).
    pub fn reset(&mut self) {
        self.controller.reset();
        if let Some(g) = self.governor.as_mut() {
            g.reset();
        }
        self.driving.reset(self.omega0_rad_s);
        self.estimates = (f64::NAN, f64::NAN, f64::NAN);
    }
}
