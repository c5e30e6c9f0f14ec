//! `hst replay`: a log's inputs into a scenario's plant, the simulated
//! outputs beside the measured ones, and the NRMSE of each channel.
//!
//! A replay reads the log twice, streaming: [`scan`] checks every row and
//! counts them (so that a bad row is reported before anything is
//! simulated, and the figures know the run's length), [`replay`] simulates
//! row by row. Memory does not grow with the log.

use crate::channels::{
    channels, initial_state, Channel, Comparator, FitStats, INITIAL_WINDOW_ROWS, INITIAL_WINDOW_S,
    MAX_CHANNELS,
};
use crate::log::{LogColumns, LogReader, LogRow};
use crate::plant::{evaluations_between, Drive, LogPlant, LogSimulator, Simulated};
use hst_io::timeseries::SeriesError;
use hst_scenario::Scenario;
use hst_sim::error::RunError;
use std::path::Path;

/// The part of a log used: rows with `from_s ≤ t_s ≤ to_s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Start, s (−∞: the first row).
    pub from_s: f64,
    /// End, s (+∞: the last row).
    pub to_s: f64,
}

impl Default for Window {
    fn default() -> Self {
        Self {
            from_s: f64::NEG_INFINITY,
            to_s: f64::INFINITY,
        }
    }
}

/// A log and the scenario whose plant it drives.
#[derive(Clone, Copy, Debug)]
pub struct LogSpec<'a> {
    /// The log file.
    pub log: &'a Path,
    /// The scenario: its `[plant]`, `[engine]`, `[[disturbance]]`, and the
    /// encoder's counts (`sensors.encoder_counts_per_rev`) and limits.
    pub scenario: &'a Scenario,
    /// What drives the plant; `None`: the angles where the log has them,
    /// else the commands.
    pub drive: Option<Drive>,
    /// The rows used.
    pub window: Window,
}

/// Why a replay (or a fit) did not run or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log is not one hst reads (names the file, line and column).
    #[error("{0}")]
    Log(#[from] SeriesError),
    /// The log cannot be replayed as asked.
    #[error("{log}: {message}")]
    Setup {
        /// The log.
        log: String,
        /// Why.
        message: String,
    },
    /// The drive asked for ([`LogSpec::drive`]) needs columns the log has
    /// not.
    #[error(
        "{log}: driving the plant by the {} needs the columns `{}` and `{}`",
        .drive.name(), .drive.columns()[0], .drive.columns()[1]
    )]
    DriveColumns {
        /// The log.
        log: String,
        /// The drive.
        drive: Drive,
    },
    /// Replaying the log takes more plant evaluations than the scenario's
    /// limit allows.
    #[error("{log}: {over}: raise the limit in the scenario, or replay a window of the log")]
    Evaluations {
        /// The log.
        log: String,
        /// Where and by what limit.
        over: EvaluationLimit,
    },
    /// The simulation left physics.
    #[error("replay of {log}: {source}")]
    Diverged {
        /// The log.
        log: String,
        /// The time and the state.
        #[source]
        source: RunError,
    },
}

/// Where a replay passes the scenario's `limits.max_plant_evaluations`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvaluationLimit {
    /// The time of the row the count passes the limit at, s.
    pub t_s: f64,
    /// The limit.
    pub limit: u64,
}

impl std::fmt::Display for EvaluationLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "replaying it up to t = {} s takes more than limits.max_plant_evaluations = {} \
             plant evaluations (RK4 steps of at most 0.25 ms between rows)",
            self.t_s, self.limit
        )
    }
}

impl ReplayError {
    /// Whether the user's input is at fault (exit status 2) rather than
    /// the simulation (1).
    pub fn is_input(&self) -> bool {
        !matches!(self, ReplayError::Diverged { .. })
    }
}

/// What [`scan`] found.
#[derive(Clone, Debug)]
pub struct LogScan {
    /// The log as the user named it.
    pub log: String,
    /// What it has.
    pub columns: LogColumns,
    /// Its columns that are not used.
    pub unused: Vec<String>,
    /// What drives the plant.
    pub drive: Drive,
    /// Rows in the window.
    pub rows: u64,
    /// The first and the last time in the window, s.
    pub t_range_s: (f64, f64),
    /// The state at the first row, estimated from the first rows
    /// ([`initial_state`]): the simulation starts there.
    pub initial: LogRow,
    /// Plant evaluations a replay takes.
    pub evaluations: u64,
}

/// A log's rows within a window.
struct Rows {
    reader: LogReader,
    window: Window,
}

impl Rows {
    fn open(spec: &LogSpec) -> Result<Self, ReplayError> {
        Ok(Self {
            reader: LogReader::open(spec.log)?,
            window: spec.window,
        })
    }

    fn next(&mut self) -> Result<Option<LogRow>, ReplayError> {
        while let Some(r) = self.reader.next_row()? {
            if r.t_s > self.window.to_s {
                return Ok(None);
            }
            if r.t_s >= self.window.from_s {
                return Ok(Some(r));
            }
        }
        Ok(None)
    }
}

/// Reads the whole log once: checks every row, counts those in the window,
/// decides the drive, and checks the replay against the scenario's
/// `limits.max_plant_evaluations`.
pub fn scan(spec: &LogSpec) -> Result<LogScan, ReplayError> {
    let mut rows = Rows::open(spec)?;
    let log = rows.reader.path().to_string();
    let setup = |message: String| ReplayError::Setup {
        log: log.clone(),
        message,
    };
    let columns = rows.reader.columns();
    let drive = match spec.drive {
        Some(drive @ Drive::Angles) if !columns.angles => {
            return Err(ReplayError::DriveColumns {
                log: log.clone(),
                drive,
            })
        }
        Some(drive @ Drive::Commands) if !columns.commands => {
            return Err(ReplayError::DriveColumns {
                log: log.clone(),
                drive,
            })
        }
        Some(d) => d,
        None if columns.angles => Drive::Angles,
        None => Drive::Commands,
    };
    let limit = spec.scenario.limits.max_plant_evaluations;
    let mut head: Vec<LogRow> = Vec::new();
    let (mut count, mut evaluations, mut last) = (0u64, 0u64, None::<LogRow>);
    while let Some(r) = rows.next()? {
        if let Some(p) = last {
            evaluations = evaluations.saturating_add(evaluations_between(p.t_s, r.t_s));
            if evaluations > limit {
                return Err(ReplayError::Evaluations {
                    log: log.clone(),
                    over: EvaluationLimit { t_s: r.t_s, limit },
                });
            }
        }
        let in_window = head
            .first()
            .is_none_or(|f| head.len() < 3 || r.t_s - f.t_s <= INITIAL_WINDOW_S);
        if in_window && head.len() < INITIAL_WINDOW_ROWS {
            head.push(r);
        }
        count += 1;
        last = Some(r);
    }
    let counts = f64::from(spec.scenario.sensors.encoder_counts_per_rev);
    let (Some(initial), Some(last), true) = (initial_state(&head, counts), last, count >= 2) else {
        return Err(setup(format!(
            "{count} row(s) in the window{}: a replay needs at least 2",
            window_words(spec.window)
        )));
    };
    Ok(LogScan {
        log,
        columns,
        unused: rows.reader.unused().to_vec(),
        drive,
        rows: count,
        t_range_s: (initial.t_s, last.t_s),
        initial,
        evaluations,
    })
}

fn window_words(w: Window) -> String {
    match (w.from_s.is_finite(), w.to_s.is_finite()) {
        (false, false) => String::new(),
        _ => format!(" [{}, {}] s", w.from_s, w.to_s),
    }
}

/// Calls `f` with every row of the log in the window.
pub(super) fn for_each_row(spec: &LogSpec, mut f: impl FnMut(&LogRow)) -> Result<(), ReplayError> {
    let mut rows = Rows::open(spec)?;
    while let Some(r) = rows.next()? {
        f(&r);
    }
    Ok(())
}

/// One row of a replay: the log's row, the simulated plant, and (measured,
/// simulated) of each channel ([`ReplayReport::channels`]' order; NaN
/// beyond their number or where not comparable).
#[derive(Clone, Copy, Debug)]
pub struct ReplayRow {
    /// The log's row.
    pub row: LogRow,
    /// The plant at that time.
    pub sim: Simulated,
    /// (measured, simulated) per channel.
    pub values: [(f64, f64); MAX_CHANNELS],
}

/// What a replay found.
#[derive(Clone, Debug)]
pub struct ReplayReport {
    /// The log's scan.
    pub scan: LogScan,
    /// Each channel's figures of fit.
    pub channels: Vec<(Channel, FitStats)>,
}

/// Simulates `scan`'s log (from [`scan`] of the same `spec`) with the
/// scenario's plant; `sink` gets every row, the first included.
pub fn replay<F: FnMut(&ReplayRow)>(
    spec: &LogSpec,
    scan: &LogScan,
    mut sink: F,
) -> Result<ReplayReport, ReplayError> {
    let plant = LogPlant::of(spec.scenario);
    let counts = f64::from(spec.scenario.sensors.encoder_counts_per_rev);
    let mut rows = Rows::open(spec)?;
    let mut compare = Comparator::new(
        channels(&scan.columns, scan.drive),
        scan.columns.speed,
        counts,
    );
    let mut stats = vec![FitStats::default(); compare.channels().len()];
    let mut sim = LogSimulator::new(&plant, scan.drive, &scan.initial);
    let mut previous: Option<LogRow> = None;
    while let Some(row) = rows.next()? {
        let y = match previous {
            None => sim.outputs(),
            Some(p) => sim
                .advance(&p, &row)
                .map_err(|source| ReplayError::Diverged {
                    log: scan.log.clone(),
                    source,
                })?,
        };
        let values = compare.compare(&row, &y);
        for (s, (m, v)) in stats.iter_mut().zip(values) {
            s.push(m, v);
        }
        sink(&ReplayRow {
            row,
            sim: y,
            values,
        });
        previous = Some(row);
    }
    Ok(ReplayReport {
        scan: scan.clone(),
        channels: compare.channels().iter().copied().zip(stats).collect(),
    })
}
