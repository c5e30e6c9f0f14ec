//! The variables of each FMU: what `modelDescription.xml` declares and what
//! the shared library serves, from one list ([`variables`]) computed from the
//! part and the scenario, so that the two always agree on names and value
//! references.
//!
//! Names connect by themselves: the plant's sensor outputs and the
//! controller's measurement inputs are the C interface's `hst_measurements`
//! (`p_a_pa`, `p_b_pa`, `encoder_count`, `alpha_p`, `alpha_m`,
//! `pump_speed_rad_s`), the commands are `u_p`, `u_m` on both sides, the true
//! values are named as the `trace.csv` columns, and every parameter by its
//! scenario key (`plant.vehicle_mass_kg`, `controller.smc.lambda_p_per_s`).

use hst_core::controller::Measurements;
use hst_scenario::{EngineModel, Scenario};
use hst_sim::trace::TRACE_COLUMNS;

/// Which part of the drive an FMU is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The truth plant with its sensors: commands in, readings out.
    Plant,
    /// The deployable controller: readings (and a reference) in, commands out.
    Controller,
    /// The whole `hst run`: the loop closed inside.
    ClosedLoop,
}

impl Part {
    /// Every part, in the order the command line lists them.
    pub const ALL: [Part; 3] = [Part::Plant, Part::Controller, Part::ClosedLoop];

    /// The name on the command line and in `resources/fmu.toml`.
    pub fn name(self) -> &'static str {
        match self {
            Part::Plant => "plant",
            Part::Controller => "controller",
            Part::ClosedLoop => "closed-loop",
        }
    }

    /// The part of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Part> {
        Part::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The FMI `modelIdentifier`: the shared library's file name in the
    /// FMU (`binaries/linux64/<id>.so`).
    pub fn model_identifier(self) -> &'static str {
        match self {
            Part::Plant => "hst_plant",
            Part::Controller => "hst_controller",
            Part::ClosedLoop => "hst_closed_loop",
        }
    }

    /// The scenario sections whose values are the FMU's parameters: the
    /// plant's, the controller's, or both for the closed loop.
    fn sections(self) -> impl Iterator<Item = &'static str> {
        const PLANT: [&str; 6] = [
            "plant",
            "truth",
            "engine",
            "sensors",
            "initial",
            "integrator",
        ];
        const CONTROLLER: [&str; 2] = ["controller", "reference"];
        let (plant, controller) = match self {
            Part::Plant => (true, false),
            Part::Controller => (false, true),
            Part::ClosedLoop => (true, true),
        };
        let plant = PLANT.into_iter().filter(move |_| plant);
        plant.chain(CONTROLLER.into_iter().filter(move |_| controller))
    }
}

/// The six measurements of the C interface's `hst_measurements`, in its
/// order: the plant's readings and the controller's inputs, by the same
/// names (what makes the two connect by themselves).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measurement {
    /// `p_a_pa`.
    PA,
    /// `p_b_pa`.
    PB,
    /// `encoder_count` (the one integer).
    Encoder,
    /// `alpha_p`.
    AlphaP,
    /// `alpha_m`.
    AlphaM,
    /// `pump_speed_rad_s`.
    PumpSpeed,
}

impl Measurement {
    /// All six, in the order of `hst_measurements`.
    pub const ALL: [Measurement; 6] = [
        Measurement::PA,
        Measurement::PB,
        Measurement::Encoder,
        Measurement::AlphaP,
        Measurement::AlphaM,
        Measurement::PumpSpeed,
    ];

    /// The variable's name and description.
    pub fn name_and_description(self) -> (&'static str, &'static str) {
        match self {
            Measurement::PA => ("p_a_pa", "line A pressure as measured (gauge), Pa"),
            Measurement::PB => ("p_b_pa", "line B pressure as measured (gauge), Pa"),
            Measurement::Encoder => (
                "encoder_count",
                "motor encoder count (wraps through the i32 register)",
            ),
            Measurement::AlphaP => ("alpha_p", "pump tilt angle α̃_P as measured (normalised)"),
            Measurement::AlphaM => ("alpha_m", "motor tilt angle α̃_M as measured (normalised)"),
            Measurement::PumpSpeed => ("pump_speed_rad_s", "pump speed as measured, rad/s"),
        }
    }

    /// Its value in `m`.
    pub fn get(self, m: &Measurements) -> Value {
        Value::Real(match self {
            Measurement::PA => m.p_a_pa,
            Measurement::PB => m.p_b_pa,
            Measurement::Encoder => return Value::Integer(m.encoder_count),
            Measurement::AlphaP => m.alpha_p,
            Measurement::AlphaM => m.alpha_m,
            Measurement::PumpSpeed => m.pump_speed_rad_s,
        })
    }

    /// Puts `v` into `m` (a value of the other type is left out).
    pub fn set(self, m: &mut Measurements, v: Value) {
        match (self, v) {
            (Measurement::Encoder, Value::Integer(n)) => m.encoder_count = n,
            (Measurement::PA, Value::Real(x)) => m.p_a_pa = x,
            (Measurement::PB, Value::Real(x)) => m.p_b_pa = x,
            (Measurement::AlphaP, Value::Real(x)) => m.alpha_p = x,
            (Measurement::AlphaM, Value::Real(x)) => m.alpha_m = x,
            (Measurement::PumpSpeed, Value::Real(x)) => m.pump_speed_rad_s = x,
            _ => {}
        }
    }
}

/// An FMI base type with its value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// `fmi2Real`.
    Real(f64),
    /// `fmi2Integer`.
    Integer(i32),
    /// `fmi2Boolean`.
    Boolean(bool),
}

/// FMI causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the master before and between steps.
    Input,
    /// Computed by the FMU.
    Output,
    /// Fixed before the run (set in initialisation mode at the latest).
    Parameter,
}

/// What a variable carries at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A measurement: the plant's output, the controller's input.
    Measurement(Measurement),
    /// A plant input ([`PlantInput`]).
    PlantInput(PlantInput),
    /// A controller input ([`ControllerInput`]).
    ControllerInput(ControllerInput),
    /// A plant output ([`PlantOutput`]).
    PlantOutput(PlantOutput),
    /// A controller output ([`ControllerOutput`]).
    ControllerOutput(ControllerOutput),
    /// A column of `trace.csv` (its index in [`TRACE_COLUMNS`]).
    Trace(usize),
    /// A scenario key, the parameter's name.
    ScenarioKey,
    /// `reference_from_inputs`: track the `omega_md_*` inputs instead of
    /// the scenario's plan.
    ReferenceFromInputs,
    /// The operator's pedals and lever (with `operator_from_inputs`).
    Operator(OperatorField),
    /// `operator_from_inputs`: the driving functions take the
    /// `operator_pedal`, `operator_direction` and `operator_inching` inputs
    /// (the closed loop's outputs `pedal`, `direction`, `inching` are what
    /// it took) instead of the scenario's plan or
    /// `[operator]` tables.
    OperatorFromInputs,
}

/// The operator's inputs (controller and closed-loop FMUs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OperatorField {
    /// Drive pedal, 0…1 (Real).
    Pedal,
    /// Direction lever: 1 forward, −1 reverse, any other value neutral
    /// (Integer; `hst_core::driving::Direction::from_code`).
    Direction,
    /// Inching pedal, 0…1 (Real).
    Inching,
}

/// The three operator inputs of the controller's and the closed loop's
/// variables.
fn add_operator_inputs(add: &mut impl FnMut(&str, Causality, Value, &str, Role)) {
    use OperatorField::{Direction, Inching, Pedal};
    let real = Value::Real(0.0);
    for (name, start, what, field) in [
        ("operator_pedal", real, "drive pedal, 0…1", Pedal),
        (
            "operator_direction",
            Value::Integer(1),
            "direction lever: 1 forward, -1 reverse, other values neutral",
            Direction,
        ),
        ("operator_inching", real, "inching pedal, 0…1", Inching),
    ] {
        let what = format!("{what} (with operator_from_inputs)");
        add(name, Causality::Input, start, &what, Role::Operator(field));
    }
}

/// The parameter that selects the operator inputs.
fn add_operator_parameter(add: &mut impl FnMut(&str, Causality, Value, &str, Role)) {
    add(
        "operator_from_inputs",
        Causality::Parameter,
        Value::Boolean(false),
        "the driving functions take the operator_pedal, operator_direction and operator_inching inputs instead of the scenario's plan or [operator] tables",
        Role::OperatorFromInputs,
    );
}

/// The plant's inputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantInput {
    /// u_P.
    UP,
    /// u_M.
    UM,
    /// A load torque at the motor shaft beyond the scenario's, N·m.
    LoadTorque,
    /// The pump's speed, rpm (with a constant-speed engine only).
    PumpSpeed,
}

/// The controller's inputs besides the measurements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerInput {
    /// ω_Md and its derivatives (with `reference_from_inputs`), index 0–3.
    Reference(usize),
}

/// The plant's outputs besides the measurements: its true values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantOutput {
    /// ω_M, rad/s.
    Omega,
    /// Δp, bar.
    Dp,
    /// p_A, bar.
    PaBar,
    /// p_B, bar.
    PbBar,
    /// ω_P, rad/s.
    OmegaP,
    /// θ_M, rad.
    Theta,
    /// α̃_P (true).
    AlphaPTrue,
    /// α̃_M (true).
    AlphaMTrue,
}

/// The controller's outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerOutput {
    /// u_P.
    UP,
    /// u_M.
    UM,
    /// Δp_d, bar.
    DpRef,
    /// ω_Md tracked, rad/s.
    OmegaRef,
    /// The plan at t, rad/s.
    OmegaPlan,
    /// The governor's delay, s.
    Delay,
    /// ω̂_M, rad/s.
    OmegaHat,
    /// Δp used by the law, bar.
    DpMeas,
    /// s_P, bar/s.
    SP,
    /// s_M, rad/s².
    SM,
    /// q̂_U, m³/s.
    QU,
    /// τ̂_U, N·m.
    TauU,
    /// The latched fault mask.
    Fault,
    /// Status flags.
    PumpSaturated,
    /// See `PumpSaturated`.
    MotorSaturated,
    /// See `PumpSaturated`.
    DpRefLimited,
    /// See `PumpSaturated`.
    SpeedValid,
    /// See `PumpSaturated`.
    Rejected,
}

/// One variable of an FMU.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its name (a scenario key for a parameter).
    pub name: String,
    /// Its FMI value reference: its index in the list.
    pub value_reference: u32,
    /// Input, output or parameter.
    pub causality: Causality,
    /// The start value (inputs and parameters), or the type of an output
    /// (its value unused).
    pub start: Value,
    /// The unit's name ([`unit_of`]), if it has one.
    pub unit: Option<&'static str>,
    /// What it is.
    pub description: String,
    /// What it carries.
    pub role: Role,
}

/// A unit with its SI base-unit exponents (kg, m, s, rad) and factor, as
/// `<UnitDefinitions>` declares it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// The unit's name, as in the variables' `unit` attribute.
    pub name: &'static str,
    /// Exponents of kg, m, s, rad.
    pub exponents: [i8; 4],
    /// value_SI = factor × value.
    pub factor: f64,
}

const PI: f64 = core::f64::consts::PI;

/// The units that name suffixes give, the longest matching suffix winning
/// (`None`: a suffix that names no unit of this list, such as
/// `_per_sqrt_s`).
const SUFFIXES: [(&str, Option<Unit>); 38] = [
    ("_m3_per_s_pa", Some(unit("m3/(s.Pa)", [-1, 4, 1, 0], 1.0))),
    (
        "_l_min_per_bar",
        Some(unit("l/(min.bar)", [-1, 4, 1, 0], 1e-3 / 60.0 / 1e5)),
    ),
    ("_per_sqrt_s", None),
    ("_per_bar", Some(unit("1/bar", [-1, 1, 2, 0], 1e-5))),
    ("_l_min", Some(unit("l/min", [0, 3, -1, 0], 1e-3 / 60.0))),
    ("_m3_s", Some(unit("m3/s", [0, 3, -1, 0], 1.0))),
    ("_kg_m2", Some(unit("kg.m2", [1, 2, 0, 0], 1.0))),
    (
        "_nm_s_per_rad",
        Some(unit("N.m.s/rad", [1, 2, -1, -1], 1.0)),
    ),
    ("_nm", Some(unit("N.m", [1, 2, -2, 0], 1.0))),
    ("_rad_s4", Some(unit("rad/s4", [0, 0, -4, 1], 1.0))),
    ("_rad_s3", Some(unit("rad/s3", [0, 0, -3, 1], 1.0))),
    ("_rad_s2", Some(unit("rad/s2", [0, 0, -2, 1], 1.0))),
    ("_rad_per_s4", Some(unit("rad/s4", [0, 0, -4, 1], 1.0))),
    ("_rad_per_s3", Some(unit("rad/s3", [0, 0, -3, 1], 1.0))),
    ("_rad_per_s2", Some(unit("rad/s2", [0, 0, -2, 1], 1.0))),
    ("_rad_s", Some(unit("rad/s", [0, 0, -1, 1], 1.0))),
    ("_rad", Some(unit("rad", [0, 0, 0, 1], 1.0))),
    ("_bar_per_s3", Some(unit("bar/s3", [1, -1, -5, 0], 1e5))),
    ("_bar_per_s2", Some(unit("bar/s2", [1, -1, -4, 0], 1e5))),
    ("_bar_per_s", Some(unit("bar/s", [1, -1, -3, 0], 1e5))),
    ("_bar_s2", Some(unit("bar/s2", [1, -1, -4, 0], 1e5))),
    ("_bar_s", Some(unit("bar/s", [1, -1, -3, 0], 1e5))),
    ("_bar", Some(unit("bar", [1, -1, -2, 0], 1e5))),
    ("_pa", Some(unit("Pa", [1, -1, -2, 0], 1.0))),
    ("_rpm", Some(unit("rpm", [0, 0, -1, 1], 2.0 * PI / 60.0))),
    ("_per_s", Some(unit("1/s", [0, 0, -1, 0], 1.0))),
    ("_cc", Some(unit("cm3", [0, 3, 0, 0], 1e-6))),
    ("_deg", Some(unit("deg", [0, 0, 0, 1], PI / 180.0))),
    ("_kg", Some(unit("kg", [1, 0, 0, 0], 1.0))),
    ("_m", Some(unit("m", [0, 1, 0, 0], 1.0))),
    ("_l", Some(unit("l", [0, 3, 0, 0], 1e-3))),
    ("_s", Some(unit("s", [0, 0, 1, 0], 1.0))),
    ("_m3", Some(unit("m3", [0, 3, 0, 0], 1.0))),
    ("_pa_s", Some(unit("Pa/s", [1, -1, -3, 0], 1.0))),
    ("_m_s", Some(unit("m/s", [0, 1, -1, 0], 1.0))),
    ("_m_s2", Some(unit("m/s2", [0, 1, -2, 0], 1.0))),
    ("_km_h", Some(unit("km/h", [0, 1, -1, 0], 1.0 / 3.6))),
    ("_kw", Some(unit("kW", [1, 2, -3, 0], 1e3))),
];

const fn unit(name: &'static str, exponents: [i8; 4], factor: f64) -> Unit {
    Unit {
        name,
        exponents,
        factor,
    }
}

/// The unit a variable's name gives by its suffix (`dp_bar` → bar): the
/// longest matching suffix. None for a factor of `[truth.scale]` (the
/// factor of a value, not the value).
pub fn unit_of(name: &str) -> Option<&'static Unit> {
    if name.starts_with("truth.scale.") {
        return None;
    }
    SUFFIXES
        .iter()
        .filter(|(suffix, _)| name.ends_with(suffix))
        .max_by_key(|(suffix, _)| suffix.len())
        .and_then(|(_, u)| u.as_ref())
}

/// What a section's values are, for a parameter's description.
fn section_description(key: &str) -> String {
    let (head, rest) = key.split_once('.').unwrap_or((key, ""));
    let what = match head {
        "plant" => "nominal parameter (the controller's model; the truth before [truth] scales it)",
        "truth" => match rest.split_once('.') {
            Some(("scale", k)) => {
                return format!("factor of the simulated truth on plant.{k}");
            }
            _ => "how the simulated truth deviates from the nominal model",
        },
        "engine" => "the engine driving the pump",
        "sensors" => "the sensors between plant and controller",
        "initial" => "initial state of the plant",
        "integrator" => "how the plant is integrated between samples",
        "controller" => "the controller",
        "reference" => "the reference (the plan the controller tracks)",
        _ => "scenario value",
    };
    format!("scenario key {key}: {what}")
}

/// The numeric and boolean values of a scenario's sections, in the order of
/// its TOML, with their dotted keys: the parameters. Arrays and strings
/// are not parameters (set them in the scenario the FMU is made from), nor
/// integers beyond the range of `fmi2Integer`, nor values that are not
/// finite.
fn scenario_values(scenario: &Scenario, part: Part) -> Vec<(String, Value)> {
    fn walk(prefix: &str, table: &toml::Table, out: &mut Vec<(String, Value)>) {
        for (k, v) in table {
            let key = format!("{prefix}.{k}");
            match v {
                toml::Value::Float(x) if x.is_finite() => out.push((key, Value::Real(*x))),
                toml::Value::Integer(i) => {
                    if let Ok(i) = i32::try_from(*i) {
                        out.push((key, Value::Integer(i)));
                    }
                }
                toml::Value::Boolean(b) => out.push((key, Value::Boolean(*b))),
                toml::Value::Table(t) => walk(&key, t, out),
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    // A scenario always serialises (`Scenario::to_toml`); should it not,
    // it has no parameters.
    let Ok(toml::Value::Table(root)) = toml::Value::try_from(scenario) else {
        return out;
    };
    for section in part.sections() {
        if let Some(toml::Value::Table(t)) = root.get(section) {
            walk(section, t, &mut out);
        }
    }
    out
}

/// The FMU's variables for `part` made from `scenario`, value reference =
/// index: inputs, outputs, then parameters.
pub fn variables(part: Part, scenario: &Scenario) -> Vec<Variable> {
    let mut list = Vec::new();
    let mut add =
        |name: &str, causality: Causality, start: Value, description: &str, role: Role| {
            let value_reference = list.len() as u32;
            list.push(Variable {
                name: name.to_string(),
                value_reference,
                causality,
                start,
                unit: unit_of(name).map(|u| u.name),
                description: description.to_string(),
                role,
            })
        };
    use Causality::{Input, Output, Parameter};
    let init = &scenario.initial;
    let truth = scenario.truth_params();
    match part {
        Part::Plant => {
            use PlantInput as I;
            use PlantOutput as O;
            for (name, start, what, input) in [
                (
                    "u_p",
                    init.alpha_p,
                    "pump valve command u_P (−1…1), held over the step",
                    I::UP,
                ),
                (
                    "u_m",
                    init.alpha_m,
                    "motor valve command u_M, held over the step",
                    I::UM,
                ),
            ] {
                add(
                    name,
                    Input,
                    Value::Real(start),
                    what,
                    Role::PlantInput(input),
                );
            }
            add("load_torque_nm", Input, Value::Real(0.0), "load torque at the motor shaft beyond the scenario's (grade, rolling, events), N·m", Role::PlantInput(I::LoadTorque));
            if scenario.engine.model == EngineModel::Constant {
                add(
                    "pump_speed_rpm",
                    Input,
                    Value::Real(truth.pump_speed_rpm),
                    "pump (engine) speed, rpm, held over the step",
                    Role::PlantInput(I::PumpSpeed),
                );
            }
            for m in Measurement::ALL {
                let (name, what) = m.name_and_description();
                let start = match m {
                    Measurement::Encoder => Value::Integer(0),
                    _ => Value::Real(0.0),
                };
                add(name, Output, start, what, Role::Measurement(m));
            }
            for (name, what, output) in [
                ("omega_rad_s", "true motor speed ω_M, rad/s", O::Omega),
                (
                    "dp_bar",
                    "true pressure difference Δp = p_A − p_B, bar",
                    O::Dp,
                ),
                ("p_a_bar", "true line A pressure (gauge), bar", O::PaBar),
                ("p_b_bar", "true line B pressure (gauge), bar", O::PbBar),
                ("omega_p_rad_s", "true pump speed ω_P, rad/s", O::OmegaP),
                ("theta_m_rad", "true motor shaft angle θ_M, rad", O::Theta),
                (
                    "alpha_p_true",
                    "true pump tilt angle α̃_P (the trace's alpha_p)",
                    O::AlphaPTrue,
                ),
                (
                    "alpha_m_true",
                    "true motor tilt angle α̃_M (the trace's alpha_m)",
                    O::AlphaMTrue,
                ),
            ] {
                add(
                    name,
                    Output,
                    Value::Real(0.0),
                    what,
                    Role::PlantOutput(output),
                );
            }
        }
        Part::Controller => {
            use ControllerInput as I;
            use ControllerOutput as O;
            let (pa0, pb0) = hst_core::model::line_pressures(
                if init.dp_from_reference {
                    0.0
                } else {
                    init.dp_bar * 1e5
                },
                truth.charge_pressure_bar * 1e5,
            );
            for m in Measurement::ALL {
                let (name, what) = m.name_and_description();
                let start = match m {
                    Measurement::PA => Value::Real(pa0),
                    Measurement::PB => Value::Real(pb0),
                    Measurement::Encoder => Value::Integer(0),
                    Measurement::AlphaP => Value::Real(init.alpha_p),
                    Measurement::AlphaM => Value::Real(init.alpha_m),
                    Measurement::PumpSpeed => Value::Real(truth.pump_speed_rad_s()),
                };
                add(name, Input, start, what, Role::Measurement(m));
            }
            for (i, (name, what)) in [
                ("omega_md_rad_s", "desired motor speed ω_Md, rad/s"),
                ("omega_md_dot_rad_s2", "its first derivative, rad/s²"),
                ("omega_md_ddot_rad_s3", "its second derivative, rad/s³"),
                ("omega_md_dddot_rad_s4", "its third derivative, rad/s⁴"),
            ]
            .into_iter()
            .enumerate()
            {
                add(
                    name,
                    Input,
                    Value::Real(0.0),
                    &format!("{what} (with reference_from_inputs)"),
                    Role::ControllerInput(I::Reference(i)),
                );
            }
            add_operator_inputs(&mut add);
            let (real, flag, count) = (Value::Real(0.0), Value::Boolean(false), Value::Integer(0));
            for (name, start, what, output) in [
                (
                    "u_p",
                    real,
                    "pump valve command u_P, to hold until the next sample",
                    O::UP,
                ),
                (
                    "u_m",
                    real,
                    "motor valve command u_M, to hold until the next sample",
                    O::UM,
                ),
                (
                    "dp_ref_bar",
                    real,
                    "desired pressure difference Δp_d (eq. 43), bar",
                    O::DpRef,
                ),
                (
                    "omega_ref_rad_s",
                    real,
                    "the reference tracked ω_Md (re-timed where infeasible), rad/s",
                    O::OmegaRef,
                ),
                (
                    "omega_plan_rad_s",
                    real,
                    "the plan at t, rad/s",
                    O::OmegaPlan,
                ),
                (
                    "reference_delay_s",
                    real,
                    "how much later than planned the reference follows the plan, s",
                    O::Delay,
                ),
                (
                    "omega_meas_rad_s",
                    real,
                    "motor speed as the controller estimates it, rad/s",
                    O::OmegaHat,
                ),
                ("dp_meas_bar", real, "Δp used by the law, bar", O::DpMeas),
                ("s_p", real, "sliding variable s_P (eq. 21), bar/s", O::SP),
                ("s_m", real, "sliding variable s_M (eq. 22), rad/s²", O::SM),
                (
                    "q_u_hat_m3_s",
                    real,
                    "estimated lumped leakage flow q̂_U, m³/s",
                    O::QU,
                ),
                (
                    "tau_u_hat_nm",
                    real,
                    "estimated lumped disturbance torque τ̂_U, N·m",
                    O::TauU,
                ),
                ("fault", count, "latched fault mask (0: healthy)", O::Fault),
                (
                    "pump_saturated",
                    flag,
                    "the pump command is at its limit",
                    O::PumpSaturated,
                ),
                (
                    "motor_saturated",
                    flag,
                    "the motor command is at its limit",
                    O::MotorSaturated,
                ),
                (
                    "dp_ref_limited",
                    flag,
                    "Δp_d is limited to its maximum",
                    O::DpRefLimited,
                ),
                (
                    "speed_valid",
                    flag,
                    "the speed estimate is valid",
                    O::SpeedValid,
                ),
            ] {
                add(name, Output, start, what, Role::ControllerOutput(output));
            }
            add("rejected", Output, count, "sensors whose measurement was rejected at this sample (bits of hst_core::supervisor::sensor)", Role::ControllerOutput(O::Rejected));
            add(
                "reference_from_inputs",
                Parameter,
                Value::Boolean(false),
                "track the omega_md_* inputs instead of the scenario's plan",
                Role::ReferenceFromInputs,
            );
            add_operator_parameter(&mut add);
        }
        Part::ClosedLoop => {
            add(
                "load_torque_nm",
                Input,
                Value::Real(0.0),
                "load torque at the motor shaft beyond the scenario's, N·m",
                Role::PlantInput(PlantInput::LoadTorque),
            );
            add_operator_inputs(&mut add);
            for (i, name) in TRACE_COLUMNS.iter().enumerate().skip(1) {
                let start = if *name == "fault" {
                    Value::Integer(0)
                } else {
                    Value::Real(0.0)
                };
                add(
                    name,
                    Output,
                    start,
                    &format!("trace.csv column {name}"),
                    Role::Trace(i),
                );
            }
            add_operator_parameter(&mut add);
        }
    }
    for (key, start) in scenario_values(scenario, part) {
        add(
            &key,
            Parameter,
            start,
            &section_description(&key),
            Role::ScenarioKey,
        );
    }
    list
}
