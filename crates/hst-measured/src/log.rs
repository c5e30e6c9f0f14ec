//! A test-rig or vehicle log: its columns, the rules they follow, and its
//! rows in SI units, read streaming through [`hst_io::timeseries`].
//!
//! | column | unit | role |
//! |---|---|---|
//! | `t_s` | s | time, strictly increasing, any sampling |
//! | `u_p`, `u_m` | − | valve commands (normalised, held from their row to the next) |
//! | `alpha_p`, `alpha_m` | − | measured normalised tilt angles (linear between rows) |
//! | `pump_speed_rpm` | rpm | optional: the pump (engine) speed, linear between rows |
//! | `load_torque_nm` | N·m | optional: a load at the motor shaft on top of the model's, linear between rows |
//! | `p_a_bar`, `p_b_bar` | bar (gauge) | line pressures |
//! | `dp_bar` | bar | Δp = p_A − p_B, where the lines are not logged |
//! | `omega_m_rad_s` | rad/s | motor speed |
//! | `encoder_count` | counts | the motor encoder's counter, where the speed is not logged |
//!
//! A log needs the commands or the angles (both of a pair), the pressures
//! (both lines, or `dp_bar`) and the speed (`omega_m_rad_s`, or
//! `encoder_count`). Where both of an alternative are logged the first
//! named is used and the other is listed as unused. Any other column is
//! ignored and listed.

use hst_io::timeseries::{SeriesError, SeriesReader};
use std::f64::consts::TAU;
use std::path::Path;

/// The columns a log may have, in the order of [`LogRow::from_values`].
const COLUMNS: [&str; 11] = [
    "u_p",
    "u_m",
    "alpha_p",
    "alpha_m",
    "pump_speed_rpm",
    "load_torque_nm",
    "p_a_bar",
    "p_b_bar",
    "dp_bar",
    "omega_m_rad_s",
    "encoder_count",
];

/// How the pressures are logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PressureColumns {
    /// `p_a_bar` and `p_b_bar`.
    Lines,
    /// `dp_bar` only.
    Difference,
}

/// How the motor speed is logged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedColumns {
    /// `omega_m_rad_s`.
    Speed,
    /// `encoder_count`.
    Encoder,
}

/// What a log has.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogColumns {
    /// `u_p` and `u_m`.
    pub commands: bool,
    /// `alpha_p` and `alpha_m`.
    pub angles: bool,
    /// `pump_speed_rpm`.
    pub pump_speed: bool,
    /// `load_torque_nm`.
    pub load_torque: bool,
    /// The pressures.
    pub pressure: PressureColumns,
    /// The speed.
    pub speed: SpeedColumns,
}

/// One row of a log, SI; NaN where the log does not have the column.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow {
    /// Time, s.
    pub t_s: f64,
    /// Pump valve command.
    pub u_p: f64,
    /// Motor valve command.
    pub u_m: f64,
    /// Measured normalised pump angle.
    pub alpha_p: f64,
    /// Measured normalised motor angle.
    pub alpha_m: f64,
    /// Pump speed, rad/s.
    pub pump_speed_rad_s: f64,
    /// Extra load at the motor shaft, N·m.
    pub load_torque_nm: f64,
    /// p_A (gauge), Pa; with `dp_bar` only: NaN.
    pub p_a_pa: f64,
    /// p_B (gauge), Pa; with `dp_bar` only: NaN.
    pub p_b_pa: f64,
    /// Δp, Pa (from the lines where they are logged).
    pub dp_pa: f64,
    /// Motor speed, rad/s; with `encoder_count` only: NaN.
    pub omega_m_rad_s: f64,
    /// The encoder's counter (as logged, not unwrapped); NaN where absent.
    pub encoder_count: f64,
}

impl LogRow {
    /// The row of `t_s` and the values of [`COLUMNS`] (bar, rpm).
    fn from_values(t_s: f64, v: &[f64; 11], columns: &LogColumns) -> Self {
        let (p_a_pa, p_b_pa, dp_pa) = match columns.pressure {
            PressureColumns::Lines => (v[6] * 1e5, v[7] * 1e5, (v[6] - v[7]) * 1e5),
            PressureColumns::Difference => (f64::NAN, f64::NAN, v[8] * 1e5),
        };
        let (omega_m_rad_s, encoder_count) = match columns.speed {
            SpeedColumns::Speed => (v[9], f64::NAN),
            SpeedColumns::Encoder => (f64::NAN, v[10]),
        };
        Self {
            t_s,
            u_p: v[0],
            u_m: v[1],
            alpha_p: v[2],
            alpha_m: v[3],
            pump_speed_rad_s: v[4] * TAU / 60.0,
            load_torque_nm: if columns.load_torque { v[5] } else { 0.0 },
            p_a_pa,
            p_b_pa,
            dp_pa,
            omega_m_rad_s,
            encoder_count,
        }
    }
}

/// The reading of the `first` columns where the log has them (its `other`
/// column is then unused), else the `second` where it has `other`.
fn first_or<T>(
    (has_first, first): (bool, T),
    (other, second): (&str, T),
    has: impl Fn(&str) -> bool,
    unused: &mut Vec<String>,
) -> Option<T> {
    match (has_first, has(other)) {
        (true, has_other) => {
            if has_other {
                unused.push(other.to_string());
            }
            Some(first)
        }
        (false, true) => Some(second),
        (false, false) => None,
    }
}

/// A log opened for reading, row by row.
#[derive(Debug)]
pub struct LogReader {
    series: SeriesReader,
    columns: LogColumns,
    unused: Vec<String>,
}

impl LogReader {
    /// Opens the log `path` and checks its header (module docs).
    pub fn open(path: &Path) -> Result<Self, SeriesError> {
        Self::new(SeriesReader::open(path, &COLUMNS)?)
    }

    /// As [`Self::open`], from a reader (named `name` in errors).
    pub fn from_reader(name: &str, reader: Box<dyn std::io::Read>) -> Result<Self, SeriesError> {
        Self::new(SeriesReader::from_reader(name, reader, &COLUMNS)?)
    }

    fn new(series: SeriesReader) -> Result<Self, SeriesError> {
        let has = |c: &str| series.has(c);
        let missing = |what: &str| series.error(Some(1), None, format!("no {what}"));
        let mut unused = Vec::new();
        let pair = |a: &str, b: &str| -> Result<bool, SeriesError> {
            match (has(a), has(b)) {
                (true, true) => Ok(true),
                (false, false) => Ok(false),
                (true, false) => Err(series.error(
                    Some(1),
                    Some(a),
                    format!("logged without `{b}`: both or neither"),
                )),
                (false, true) => Err(series.error(
                    Some(1),
                    Some(b),
                    format!("logged without `{a}`: both or neither"),
                )),
            }
        };
        let commands = pair("u_p", "u_m")?;
        let angles = pair("alpha_p", "alpha_m")?;
        if !(commands || angles) {
            return Err(missing(
                "inputs: the log needs the valve commands `u_p`, `u_m` or the measured \
                 angles `alpha_p`, `alpha_m`",
            ));
        }
        let pressure = first_or(
            (pair("p_a_bar", "p_b_bar")?, PressureColumns::Lines),
            ("dp_bar", PressureColumns::Difference),
            has,
            &mut unused,
        )
        .ok_or_else(|| missing("pressures: the log needs `p_a_bar` and `p_b_bar`, or `dp_bar`"))?;
        let speed = first_or(
            (has("omega_m_rad_s"), SpeedColumns::Speed),
            ("encoder_count", SpeedColumns::Encoder),
            has,
            &mut unused,
        )
        .ok_or_else(|| missing("motor speed: the log needs `omega_m_rad_s` or `encoder_count`"))?;
        let columns = LogColumns {
            commands,
            angles,
            pump_speed: has("pump_speed_rpm"),
            load_torque: has("load_torque_nm"),
            pressure,
            speed,
        };
        unused.extend(series.ignored().into_iter().map(str::to_string));
        Ok(Self {
            series,
            columns,
            unused,
        })
    }

    /// What the log has.
    pub fn columns(&self) -> LogColumns {
        self.columns
    }

    /// The columns of the header that are not used: unknown ones, and the
    /// second of an alternative.
    pub fn unused(&self) -> &[String] {
        &self.unused
    }

    /// The log as the user named it.
    pub fn path(&self) -> &str {
        self.series.path()
    }

    /// The next row, `None` at the end.
    pub fn next_row(&mut self) -> Result<Option<LogRow>, SeriesError> {
        let mut v = [f64::NAN; 11];
        let Some(t) = self.series.next_row(&mut v)? else {
            return Ok(None);
        };
        Ok(Some(LogRow::from_values(t, &v, &self.columns)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn open(text: &str) -> Result<LogReader, SeriesError> {
        LogReader::from_reader("rig.csv", Box::new(std::io::Cursor::new(text.to_string())))
    }

    #[test]
    fn rows_come_in_si_with_the_alternatives_resolved() {
        let mut r = open(
            "t_s,u_p,u_m,p_a_bar,p_b_bar,dp_bar,encoder_count,pump_speed_rpm,extra\n\
             0,0.5,1,120,20,99,7,1800,x\n",
        )
        .unwrap();
        let c = r.columns();
        assert!(c.commands && !c.angles && c.pump_speed && !c.load_torque);
        assert_eq!(
            (c.pressure, c.speed),
            (PressureColumns::Lines, SpeedColumns::Encoder)
        );
        assert_eq!(r.unused(), ["dp_bar", "extra"]);
        let row = r.next_row().unwrap().unwrap();
        assert_eq!(row.dp_pa, 100e5);
        assert_eq!(row.encoder_count, 7.0);
        assert!((row.pump_speed_rad_s - 1800.0 * TAU / 60.0).abs() < 1e-12);
        assert_eq!(row.load_torque_nm, 0.0);
        assert!(row.alpha_p.is_nan());
        assert!(r.next_row().unwrap().is_none());
    }

    #[test]
    fn a_log_without_what_it_needs_says_what() {
        let cases = [
            ("t_s,dp_bar,omega_m_rad_s\n", "no inputs"),
            (
                "t_s,u_p,dp_bar,omega_m_rad_s\n",
                "column `u_p`: logged without `u_m`",
            ),
            ("t_s,u_p,u_m,omega_m_rad_s\n", "no pressures"),
            (
                "t_s,u_p,u_m,p_b_bar,omega_m_rad_s\n",
                "column `p_b_bar`: logged without `p_a_bar`",
            ),
            ("t_s,u_p,u_m,dp_bar\n", "no motor speed"),
        ];
        for (text, want) in cases {
            let e = open(text).unwrap_err().to_string();
            assert!(
                e.starts_with("rig.csv, line 1") && e.contains(want),
                "{text:?}: {e}"
            );
        }
    }
}
