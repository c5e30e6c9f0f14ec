//! `[operator]`: the operator's pedals and direction lever over time, and
//! the settings of the driving functions ([`hst_core::driving`]) that turn
//! them into the speed reference online. With `[operator]` the reference
//! comes from it instead of `[reference]`'s segments.

use crate::error::Check;
use crate::tables::{read_tables, table_value, InputTable, Loaded, NotLoaded};
use crate::vehicle::VehicleParams;
use crate::ScenarioError;
use hst_core::driving::{Direction, DrivingConfig, DrivingField, OperatorInput};
use hst_io::timeseries::{RowLimit, SeriesError, SeriesReader};
use serde::{Deserialize, Serialize};

/// The operator and the driving functions (SI at the core; vehicle units
/// here: km/h, m/s², bar, rpm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Operator {
    /// Drive pedal over time, `[[t_s, 0…1], …]`, linear between points,
    /// held beyond the ends (none: 0).
    pub pedal: Vec<[f64; 2]>,
    /// Direction lever over time, `[[t_s, -1 | 0 | 1], …]`: each value held
    /// from its time to the next (before the first: the first; none: 1).
    pub direction: Vec<[f64; 2]>,
    /// Inching pedal over time, `[[t_s, 0…1], …]`, linear (none: 0).
    pub inching: Vec<[f64; 2]>,
    /// The three from a CSV instead (`t_s`, `pedal`, and optionally
    /// `direction`, `inching`; others ignored), each row a point of each,
    /// used as the inline tables are. Relative to the folder of the file
    /// that names it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub csv: Option<String>,
    /// The speed limit, km/h: the vehicle is never asked for more.
    pub max_speed_km_h: f64,
    /// Vehicle speed at full pedal, km/h (the pedal map's top).
    pub full_pedal_km_h: f64,
    /// Pedal travel without demand, 0 ≤ b < 1.
    pub pedal_dead_band: f64,
    /// Progression of the pedal map, 1…5 (1 linear; 1.5: finer at low speed).
    pub pedal_exponent: f64,
    /// Comfort acceleration of the vehicle, m/s².
    pub accel_m_s2: f64,
    /// Deceleration when the pedal is released or the direction changed, m/s².
    pub decel_m_s2: f64,
    /// Time constant of each of the four lags smoothing the ramp, s: the
    /// jerk is at most 0.448 a/T for a rate a.
    pub smoothing_s: f64,
    /// The Δp cap at full inching, bar.
    pub inching_dp_bar: f64,
    /// Anti-stall on: the pump takes at most the engine's full-load torque
    /// at its measured speed (`[engine] full_load_torque`), none at
    /// `stall_speed_rpm`.
    pub anti_stall: bool,
    /// Engine speed at which the pump may take no torque, rpm.
    pub stall_speed_rpm: f64,
    /// Engine speed from which the pump may take the full-load torque, rpm.
    pub anti_stall_onset_rpm: f64,
    /// The tables of `csv` as read when the scenario was built.
    #[serde(skip)]
    pub(super) loaded: Option<Loaded<OperatorTables>>,
}

/// The operator's tables read from `[operator] csv`.
#[derive(Clone, PartialEq)]
pub struct OperatorTables {
    /// Drive pedal, `[t_s, value]`.
    pub pedal: Vec<[f64; 2]>,
    /// Direction lever (empty: the column is not in the file).
    pub direction: Vec<[f64; 2]>,
    /// Inching pedal (empty: not in the file).
    pub inching: Vec<[f64; 2]>,
}

impl std::fmt::Debug for OperatorTables {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OperatorTables")
            .field("points", &self.pedal.len())
            .finish()
    }
}

/// The columns of an operator file besides `t_s`.
const OPERATOR_COLUMNS: [&str; 3] = ["pedal", "direction", "inching"];

impl OperatorTables {
    /// Reads `path`: `t_s` and `pedal` required, at least one row, at
    /// most `limit.max`.
    pub fn read(path: &std::path::Path, limit: RowLimit) -> Result<Self, SeriesError> {
        let mut reader = SeriesReader::open(path, &OPERATOR_COLUMNS)?;
        if !reader.has("pedal") {
            return Err(reader.error(
                Some(1),
                Some("pedal"),
                "missing: an operator file's header names `t_s` and `pedal` (and `direction`, `inching` if used)".into(),
            ));
        }
        let no_rows = "no rows: an operator file needs at least one";
        let [pedal, direction, inching] =
            read_tables(&mut reader, OPERATOR_COLUMNS, limit, no_rows)?;
        Ok(Self {
            pedal,
            direction,
            inching,
        })
    }
}

/// The operator's three tables, inline or read ([`Operator::view`]).
#[derive(Clone, Copy, Debug)]
pub struct OperatorView<'a> {
    pedal: &'a InputTable,
    direction: &'a InputTable,
    inching: &'a InputTable,
}

impl OperatorView<'_> {
    /// What the operator gives at `t_s`.
    pub fn at(&self, t_s: f64) -> OperatorInput {
        OperatorInput {
            pedal: table_value(self.pedal, t_s),
            direction: Direction::from_value(held(self.direction, t_s).unwrap_or(1.0)),
            inching: table_value(self.inching, t_s),
        }
    }
}

impl Default for Operator {
    fn default() -> Self {
        Self {
            pedal: Vec::new(),
            direction: Vec::new(),
            inching: Vec::new(),
            max_speed_km_h: 14.0,
            full_pedal_km_h: 14.0,
            pedal_dead_band: 0.05,
            pedal_exponent: 1.5,
            accel_m_s2: 1.0,
            decel_m_s2: 1.5,
            smoothing_s: 0.1,
            inching_dp_bar: 50.0,
            anti_stall: true,
            stall_speed_rpm: 1100.0,
            anti_stall_onset_rpm: 1500.0,
            csv: None,
            loaded: None,
        }
    }
}

/// The value held from the last point at or before `t` (the first before it).
fn held(table: &[[f64; 2]], t: f64) -> Option<f64> {
    let first = table.first()?;
    let i = table.partition_point(|p| p[0] <= t);
    Some(if i == 0 { first[1] } else { table[i - 1][1] })
}

impl Operator {
    /// The tables: those of `csv` as [`crate::Scenario::load_files`] read
    /// them, else the inline ones; [`NotLoaded`] if `csv` changed since.
    pub fn view(&self) -> Result<OperatorView<'_>, NotLoaded> {
        let Some(csv) = &self.csv else {
            return Ok(OperatorView {
                pedal: &self.pedal,
                direction: &self.direction,
                inching: &self.inching,
            });
        };
        match &self.loaded {
            Some(l) if l.path == *csv => Ok(OperatorView {
                pedal: &l.data.pedal,
                direction: &l.data.direction,
                inching: &l.data.inching,
            }),
            _ => Err(NotLoaded {
                key: "operator.csv",
                path: csv.clone(),
            }),
        }
    }

    /// The read tables' values within their ranges (after
    /// [`crate::Scenario::load_files`]).
    pub(super) fn validate_loaded(&self, at: &Check) -> Result<(), ScenarioError> {
        if let Some(l) = &self.loaded {
            let t = &l.data;
            validate_tables(at, "operator.csv", [&t.pedal, &t.direction, &t.inching])?;
        }
        Ok(())
    }

    /// The core's settings for a vehicle `plant` (its wheel and ratios turn
    /// vehicle speeds into motor speeds) and the engine's full-load curve
    /// (`full_load`, rpm and N·m; ignored without `anti_stall`).
    pub fn to_driving_config(
        &self,
        plant: &VehicleParams,
        full_load: &[[f64; 2]],
    ) -> DrivingConfig {
        // motor rad/s per vehicle m/s
        let k = plant.gearbox_ratio * plant.axle_ratio / plant.wheel_radius_m;
        let kmh = 1.0 / 3.6;
        let rpm = std::f64::consts::TAU / 60.0;
        let mut curve = [(0.0, 0.0); hst_core::engine::MAX_CURVE_POINTS];
        let mut curve_len = 0;
        if self.anti_stall {
            for (slot, p) in curve.iter_mut().zip(full_load) {
                *slot = (p[0] * rpm, p[1]);
                curve_len += 1;
            }
        }
        DrivingConfig {
            full_pedal_rad_s: self.full_pedal_km_h * kmh * k,
            pedal_dead_band: self.pedal_dead_band,
            pedal_exponent: self.pedal_exponent,
            speed_limit_rad_s: self.max_speed_km_h * kmh * k,
            accel_rad_s2: self.accel_m_s2 * k,
            decel_rad_s2: self.decel_m_s2 * k,
            smoothing_s: self.smoothing_s,
            inching_dp_pa: self.inching_dp_bar * 1e5,
            stall_speed_rad_s: self.stall_speed_rpm * rpm,
            anti_stall_onset_rad_s: self.anti_stall_onset_rpm * rpm,
            full_load: curve,
            curve_len,
        }
    }

    /// Tables ordered in time, finite, within their ranges; the settings
    /// within theirs: the core's rules ([`DrivingConfig::check`]) on the
    /// settings as converted for `plant` and the engine's `full_load` curve
    /// ([`Operator::to_driving_config`]), the error naming the key and the
    /// value as given.
    pub(super) fn validate(
        &self,
        at: &Check,
        plant: &VehicleParams,
        full_load: &[[f64; 2]],
    ) -> Result<(), ScenarioError> {
        if self.csv.is_some()
            && !(self.pedal.is_empty() && self.direction.is_empty() && self.inching.is_empty())
        {
            return Err(at.invalid(
                "operator.csv",
                &"…",
                "give the tables inline or in the file, not both",
            ));
        }
        validate_tables(
            at,
            "operator",
            [&self.pedal, &self.direction, &self.inching],
        )?;
        self.to_driving_config(plant, full_load)
            .check()
            .map_err(|issue| {
                let (key, value) = self.origin(issue.field, full_load);
                let rule = issue.field.rule();
                let reason = rule.describe(|f| self.origin(f, full_load).0);
                at.invalid(key, &value, &reason.to_string())
            })
    }

    /// The key and the value as given of the setting the core's `field`
    /// is converted from.
    fn origin(&self, field: DrivingField, full_load: &[[f64; 2]]) -> (&'static str, String) {
        use DrivingField as F;
        let (key, value) = match field {
            F::FullPedal => ("operator.full_pedal_km_h", self.full_pedal_km_h),
            F::PedalDeadBand => ("operator.pedal_dead_band", self.pedal_dead_band),
            F::PedalExponent => ("operator.pedal_exponent", self.pedal_exponent),
            F::SpeedLimit => ("operator.max_speed_km_h", self.max_speed_km_h),
            F::Accel => ("operator.accel_m_s2", self.accel_m_s2),
            F::Decel => ("operator.decel_m_s2", self.decel_m_s2),
            F::Smoothing => ("operator.smoothing_s", self.smoothing_s),
            F::InchingDp => ("operator.inching_dp_bar", self.inching_dp_bar),
            F::StallSpeed => ("operator.stall_speed_rpm", self.stall_speed_rpm),
            F::AntiStallOnset => ("operator.anti_stall_onset_rpm", self.anti_stall_onset_rpm),
            F::CurveLen | F::FullLoad => {
                return ("engine.full_load_torque", format!("{full_load:?}"));
            }
        };
        (key, value.to_string())
    }
}

/// Tables ordered in time, finite, within their ranges: pedal and inching
/// in [0, 1], the lever −1, 0 or 1. `prefix` names them in errors.
fn validate_tables(
    at: &Check,
    prefix: &str,
    tables: [&Vec<[f64; 2]>; 3],
) -> Result<(), ScenarioError> {
    for ((name, allowed), table) in [
        ("pedal", "within [0, 1]"),
        ("direction", "-1, 0 or 1"),
        ("inching", "within [0, 1]"),
    ]
    .into_iter()
    .zip(tables)
    {
        let key = format!("{prefix}.{name}");
        for (i, p) in table.iter().enumerate() {
            if !(p[0].is_finite() && p[0] >= 0.0) {
                return Err(at.invalid(
                    &format!("{key}[{i}][0]"),
                    &p[0],
                    "a time must be finite and ≥ 0",
                ));
            }
            let ok = match name {
                "direction" => [-1.0, 0.0, 1.0].contains(&p[1]),
                _ => (0.0..=1.0).contains(&p[1]),
            };
            if !ok {
                return Err(at.invalid(
                    &format!("{key}[{i}][1]"),
                    &p[1],
                    &format!("must be {allowed}"),
                ));
            }
            if i > 0 && p[0] <= table[i - 1][0] {
                return Err(at.invalid(&format!("{key}[{i}][0]"), &p[0], "times must increase"));
            }
        }
    }
    Ok(())
}
