//! One FMU instance, apart from the C calling convention ([`crate::fmi2`]):
//! its variables' values, its phase in the FMI state machine, and the
//! simulation it steps. Plain data: a clone is an FMU state
//! (`fmi2GetFMUstate`). No global state: every instance owns all it uses.
//!
//! * **plant**: [`PlantStepper`]. `doStep` holds u_P, u_M (and the load
//!   torque, the pump speed) over the step, in sub-steps of at most the
//!   scenario's sample time; the readings are the sensors' at its end.
//! * **controller**: [`ScenarioController`]. Its commands follow the
//!   measurements at the same instant (direct feedthrough): reading an
//!   output computes the sample from the inputs as they are set, on a copy;
//!   `doStep` (exactly one sample time) makes that sample the controller's.
//! * **closed-loop**: [`ClosedLoop`], the rows of `hst run`; `doStep`
//!   takes a whole number of samples.

use crate::variables::{
    variables, Causality, ControllerInput, ControllerOutput, OperatorField, Part, PlantInput,
    PlantOutput, Role, Value, Variable,
};
use hst_core::controller::Measurements;
use hst_core::driving::{Direction, OperatorInput};
use hst_core::trajectory::{Segment, SpeedReference};
use hst_scenario::{Scenario, ScenarioSource};
use hst_sim::closed_loop::{operator_view, ClosedLoop};
use hst_sim::controller::{ControllerStep, ScenarioController, Tracked};
use hst_sim::error::RunError;
use hst_sim::plant::{PlantStepper, Reading};
use std::f64::consts::TAU;
use std::path::Path;
use std::sync::Arc;

/// The largest resource file read, bytes.
const MAX_RESOURCE_BYTES: u64 = 16 << 20;

/// What an FMU's resources say: shared by an instance and its states.
pub struct Fmu {
    /// The part.
    pub part: Part,
    /// The scenario as the FMU carries it (`resources/scenario.toml`).
    source: ScenarioSource,
    /// That scenario built without overrides: the start values.
    base: Scenario,
    /// The variables ([`variables`]).
    pub variables: Vec<Variable>,
    /// The GUID its files give.
    pub guid: String,
}

fn read_resource(dir: &Path, name: &str) -> Result<String, String> {
    use std::io::Read;
    let path = dir.join(name);
    let file = std::fs::File::open(&path)
        .map_err(|e| format!("cannot open the FMU's {}: {e}", path.display()))?;
    let mut text = String::new();
    file.take(MAX_RESOURCE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| format!("cannot read the FMU's {}: {e}", path.display()))?;
    if text.len() as u64 > MAX_RESOURCE_BYTES {
        return Err(format!(
            "the FMU's {} is larger than {MAX_RESOURCE_BYTES} bytes",
            path.display()
        ));
    }
    Ok(text)
}

impl Fmu {
    /// Reads an FMU's `resources/` folder: `fmu.toml` (its part and the
    /// scenario's name) and `scenario.toml`.
    pub fn load(resources: &Path) -> Result<Self, String> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Manifest {
            part: String,
            scenario: String,
        }
        let manifest: Manifest = toml::from_str(&read_resource(resources, crate::MANIFEST)?)
            .map_err(|e| format!("the FMU's {}: {e}", crate::MANIFEST))?;
        let part = Part::from_name(&manifest.part).ok_or_else(|| {
            format!(
                "the FMU's {}: part = {:?} is not plant, controller or closed-loop",
                crate::MANIFEST,
                manifest.part
            )
        })?;
        let text = read_resource(resources, crate::SCENARIO)?;
        let source = ScenarioSource::from_toml(&text, &manifest.scenario, Some(resources))
            .map_err(|e| e.to_string())?;
        let base = source.build(&[]).map_err(|e| e.to_string())?;
        Ok(Self {
            part,
            variables: variables(part, &base),
            guid: crate::model_description::guid(part, &text),
            source,
            base,
        })
    }
}

/// The phases of the FMI 2.0 Co-Simulation state machine that matter here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    StepMode,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an error: only reads, `fmi2Reset` and `fmi2FreeInstance`.
    Failed,
}

/// The controller and what its next sample needs.
#[derive(Clone)]
struct ControllerSim {
    scenario: Arc<Scenario>,
    segments: Arc<[Segment]>,
    controller: ScenarioController,
    /// The sample at the current instant from the inputs as set, on a copy
    /// of the controller: made the controller's by `doStep`.
    pending: Option<(ScenarioController, ControllerStep)>,
    /// Samples taken: the current instant is `samples` T_s.
    samples: u64,
}

/// What an instance simulates.
#[derive(Clone)]
enum Sim {
    Plant(Box<(PlantStepper, Reading)>),
    Controller(Box<ControllerSim>),
    ClosedLoop(Box<ClosedLoop>),
}

/// An FMU instance ([module docs](self)).
#[derive(Clone)]
pub struct Instance {
    fmu: Arc<Fmu>,
    values: Vec<Value>,
    phase: Phase,
    sim: Option<Sim>,
    /// A parameter changed since `sim` was built.
    stale: bool,
    /// The master's time, s (`fmi2SetupExperiment`'s start, then the end
    /// of each step).
    time_s: f64,
    start_time_s: f64,
}

/// The value of a variable as `key=value` for an override: what TOML reads
/// back to the same value.
fn override_of(key: &str, v: Value) -> String {
    match v {
        Value::Real(x) => format!("{key}={x:?}"),
        Value::Integer(n) => format!("{key}={n}"),
        Value::Boolean(b) => format!("{key}={b}"),
    }
}

fn run_error(e: RunError) -> String {
    e.to_string()
}

impl Instance {
    /// A new instance of `fmu`, every variable at its start value.
    pub fn new(fmu: Arc<Fmu>) -> Self {
        let values = fmu.variables.iter().map(|v| v.start).collect();
        Self {
            fmu,
            values,
            phase: Phase::Instantiated,
            sim: None,
            stale: true,
            time_s: 0.0,
            start_time_s: 0.0,
        }
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Marks the instance failed (after an error its state is unknown).
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    /// Back to the state after instantiation.
    pub fn reset(&mut self) {
        *self = Self::new(self.fmu.clone());
    }

    /// The master's time, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// `fmi2SetupExperiment`: the start time (the scenario's t = 0).
    pub fn setup(&mut self, start_time_s: f64) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2SetupExperiment")?;
        if !start_time_s.is_finite() {
            return Err(format!("startTime = {start_time_s}: not a finite time"));
        }
        self.start_time_s = start_time_s;
        self.time_s = start_time_s;
        Ok(())
    }

    fn expect(&self, phases: &[Phase], call: &str) -> Result<(), String> {
        if phases.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!("{call} is not allowed in phase {:?}", self.phase))
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: builds the simulation from the
    /// parameters as set.
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.expect(&[Phase::Initialization], "fmi2ExitInitializationMode")?;
        self.ensure_built()?;
        self.phase = Phase::StepMode;
        Ok(())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), String> {
        self.expect(&[Phase::StepMode], "fmi2Terminate")?;
        self.phase = Phase::Terminated;
        Ok(())
    }

    fn variable(&self, vr: u32) -> Result<&Variable, String> {
        self.fmu.variables.get(vr as usize).ok_or_else(|| {
            format!(
                "value reference {vr}: this FMU has {} variables",
                self.fmu.variables.len()
            )
        })
    }

    fn input(&self, vr: usize) -> Value {
        self.values[vr]
    }

    fn real_of(&self, role: Role) -> f64 {
        self.fmu
            .variables
            .iter()
            .position(|v| v.role == role)
            .and_then(|i| match self.input(i) {
                Value::Real(x) => Some(x),
                _ => None,
            })
            .unwrap_or(0.0)
    }

    fn start_of(&self, role: Role) -> Option<Value> {
        self.fmu
            .variables
            .iter()
            .find(|v| v.role == role)
            .map(|v| v.start)
    }

    /// Sets variable `vr` (the type already checked against it by the
    /// caller's choice of `fmi2SetReal` &c.: a mismatch is an error here).
    pub fn set(&mut self, vr: u32, value: Value) -> Result<(), String> {
        let v = self.variable(vr)?;
        let name = v.name.clone();
        if core::mem::discriminant(&v.start) != core::mem::discriminant(&value) {
            return Err(format!("{name} (value reference {vr}) is of another type"));
        }
        if let Value::Real(x) = value {
            if !x.is_finite() {
                return Err(format!("{name} = {x}: not a finite number"));
            }
        }
        match v.causality {
            Causality::Output => return Err(format!("{name} is an output: it cannot be set")),
            Causality::Parameter => {
                self.expect(
                    &[Phase::Instantiated, Phase::Initialization],
                    &format!("setting the parameter {name}"),
                )?;
                self.stale = true;
            }
            Causality::Input => {
                self.expect(
                    &[Phase::Instantiated, Phase::Initialization, Phase::StepMode],
                    &format!("setting the input {name}"),
                )?;
                if let Some(Sim::Controller(c)) = self.sim.as_mut() {
                    c.pending = None;
                }
            }
        }
        self.values[vr as usize] = value;
        Ok(())
    }

    /// Gets variable `vr` (an output: computed as of now).
    pub fn get(&mut self, vr: u32) -> Result<Value, String> {
        let causality = self.variable(vr)?.causality;
        if causality == Causality::Output {
            match self.phase {
                Phase::Instantiated => {
                    return Err(format!(
                        "{} is an output: it has a value from fmi2EnterInitializationMode on",
                        self.fmu.variables[vr as usize].name
                    ))
                }
                Phase::Initialization => self.ensure_built()?,
                _ => {}
            }
            if self.phase != Phase::Failed {
                self.refresh_outputs()?;
            }
        }
        Ok(self.values[vr as usize])
    }

    /// The scenario of the parameters as set.
    fn scenario(&self) -> Result<Scenario, String> {
        let overrides: Vec<String> = self
            .fmu
            .variables
            .iter()
            .zip(&self.values)
            .filter(|(v, x)| v.role == Role::ScenarioKey && v.start != **x)
            .map(|(v, x)| override_of(&v.name, *x))
            .collect();
        if overrides.is_empty() {
            return Ok(self.fmu.base.clone());
        }
        self.fmu.source.build(&overrides).map_err(|e| e.to_string())
    }

    fn ensure_built(&mut self) -> Result<(), String> {
        if !self.stale && self.sim.is_some() {
            return Ok(());
        }
        let sc = self.scenario()?;
        let sim = match self.fmu.part {
            Part::Plant => {
                let pump = Role::PlantInput(PlantInput::PumpSpeed);
                let (stepper, reading) = match self.start_of(pump) {
                    Some(_) => PlantStepper::with_pump_speed(&sc, self.real_of(pump) * TAU / 60.0),
                    None => PlantStepper::new(&sc),
                }
                .map_err(run_error)?;
                Sim::Plant(Box::new((stepper, reading)))
            }
            Part::Controller => Sim::Controller(Box::new(ControllerSim {
                controller: ScenarioController::new(&sc).map_err(run_error)?,
                segments: sc.reference.core_segments().into(),
                scenario: Arc::new(sc),
                pending: None,
                samples: 0,
            })),
            Part::ClosedLoop => Sim::ClosedLoop(Box::new(
                ClosedLoop::with_operator_input(&sc, self.operator_input()).map_err(run_error)?,
            )),
        };
        self.sim = Some(sim);
        self.stale = false;
        Ok(())
    }

    /// The operator's input, with `operator_from_inputs` (`None` without).
    fn operator_input(&self) -> Option<OperatorInput> {
        let mut selected = false;
        let mut op = OperatorInput {
            pedal: 0.0,
            direction: Direction::Neutral,
            inching: 0.0,
        };
        for (v, x) in self.fmu.variables.iter().zip(&self.values) {
            match (v.role, *x) {
                (Role::OperatorFromInputs, Value::Boolean(b)) => selected = b,
                (Role::Operator(OperatorField::Pedal), Value::Real(p)) => op.pedal = p,
                (Role::Operator(OperatorField::Inching), Value::Real(i)) => op.inching = i,
                (Role::Operator(OperatorField::Direction), Value::Integer(d)) => {
                    op.direction = Direction::from_code(d)
                }
                _ => {}
            }
        }
        selected.then_some(op)
    }

    /// The controller's measurements and what it tracks, from the inputs.
    fn controller_inputs(&self) -> (Measurements, Option<SpeedReference>) {
        let mut m = Measurements {
            p_a_pa: 0.0,
            p_b_pa: 0.0,
            encoder_count: 0,
            alpha_p: 0.0,
            alpha_m: 0.0,
            pump_speed_rad_s: 0.0,
        };
        let mut r = [0.0; 4];
        let mut from_inputs = false;
        for (v, x) in self.fmu.variables.iter().zip(&self.values) {
            match (v.role, *x) {
                (Role::Measurement(which), x) if v.causality == Causality::Input => {
                    which.set(&mut m, x)
                }
                (Role::ControllerInput(ControllerInput::Reference(k)), Value::Real(x)) => r[k] = x,
                (Role::ReferenceFromInputs, Value::Boolean(b)) => from_inputs = b,
                _ => {}
            }
        }
        let reference = from_inputs.then_some(SpeedReference {
            omega_rad_s: r[0],
            omega_dot: r[1],
            omega_ddot: r[2],
            omega_dddot: r[3],
        });
        (m, reference)
    }

    /// Writes the outputs of the current instant into `values`.
    fn refresh_outputs(&mut self) -> Result<(), String> {
        let (m, reference) = self.controller_inputs();
        let operator_input = self.operator_input();
        let Some(sim) = self.sim.as_mut() else {
            return Err("the simulation is not built".into());
        };
        let mut out: Vec<(usize, Value)> = Vec::new();
        match sim {
            Sim::Plant(p) => {
                let reading = &p.1;
                for (i, v) in self.fmu.variables.iter().enumerate() {
                    match v.role {
                        Role::Measurement(which) => out.push((i, which.get(&reading.measurements))),
                        Role::PlantOutput(o) => out.push((i, plant_output(reading, o))),
                        _ => {}
                    }
                }
            }
            Sim::Controller(c) => {
                if c.pending.is_none() {
                    let t = c.samples as f64 * c.scenario.controller.sample_time_s;
                    let plan = c
                        .scenario
                        .reference
                        .plan(&c.segments)
                        .map_err(|e| e.to_string())?;
                    let tables = c
                        .scenario
                        .controller
                        .input_tables()
                        .map_err(|e| e.to_string())?;
                    let operator = operator_view(&c.scenario).map_err(run_error)?;
                    let tracked = match (reference, operator_input, operator) {
                        (Some(r), _, _) => Tracked::Given(r),
                        (None, Some(op), _) => Tracked::Operator(op),
                        (None, None, Some(op)) => Tracked::Operator(op.at(t)),
                        (None, None, None) => Tracked::Plan(&plan),
                    };
                    let mut next = c.controller.clone();
                    let step = next.step(t, &m, tracked, tables);
                    c.pending = Some((next, step));
                }
                let Some((_, step)) = &c.pending else {
                    return Err("the controller's sample was not taken".into());
                };
                for (i, v) in self.fmu.variables.iter().enumerate() {
                    if let Role::ControllerOutput(o) = v.role {
                        out.push((i, controller_output(step, o)));
                    }
                }
            }
            Sim::ClosedLoop(lp) => {
                let values = lp.row().values();
                for (i, v) in self.fmu.variables.iter().enumerate() {
                    if let Role::Trace(k) = v.role {
                        out.push((
                            i,
                            match v.start {
                                Value::Integer(_) => Value::Integer(values[k] as i32),
                                _ => Value::Real(values[k]),
                            },
                        ));
                    }
                }
            }
        }
        for (i, x) in out {
            self.values[i] = x;
        }
        Ok(())
    }

    /// `fmi2DoStep` from `t_s` over `h_s`.
    pub fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), String> {
        self.expect(&[Phase::StepMode], "fmi2DoStep")?;
        if !(h_s.is_finite() && h_s > 0.0) {
            return Err(format!(
                "communicationStepSize = {h_s}: must be a positive finite time"
            ));
        }
        let tol = 1e-9 * self.time_s.abs().max(1.0);
        if !t_s.is_finite() || (t_s - self.time_s).abs() > tol {
            return Err(format!(
                "currentCommunicationPoint = {t_s} s: the FMU is at {} s (a step starts where the last ended)",
                self.time_s
            ));
        }
        let load = self.real_of(Role::PlantInput(PlantInput::LoadTorque));
        let operator_input = self.operator_input();
        let pump = Role::PlantInput(PlantInput::PumpSpeed);
        let pump_rpm = self.start_of(pump).map(|_| self.real_of(pump));
        let (u_p, u_m) = (
            self.real_of(Role::PlantInput(PlantInput::UP)),
            self.real_of(Role::PlantInput(PlantInput::UM)),
        );
        if self.fmu.part == Part::Controller {
            // the sample at this instant, from the inputs as set
            self.refresh_outputs()?;
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err("the simulation is not built".into());
        };
        match sim {
            Sim::Plant(p) => {
                let (stepper, reading) = &mut **p;
                let ts = stepper.sample_time_s();
                let n = samples_in(h_s, ts, self.fmu.base.limits.max_samples, false)?;
                let dt = if n == 1 && (h_s - ts).abs() <= 1e-12 * ts {
                    ts
                } else {
                    h_s / n as f64
                };
                stepper.set_load_torque_nm(load);
                if let Some(rpm) = pump_rpm {
                    stepper
                        .set_pump_speed_rad_s(rpm * TAU / 60.0)
                        .map_err(run_error)?;
                }
                for _ in 0..n {
                    *reading = stepper.step(u_p, u_m, dt).map_err(run_error)?;
                }
            }
            Sim::Controller(c) => {
                let ts = c.scenario.controller.sample_time_s;
                if (h_s - ts).abs() > 1e-9 * ts {
                    return Err(format!(
                        "communicationStepSize = {h_s} s: the controller FMU steps at its sample time, controller.sample_time_s = {ts} s"
                    ));
                }
                let Some((next, _)) = c.pending.take() else {
                    return Err("the controller's sample was not taken".into());
                };
                c.controller = next;
                c.samples += 1;
            }
            Sim::ClosedLoop(lp) => {
                let ts = lp.sample_time_s();
                let n = samples_in(h_s, ts, self.fmu.base.limits.max_samples, true)?;
                lp.set_load_torque_nm(load);
                lp.set_operator_input(operator_input);
                for _ in 0..n {
                    lp.step().map_err(run_error)?;
                }
            }
        }
        self.time_s = t_s + h_s;
        if self.fmu.part != Part::Controller {
            self.refresh_outputs()?;
        }
        Ok(())
    }
}

/// How many samples of `ts` a step `h` takes: `whole` asks that h be a
/// whole number of them (within 1e-9 of a sample), else h is split into
/// the fewest equal parts of at most `ts`. At most `max` (the scenario's
/// `limits.max_samples`).
fn samples_in(h: f64, ts: f64, max: u64, whole: bool) -> Result<u64, String> {
    let x = h / ts;
    let n = if whole {
        x.round()
    } else {
        (x * (1.0 - 1e-12)).ceil()
    };
    if whole && (n < 1.0 || (x - n).abs() > 1e-9 * n.max(1.0)) {
        return Err(format!(
            "communicationStepSize = {h} s: the closed loop steps a whole number of samples of controller.sample_time_s = {ts} s"
        ));
    }
    let n = n.max(1.0);
    if n > max as f64 {
        return Err(format!(
            "communicationStepSize = {h} s is {n} samples of {ts} s: more than limits.max_samples = {max}"
        ));
    }
    Ok(n as u64)
}

fn plant_output(r: &Reading, o: PlantOutput) -> Value {
    let y = &r.outputs;
    Value::Real(match o {
        PlantOutput::Omega => y.omega_m_rad_s,
        PlantOutput::Dp => y.dp_pa() * 1e-5,
        PlantOutput::PaBar => y.p_a_pa * 1e-5,
        PlantOutput::PbBar => y.p_b_pa * 1e-5,
        PlantOutput::OmegaP => y.pump_speed_rad_s,
        PlantOutput::Theta => y.theta_m_rad,
        PlantOutput::AlphaPTrue => r.alpha_p,
        PlantOutput::AlphaMTrue => r.alpha_m,
    })
}

fn controller_output(s: &ControllerStep, o: ControllerOutput) -> Value {
    let (out, st) = (&s.output, &s.output.status);
    use ControllerOutput as O;
    Value::Real(match o {
        O::UP => s.u_p,
        O::UM => s.u_m,
        O::DpRef => out.dp_ref.dp_pa * 1e-5,
        O::OmegaRef => s.reference.omega_rad_s,
        O::OmegaPlan => s.planned.omega_rad_s,
        O::Delay => s.delay_s,
        O::OmegaHat => out.omega_hat_rad_s,
        O::DpMeas => out.dp_pa * 1e-5,
        O::SP => out.s_p * 1e-5,
        O::SM => out.s_m,
        O::QU => out.disturbance.q_u_m3_s,
        O::TauU => out.disturbance.tau_u_nm,
        O::Fault => return Value::Integer(i32::from(st.fault)),
        O::PumpSaturated => return Value::Boolean(st.pump_saturated),
        O::MotorSaturated => return Value::Boolean(st.motor_saturated),
        O::DpRefLimited => return Value::Boolean(st.dp_ref_limited),
        O::SpeedValid => return Value::Boolean(st.speed_valid),
        O::Rejected => return Value::Integer(i32::from(st.rejected)),
    })
}
