//! Gain tuning: a derivative-free optimiser (Nelder–Mead, `argmin`) on the
//! gains of one controller kind, against one cost, over a set of scenarios.
//!
//! Every kind is tuned the same way, which is what makes the comparison of
//! `hst compare` fair:
//!
//! * the gains are searched in log space (all are positive), starting from
//!   the kind's shipped tuned gains or from the scenarios' own gains
//!   ([`TuneStart`]) with a simplex of factor-2 steps, restarted from the
//!   best point whenever the simplex has converged, until the budget is
//!   spent;
//! * the cost of a gain set is the mean over the scenarios of
//!   J = IAE_ω/0.1 rad + IAE_Δp/(1 bar·s) + w_c (chatter_P + chatter_M),
//!   w_c = 0.002 s by default ([`CostWeights`]); a run that diverges at t
//!   costs 1000 (2 − t/T), so that the search still sees which way is better;
//! * the budget is the number of gain sets evaluated (each one run per
//!   scenario), the same for every kind;
//! * the result is written to the fewest significant digits, from four (a
//!   gain is not known better than that), whose cost is no worse than the
//!   search's best (J is rough in the gains under noise and switching, so
//!   four digits can cost several per cent); at 17 digits the gains are the
//!   search's own. The J that [`gains_fragment`] writes in its header is the
//!   J of the gains below it.
//!
//! The front end every controller shares (encoder speed estimator) is not
//! tuned; the observer gains are tuned for the kinds whose law uses the
//! observer's estimates.

use argmin::core::{CostFunction, Error, Executor};
use argmin::solver::neldermead::NelderMead;
use hst_scenario::{
    value_of, ControllerKind, EstimatorKind, Scenario, ScenarioError, ScenarioSource,
};
use hst_sim::error::RunError;
use hst_sim::metrics::{Metrics, MetricsAccumulator};
use hst_sim::runner::run_with;
use rayon::prelude::*;
use std::sync::Mutex;

/// Weights of the tuning cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostWeights {
    /// IAE of ω_M that counts as 1, rad.
    pub omega_iae_scale_rad: f64,
    /// IAE of Δp that counts as 1, bar·s.
    pub dp_iae_scale_bar_s: f64,
    /// Weight of the summed chattering indices, s.
    pub chatter_weight_s: f64,
    /// Weight of the RMS of e_Δp, 1/bar: the transients that IAE hardly
    /// sees (a leak's) weigh more (0: IAE only).
    pub dp_rms_weight_per_bar: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            omega_iae_scale_rad: 0.1,
            dp_iae_scale_bar_s: 1.0,
            chatter_weight_s: 0.002,
            dp_rms_weight_per_bar: 0.0,
        }
    }
}

/// The cost of a failed run.
pub const FAILED_RUN_COST: f64 = 1000.0;

impl std::fmt::Display for CostWeights {
    /// The cost as a formula, for the header of a gains fragment.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "J = mean over scenarios of IAE_w/{} rad + IAE_dp/({} bar s) + {} s (chatter_u_p + chatter_u_m)",
            self.omega_iae_scale_rad, self.dp_iae_scale_bar_s, self.chatter_weight_s
        )?;
        if self.dp_rms_weight_per_bar != 0.0 {
            write!(f, " + RMS_dp {}/bar", self.dp_rms_weight_per_bar)?;
        }
        Ok(())
    }
}

impl CostWeights {
    /// J of one run's metrics.
    pub fn cost(&self, m: &Metrics) -> f64 {
        let j = m.omega_iae / self.omega_iae_scale_rad
            + m.dp_iae / self.dp_iae_scale_bar_s
            + self.chatter_weight_s * (m.chatter_u_p_per_s + m.chatter_u_m_per_s)
            + self.dp_rms_weight_per_bar * m.dp_err_rms_bar;
        if j.is_finite() {
            j
        } else {
            FAILED_RUN_COST
        }
    }
}

/// The scenario keys tuned for a controller kind with the front end
/// `estimator`: the disturbance observer's rates only with the paper's
/// front end (the Kalman filter has none).
pub fn tuned_keys(kind: ControllerKind, estimator: EstimatorKind) -> Vec<&'static str> {
    kind_keys(kind)
        .iter()
        .copied()
        .filter(|k| estimator == EstimatorKind::Paper || !k.starts_with("controller.observer."))
        .collect()
}

/// Every scenario key a kind's law has.
fn kind_keys(kind: ControllerKind) -> &'static [&'static str] {
    const SMC: [&str; 6] = [
        "controller.smc.lambda_p_per_s",
        "controller.smc.lambda_m_per_s",
        "controller.smc.eta_p_bar_per_s2",
        "controller.smc.eta_m_rad_per_s3",
        "controller.smc.boundary_layer_p_bar_per_s",
        "controller.smc.boundary_layer_m_rad_per_s2",
    ];
    match kind {
        ControllerKind::SmcObserver | ControllerKind::OpenLoop => &[
            SMC[0],
            SMC[1],
            SMC[2],
            SMC[3],
            SMC[4],
            SMC[5],
            "controller.observer.s_b1_per_s",
            "controller.observer.s_b2_per_s",
        ],
        ControllerKind::Smc => &SMC,
        ControllerKind::InverseDynamics => &[
            SMC[0],
            SMC[1],
            "controller.observer.s_b1_per_s",
            "controller.observer.s_b2_per_s",
        ],
        ControllerKind::SuperTwisting => &[
            SMC[0],
            SMC[1],
            "controller.super_twisting.alpha_p_bar_per_s2",
            "controller.super_twisting.beta_p_bar_per_s3",
            "controller.super_twisting.alpha_m_rad_per_s3",
            "controller.super_twisting.beta_m_rad_per_s4",
            "controller.observer.s_b1_per_s",
            "controller.observer.s_b2_per_s",
        ],
        ControllerKind::PiScheduled => &[
            "controller.pi.kp_low",
            "controller.pi.kp_high",
            "controller.pi.ki_low_per_s",
            "controller.pi.ki_high_per_s",
            "controller.pi.pressure_damping_per_bar",
            "controller.pi.damping_filter_s",
        ],
    }
}

/// Why tuning could not start.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// A scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The kind cannot be tuned.
    #[error("controller kind `{0}` has no gains to tune")]
    NotTunable(&'static str),
    /// The budget is too small for the number of gains.
    #[error("a budget of {budget} gain sets is too small: {needed} are needed to start the simplex for {keys} gains")]
    BudgetTooSmall {
        /// Given.
        budget: usize,
        /// Needed.
        needed: usize,
        /// Number of tuned gains.
        keys: usize,
    },
    /// A scenario key to tune is not a positive number.
    #[error("`{0}` is not a positive number in the scenario; it cannot be tuned in log space")]
    BadStart(String),
    /// The chattering weight is negative or not finite.
    #[error("chattering weight {0}: must be a finite number of at least 0 (s)")]
    BadWeight(f64),
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimiser(String),
}

impl TuneError {
    /// Whether the error is the user's input (exit status 2) rather than a
    /// failure of the search.
    pub fn is_input(&self) -> bool {
        !matches!(self, Self::Optimiser(_))
    }
}

/// Where the search starts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TuneStart {
    /// The kind's shipped tuned gains (`gains/<kind>.toml`) on the scenarios.
    #[default]
    Shipped,
    /// The scenarios' own gains: for the built-in scenarios the defaults of
    /// `hst show`. The shipped gains in `gains/` are tuned from here.
    Scenario,
}

impl TuneStart {
    /// Every start, in order.
    pub const ALL: [TuneStart; 2] = [TuneStart::Shipped, TuneStart::Scenario];

    /// The name (`shipped`, `scenario`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Shipped => "shipped",
            Self::Scenario => "scenario",
        }
    }
}

/// What to tune.
#[derive(Clone, Debug)]
pub struct TuneSpec {
    /// The scenarios (with `base`/`include` resolved) the cost is averaged over.
    pub scenarios: Vec<ScenarioSource>,
    /// The kind whose gains are tuned.
    pub kind: ControllerKind,
    /// Where the search starts.
    pub start: TuneStart,
    /// Number of gain sets to evaluate.
    pub budget: usize,
    /// Overrides applied to every scenario (e.g. the noise seed).
    pub overrides: Vec<String>,
    /// The cost.
    pub weights: CostWeights,
}

/// The outcome of a tuning run.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneResult {
    /// The tuned keys and their best values, to [`Self::digits`] significant digits.
    pub gains: Vec<(String, f64)>,
    /// Significant digits of [`Self::gains`]: the fewest from four whose
    /// cost is no worse than [`Self::best_cost`].
    pub digits: usize,
    /// Cost at the start.
    pub initial_cost: f64,
    /// Best cost the search found (unrounded gains).
    pub best_cost: f64,
    /// Cost of [`Self::gains`] as written: what a scenario including them gets.
    pub cost: f64,
    /// Gain sets evaluated by the search (the evaluations of the rounded gains not counted).
    pub evaluations: usize,
}

impl TuneSpec {
    /// A scenario of the spec with the start's gains, then the overrides.
    fn scenario(
        &self,
        src: &ScenarioSource,
        overrides: &[String],
    ) -> Result<Scenario, ScenarioError> {
        match self.start {
            TuneStart::Shipped => src.with_tuned_gains(self.kind)?.build(overrides),
            TuneStart::Scenario => {
                let mut all = vec![format!("controller.kind={}", self.kind.name())];
                all.extend_from_slice(overrides);
                src.build(&all)
            }
        }
    }

    /// The cost of gains (`key`, value) on the spec's scenarios: the mean of
    /// J over them, with the spec's overrides below the gains.
    pub fn cost(&self, gains: &[(String, f64)]) -> f64 {
        let mut overrides = self.overrides.clone();
        overrides.extend(gains.iter().map(|(key, v)| format!("{key}={v:e}")));
        let costs: Vec<f64> = self
            .scenarios
            .par_iter()
            .map(|src| {
                let Ok(sc) = self.scenario(src, &overrides) else {
                    return FAILED_RUN_COST;
                };
                let mut acc = MetricsAccumulator::for_scenario(&sc);
                match run_with(&sc, |r| acc.push(r)) {
                    Ok(_) => self.weights.cost(&acc.finish()),
                    // the earlier a run fails, the worse: the search can still tell
                    Err(RunError::Diverged { t_s, .. }) => {
                        FAILED_RUN_COST * (2.0 - t_s / sc.duration_s)
                    }
                    Err(_) => 2.0 * FAILED_RUN_COST,
                }
            })
            .collect();
        costs.iter().sum::<f64>() / costs.len().max(1) as f64
    }
}

/// Fewest significant digits a gains fragment writes.
const MIN_DIGITS: usize = 4;
/// Significant digits that give back every `f64` exactly.
const EXACT_DIGITS: usize = 17;

/// `value` to `digits` significant digits (1 ≤ digits ≤ 17).
fn round_gain(value: f64, digits: usize) -> f64 {
    let decimals = digits.clamp(1, EXACT_DIGITS) - 1;
    format!("{value:.decimals$e}").parse().unwrap_or(value)
}

struct Evaluation<'a> {
    spec: &'a TuneSpec,
    keys: &'a [&'static str],
    start: Vec<f64>,
    record: &'a Mutex<Record>,
    progress: &'a (dyn Fn(usize, f64) + Sync),
}

#[derive(Default)]
struct Record {
    evaluations: usize,
    best: Option<(Vec<f64>, f64)>,
    first_cost: Option<f64>,
}

impl Evaluation<'_> {
    fn gains(&self, x: &[f64]) -> Vec<(String, f64)> {
        self.keys
            .iter()
            .zip(&self.start)
            .zip(x)
            .map(|((key, x0), xi)| (key.to_string(), x0 * xi.exp()))
            .collect()
    }
}

impl CostFunction for Evaluation<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        {
            let rec = self.record.lock().map_err(|_| Error::msg("poisoned"))?;
            if rec.evaluations >= self.spec.budget {
                return Err(Error::msg("budget exhausted"));
            }
        }
        let j = self.spec.cost(&self.gains(x));
        let mut rec = self.record.lock().map_err(|_| Error::msg("poisoned"))?;
        rec.evaluations += 1;
        rec.first_cost.get_or_insert(j);
        if rec.best.as_ref().is_none_or(|(_, b)| j < *b) {
            rec.best = Some((x.clone(), j));
        }
        let best = rec.best.as_ref().map(|b| b.1).unwrap_or(j);
        (self.progress)(rec.evaluations, best);
        Ok(j)
    }
}

/// Tunes the gains of `spec.kind`; `progress(evaluations, best_cost)` is
/// called after every evaluation. Deterministic: the same spec gives the
/// same result, whatever the thread count.
pub fn tune(
    spec: &TuneSpec,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<TuneResult, TuneError> {
    if spec.kind == ControllerKind::OpenLoop {
        return Err(TuneError::NotTunable("open-loop"));
    }
    for w in [
        spec.weights.chatter_weight_s,
        spec.weights.dp_rms_weight_per_bar,
    ] {
        if !(w.is_finite() && w >= 0.0) {
            return Err(TuneError::BadWeight(w));
        }
    }
    // every scenario is checked now, so that bad input is reported before the search
    let mut first = None;
    for src in &spec.scenarios {
        let sc = spec.scenario(src, &spec.overrides)?;
        first.get_or_insert(sc);
    }
    let first = first.ok_or_else(|| TuneError::Optimiser("no scenario".into()))?;
    let keys = tuned_keys(spec.kind, first.controller.estimator);
    let needed = 2 * (keys.len() + 1);
    if spec.budget < needed {
        return Err(TuneError::BudgetTooSmall {
            budget: spec.budget,
            needed,
            keys: keys.len(),
        });
    }
    let mut start = Vec::with_capacity(keys.len());
    for key in &keys {
        match value_of(&first, key) {
            Some(v) if v > 0.0 && v.is_finite() => start.push(v),
            _ => return Err(TuneError::BadStart(key.to_string())),
        }
    }
    // Nelder–Mead in log space, restarted from the best point with a fresh
    // simplex (factor-2 steps along each axis) whenever it has converged,
    // until the budget is spent: every kind uses its whole budget.
    let n = keys.len();
    let record = Mutex::new(Record::default());
    let mut centre = vec![0.0; n];
    loop {
        let used = record
            .lock()
            .map_err(|_| TuneError::Optimiser("poisoned".into()))?
            .evaluations;
        // argmin evaluates the n + 1 vertices before its first iteration
        if spec.budget - used < 2 * (n + 1) {
            break;
        }
        let mut simplex = vec![centre.clone()];
        for i in 0..n {
            let mut v = centre.clone();
            v[i] += std::f64::consts::LN_2;
            simplex.push(v);
        }
        let eval = Evaluation {
            spec,
            keys: &keys,
            start: start.clone(),
            record: &record,
            progress,
        };
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-6)
            .map_err(|e| TuneError::Optimiser(e.to_string()))?;
        // A search ends when the simplex has converged, or with the "budget
        // exhausted" error of the cost function: both are normal ends.
        let outcome = Executor::new(eval, solver)
            .configure(|s| s.max_iters(spec.budget as u64))
            .run();
        if let Err(e) = outcome {
            if !e.to_string().contains("budget exhausted") {
                return Err(TuneError::Optimiser(e.to_string()));
            }
        }
        let rec = record
            .lock()
            .map_err(|_| TuneError::Optimiser("poisoned".into()))?;
        match &rec.best {
            Some((x, _)) => centre = x.clone(),
            None => break,
        }
    }
    let rec = record
        .into_inner()
        .map_err(|_| TuneError::Optimiser("poisoned".into()))?;
    let (x, best_cost) = rec
        .best
        .ok_or_else(|| TuneError::Optimiser("nothing evaluated".into()))?;
    let best: Vec<(&str, f64)> = keys
        .iter()
        .zip(&start)
        .zip(&x)
        .map(|((k, x0), xi)| (*k, x0 * xi.exp()))
        .collect();
    // the fewest digits that lose nothing; at EXACT_DIGITS the gains are
    // the search's best itself, so the loop ends there at the latest
    let mut digits = MIN_DIGITS;
    let (gains, cost) = loop {
        let gains: Vec<(String, f64)> = best
            .iter()
            .map(|(k, v)| (k.to_string(), round_gain(*v, digits)))
            .collect();
        let cost = spec.cost(&gains);
        if cost <= best_cost || digits >= EXACT_DIGITS {
            break (gains, cost);
        }
        digits += 1;
    };
    Ok(TuneResult {
        cost,
        gains,
        digits,
        initial_cost: rec.first_cost.unwrap_or(best_cost),
        best_cost,
        evaluations: rec.evaluations,
    })
}

/// The header line that states the cost of the gains below it, as
/// [`gains_fragment`] writes it and [`stated_costs`] reads it back.
const COST_LINE: &str = "J at the start -> with the gains below:";

/// The tuned gains as a TOML fragment a scenario can include
/// (`include = ["file.toml"]`), with a header saying how they were obtained:
/// `command` (how to repeat it), the start, the cost formula, the cost at
/// the start and with the gains as written, the tuned keys.
pub fn gains_fragment(spec: &TuneSpec, result: &TuneResult, command: &str) -> String {
    let kind = spec.kind;
    let mut root = toml::Table::new();
    let mut controller = toml::Table::new();
    controller.insert("kind".into(), toml::Value::String(kind.name().into()));
    for (key, value) in &result.gains {
        let parts: Vec<&str> = key.split('.').collect();
        // keys are controller.<section>.<name>
        if let [_, section, name] = parts[..] {
            let entry = controller
                .entry(section.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = entry {
                t.insert(name.to_string(), toml::Value::Float(*value));
            }
        }
    }
    root.insert("controller".into(), toml::Value::Table(controller));
    let body = toml::to_string(&root).unwrap_or_default();
    let start = match spec.start {
        TuneStart::Shipped => "the shipped tuned gains",
        TuneStart::Scenario => "the scenarios' own gains",
    };
    let header = format!(
        "Tuned gains of `{}`, written by `hst tune`:\n\
         {command}\n\
         Nelder-Mead in log space from {start}, {} gain sets, each run on every scenario.\n\
         {}\n\
         {COST_LINE} {:.4} -> {:.4} (search best {:.4}; gains to {} significant digits).\n\
         Tuned keys: {}",
        kind.name(),
        result.evaluations,
        spec.weights,
        result.initial_cost,
        result.cost,
        result.best_cost,
        result.digits,
        result
            .gains
            .iter()
            .map(|(k, _)| k.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    );
    let mut out = String::new();
    for line in header.lines() {
        out.push_str("# ");
        out.push_str(line);
        out.push('\n');
    }
    out.push_str(&body);
    out
}

/// The costs a gains fragment's header states: (at the start, with its gains).
pub fn stated_costs(fragment: &str) -> Option<(f64, f64)> {
    let line = fragment
        .lines()
        .find_map(|l| l.strip_prefix("# ")?.strip_prefix(COST_LINE))?;
    let mut words = line.split_whitespace();
    let start = words.next()?.parse().ok()?;
    words.next().filter(|w| *w == "->")?;
    let with_gains = words.next()?.parse().ok()?;
    Some((start, with_gains))
}

/// Writes a gains fragment to `path` atomically, creating its folder.
pub fn write_fragment(path: &std::path::Path, fragment: &str) -> std::io::Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        hst_io::files::create_dir_all(parent)?;
    }
    hst_io::atomic::write_atomic(path, fragment.as_bytes())
}
