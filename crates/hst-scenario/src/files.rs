//! The files a scenario names besides its layers: the measured cycle of
//! `reference.csv` ([`SmoothedCycle`]), the open-loop inputs of
//! `controller.inputs_csv` and the operator's tables of `operator.csv`
//! (`crate::tables`, `crate::operator`), CSV time series read by
//! [`hst_io::timeseries`].
//!
//! * **Paths.** A relative path is relative to the folder of the scenario
//!   file (or include) that names it, as an `include` is
//!   ([`resolve_file_keys`], while the layers are resolved); in an override
//!   (`--set reference.csv=…`) or a text without a folder, to the current
//!   folder. Once built, the scenario holds the path absolute and canonical,
//!   so that the `scenario.toml` a run writes reruns from any folder to the
//!   same trace, and a campaign's scenario names its file one way.
//! * **Read once.** [`Scenario::load_files`] reads them when the scenario is
//!   built (after it is validated): what a run uses is what was checked, and
//!   clones share it. A bad file is [`ScenarioError::Series`]: the key, then
//!   the file, line and column.
//! * **Bounded.** At most `limits.max_samples` rows each (and as many means
//!   of a smoothed cycle).
//! * A run of a scenario whose file keys were changed in code after it was
//!   built is refused ([`NotLoaded`]), never run on the old file's data.

use crate::cycle::SmoothedCycle;
use crate::error::Check;
use crate::tables::{InputTable, InputTables, Loaded, NotLoaded};
use crate::{Controller, Reference, Scenario, ScenarioError};
use hst_core::trajectory::{PlanBounds, Segment, SpeedPlan, SpeedReference, SpeedTrajectory};
use hst_io::timeseries::{RowLimit, SeriesError};
use std::path::Path;
use std::sync::Arc;

/// The keys whose values are file paths, as (section, key).
const FILE_KEYS: [(&str, &str); 3] = [
    ("reference", "csv"),
    ("controller", "inputs_csv"),
    ("operator", "csv"),
];

/// The setting that bounds the rows of a scenario's series files.
const ROW_LIMIT_SETTING: &str = "limits.max_samples";

/// Joins the relative file paths a layer's own table sets
/// (`reference.csv`, `controller.inputs_csv`) to `dir`, the folder of its
/// file. A value that is not a string is left for the schema to refuse.
pub(super) fn resolve_file_keys(table: &mut toml::Table, dir: &Path) {
    for (section, key) in FILE_KEYS {
        let Some(toml::Value::Table(section)) = table.get_mut(section) else {
            continue;
        };
        if let Some(toml::Value::String(path)) = section.get_mut(key) {
            if Path::new(path.as_str()).is_relative() {
                *path = dir.join(path.as_str()).to_string_lossy().into_owned();
            }
        }
    }
}

/// `path` absolute (a relative one against the current folder), as text:
/// canonical (no `.`, `..` or symbolic link: one name per file, whichever
/// way it was named), or, for a path that cannot be resolved (a file that
/// does not exist), as given made absolute, for the reader to refuse.
fn absolute(at: &Check, key: &str, path: &str) -> Result<String, ScenarioError> {
    let full = std::fs::canonicalize(path)
        .or_else(|_| std::path::absolute(path))
        .map_err(|e| at.invalid(key, &path, &format!("cannot be made absolute: {e}")))?;
    full.into_os_string()
        .into_string()
        .map_err(|_| at.invalid(key, &path, "its absolute path is not UTF-8"))
}

/// Reads one file of `key` (its path made absolute and stored back).
fn load<T>(
    source_name: &str,
    key: &'static str,
    path: &mut String,
    read: impl FnOnce(&Path) -> Result<T, SeriesError>,
) -> Result<Loaded<T>, ScenarioError> {
    *path = absolute(&Check::new(source_name), key, path)?;
    let data = read(Path::new(path)).map_err(|error| ScenarioError::Series {
        source_name: source_name.to_string(),
        key: key.to_string(),
        error: Box::new(error),
    })?;
    Ok(Loaded {
        path: path.clone(),
        data: Arc::new(data),
    })
}

impl Scenario {
    /// Reads the files the scenario names (`reference.csv`,
    /// `controller.inputs_csv`), their paths made absolute first (a relative
    /// one against the current folder) and stored so, the cycle's smoothing
    /// written out (`reference.csv_smoothing_s`). [`crate::ScenarioSource::build`]
    /// calls it on the validated scenario; code that changes a file key of a
    /// built scenario calls it again.
    pub fn load_files(&mut self, source_name: &str) -> Result<(), ScenarioError> {
        let limit = RowLimit {
            max: self.limits.max_samples,
            setting: ROW_LIMIT_SETTING,
        };
        let r = &mut self.reference;
        let h = r.smoothing_s();
        if let Some(path) = r.csv.as_mut() {
            r.cycle = Some(load(source_name, "reference.csv", path, |p| {
                SmoothedCycle::read(p, h, limit)
            })?);
            r.csv_smoothing_s = Some(h);
        }
        let c = &mut self.controller;
        if let Some(path) = c.inputs_csv.as_mut() {
            c.inputs = Some(load(source_name, "controller.inputs_csv", path, |p| {
                InputTables::read(p, limit)
            })?);
        }
        if let Some(op) = self.operator.as_mut() {
            if let Some(path) = op.csv.as_mut() {
                op.loaded = Some(load(source_name, "operator.csv", path, |p| {
                    crate::operator::OperatorTables::read(p, limit)
                })?);
            }
            op.validate_loaded(&Check::new(source_name))?;
        }
        Ok(())
    }
}

impl Reference {
    /// The cycle of `csv` as [`Scenario::load_files`] read it; `None`
    /// without `csv`; [`NotLoaded`] if `csv` or its smoothing changed since.
    pub fn cycle(&self) -> Result<Option<&SmoothedCycle>, NotLoaded> {
        let Some(csv) = &self.csv else {
            return Ok(None);
        };
        match &self.cycle {
            Some(l) if l.path == *csv && l.data.smoothing_s() == self.smoothing_s() => {
                Ok(Some(&l.data))
            }
            _ => Err(NotLoaded {
                key: "reference.csv",
                path: csv.clone(),
            }),
        }
    }
}

/// A scenario's plan: its segments, or its measured cycle
/// ([`Reference::plan`]).
pub enum Plan<'a> {
    /// The 7th-order segments (`reference.segments`).
    Segments(SpeedTrajectory<'a>),
    /// The smoothed cycle of `reference.csv`.
    Cycle(&'a SmoothedCycle),
}

impl SpeedPlan for Plan<'_> {
    fn at(&self, t_s: f64) -> SpeedReference {
        match self {
            Plan::Segments(s) => s.at(t_s),
            Plan::Cycle(c) => c.at(t_s),
        }
    }

    fn bounds(&self, from_s: f64, to_s: f64) -> PlanBounds {
        match self {
            Plan::Segments(s) => s.bounds(from_s, to_s),
            Plan::Cycle(c) => c.bounds(from_s, to_s),
        }
    }
}

impl Reference {
    /// What the controller tracks: the cycle of `csv` where there is one
    /// ([`Reference::cycle`]), else the trajectory of `segments`, given as
    /// [`Reference::core_segments`] (the caller holds them).
    pub fn plan<'a>(&'a self, segments: &'a [Segment]) -> Result<Plan<'a>, NotLoaded> {
        Ok(match self.cycle()? {
            Some(cycle) => Plan::Cycle(cycle),
            None => Plan::Segments(SpeedTrajectory {
                initial_omega_rad_s: self.initial_omega_rad_s,
                segments,
            }),
        })
    }
}

impl Controller {
    /// The open-loop tables (u_P, u_M): the inline ones, or those of
    /// `inputs_csv` as [`Scenario::load_files`] read them ([`NotLoaded`] if
    /// it changed since).
    pub fn input_tables(&self) -> Result<(&InputTable, &InputTable), NotLoaded> {
        let Some(csv) = &self.inputs_csv else {
            return Ok((&self.u_p, &self.u_m));
        };
        match &self.inputs {
            Some(l) if l.path == *csv => Ok((&l.data.u_p, &l.data.u_m)),
            _ => Err(NotLoaded {
                key: "controller.inputs_csv",
                path: csv.clone(),
            }),
        }
    }
}
