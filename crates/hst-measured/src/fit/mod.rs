//! `hst fit`: numeric `[plant]` keys of a scenario estimated from a log by
//! output-error least squares, with confidence intervals and a word where
//! the log does not determine a parameter.
//!
//! The log's inputs drive the plant at θ and its outputs are compared with
//! the log's, channel by channel, in the channels' spreads
//! (`problem`: single or multiple shooting, the initial state as nuisance
//! parameters); θ is searched within its bounds through a logistic map in
//! log space (`params`) by Levenberg–Marquardt (`search`); at the
//! estimate, the sandwich covariance with Newey–West weights gives the
//! intervals, and a parameter the log does not determine gets a warning
//! (`uncertainty`). This module holds what a caller sees: [`FitSpec`] in,
//! [`FitReport`] or [`FitError`] out, and the order of the steps.
//!
//! # Modules
//!
//! `params` (the fitted keys, their bounds, the map) ← `problem` (the
//! residuals and their Jacobian) ← `search` (the minimisation) and
//! `uncertainty` (the covariance and the warnings); this module over them.

mod params;
mod problem;
mod search;
mod uncertainty;

pub use params::{parse_params, FitParam, ParamError, ParamReason, MAX_PARAMS};
pub use problem::{SegmentsError, MAX_SEGMENTS, MIN_SEGMENT_ROWS, PENALTY};
pub use uncertainty::{FittedParam, ParamWarning, MAX_CORRELATION, MAX_LAG_ROWS, MAX_RELATIVE_SE};

use crate::channels::{channels, Channel, FitStats};
use crate::log::LogRow;
use crate::plant::Drive;
use crate::replay::{scan, LogScan, LogSpec, ReplayError, Window};
use hst_scenario::{ScenarioError, ScenarioSource};
use problem::{Problem, Setup};
use std::path::Path;
use std::sync::atomic::AtomicBool;
use uncertainty::{uncertainty, Uncertainty};

/// The most log rows a fit holds in memory (a fit simulates the log many
/// times): a longer log is fitted on a window (`--from-s`, `--to-s`).
pub const MAX_FIT_ROWS: u64 = 1_000_000;

/// What to fit.
#[derive(Clone, Debug)]
pub struct FitSpec {
    /// The scenario (a built-in or a file) and its overrides.
    pub source: ScenarioSource,
    /// `--set` overrides.
    pub overrides: Vec<String>,
    /// The log.
    pub log: std::path::PathBuf,
    /// What drives the plant (`None`: as [`LogSpec::drive`]).
    pub drive: Option<Drive>,
    /// The rows used.
    pub window: Window,
    /// `KEY` or `KEY=LO:HI`, comma-separated or one per entry.
    pub params: Vec<String>,
    /// Shooting segments: 1 is single shooting; more cut the log into that
    /// many (`problem`, "Multiple shooting").
    pub segments: usize,
}

/// Why a fit did not run.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The scenario or an override.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The log.
    #[error(transparent)]
    Log(#[from] ReplayError),
    /// An entry of [`FitSpec::params`].
    #[error(transparent)]
    Param(#[from] ParamError),
    /// [`FitSpec::segments`]: the log cannot be cut into that many.
    #[error("{n} shooting segments: {0}", n = .0.segments)]
    Segments(#[from] SegmentsError),
    /// The window holds more than [`MAX_FIT_ROWS`] rows.
    #[error(
        "{log}: {rows} rows in the window, more than the {MAX_FIT_ROWS} a fit holds in \
         memory: fit a window of the log"
    )]
    TooManyRows {
        /// The log.
        log: String,
        /// Its rows in the window.
        rows: u64,
    },
    /// The simulation at the start failed (single shooting): nothing to
    /// fit from. Why it stopped.
    #[error(
        "the plant at the start does not replay the log: {0} (multiple shooting, more \
         than one segment, follows a log that single shooting cannot; or start from \
         values closer to the log's)"
    )]
    Start(String),
    /// The caller's cancel flag was set ([`fit_cancellable`]).
    #[error("{}", problem::CANCELLED)]
    Cancelled,
}

impl FitError {
    /// Whether the user's input is at fault (exit status 2).
    pub fn is_input(&self) -> bool {
        match self {
            FitError::Scenario(e) => e.is_input(),
            FitError::Log(e) => e.is_input(),
            FitError::Param(_) | FitError::Segments(_) | FitError::TooManyRows { .. } => true,
            FitError::Start(_) | FitError::Cancelled => false,
        }
    }
}

/// What a fit found.
#[derive(Clone, Debug)]
pub struct FitReport {
    /// The log's scan.
    pub scan: LogScan,
    /// The channels, in the order of the NRMSE lists.
    pub channels: Vec<Channel>,
    /// The parameters.
    pub params: Vec<FittedParam>,
    /// Correlations of ln θ̂ (row-major, params × params).
    pub correlation: Vec<Vec<f64>>,
    /// NRMSE per channel at the start and at the estimate.
    pub nrmse_before: Vec<Option<f64>>,
    /// See [`Self::nrmse_before`].
    pub nrmse_after: Vec<Option<f64>>,
    /// Simulations of the log.
    pub simulations: usize,
    /// How the search ended (MINPACK's words).
    pub termination: String,
    /// The Newey–West lag L, rows.
    pub lag_rows: usize,
    /// Residuals (rows × channels compared).
    pub residuals: usize,
    /// The channels over the log, for figures.
    pub series: FitSeries,
    /// What makes the whole fit doubtful (empty: nothing): the plant at the
    /// estimate does not follow the log to its end.
    pub warnings: Vec<String>,
}

/// The channels of a fit over the log's rows, channel-major (at most
/// [`MAX_FIT_ROWS`] rows): measured, simulated at the start and at the
/// estimate (NaN where there is no value).
#[derive(Clone, Debug, Default)]
pub struct FitSeries {
    /// The rows' times, s.
    pub t_s: Vec<f64>,
    /// Measured.
    pub measured: Vec<Vec<f64>>,
    /// Simulated from the scenario's values.
    pub before: Vec<Vec<f64>>,
    /// Simulated from the estimate.
    pub after: Vec<Vec<f64>>,
}

impl FitReport {
    /// The overrides that set the fitted values (`key=value`, exact).
    pub fn overrides(&self) -> Vec<String> {
        self.params
            .iter()
            .map(|p| format!("{}={:e}", p.param.key, p.value))
            .collect()
    }
}

/// Fits `spec`; `progress(simulations, best ½Σr²)` after every evaluation.
/// Deterministic: the same spec gives the same result, whatever the thread
/// count.
pub fn fit(spec: &FitSpec, progress: &(dyn Fn(usize, f64) + Sync)) -> Result<FitReport, FitError> {
    fit_until(spec, progress, None)
}

/// [`fit`] that gives up once `cancel` is set (by another thread: a Ctrl-C
/// handler, say): every simulation stops at its next row, the search ends,
/// and the result is [`FitError::Cancelled`]. Unset, it is [`fit`].
pub fn fit_cancellable(
    spec: &FitSpec,
    progress: &(dyn Fn(usize, f64) + Sync),
    cancel: &AtomicBool,
) -> Result<FitReport, FitError> {
    fit_until(spec, progress, Some(cancel))
}

fn fit_until(
    spec: &FitSpec,
    progress: &(dyn Fn(usize, f64) + Sync),
    cancel: Option<&AtomicBool>,
) -> Result<FitReport, FitError> {
    let scenario = spec.source.build(&spec.overrides)?;
    let params = parse_params(&spec.params, &scenario)?;
    let log_spec = LogSpec {
        log: Path::new(&spec.log),
        scenario: &scenario,
        drive: spec.drive,
        window: spec.window,
    };
    let scan = scan(&log_spec)?;
    if scan.rows > MAX_FIT_ROWS {
        return Err(FitError::TooManyRows {
            log: scan.log.clone(),
            rows: scan.rows,
        });
    }
    let rows = load_rows(&log_spec, &scan)?;
    let chans = channels(&scan.columns, scan.drive);
    let problem = Problem::new(
        Setup {
            source: &spec.source,
            overrides: &spec.overrides,
            params: &params,
            scan: &scan,
            rows: &rows,
            counts_per_rev: f64::from(scenario.sensors.encoder_counts_per_rev),
            segments: spec.segments,
            progress,
            cancel,
        },
        &chans,
    )?;
    let check = |problem: &Problem| {
        if problem.cancelled() {
            Err(FitError::Cancelled)
        } else {
            Ok(())
        }
    };
    let mut start: Vec<f64> = params.iter().map(|p| p.start.ln()).collect();
    start.resize(problem.dimension(), 0.0);
    let first = problem.simulate(&start);
    check(&problem)?;
    if let (Some(why), 1) = (first.stopped.as_ref(), problem.segments()) {
        return Err(FitError::Start(why.clone()));
    }
    let before = first.values;
    let found = search::search(&problem, &start);
    check(&problem)?;
    let w = found.w;
    let last = problem.simulate(&w);
    let mut warnings = Vec::new();
    if let Some(why) = &last.stopped {
        warnings.push(format!(
            "at the estimate the plant does not follow the log: {why}; the values and \
             intervals are not a fit (a log beyond the model's range: plant.model = \
             \"two-line\" for one that reaches the relief valves)"
        ));
    }
    let after = last.values;
    let nrmse = |sim: &[Vec<f64>]| -> Vec<Option<f64>> {
        problem
            .measured
            .iter()
            .zip(sim)
            .map(|(m, s)| {
                let mut st = FitStats::default();
                m.iter().zip(s).for_each(|(&a, &b)| st.push(a, b));
                st.nrmse()
            })
            .collect()
    };
    let (nrmse_before, nrmse_after) = (nrmse(&before), nrmse(&after));
    let Uncertainty {
        params: fitted,
        correlation,
        lag_rows,
        residuals,
        edge,
    } = uncertainty(&problem, &w);
    check(&problem)?;
    if let (Some(why), true) = (edge, warnings.is_empty()) {
        warnings.push(format!(
            "the estimate lies at the edge of the model's range (next to it the plant \
             does not follow the log: {why}): its intervals are not to be trusted (a log \
             that reaches the relief valves needs plant.model = \"two-line\")"
        ));
    }
    let series = FitSeries {
        t_s: rows.iter().map(|r| r.t_s).collect(),
        measured: problem.measured.clone(),
        before,
        after,
    };
    Ok(FitReport {
        scan: scan.clone(),
        channels: chans,
        params: fitted,
        correlation,
        nrmse_before,
        nrmse_after,
        simulations: problem.simulations(),
        termination: found.termination,
        lag_rows,
        residuals,
        series,
        warnings,
    })
}

/// The log's rows in the window, in memory (at most [`MAX_FIT_ROWS`]).
fn load_rows(spec: &LogSpec, scan: &LogScan) -> Result<Vec<LogRow>, ReplayError> {
    let mut rows = Vec::with_capacity(usize::try_from(scan.rows).unwrap_or(0));
    crate::replay::for_each_row(spec, |r| rows.push(*r))?;
    Ok(rows)
}
