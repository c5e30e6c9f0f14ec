//! `hst fit`: numeric `[plant]` keys of a scenario estimated from a log by
//! output-error least squares, with confidence intervals and a word where
//! the log does not determine a parameter.
//!
//! # The problem
//!
//! The log's inputs drive the plant ([`crate::plant`], single shooting
//! from the log's first row: its Δp and ω_M, and where the commands drive
//! and the log has the angles, α̃_P and α̃_M, estimated from the first rows
//! and offset by nuisance parameters fitted with θ); the residuals are r_{c,k} = (ŷ_{c,k} −
//! y_{c,k})/s_c for every channel c ([`crate::channels`]) and row k with a
//! measured value, s_c the standard deviation of the measured channel (so
//! that bar and rad/s weigh alike, as NRMSE does). Minimised: ½ Σ r² by
//! Levenberg–Marquardt (MINPACK's `lmder`, the `levenberg-marquardt`
//! crate) with the Jacobian by central differences (each column two
//! simulations, in parallel).
//!
//! # Multiple shooting
//!
//! With `segments` = N > 1 the log is cut into N segments of equal rows
//! (at least [`MIN_SEGMENT_ROWS`] each), each simulated from its own initial
//! Δp and ω_M (estimated from its first rows, offsets fitted as nuisance
//! parameters) with the angles, shaft angle and pump speed carried on; the
//! residuals gain the continuity defects at each boundary, (x̂_end − x_start)
//! in the channels' spreads, weighted by √(rows per segment). A segment
//! cannot drift far from the log, so a start that single shooting cannot
//! follow (it diverges, or lands in a local minimum of a long log) still
//! converges; at the estimate the defects are at the level of the noise.
//!
//! # Bounds
//!
//! A parameter θ ∈ [lo, hi] (default [θ₀/10, 10 θ₀]) is searched as z with
//! θ = exp(a + (b − a) σ(z)), a = ln lo, b = ln hi, σ the logistic
//! function: every z is a θ within its bounds, positive. A simulation that
//! diverges, or a value the scenario refuses, gives residuals of
//! [`PENALTY`] from where it stopped, so the search turns back.
//!
//! # Uncertainty
//!
//! At the estimate, the Jacobian J in u = ln θ gives the covariance of û by
//! the sandwich A⁻¹ B A⁻¹, A = JᵀJ, with B the Newey–West estimate of the
//! covariance of the scores g_k = Σ_c J_{c,k}ᵀ r_{c,k} of the log's rows k
//! (summed over the channels, which share a row's noise: Δp is p_A − p_B;
//! Bartlett weights up to a lag L): residuals of a
//! real log are not white (sensor filters, the encoder's difference
//! quotient, what the model leaves out), and the plain σ² A⁻¹ would then
//! claim far too much. L is twice the lag beyond which every channel's
//! residual autocorrelation stays within ±0.1 (at least 1, at most
//! [`MAX_LAG_ROWS`] and a tenth of the rows), measured on each channel's
//! residuals less their least-squares fit by the channel's own rows of J:
//! the estimate's error θ̂ − θ leaves J_c (θ̂ − θ) in channel c, a smooth
//! signal that is no noise; where a channel's noise is small for the weight
//! 1/s_c (the angles, a speed logged to 10⁻⁶ rad/s), it outweighs the
//! noise, would pass for correlation that lasts the whole log and take L
//! to its limit, and Bartlett weights that long bias B low (Σ_k g_k = 0
//! at the estimate): intervals that claim up to twice too much. The
//! covariance is over the nuisance parameters too (the initial state),
//! the parameters' marginalised from it. The 95 % interval of θ is
//! θ̂ exp(±1.96 se(û)) (positive, as θ is), its standard error θ̂ se(û).
//!
//! Measured (`cargo run --release --example fit_coverage -- N`: N machines
//! drawn from ±40 % around the reference vehicle, logs of the independent
//! rig in `tests/rig` with its noise, five keys fitted): how often the
//! intervals hold the truth, and (ln θ̂ − ln θ)/se(û), whose spread is 1
//! where the standard errors are right (the figures: README, "Measured
//! data").
//!
//! # Identifiability
//!
//! A parameter gets a warning where the log does not determine it: a
//! standard error of u above [`MAX_RELATIVE_SE`] (its interval spans more
//! than a factor e^{±1.96·0.5} ≈ 2.7), a correlation above
//! [`MAX_CORRELATION`] with another (the log determines a combination),
//! an estimate at its bound, or a direction of J that is flat (singular
//! value below 10⁻⁸ of the largest).

use crate::channels::{
    channels, initial_state, Channel, Comparator, FitStats, INITIAL_WINDOW_ROWS,
};
use crate::log::LogRow;
use crate::plant::{Drive, LogPlant, LogSimulator, Simulated};
use crate::replay::{scan, LogScan, LogSpec, ReplayError, Window};
use hst_scenario::value_of;
use hst_scenario::{Scenario, ScenarioError, ScenarioSource};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};
use rayon::prelude::*;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The most log rows a fit holds in memory (a fit simulates the log many
/// times): a longer log is fitted on a window (`--from-s`, `--to-s`).
pub const MAX_FIT_ROWS: u64 = 1_000_000;

/// The most parameters fitted at once.
pub const MAX_PARAMS: usize = 16;

/// The most shooting segments.
pub const MAX_SEGMENTS: usize = 200;

/// The fewest rows of a shooting segment.
pub const MIN_SEGMENT_ROWS: usize = 50;

/// The residual of a row the simulation did not reach.
pub const PENALTY: f64 = 10.0;

/// The longest Newey–West lag, rows.
pub const MAX_LAG_ROWS: usize = 2000;

/// A standard error of ln θ beyond which a parameter is not identified.
pub const MAX_RELATIVE_SE: f64 = 0.5;

/// A correlation beyond which two parameters are not told apart.
pub const MAX_CORRELATION: f64 = 0.95;

/// Simulations the search may take, per parameter (MINPACK's patience).
const PATIENCE: usize = 100;

/// The most searches from the estimate of the one before.
const MAX_PASSES: usize = 4;

/// The relative lowering of the cost a pass must bring for another.
const PASS_IMPROVEMENT: f64 = 1e-6;

/// The first trust region, relative to the scaled start (MINPACK's
/// `factor`, 100 by default): a log's plant is far from linear in its
/// parameters, and a first step into divergence would only be shrunk back.
const STEP_BOUND: f64 = 1.0;

/// A parameter to fit: a numeric `[plant]` key and its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParam {
    /// `plant.<key>`.
    pub key: String,
    /// The scenario's value, where the search starts.
    pub start: f64,
    /// Lower bound (> 0).
    pub lower: f64,
    /// Upper bound (> lower).
    pub upper: f64,
}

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
    /// many (module docs, "Multiple shooting").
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
    /// A parameter named on the command line.
    #[error("--params `{param}`: {message}")]
    Param {
        /// As typed.
        param: String,
        /// Why.
        message: String,
    },
    /// The simulation at the start failed: nothing to fit from.
    #[error("the plant at the start does not replay the log: {0}")]
    Start(String),
    /// The caller's cancel flag was set ([`fit_cancellable`]).
    #[error("the fit was cancelled")]
    Cancelled,
}

impl FitError {
    /// Whether the user's input is at fault (exit status 2).
    pub fn is_input(&self) -> bool {
        match self {
            FitError::Scenario(e) => e.is_input(),
            FitError::Log(e) => e.is_input(),
            FitError::Param { .. } => true,
            FitError::Start(_) | FitError::Cancelled => false,
        }
    }
}

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedParam {
    /// The parameter and its bounds.
    pub param: FitParam,
    /// The estimate.
    pub value: f64,
    /// Its standard error (θ̂ se(ln θ̂)).
    pub standard_error: f64,
    /// Its 95 % interval.
    pub interval_95: (f64, f64),
    /// Why the log may not determine it (empty: it does).
    pub warnings: Vec<String>,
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

/// Parses `--params` entries against the scenario.
pub fn parse_params(entries: &[String], scenario: &Scenario) -> Result<Vec<FitParam>, FitError> {
    let mut out: Vec<FitParam> = Vec::new();
    for entry in entries.iter().flat_map(|e| e.split(',')) {
        let entry = entry.trim();
        let bad = |message: String| FitError::Param {
            param: entry.to_string(),
            message,
        };
        let (key, bounds) = match entry.split_once('=') {
            Some((k, b)) => (k.trim(), Some(b)),
            None => (entry, None),
        };
        if !key.starts_with("plant.") || key.matches('.').count() != 1 {
            return Err(bad(
                "a fitted parameter is a numeric [plant] key, `plant.<key>`".into(),
            ));
        }
        if key == "plant.model" {
            return Err(bad("plant.model is not a number".into()));
        }
        let Some(start) = value_of(scenario, key) else {
            return Err(bad(
                "no such numeric key in the scenario (`hst show` lists the [plant] keys)".into(),
            ));
        };
        if !(start > 0.0 && start.is_finite()) {
            return Err(bad(format!(
                "its value in the scenario is {start}: a fit starts from a positive value \
                 (set one with --set {key}=…)"
            )));
        }
        let (lower, upper) = match bounds {
            None => (start / 10.0, start * 10.0),
            Some(b) => {
                let parsed = b.split_once(':').and_then(|(lo, hi)| {
                    Some((
                        lo.trim().parse::<f64>().ok()?,
                        hi.trim().parse::<f64>().ok()?,
                    ))
                });
                match parsed {
                    Some((lo, hi)) if lo > 0.0 && hi > lo && hi.is_finite() => (lo, hi),
                    _ => {
                        return Err(bad(
                            "bounds are `LO:HI`, two numbers with 0 < LO < HI".into()
                        ))
                    }
                }
            }
        };
        if !(lower < start && start < upper) {
            return Err(bad(format!(
                "the start {start} (the scenario's value) must lie strictly within the \
                 bounds [{lower}, {upper}]"
            )));
        }
        if out.iter().any(|p| p.key == key) {
            return Err(bad("named twice".into()));
        }
        out.push(FitParam {
            key: key.to_string(),
            start,
            lower,
            upper,
        });
    }
    if out.is_empty() {
        return Err(FitError::Param {
            param: String::new(),
            message: "no parameter to fit".into(),
        });
    }
    if out.len() > MAX_PARAMS {
        return Err(FitError::Param {
            param: entries.join(","),
            message: format!("{} parameters, at most {MAX_PARAMS} at once", out.len()),
        });
    }
    Ok(out)
}

/// The log in memory and what a simulation of it needs.
struct Problem<'a> {
    spec: &'a FitSpec,
    params: &'a [FitParam],
    scan: &'a LogScan,
    rows: &'a [LogRow],
    counts_per_rev: f64,
    channels: Vec<Channel>,
    /// The measured value of each residual, channel-major: (channel, row).
    measured: Vec<Vec<f64>>,
    /// s_c.
    scale: Vec<f64>,
    /// The first row of each shooting segment, and the log's length last.
    bounds: Vec<usize>,
    /// The state each segment starts from before its offsets (the first:
    /// the scan's initial state).
    starts: Vec<LogRow>,
    /// The defects' weight: √(rows per segment).
    defect_weight: f64,
    /// Whether the initial angles are fitted too (the commands drive the
    /// plant and the log has the angles): two more nuisance parameters.
    fit_angles: bool,
    simulations: &'a AtomicUsize,
    progress: &'a (dyn Fn(usize, f64) + Sync),
    /// Once set, every simulation stops at its next row and the search ends.
    cancel: Option<&'a AtomicBool>,
}

/// The working coordinates w of a fit: ln θ of each parameter, then for
/// each shooting segment the offsets of its initial Δp (bar) and ω_M
/// (rad/s) from their estimates, then, where the commands drive the plant
/// and the log has the angles, the offsets of the initial α̃_P and α̃_M
/// (nuisance parameters: the initial state is estimated with θ, as an
/// output-error fit of a lightly damped system needs; the angles carry on
/// from segment to segment).
const OFFSETS_PER_SEGMENT: usize = 2;

/// The offsets of the initial angles, where they are fitted.
const ANGLE_OFFSETS: usize = 2;

/// The central-difference steps in w: relative in θ, then bar, rad/s and
/// the angles'.
const STEP_LOG: f64 = 1e-4;
const STEP_DP_BAR: f64 = 1e-2;
const STEP_OMEGA_RAD_S: f64 = 1e-3;
const STEP_ANGLE: f64 = 1e-4;

/// Where the search's coordinates z have the start (module docs: z − 1 in
/// the formulas): MINPACK sizes its first trust region relative to ‖D z‖,
/// which at z = 0 would be no step at all.
const Z_ORIGIN: f64 = 1.0;

impl Problem<'_> {
    /// Whether the caller has cancelled the fit.
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// w at z: θ within its bounds (module docs), the offsets as they are.
    fn w_of_z(&self, z: &[f64]) -> Vec<f64> {
        let mut w: Vec<f64> = z.iter().map(|zi| zi - Z_ORIGIN).collect();
        for (wi, p) in w.iter_mut().zip(self.params.iter()) {
            let (a, b) = (p.lower.ln(), p.upper.ln());
            *wi = a + (b - a) * logistic(*wi);
        }
        debug_assert_eq!(w.len(), self.dimension());
        w
    }

    /// The length of w: the parameters and the nuisance offsets.
    fn dimension(&self) -> usize {
        self.params.len()
            + OFFSETS_PER_SEGMENT * self.starts.len()
            + if self.fit_angles { ANGLE_OFFSETS } else { 0 }
    }

    /// z at w.
    fn z_of_w(&self, w: &[f64]) -> Vec<f64> {
        let mut z = w.to_vec();
        for (zi, (p, &wi)) in z.iter_mut().zip(self.params.iter().zip(w)) {
            let (a, b) = (p.lower.ln(), p.upper.ln());
            let s = ((wi - a) / (b - a)).clamp(1e-12, 1.0 - 1e-12);
            *zi = (s / (1.0 - s)).ln();
        }
        z.iter().map(|zi| zi + Z_ORIGIN).collect()
    }

    /// The state segment `k` starts from at w.
    fn start_of(&self, k: usize, w: &[f64]) -> LogRow {
        let at = self.params.len() + OFFSETS_PER_SEGMENT * k;
        let mut x = self.starts[k];
        let dp_offset_pa = w.get(at).copied().unwrap_or(0.0) * 1e5;
        x.dp_pa += dp_offset_pa;
        x.p_a_pa += 0.5 * dp_offset_pa;
        x.p_b_pa -= 0.5 * dp_offset_pa;
        x.omega_m_rad_s += w.get(at + 1).copied().unwrap_or(0.0);
        if k == 0 && self.fit_angles {
            let at = self.params.len() + OFFSETS_PER_SEGMENT * self.starts.len();
            x.alpha_p += w.get(at).copied().unwrap_or(0.0);
            x.alpha_m += w.get(at + 1).copied().unwrap_or(0.0);
        }
        x
    }

    /// The simulated channels at w, channel-major (NaN where the simulation
    /// did not get); the state (Δp in Pa, ω_M) each segment but the last
    /// ends in at the next one's first row; and why a segment stopped (it
    /// diverged, or the scenario refused θ).
    fn simulate(&self, w: &[f64]) -> Simulation {
        self.simulations.fetch_add(1, Ordering::Relaxed);
        let n = self.rows.len();
        let segments = self.starts.len();
        let mut out = Simulation {
            values: vec![vec![f64::NAN; n]; self.channels.len()],
            ends: vec![None; segments - 1],
            stopped: None,
        };
        let mut overrides = self.spec.overrides.clone();
        overrides.extend(
            self.params
                .iter()
                .zip(w)
                .map(|(p, u)| format!("{}={:e}", p.key, u.exp())),
        );
        let scenario = match self.spec.source.build(&overrides) {
            Ok(s) => s,
            Err(e) => {
                out.stopped = Some(e.to_string());
                return out;
            }
        };
        let plant = LogPlant::of(&scenario);
        let mut compare = Comparator::new(
            self.channels.clone(),
            self.scan.columns.speed,
            self.counts_per_rev,
        );
        let mut sim = LogSimulator::new(&plant, self.scan.drive, &self.start_of(0, w));
        for k in 0..segments {
            let (a, b) = (self.bounds[k], self.bounds[k + 1]);
            if k > 0 {
                sim.restart(&self.start_of(k, w));
            }
            let mut y = sim.outputs();
            let mut failed = None;
            for i in a..b {
                if self.cancelled() {
                    failed = Some(FitError::Cancelled.to_string());
                    break;
                }
                if i > a {
                    match sim.advance(&self.rows[i - 1], &self.rows[i]) {
                        Ok(next) => y = next,
                        Err(e) => {
                            failed = Some(e.to_string());
                            break;
                        }
                    }
                }
                let values = compare.compare(&self.rows[i], &y);
                for (c, (_, v)) in values.iter().take(self.channels.len()).enumerate() {
                    out.values[c][i] = *v;
                }
            }
            if failed.is_none() && k + 1 < segments {
                match sim.advance(&self.rows[b - 1], &self.rows[b]) {
                    Ok(end) => out.ends[k] = Some((end.dp_pa(), end.omega_m_rad_s)),
                    Err(e) => failed = Some(e.to_string()),
                }
            }
            if let Some(why) = failed {
                out.stopped.get_or_insert(why);
                // the next segment from a fresh plant (this one left physics)
                if k + 1 < segments {
                    sim = LogSimulator::new(&plant, self.scan.drive, &self.start_of(k + 1, w));
                    compare = Comparator::new(
                        self.channels.clone(),
                        self.scan.columns.speed,
                        self.counts_per_rev,
                    );
                } else {
                    break;
                }
            }
        }
        out
    }

    /// The residual vector at w: the channels', then each segment
    /// boundary's continuity defects of Δp and ω_M (in the channels'
    /// spreads, times the defect weight).
    fn residuals_at(&self, w: &[f64]) -> DVector<f64> {
        self.residuals_and_stop(w).0
    }

    /// [`Self::residuals_at`], and why the simulation stopped, if it did.
    fn residuals_and_stop(&self, w: &[f64]) -> (DVector<f64>, Option<String>) {
        let sim = self.simulate(w);
        let mut r = Vec::with_capacity(self.measured.iter().map(Vec::len).sum());
        for (c, meas) in self.measured.iter().enumerate() {
            for (k, &m) in meas.iter().enumerate() {
                if m.is_finite() {
                    let s = sim.values[c][k];
                    r.push(if s.is_finite() {
                        (s - m) / self.scale[c]
                    } else {
                        PENALTY
                    });
                }
            }
        }
        let (s_dp, s_w) = (self.scale_of(Channel::Dp), self.scale_of(Channel::Omega));
        for (k, end) in sim.ends.iter().enumerate() {
            let next = self.start_of(k + 1, w);
            match end {
                Some((dp, omega)) if dp.is_finite() && omega.is_finite() => {
                    r.push((dp - next.dp_pa) * 1e-5 / s_dp * self.defect_weight);
                    r.push((omega - next.omega_m_rad_s) / s_w * self.defect_weight);
                }
                _ => r.extend([PENALTY * self.defect_weight; 2]),
            }
        }
        (DVector::from_vec(r), sim.stopped)
    }

    /// The spread of a channel (1 where it is not compared).
    fn scale_of(&self, channel: Channel) -> f64 {
        self.channels
            .iter()
            .position(|&c| c == channel)
            .map_or(1.0, |i| self.scale[i])
    }

    /// ∂r/∂w by central differences, columns in parallel.
    fn jacobian_in_w(&self, w: &[f64]) -> DMatrix<f64> {
        self.jacobian_and_stop(w).0
    }

    /// [`Self::jacobian_in_w`], and why a simulation of a column stopped
    /// (the first column's that did), if one did.
    fn jacobian_and_stop(&self, w: &[f64]) -> (DMatrix<f64>, Option<String>) {
        let k = self.params.len();
        let state_offsets = OFFSETS_PER_SEGMENT * self.starts.len();
        let cols: Vec<(DVector<f64>, Option<String>)> = (0..w.len())
            .into_par_iter()
            .map(|j| {
                let h = match j.checked_sub(k) {
                    None => STEP_LOG,
                    Some(o) if o >= state_offsets => STEP_ANGLE,
                    Some(o) if o % OFFSETS_PER_SEGMENT == 0 => STEP_DP_BAR,
                    Some(_) => STEP_OMEGA_RAD_S,
                };
                let at = |sign: f64| {
                    let mut v = w.to_vec();
                    v[j] += sign * h;
                    self.residuals_and_stop(&v)
                };
                let ((up, s1), (down, s2)) = (at(1.0), at(-1.0));
                ((up - down) / (2.0 * h), s1.or(s2))
            })
            .collect();
        let stop = cols.iter().find_map(|(_, s)| s.clone());
        let columns: Vec<DVector<f64>> = cols.into_iter().map(|(c, _)| c).collect();
        (DMatrix::from_columns(&columns), stop)
    }
}

/// One simulation of the log (see [`Problem::simulate`]).
struct Simulation {
    values: Vec<Vec<f64>>,
    ends: Vec<Option<(f64, f64)>>,
    stopped: Option<String>,
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// The least-squares problem in z for the LM crate.
struct Search<'a> {
    problem: &'a Problem<'a>,
    z: DVector<f64>,
    best: std::cell::Cell<f64>,
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Search<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, z: &DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        if self.problem.cancelled() {
            return None;
        }
        let w = self.problem.w_of_z(self.z.as_slice());
        let r = self.problem.residuals_at(&w);
        let cost = 0.5 * r.norm_squared();
        if cost < self.best.get() {
            self.best.set(cost);
        }
        (self.problem.progress)(
            self.problem.simulations.load(Ordering::Relaxed),
            self.best.get(),
        );
        Some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        // ∂r/∂z = ∂r/∂u · du/dz, du/dz = (b − a) σ(z)(1 − σ(z)); the
        // offsets are z themselves
        let w = self.problem.w_of_z(self.z.as_slice());
        let mut j = self.problem.jacobian_in_w(&w);
        if self.problem.cancelled() {
            return None;
        }
        for (col, (p, &z)) in self.problem.params.iter().zip(self.z.iter()).enumerate() {
            let s = logistic(z - Z_ORIGIN);
            let du_dz = (p.upper.ln() - p.lower.ln()) * s * (1.0 - s);
            j.column_mut(col).scale_mut(du_dz);
        }
        Some(j)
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
        return Err(FitError::Log(ReplayError::Setup {
            log: scan.log.clone(),
            message: format!(
                "{} rows in the window, more than the {MAX_FIT_ROWS} a fit holds in memory: \
                 fit a window (--from-s, --to-s)",
                scan.rows
            ),
        }));
    }
    let rows = load_rows(&log_spec, &scan)?;
    let chans = channels(&scan.columns, scan.drive);
    // the measured channels, through the same comparator as the simulation
    let counts_per_rev = f64::from(scenario.sensors.encoder_counts_per_rev);
    let mut measured = vec![Vec::with_capacity(rows.len()); chans.len()];
    let mut compare = Comparator::new(chans.clone(), scan.columns.speed, counts_per_rev);
    let dummy = Simulated::default();
    for r in &rows {
        let v = compare.compare(r, &dummy);
        for (c, m) in measured.iter_mut().enumerate() {
            m.push(v[c].0);
        }
    }
    // s_c: the spread of the measured values (a constant channel weighs as 1 unit)
    let scale: Vec<f64> = measured
        .iter()
        .map(|m| {
            let mut s = FitStats::default();
            m.iter().for_each(|&v| s.push(v, v));
            s.std_dev().filter(|&d| d > 0.0).unwrap_or(1.0)
        })
        .collect();
    let (bounds, starts) = segments(spec.segments, &rows, &scan, counts_per_rev)?;
    let defect_weight = ((rows.len() / starts.len()) as f64).sqrt();
    let simulations = AtomicUsize::new(0);
    let problem = Problem {
        spec,
        params: &params,
        scan: &scan,
        rows: &rows,
        counts_per_rev,
        channels: chans.clone(),
        measured,
        scale,
        bounds,
        starts,
        defect_weight,
        // the angles are compared (and so fitted) only where the commands drive
        fit_angles: chans.contains(&Channel::AlphaP),
        simulations: &simulations,
        progress,
        cancel,
    };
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
    if let (Some(why), 1) = (&first.stopped, problem.starts.len()) {
        return Err(FitError::Start(format!(
            "{why} (multiple shooting, --segments N, follows a log that single shooting \
             cannot; or start closer with --set)"
        )));
    }
    let before = first.values;
    let mut search = Search {
        problem: &problem,
        z: DVector::from_vec(problem.z_of_w(&start)),
        best: std::cell::Cell::new(f64::INFINITY),
    };
    // MINPACK stops where its trust region has shrunk; a fresh one from
    // the estimate goes on while that still lowers the cost
    let mut cost = f64::INFINITY;
    let mut termination = String::new();
    for _ in 0..MAX_PASSES {
        let (done, report) = LevenbergMarquardt::new()
            .with_patience(PATIENCE)
            .with_stepbound(STEP_BOUND)
            .minimize(search);
        search = done;
        termination = termination_words(&report.termination);
        let improved = report.objective_function < cost * (1.0 - PASS_IMPROVEMENT);
        cost = cost.min(report.objective_function);
        if !improved || !report.termination.was_successful() {
            break;
        }
    }
    check(&problem)?;
    let w = problem.w_of_z(search.z.as_slice());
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
        simulations: simulations.load(Ordering::Relaxed),
        termination,
        lag_rows,
        residuals,
        series,
        warnings,
    })
}

/// The shooting segments of `rows`: their first rows (and the log's length
/// last), and the state each starts from (the first: the scan's; the others
/// estimated from their own first rows as the scan estimates the first).
fn segments(
    segments: usize,
    rows: &[LogRow],
    scan: &LogScan,
    counts_per_rev: f64,
) -> Result<(Vec<usize>, Vec<LogRow>), FitError> {
    let n = rows.len();
    let most = (n / MIN_SEGMENT_ROWS).clamp(1, MAX_SEGMENTS);
    if segments == 0 || segments > most {
        return Err(FitError::Param {
            param: format!("--segments {segments}"),
            message: format!(
                "between 1 (single shooting) and {most} for this log ({n} rows, at least \
                 {MIN_SEGMENT_ROWS} per segment, at most {MAX_SEGMENTS} segments)"
            ),
        });
    }
    let mut bounds: Vec<usize> = (0..segments).map(|k| k * n / segments).collect();
    bounds.push(n);
    let mut starts = vec![scan.initial];
    for &b in &bounds[1..segments] {
        let head = rows.get(b..).unwrap_or_default();
        let head = &head[..head.len().min(INITIAL_WINDOW_ROWS)];
        starts.push(initial_state(head, counts_per_rev).unwrap_or(rows[b]));
    }
    Ok((bounds, starts))
}

/// How MINPACK's search ended, in words.
fn termination_words(t: &levenberg_marquardt::TerminationReason) -> String {
    use levenberg_marquardt::TerminationReason as T;
    match t {
        T::Converged { ftol, xtol } => format!(
            "converged ({})",
            match (ftol, xtol) {
                (true, true) => "the cost and the parameters no longer change",
                (true, false) => "the cost no longer changes",
                _ => "the parameters no longer change",
            }
        ),
        T::Orthogonal => "converged (the gradient vanishes)".into(),
        T::ResidualsZero => "converged (the residuals are zero)".into(),
        T::LostPatience => format!(
            "stopped: {PATIENCE} simulations per parameter without converging (the \
             estimate is the best found)"
        ),
        other => format!("stopped: {other:?}"),
    }
}

/// The log's rows in the window, in memory (at most [`MAX_FIT_ROWS`]).
fn load_rows(spec: &LogSpec, scan: &LogScan) -> Result<Vec<LogRow>, ReplayError> {
    let mut rows = Vec::with_capacity(usize::try_from(scan.rows).unwrap_or(0));
    crate::replay::for_each_row(spec, |r| rows.push(*r))?;
    Ok(rows)
}

/// The estimate's uncertainty and warnings, the correlation matrix (of the
/// parameters; the initial offsets are marginalised), the lag L and the
/// number of residuals.
fn uncertainty(problem: &Problem, w: &[f64]) -> Uncertainty {
    let p = w.len();
    let n = problem.params.len();
    let r = problem.residuals_at(w);
    let (j, edge) = problem.jacobian_and_stop(w);
    let m = r.len();
    // the residual index ranges of each channel (rows with a measured value)
    let mut ranges = Vec::new();
    let mut at = 0;
    for meas in &problem.measured {
        let n = meas.iter().filter(|v| v.is_finite()).count();
        ranges.push(at..at + n);
        at += n;
    }
    // the continuity defects: each its own (no lag between them)
    ranges.extend((at..m).map(|i| i..i + 1));
    let lag = newey_west_lag(&r, &j, &ranges);
    let a = j.transpose() * &j;
    // the scores per log row, summed over the channels (the channels of a
    // row share its noise: Δp is p_A − p_B), then Newey–West over the rows;
    // each continuity defect a score of its own
    let rows = problem.rows.len();
    let mut scores = vec![DVector::<f64>::zeros(p); rows];
    let mut at = 0;
    for meas in &problem.measured {
        for (k, m) in meas.iter().enumerate() {
            if m.is_finite() {
                scores[k] += j.row(at).transpose() * r[at];
                at += 1;
            }
        }
    }
    let mut b = DMatrix::<f64>::zeros(p, p);
    for i in at..m {
        let g = j.row(i).transpose() * r[i];
        b.ger(1.0, &g, &g, 1.0);
    }
    for g in &scores {
        b.ger(1.0, g, g, 1.0);
    }
    let mut s = DMatrix::<f64>::zeros(p, p);
    for l in 1..=lag.min(rows.saturating_sub(1)) {
        let weight = 1.0 - l as f64 / (lag as f64 + 1.0);
        s.fill(0.0);
        for k in l..rows {
            s.ger(1.0, &scores[k], &scores[k - l], 1.0);
        }
        b += (&s + s.transpose()) * weight;
    }
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let a_inv = svd
        .pseudo_inverse(1e-12 * smax)
        .unwrap_or_else(|_| DMatrix::zeros(p, p));
    let cov = &a_inv * b * &a_inv;
    let se: Vec<f64> = (0..p).map(|i| cov[(i, i)].max(0.0).sqrt()).collect();
    let correlation: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|k| {
                    let d = se[i] * se[k];
                    if d > 0.0 {
                        (cov[(i, k)] / d).clamp(-1.0, 1.0)
                    } else if i == k {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    // flat directions of J in ln θ: the parameters that carry them
    let js = j.columns(0, n).clone_owned().svd(false, true);
    let jmax = js.singular_values.max();
    let mut flat = vec![false; n];
    if let Some(vt) = &js.v_t {
        for (i, &s) in js.singular_values.iter().enumerate() {
            if s <= 1e-8 * jmax {
                for (k, f) in flat.iter_mut().enumerate() {
                    *f |= vt[(i, k)].abs() > 0.3;
                }
            }
        }
    }
    let fitted = problem
        .params
        .iter()
        .enumerate()
        .map(|(i, param)| {
            let value = w[i].exp();
            let mut warnings = Vec::new();
            if flat[i] || !se[i].is_finite() {
                warnings.push(
                    "not identifiable from this log: the fit is flat in this parameter".into(),
                );
            } else if se[i] > MAX_RELATIVE_SE {
                warnings.push(format!(
                    "not identifiable from this log: its 95 % interval spans a factor of {:.1}",
                    (2.0 * 1.96 * se[i]).exp()
                ));
            }
            for (k, other) in problem.params.iter().enumerate() {
                if k != i && correlation[i][k].abs() > MAX_CORRELATION {
                    warnings.push(format!(
                        "strongly correlated with {} (ρ = {:.3}): the log determines a \
                         combination of the two, not each",
                        other.key, correlation[i][k]
                    ));
                }
            }
            let (lo, hi) = (param.lower, param.upper);
            if (value / lo).ln() < 1e-3 * (hi / lo).ln()
                || (hi / value).ln() < 1e-3 * (hi / lo).ln()
            {
                warnings.push(format!(
                    "at its bound [{lo:e}, {hi:e}]: widen the bounds (--params {}=LO:HI)",
                    param.key
                ));
            }
            let half = 1.96 * se[i];
            FittedParam {
                param: param.clone(),
                value,
                standard_error: value * se[i],
                interval_95: (value * (-half).exp(), value * half.exp()),
                warnings,
            }
        })
        .collect();
    Uncertainty {
        params: fitted,
        correlation,
        lag_rows: lag,
        residuals: m,
        edge,
    }
}

/// What [`uncertainty`] finds.
struct Uncertainty {
    params: Vec<FittedParam>,
    correlation: Vec<Vec<f64>>,
    lag_rows: usize,
    residuals: usize,
    /// Why a simulation next to the estimate stopped, if one did.
    edge: Option<String>,
}

/// Twice the lag beyond which every channel's residual autocorrelation
/// stays within ±0.1 (module docs; an encoder's difference quotient over M
/// rows correlates its residuals negatively at lag M), each channel's
/// residuals taken off their least-squares fit by its own columns of `j`
/// first (module docs: the part J_c (θ̂ − θ) that the estimate's error
/// leaves in them is smooth, and would pass for correlated noise).
fn newey_west_lag(r: &DVector<f64>, j: &DMatrix<f64>, ranges: &[std::ops::Range<usize>]) -> usize {
    let mut lag = 1;
    for range in ranges {
        let n = range.len();
        if n < 4 {
            continue;
        }
        let x = off_own_columns(
            &r.rows(range.start, n).clone_owned(),
            &j.rows(range.start, n).clone_owned(),
        );
        let mean = x.iter().sum::<f64>() / n as f64;
        let var: f64 = x.iter().map(|v| (v - mean).powi(2)).sum();
        if var <= 0.0 {
            continue;
        }
        let max_l = MAX_LAG_ROWS.min(n / 10).max(1);
        let mut last_high = 0;
        for l in 1..=max_l {
            // 50 lags in a row below the threshold: it has decayed
            if l > 2 * last_high + 50 {
                break;
            }
            let c: f64 = (l..n).map(|k| (x[k] - mean) * (x[k - l] - mean)).sum();
            if (c / var).abs() >= 0.1 {
                last_high = l;
            }
        }
        lag = lag.max(2 * last_high).min(max_l.max(1));
    }
    lag
}

/// `r` less its least-squares fit by the columns of `j` (by the SVD: a
/// column that is zero in this channel, or two that it does not tell
/// apart, fit nothing).
fn off_own_columns(r: &DVector<f64>, j: &DMatrix<f64>) -> Vec<f64> {
    let svd = j.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if smax.is_nan() || smax <= 0.0 {
        return r.iter().copied().collect();
    }
    let fitted = svd
        .solve(r, 1e-10 * smax)
        .map(|c| j * c)
        .unwrap_or_else(|_| DVector::zeros(r.len()));
    (r - fitted).iter().copied().collect()
}
