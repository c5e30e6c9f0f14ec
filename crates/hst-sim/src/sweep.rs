//! Campaigns: Monte Carlo draws and grids over any scenario key (`hst sweep`).
//!
//! A sweep runs one scenario many times, each run with other values of some
//! of its keys, keeps the metrics of every run (never a trace), and sums them
//! up: how often does the controller stay within its bounds over a box of
//! uncertain parameters, and where in the box is it worst?
//!
//! # The spec
//!
//! ```toml
//! description = "what the campaign is for"   # optional
//! scenario = "paper"          # a built-in scenario or a file (relative to the spec's folder)
//! controller = "pi-scheduled" # optional: that kind's shipped tuned gains, below `set` and `vary`
//! runs = 2000                 # Monte Carlo draws per grid point (omit: one run per point)
//! seed = 7                    # the campaign seed (default 1)
//! set = ["duration_s=5.0"]    # optional: fixed overrides, as `hst run --set`
//!
//! [vary]                      # any scenario key, as a quoted dotted key or as nested tables
//! "truth.scale.vehicle_mass_kg" = { uniform = [0.8, 1.5] }        # lo ≤ hi
//! "truth.scale.pump_time_constant_s" = { log_uniform = [0.3, 3.0] } # 0 < lo ≤ hi
//! "sensors.pressure_noise_std_bar" = { normal = [0.1, 0.03] }     # mean, std ≥ 0
//! "controller.sample_time_s" = { grid = [0.0005, 0.001, 0.002] }  # any TOML scalars
//!
//! [bounds]                    # optional: metric = upper bound, for the fraction within
//! omega_err_max_rad_s = 0.5
//! dp_err_max_bar = 2.0
//! ```
//!
//! Unknown keys, distributions or metrics, bad bounds of a distribution, and
//! a varied key the scenario does not have (found by building the scenario
//! once with the key at its centre: the mid-point, the geometric mean, the
//! mean, the first grid value) are [`SweepError::Spec`] errors naming the
//! spec and the key. So is a grid value, or the centre of the box, that does
//! not give a valid scenario. A random draw that gives an invalid scenario
//! (a normal draw below zero for a positive key) is a run with status
//! `invalid`, not an error of the spec.
//!
//! Grid values are applied as written (`4096` stays an integer, `"sign"` a
//! string). Random draws are applied as `{:e}` floats, which round-trip; a
//! key that only takes integers (`sensors.encoder_counts_per_rev`) gets the
//! draw rounded to the nearest integer.
//!
//! # Runs, indices and seeds
//!
//! With grid keys g₁ … g_m of n₁ … n_m values (in the spec's order) and D
//! draws (`runs`, default 1), the campaign has n₁ ⋯ n_m · D runs. Run `i`
//! is draw `d = i mod D` of grid point `g = i div D`, and the grid point is
//! read in mixed radix with the *last* grid key varying fastest. Every run
//! is a pure function of (spec, `i`):
//!
//! * its seed is [`run_seed`]`(seed, i)` = SplitMix64(seed ⊕ i·0x9E3779B97F4A7C15);
//! * a ChaCha8 generator seeded with it gives first the run's noise seed
//!   (`sensors.seed`, 63 bits) and then one draw per random key, in the
//!   spec's order (uniform: one 53-bit number u ∈ [0, 1); log-uniform: the
//!   same in log space; normal: Box–Muller from two);
//! * its overrides are `sensors.seed=…`, then `set`, then the varied keys
//!   (so a `set` or `vary` of `sensors.seed` wins), on the scenario with the
//!   `controller`'s tuned gains.
//!
//! So the results depend neither on the thread count nor on the order in
//! which runs finish, nor on interruptions or shards.
//!
//! # Files
//!
//! The output folder holds:
//!
//! * `spec.toml`: the spec as given; `scenario.toml`: the resolved scenario
//!   with every varied key at its centre (`hst run` reruns it);
//! * `campaign.json`: what resume and merge check: the number of runs, the
//!   shard, FNV-1a hashes of the spec's text and of `scenario.toml`;
//! * `runs.csv`: one line per run: `index, seed, <varied keys>, status,
//!   <metrics of metrics.json except from_s>, error`, where `seed` is the
//!   run's `sensors.seed` and status is `ok`, `diverged` (the simulation
//!   left physics), `invalid` (the drawn scenario is invalid) or `failed`;
//!   the metrics are empty and `error` says why unless the status is `ok`.
//!   During a campaign every finished run appends one complete line (a
//!   single write to the kernel, so a killed process leaves at most a
//!   partial last line); completion order may differ from index order. When
//!   every run is done the file is rewritten sorted by index (temporary file,
//!   rename), and is then the same bytes whatever the thread count,
//!   interruptions or sharding;
//! * `summary.json` ([`Summary`]), when every run is done: per metric min,
//!   median, mean, p95 (linear interpolation between order statistics), max
//!   and the index of the worst run over the `ok` runs; the counts per
//!   status; per bound the runs within it (value ≤ bound) as a fraction of
//!   *all* runs (a failed run is outside), and the runs within every bound.
//!
//! Figures are drawn by `hst_report::sweep_figures` from [`SweepRuns`].
//!
//! # Resume
//!
//! [`run_sweep`] with `resume` on a folder of the same campaign (same spec
//! text, same resolved scenario, same shard; else [`SweepError::Campaign`])
//! keeps every complete line of `runs.csv`, discards a partial last line,
//! and runs the missing indices only; it ends with every run exactly once.
//! Without `resume` a folder that is not empty is refused. `resume` on a
//! missing or empty folder starts the campaign, so a batch job can always
//! pass it. A cancel flag (Ctrl-C) stops starting runs; those in progress
//! finish and are written.
//!
//! # Shards
//!
//! [`Shard`] `K/N` (1-based) runs the indices `i` with `i mod N = K − 1`;
//! its folder holds only those rows (and its own `summary.json`). [`merge`]
//! checks that the shards come from the same campaign, that all N are
//! there, each once and complete, and writes the folder an unsharded run
//! would have written, byte for byte.

use crate::metrics::MetricsAccumulator;
use crate::runner::{run_with, RunError};
use crate::scenario::{ControllerKind, Scenario, ScenarioError, ScenarioSource, BUILTIN};
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;
use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

pub use crate::metrics::{metric_values, METRIC_NAMES, N_METRICS};

/// The position of a metric in [`METRIC_NAMES`].
pub fn metric_index(name: &str) -> Option<usize> {
    METRIC_NAMES.iter().position(|m| *m == name)
}

/// The built-in sweeps (`sweeps/*.toml`, embedded): name, spec text.
pub const BUILTIN_SWEEPS: [(&str, &str); 5] = [
    (
        "paper-box-smc-observer",
        include_str!("../../../sweeps/paper-box-smc-observer.toml"),
    ),
    (
        "paper-box-smc",
        include_str!("../../../sweeps/paper-box-smc.toml"),
    ),
    (
        "paper-box-inverse-dynamics",
        include_str!("../../../sweeps/paper-box-inverse-dynamics.toml"),
    ),
    (
        "paper-box-super-twisting",
        include_str!("../../../sweeps/paper-box-super-twisting.toml"),
    ),
    (
        "paper-box-pi-scheduled",
        include_str!("../../../sweeps/paper-box-pi-scheduled.toml"),
    ),
];

/// The spec text of a built-in sweep.
pub fn builtin_sweep(name: &str) -> Option<&'static str> {
    BUILTIN_SWEEPS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
}

/// Campaigns larger than this are refused (a typo in `runs`, most likely).
pub const MAX_RUNS: u64 = 1_000_000_000;

/// The golden-ratio increment of SplitMix64.
const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function of `x` (Steele, Lea, Flood 2014).
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(GOLDEN);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` of a campaign: SplitMix64(seed ⊕ index·φ), φ =
/// 0x9E3779B97F4A7C15. It depends on nothing else.
pub fn run_seed(campaign_seed: u64, index: u64) -> u64 {
    splitmix64(campaign_seed ^ index.wrapping_mul(GOLDEN))
}

// ---------------------------------------------------------------------------
// Errors.

/// Why a campaign could not be run or merged.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The spec is wrong (bad input: exit status 2).
    #[error("{source_name}: {message}")]
    Spec {
        /// The spec file or built-in name.
        source_name: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// The output folder does not fit the request: not empty without
    /// resume, another campaign, shards that do not fit (bad input: exit 2).
    #[error("{dir}: {message}")]
    Campaign {
        /// The folder.
        dir: String,
        /// What is wrong and what to do.
        message: String,
    },
    /// A file could not be read or written.
    #[error("cannot {action} {path}: {source}")]
    Io {
        /// read, write, create, …
        action: &'static str,
        /// The file or folder.
        path: String,
        /// The cause.
        #[source]
        source: io::Error,
    },
    /// A file of the campaign is damaged (not a partial last line: that is
    /// discarded on resume).
    #[error("{path}, line {line}: {message}")]
    Corrupt {
        /// The file.
        path: String,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

impl SweepError {
    /// Whether the user's input is at fault (exit status 2).
    pub fn is_input(&self) -> bool {
        matches!(self, SweepError::Spec { .. } | SweepError::Campaign { .. })
    }
}

fn io_err(action: &'static str, path: &Path) -> impl FnOnce(io::Error) -> SweepError {
    let path = path.display().to_string();
    move |source| SweepError::Io {
        action,
        path,
        source,
    }
}

fn campaign_err(dir: &Path, message: impl Into<String>) -> SweepError {
    SweepError::Campaign {
        dir: dir.display().to_string(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------
// The spec.

/// How a varied key takes its values.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// `{ uniform = [lo, hi] }`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `{ log_uniform = [lo, hi] }`: uniform in ln x.
    LogUniform {
        /// Lower end, > 0.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// `{ normal = [mean, std] }`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, ≥ 0.
        std: f64,
    },
    /// `{ grid = [v, …] }`: every value, as written.
    Grid(Vec<toml::Value>),
}

impl Distribution {
    /// The value the key is checked with: mid-point, geometric mean, mean,
    /// first grid value.
    fn centre(&self) -> f64 {
        match *self {
            Distribution::Uniform { lo, hi } => 0.5 * (lo + hi),
            Distribution::LogUniform { lo, hi } => (lo * hi).sqrt(),
            Distribution::Normal { mean, .. } => mean,
            Distribution::Grid(_) => f64::NAN,
        }
    }

    fn check(&self) -> Result<(), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match *self {
            Distribution::Uniform { lo, hi } => {
                if !finite(&[lo, hi]) || lo > hi {
                    return Err(format!("uniform = [{lo}, {hi}]: needs finite lo ≤ hi"));
                }
            }
            Distribution::LogUniform { lo, hi } => {
                if !finite(&[lo, hi]) || lo <= 0.0 || lo > hi {
                    return Err(format!(
                        "log_uniform = [{lo}, {hi}]: needs finite 0 < lo ≤ hi"
                    ));
                }
            }
            Distribution::Normal { mean, std } => {
                if !finite(&[mean, std]) || std < 0.0 {
                    return Err(format!(
                        "normal = [{mean}, {std}]: needs a finite mean and std ≥ 0"
                    ));
                }
            }
            Distribution::Grid(ref values) => {
                if values.is_empty() {
                    return Err("grid = []: needs at least one value".into());
                }
                for v in values {
                    if matches!(v, toml::Value::Array(_) | toml::Value::Table(_)) {
                        return Err(format!(
                            "grid value {v}: must be a number, string or boolean"
                        ));
                    }
                    if let toml::Value::Float(f) = v {
                        if !f.is_finite() {
                            return Err(format!("grid value {f}: must be finite"));
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

/// `[vary]`: dotted keys to distributions, in the order of the spec.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Vary(pub Vec<(String, Distribution)>);

/// A node of `[vary]` while it is read: a distribution, a table of them
/// (dotted keys written as nested tables), or something else.
enum VaryNode {
    Leaf(Distribution),
    Table(Vec<(String, Distribution)>),
    Other(&'static str),
}

const DISTRIBUTIONS: &str = "{ uniform = [lo, hi] }, { log_uniform = [lo, hi] }, { normal = [mean, std] } or { grid = [v, ...] }";

struct VaryVisitor;

impl<'de> Visitor<'de> for VaryVisitor {
    type Value = VaryNode;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a distribution: {DISTRIBUTIONS}")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<VaryNode, A::Error> {
        let mut leaf: Option<Distribution> = None;
        let mut entries = Vec::new();
        let mut n = 0;
        while let Some(key) = map.next_key::<String>()? {
            n += 1;
            let pair = |v: [f64; 2]| (v[0], v[1]);
            let dist = match key.as_str() {
                "uniform" => {
                    let (lo, hi) = pair(map.next_value()?);
                    Some(Distribution::Uniform { lo, hi })
                }
                "log_uniform" => {
                    let (lo, hi) = pair(map.next_value()?);
                    Some(Distribution::LogUniform { lo, hi })
                }
                "normal" => {
                    let (mean, std) = pair(map.next_value()?);
                    Some(Distribution::Normal { mean, std })
                }
                "grid" => Some(Distribution::Grid(map.next_value()?)),
                _ => None,
            };
            match dist {
                Some(d) => leaf = Some(d),
                None => match map.next_value::<VaryNode>()? {
                    VaryNode::Leaf(d) => entries.push((key, d)),
                    VaryNode::Table(sub) => {
                        entries.extend(sub.into_iter().map(|(k, d)| (format!("{key}.{k}"), d)))
                    }
                    VaryNode::Other("an array") => {
                        return Err(de::Error::custom(format!(
                            "unknown distribution `{key}`: expected {DISTRIBUTIONS}"
                        )))
                    }
                    VaryNode::Other(what) => {
                        return Err(de::Error::custom(format!(
                            "`{key}` = {what}: expected a distribution, {DISTRIBUTIONS}"
                        )))
                    }
                },
            }
        }
        match leaf {
            Some(d) if n == 1 => Ok(VaryNode::Leaf(d)),
            Some(_) => Err(de::Error::custom(format!(
                "a distribution is a table with exactly one key: {DISTRIBUTIONS}"
            ))),
            None if n == 0 => Err(de::Error::custom(format!(
                "an empty table: expected {DISTRIBUTIONS}"
            ))),
            None => Ok(VaryNode::Table(entries)),
        }
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<VaryNode, A::Error> {
        while seq.next_element::<IgnoredAny>()?.is_some() {}
        Ok(VaryNode::Other("an array"))
    }

    fn visit_bool<E>(self, _: bool) -> Result<VaryNode, E> {
        Ok(VaryNode::Other("a boolean"))
    }

    fn visit_i64<E>(self, _: i64) -> Result<VaryNode, E> {
        Ok(VaryNode::Other("a number"))
    }

    fn visit_u64<E>(self, _: u64) -> Result<VaryNode, E> {
        Ok(VaryNode::Other("a number"))
    }

    fn visit_f64<E>(self, _: f64) -> Result<VaryNode, E> {
        Ok(VaryNode::Other("a number"))
    }

    fn visit_str<E>(self, _: &str) -> Result<VaryNode, E> {
        Ok(VaryNode::Other("a string"))
    }
}

impl<'de> Deserialize<'de> for VaryNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(VaryVisitor)
    }
}

impl<'de> Deserialize<'de> for Vary {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_map(VaryVisitor)? {
            VaryNode::Table(entries) => Ok(Vary(entries)),
            VaryNode::Leaf(_) => Err(de::Error::custom(
                "[vary] holds scenario keys, e.g. \"truth.scale.vehicle_mass_kg\" = { uniform = [0.9, 1.3] }",
            )),
            VaryNode::Other(what) => Err(de::Error::custom(format!("is {what}, not a table"))),
        }
    }
}

fn default_seed() -> u64 {
    1
}

/// A sweep spec as written (see the module documentation).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// What the campaign is for.
    #[serde(default)]
    pub description: String,
    /// A built-in scenario name or a file, relative to the spec's folder.
    pub scenario: String,
    /// A closed-loop kind whose shipped tuned gains go on the scenario.
    #[serde(default)]
    pub controller: Option<String>,
    /// Draws per grid point (default 1).
    #[serde(default)]
    pub runs: Option<u64>,
    /// The campaign seed.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Fixed overrides, `key=value` as `hst run --set`.
    #[serde(default)]
    pub set: Vec<String>,
    /// The varied keys.
    #[serde(default)]
    pub vary: Vary,
    /// Upper bounds on metrics.
    #[serde(default)]
    pub bounds: BTreeMap<String, f64>,
}

fn line_of(text: &str, byte: usize) -> usize {
    text.as_bytes()[..byte.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl SweepSpec {
    /// Parses a spec; errors name `source_name`, the line and the key.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Self, SweepError> {
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let mut message = String::new();
            if let Some(span) = inner.span() {
                message.push_str(&format!("line {}: ", line_of(text, span.start)));
            }
            if path != "." && !path.is_empty() {
                message.push_str(&format!("key `{path}`: "));
            }
            message.push_str(inner.message().trim_end());
            SweepError::Spec {
                source_name: source_name.to_string(),
                message,
            }
        })
    }
}

// ---------------------------------------------------------------------------
// The layout of a campaign's files, which needs the spec only.

/// How a varied key is laid out on a figure's axis.
#[derive(Clone, Debug, PartialEq)]
pub enum AxisScale {
    /// Uniform or normal: linear bins.
    Linear,
    /// Log-uniform: logarithmic bins.
    Log,
    /// Grid: one bin per value, labelled as in `runs.csv`, in the spec's order.
    Categories(Vec<String>),
}

/// A varied key as the figures see it.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyAxis {
    /// The dotted key.
    pub name: String,
    /// Its scale.
    pub scale: AxisScale,
}

/// The columns of `runs.csv`, the axes of the figures and the bounds: what
/// the spec alone determines.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The varied keys, in the spec's order.
    pub keys: Vec<KeyAxis>,
    /// (metric, upper bound), in the order of [`METRIC_NAMES`].
    pub bounds: Vec<(String, f64)>,
}

impl Layout {
    fn of(spec: &SweepSpec) -> Self {
        Layout {
            keys: spec
                .vary
                .0
                .iter()
                .map(|(name, d)| KeyAxis {
                    name: name.clone(),
                    scale: match d {
                        Distribution::Uniform { .. } | Distribution::Normal { .. } => {
                            AxisScale::Linear
                        }
                        Distribution::LogUniform { .. } => AxisScale::Log,
                        Distribution::Grid(values) => {
                            AxisScale::Categories(values.iter().map(value_text).collect())
                        }
                    },
                })
                .collect(),
            bounds: METRIC_NAMES
                .iter()
                .filter_map(|m| spec.bounds.get(*m).map(|b| (m.to_string(), *b)))
                .collect(),
        }
    }

    /// The header of `runs.csv`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["index".to_string(), "seed".to_string()];
        h.extend(self.keys.iter().map(|k| k.name.clone()));
        h.push("status".into());
        h.extend(METRIC_NAMES.iter().map(|m| m.to_string()));
        h.push("error".into());
        h
    }
}

/// A float as `runs.csv` writes it: shortest round-trip form, in exponent
/// form when very small or very large.
pub fn float_text(v: f64) -> String {
    let a = v.abs();
    if v != 0.0 && a.is_finite() && !(1e-4..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A TOML scalar as `runs.csv` writes it (strings without quotes).
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => one_line(s),
        toml::Value::Float(f) => float_text(*f),
        other => other.to_string(),
    }
}

fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

// ---------------------------------------------------------------------------
// A campaign.

#[derive(Clone, Debug)]
struct Key {
    name: String,
    dist: Distribution,
    /// A random key that takes integers only: draws are rounded.
    integer: bool,
}

/// A validated campaign: the spec with its scenario resolved.
#[derive(Clone, Debug)]
pub struct Sweep {
    name: String,
    text: String,
    spec: SweepSpec,
    layout: Layout,
    source: ScenarioSource,
    keys: Vec<Key>,
    draws: u64,
    total: u64,
    centre_toml: String,
}

/// What run `index` gets.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInputs {
    /// The run index.
    pub index: u64,
    /// [`run_seed`] of the run.
    pub run_seed: u64,
    /// The noise seed derived from it (`sensors.seed` unless `set`/`vary` give one).
    pub sensors_seed: u64,
    /// One value per varied key, in the spec's order.
    pub values: Vec<toml::Value>,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunStatus {
    /// Ran to the end; the metrics are there.
    Ok,
    /// The simulation left physics (non-finite state, Δp beyond relief).
    Diverged,
    /// The drawn values give an invalid scenario.
    Invalid,
    /// Anything else (controller configuration rejected, a panic).
    Failed,
}

impl RunStatus {
    /// Every status, in the order of `summary.json`.
    pub const ALL: [RunStatus; 4] = [
        RunStatus::Ok,
        RunStatus::Diverged,
        RunStatus::Invalid,
        RunStatus::Failed,
    ];

    /// As written in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            RunStatus::Ok => "ok",
            RunStatus::Diverged => "diverged",
            RunStatus::Invalid => "invalid",
            RunStatus::Failed => "failed",
        }
    }

    fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// One line of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// The run index.
    pub index: u64,
    /// The run's `sensors.seed`.
    pub seed: u64,
    /// The varied values as written in `runs.csv`, in the spec's order.
    pub values: Vec<String>,
    /// How it ended.
    pub status: RunStatus,
    /// The metrics ([`METRIC_NAMES`]) when the status is `ok`.
    pub metrics: Option<[f64; N_METRICS]>,
    /// Why it failed; empty when ok.
    pub error: String,
}

impl RunRow {
    fn fields(&self) -> Vec<String> {
        let mut f = Vec::with_capacity(self.values.len() + N_METRICS + 4);
        f.push(self.index.to_string());
        f.push(self.seed.to_string());
        f.extend(self.values.iter().cloned());
        f.push(self.status.name().to_string());
        match &self.metrics {
            Some(m) => f.extend(m.iter().map(|v| float_text(*v))),
            None => f.extend(std::iter::repeat_n(String::new(), N_METRICS)),
        }
        f.push(one_line(&self.error));
        f
    }

    /// The line of `runs.csv`, with its newline.
    pub fn csv_line(&self) -> Vec<u8> {
        csv_line(&self.fields())
    }
}

fn csv_line(fields: &[String]) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::with_capacity(256));
    // Writing into a Vec cannot fail.
    let _ = w.write_record(fields);
    w.into_inner().unwrap_or_default()
}

/// A finished campaign (or shard) as read back from `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRuns {
    /// Keys and bounds.
    pub layout: Layout,
    /// Every row, sorted by index.
    pub rows: Vec<RunRow>,
}

impl Sweep {
    /// A built-in sweep by name.
    pub fn builtin(name: &str) -> Option<Result<Self, SweepError>> {
        builtin_sweep(name).map(|text| Self::from_toml(text, name, None))
    }

    /// A spec file; its `scenario`, if a file, is looked up beside it.
    pub fn file(path: &Path) -> Result<Self, SweepError> {
        let text = fs::read_to_string(path).map_err(|e| SweepError::Spec {
            source_name: path.display().to_string(),
            message: format!("cannot read the spec: {e}"),
        })?;
        Self::from_toml(&text, &path.display().to_string(), path.parent())
    }

    /// Parses and validates a spec; `dir` is where a scenario file is looked up.
    pub fn from_toml(text: &str, name: &str, dir: Option<&Path>) -> Result<Self, SweepError> {
        let spec = SweepSpec::from_toml(text, name)?;
        let err = |message: String| SweepError::Spec {
            source_name: name.to_string(),
            message,
        };
        let scenario_err = |what: &str, e: ScenarioError| err(format!("{what}: {e}"));

        let source = match ScenarioSource::builtin(&spec.scenario) {
            Some(s) => s.map_err(|e| scenario_err("`scenario`", e))?,
            None => {
                let path = match dir {
                    Some(d) if !Path::new(&spec.scenario).is_absolute() => d.join(&spec.scenario),
                    _ => PathBuf::from(&spec.scenario),
                };
                if !path.is_file() {
                    let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
                    return Err(err(format!(
                        "`scenario` = \"{}\": neither a built-in scenario ({}) nor a file ({})",
                        spec.scenario,
                        names.join(", "),
                        path.display()
                    )));
                }
                // Named as written in the spec, so that the rows' error
                // messages do not depend on the folder hst runs in.
                let text = fs::read_to_string(&path)
                    .map_err(|e| err(format!("`scenario`: cannot read {}: {e}", path.display())))?;
                ScenarioSource::from_toml(&text, &spec.scenario, path.parent())
                    .map_err(|e| scenario_err("`scenario`", e))?
            }
        };
        let source = match &spec.controller {
            None => source,
            Some(c) => {
                let kind = ControllerKind::from_name(c)
                    .filter(|k| *k != ControllerKind::OpenLoop)
                    .ok_or_else(|| {
                        let names: Vec<&str> = ControllerKind::CLOSED_LOOP
                            .iter()
                            .map(|k| k.name())
                            .collect();
                        err(format!(
                            "`controller` = \"{c}\": not a closed-loop kind (one of {})",
                            names.join(", ")
                        ))
                    })?;
                source
                    .with_tuned_gains(kind)
                    .map_err(|e| scenario_err("`controller`", e))?
            }
        };
        if spec.runs == Some(0) {
            return Err(err(
                "`runs` = 0: needs at least one draw (or omit it for a pure grid)".into(),
            ));
        }
        for (key, bound) in &spec.bounds {
            if metric_index(key).is_none() {
                return Err(err(format!(
                    "[bounds] `{key}`: not a metric (one of {})",
                    METRIC_NAMES.join(", ")
                )));
            }
            if !bound.is_finite() {
                return Err(err(format!("[bounds] `{key}` = {bound}: must be finite")));
            }
        }
        // The fixed overrides alone: a malformed entry or an unknown key.
        if let Err(e) = source.build(&spec.set) {
            if !matches!(e, ScenarioError::Invalid { .. }) {
                return Err(scenario_err("`set`", e));
            }
        }

        let mut keys: Vec<Key> = Vec::new();
        for (name, dist) in &spec.vary.0 {
            if keys.iter().any(|k| &k.name == name) {
                return Err(err(format!("[vary] `{name}` is given twice")));
            }
            dist.check()
                .map_err(|m| err(format!("[vary] `{name}`: {m}")))?;
            // Does the key exist, with this type? Build with it alone at its centre.
            let try_value = |v: &str| {
                let mut o = spec.set.clone();
                o.push(format!("{name}={v}"));
                match source.build(&o) {
                    Ok(_) | Err(ScenarioError::Invalid { .. }) => Ok(()),
                    Err(e) => Err(e),
                }
            };
            let mut integer = false;
            match dist {
                Distribution::Grid(values) => {
                    for v in values {
                        try_value(&v.to_string())
                            .map_err(|e| err(format!("[vary] `{name}`: grid value {v}: {e}")))?;
                    }
                }
                _ => {
                    let c = dist.centre();
                    if let Err(e) = try_value(&format!("{c:e}")) {
                        if try_value(&format!("{}", c.round() as i64)).is_ok() {
                            integer = true;
                        } else {
                            return Err(err(format!("[vary] `{name}`: {e}")));
                        }
                    }
                }
            }
            keys.push(Key {
                name: name.clone(),
                dist: dist.clone(),
                integer,
            });
        }

        let mut total: u64 = spec.runs.unwrap_or(1);
        for k in &keys {
            if let Distribution::Grid(v) = &k.dist {
                total = total.saturating_mul(v.len() as u64);
            }
        }
        if total > MAX_RUNS {
            return Err(err(format!(
                "{total} runs: more than {MAX_RUNS} (check `runs` and the grids)"
            )));
        }

        let mut sweep = Sweep {
            name: name.to_string(),
            text: text.to_string(),
            layout: Layout::of(&spec),
            draws: spec.runs.unwrap_or(1),
            spec,
            source,
            keys,
            total,
            centre_toml: String::new(),
        };
        // Every key at its centre, and each grid value with the others there.
        let centre = sweep.centre_values();
        let centre_sc = sweep
            .source
            .build(&sweep.overrides(0, &centre))
            .map_err(|e| {
                err(format!(
                    "the scenario with every varied key at its centre ({}): {e}",
                    sweep.describe(&centre)
                ))
            })?;
        for (j, k) in sweep.keys.iter().enumerate() {
            if let Distribution::Grid(values) = &k.dist {
                for v in values.iter().skip(1) {
                    let mut vals = centre.clone();
                    vals[j] = v.clone();
                    sweep
                        .source
                        .build(&sweep.overrides(0, &vals))
                        .map_err(|e| {
                            err(format!(
                            "[vary] `{}`: grid value {v} with the other keys at their centre: {e}",
                            k.name
                        ))
                        })?;
                }
            }
        }
        // Nothing here may depend on how the spec was named on the command
        // line: the file's hash identifies the campaign across machines.
        sweep.centre_toml = format!(
            "# The scenario of this sweep with every varied key at its centre{}.\n{}",
            if sweep.keys.is_empty() {
                String::new()
            } else {
                format!(" ({})", sweep.describe(&centre))
            },
            centre_sc.to_toml()
        );
        Ok(sweep)
    }

    fn centre_values(&self) -> Vec<toml::Value> {
        self.keys
            .iter()
            .map(|k| match &k.dist {
                Distribution::Grid(v) => v[0].clone(),
                d => self.random_value(k, d.centre()),
            })
            .collect()
    }

    fn random_value(&self, key: &Key, x: f64) -> toml::Value {
        if key.integer {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(x)
        }
    }

    fn describe(&self, values: &[toml::Value]) -> String {
        self.keys
            .iter()
            .zip(values)
            .map(|(k, v)| format!("{} = {}", k.name, value_text(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The overrides of a run: its noise seed, `set`, the varied values.
    fn overrides(&self, sensors_seed: u64, values: &[toml::Value]) -> Vec<String> {
        let mut o = Vec::with_capacity(1 + self.spec.set.len() + values.len());
        o.push(format!("sensors.seed={sensors_seed}"));
        o.extend(self.spec.set.iter().cloned());
        for (k, v) in self.keys.iter().zip(values) {
            let text = match v {
                toml::Value::Float(f) => format!("{f:e}"),
                other => other.to_string(),
            };
            o.push(format!("{}={text}", k.name));
        }
        o
    }

    /// The name it was loaded under (built-in name or file).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The spec as parsed.
    pub fn spec(&self) -> &SweepSpec {
        &self.spec
    }

    /// The spec's text, as given.
    pub fn spec_text(&self) -> &str {
        &self.text
    }

    /// Keys and bounds.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Runs in the whole campaign.
    pub fn total_runs(&self) -> u64 {
        self.total
    }

    /// Grid points (1 without grid keys).
    pub fn grid_points(&self) -> u64 {
        self.total / self.draws
    }

    /// Draws per grid point.
    pub fn draws(&self) -> u64 {
        self.draws
    }

    /// `scenario.toml`: the resolved scenario with every key at its centre.
    pub fn centre_toml(&self) -> &str {
        &self.centre_toml
    }

    /// What run `index` gets (see the module documentation for the order).
    pub fn run_inputs(&self, index: u64) -> RunInputs {
        let seed = run_seed(self.spec.seed, index);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // TOML integers are i64: 63 bits.
        let sensors_seed = rng.next_u64() >> 1;
        let mut g = index / self.draws;
        let mut grid_pick = vec![0usize; self.keys.len()];
        for (j, k) in self.keys.iter().enumerate().rev() {
            if let Distribution::Grid(v) = &k.dist {
                let n = v.len() as u64;
                grid_pick[j] = (g % n) as usize;
                g /= n;
            }
        }
        let mut unit = || (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        let values = self
            .keys
            .iter()
            .zip(&grid_pick)
            .map(|(k, &pick)| match k.dist {
                Distribution::Grid(ref v) => v[pick].clone(),
                Distribution::Uniform { lo, hi } => {
                    self.random_value(k, (lo + (hi - lo) * unit()).clamp(lo, hi))
                }
                Distribution::LogUniform { lo, hi } => {
                    let (a, b) = (lo.ln(), hi.ln());
                    self.random_value(k, (a + (b - a) * unit()).exp().clamp(lo, hi))
                }
                Distribution::Normal { mean, std } => {
                    let u1 = 1.0 - unit(); // (0, 1]
                    let u2 = unit();
                    let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
                    self.random_value(k, mean + std * z)
                }
            })
            .collect();
        RunInputs {
            index,
            run_seed: seed,
            sensors_seed,
            values,
        }
    }

    /// The scenario of run `index`, as it runs (for `hst run` of one run).
    pub fn scenario_of(&self, index: u64) -> Result<Scenario, ScenarioError> {
        let inputs = self.run_inputs(index);
        self.source
            .build(&self.overrides(inputs.sensors_seed, &inputs.values))
    }

    /// Runs run `index` (metrics only, no trace). Never fails: a failure is
    /// a row with its status and error.
    pub fn run_one(&self, index: u64) -> RunRow {
        let inputs = self.run_inputs(index);
        let values: Vec<String> = inputs.values.iter().map(value_text).collect();
        let mut row = RunRow {
            index,
            seed: inputs.sensors_seed,
            values,
            status: RunStatus::Ok,
            metrics: None,
            error: String::new(),
        };
        let sc = match self
            .source
            .build(&self.overrides(inputs.sensors_seed, &inputs.values))
        {
            Ok(sc) => sc,
            Err(e) => {
                row.status = RunStatus::Invalid;
                row.error = e.to_string();
                return row;
            }
        };
        row.seed = sc.sensors.seed;
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut acc = MetricsAccumulator::new(sc.metrics.from_s);
            run_with(&sc, |r| acc.push(r)).map(|_| acc.finish())
        }));
        match outcome {
            Ok(Ok(m)) => row.metrics = Some(metric_values(&m)),
            Ok(Err(e)) => {
                row.status = match e {
                    RunError::Diverged { .. } => RunStatus::Diverged,
                    _ => RunStatus::Failed,
                };
                row.error = e.to_string();
            }
            Err(panic) => {
                row.status = RunStatus::Failed;
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                row.error = format!("panic: {what}");
            }
        }
        row
    }
}

// ---------------------------------------------------------------------------
// Shards.

/// A slice of a campaign: `K/N` runs the indices i with i mod N = K − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// K, 1-based.
    pub index: u64,
    /// N.
    pub count: u64,
}

impl Shard {
    /// The whole campaign, `1/1`.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: expected K/N with 1 ≤ K ≤ N, e.g. 3/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u64 = k.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether run `i` belongs to this shard.
    pub fn contains(&self, i: u64) -> bool {
        i % self.count == self.index - 1
    }

    /// The runs of this shard in a campaign of `total`.
    pub fn len(&self, total: u64) -> u64 {
        let first = self.index - 1;
        if first >= total {
            0
        } else {
            (total - first).div_ceil(self.count)
        }
    }

    /// Whether this shard has no run in a campaign of `total`.
    pub fn is_empty(&self, total: u64) -> bool {
        self.len(total) == 0
    }

    /// The indices of this shard, in order.
    pub fn indices(&self, total: u64) -> impl Iterator<Item = u64> {
        (self.index - 1..total).step_by(self.count as usize)
    }

    /// The position of index `i` among [`Shard::indices`].
    fn slot(&self, i: u64) -> usize {
        (i / self.count) as usize
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

// ---------------------------------------------------------------------------
// The campaign folder.

/// `campaign.json`: what resume and merge check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    format: u32,
    hst_sim_version: String,
    total_runs: u64,
    shard: String,
    spec_fnv1a64: String,
    scenario_fnv1a64: String,
}

const FORMAT: u32 = 1;

/// FNV-1a, 64 bit: to tell two texts apart, not against an adversary.
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl CampaignFile {
    fn of(sweep: &Sweep, shard: Shard) -> Self {
        CampaignFile {
            format: FORMAT,
            hst_sim_version: env!("CARGO_PKG_VERSION").to_string(),
            total_runs: sweep.total,
            shard: shard.to_string(),
            spec_fnv1a64: fnv1a64(sweep.text.as_bytes()),
            scenario_fnv1a64: fnv1a64(sweep.centre_toml.as_bytes()),
        }
    }

    fn text(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(CAMPAIGN_FILE);
        let text = fs::read_to_string(&path).map_err(io_err("read", &path))?;
        serde_json::from_str(&text).map_err(|e| SweepError::Corrupt {
            path: path.display().to_string(),
            line: e.line() as u64,
            message: e.to_string(),
        })
    }
}

/// File names in a campaign folder.
pub const RUNS_FILE: &str = "runs.csv";
/// See the module documentation.
pub const SUMMARY_FILE: &str = "summary.json";
/// See the module documentation.
pub const SPEC_FILE: &str = "spec.toml";
/// See the module documentation.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// See the module documentation.
pub const CAMPAIGN_FILE: &str = "campaign.json";

/// [`crate::atomic::write_atomic`], the error naming the file.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    crate::atomic::write_atomic(path, bytes).map_err(io_err("write", path))
}

fn dir_entries(dir: &Path) -> Result<Vec<String>, SweepError> {
    match fs::read_dir(dir) {
        Ok(rd) => {
            let mut names = Vec::new();
            for e in rd {
                let e = e.map_err(io_err("read", dir))?;
                names.push(e.file_name().to_string_lossy().into_owned());
            }
            names.sort();
            Ok(names)
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(e) => Err(io_err("read", dir)(e)),
    }
}

/// The rows of a `runs.csv` that are complete, and whether a partial last
/// line was left out.
struct ReadRuns {
    rows: Vec<RunRow>,
    partial: bool,
}

fn parse_row(rec: &csv::StringRecord, layout: &Layout) -> Result<RunRow, String> {
    let nk = layout.keys.len();
    let expected = nk + N_METRICS + 4;
    if rec.len() != expected {
        return Err(format!("{} fields, expected {expected}", rec.len()));
    }
    let index: u64 = rec[0]
        .parse()
        .map_err(|_| format!("index `{}` is not a run index", &rec[0]))?;
    let seed: u64 = rec[1]
        .parse()
        .map_err(|_| format!("seed `{}` is not a seed", &rec[1]))?;
    let values = (0..nk).map(|j| rec[2 + j].to_string()).collect();
    let status = RunStatus::from_name(&rec[2 + nk])
        .ok_or_else(|| format!("status `{}` is unknown", &rec[2 + nk]))?;
    let metrics = if status == RunStatus::Ok {
        let mut m = [0.0; N_METRICS];
        for (j, v) in m.iter_mut().enumerate() {
            let s = &rec[3 + nk + j];
            *v = s
                .parse()
                .map_err(|_| format!("{} = `{s}` is not a number", METRIC_NAMES[j]))?;
        }
        Some(m)
    } else {
        None
    };
    Ok(RunRow {
        index,
        seed,
        values,
        status,
        metrics,
        error: rec[expected - 1].to_string(),
    })
}

/// Reads `runs.csv`: its header must be the layout's; rows must belong to
/// the shard; a duplicate index must repeat the same row.
fn read_runs(
    path: &Path,
    layout: &Layout,
    shard: Shard,
    total: u64,
) -> Result<ReadRuns, SweepError> {
    let bytes = fs::read(path).map_err(io_err("read", path))?;
    let complete = bytes
        .iter()
        .rposition(|&b| b == b'\n')
        .map(|p| p + 1)
        .unwrap_or(0);
    let corrupt = |line: u64, message: String| SweepError::Corrupt {
        path: path.display().to_string(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(&bytes[..complete]);
    let mut records = reader.records();
    let header: Vec<String> = match records.next() {
        Some(Ok(h)) => h.iter().map(str::to_string).collect(),
        Some(Err(e)) => return Err(corrupt(1, e.to_string())),
        None => return Err(corrupt(1, "no header".into())),
    };
    if header != layout.header() {
        return Err(corrupt(
            1,
            format!(
                "the header is `{}`, expected `{}` (written by another spec or version?)",
                header.join(","),
                layout.header().join(",")
            ),
        ));
    }
    let mut seen: Vec<Option<usize>> = vec![None; shard.len(total) as usize];
    let mut rows: Vec<RunRow> = Vec::new();
    for rec in records {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            corrupt(line, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let row = parse_row(&rec, layout).map_err(|m| corrupt(line, m))?;
        if row.index >= total || !shard.contains(row.index) {
            return Err(corrupt(
                line,
                format!(
                    "run {} is not in {} of a campaign of {total} runs",
                    row.index,
                    if shard == Shard::WHOLE {
                        "the runs".to_string()
                    } else {
                        format!("shard {shard}")
                    }
                ),
            ));
        }
        let slot = shard.slot(row.index);
        match seen[slot] {
            Some(i) if rows[i] == row => {}
            Some(_) => {
                return Err(corrupt(
                    line,
                    format!("run {} appears twice, with different results", row.index),
                ))
            }
            None => {
                seen[slot] = Some(rows.len());
                rows.push(row);
            }
        }
    }
    Ok(ReadRuns {
        rows,
        partial: complete < bytes.len(),
    })
}

fn runs_bytes(layout: &Layout, rows: &[RunRow]) -> Vec<u8> {
    let mut out = csv_line(&layout.header());
    for r in rows {
        out.extend(r.csv_line());
    }
    out
}

/// How far a campaign is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepProgress {
    /// Runs of the shard done (including those found on resume).
    pub done: u64,
    /// Runs of the shard.
    pub total: u64,
    /// Of the done runs, those that did not end `ok`.
    pub failed: u64,
}

/// How to run a campaign.
pub struct SweepOptions<'a> {
    /// The output folder.
    pub out: &'a Path,
    /// Continue a campaign in `out` (see the module documentation).
    pub resume: bool,
    /// The slice to run.
    pub shard: Shard,
    /// Set it to stop starting runs (Ctrl-C); the runs in progress are written.
    pub cancel: Option<&'a AtomicBool>,
    /// Called once before the first run and after every run.
    pub progress: Option<&'a (dyn Fn(SweepProgress) + Sync)>,
}

/// How a campaign ended.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepOutcome {
    /// Every run of the shard is done; `runs.csv` is sorted, `summary.json` written.
    Complete {
        /// The rows, sorted.
        runs: SweepRuns,
        /// Its summary.
        summary: Summary,
        /// Runs run by this call (the rest were there already).
        ran: u64,
    },
    /// Cancelled; continue with `resume`.
    Interrupted {
        /// Runs of the shard done and written.
        done: u64,
        /// Runs of the shard.
        total: u64,
    },
}

/// Runs (or continues) a campaign in `opts.out` on the current rayon pool.
pub fn run_sweep(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepOutcome, SweepError> {
    let dir = opts.out;
    let shard = opts.shard;
    let expected = CampaignFile::of(sweep, shard);
    let entries = dir_entries(dir)?;
    let runs_path = dir.join(RUNS_FILE);
    let layout = &sweep.layout;
    let own = |n: &str| n == SPEC_FILE || n == SCENARIO_FILE || n.starts_with('.');
    let fresh = if entries.is_empty() {
        true
    } else if !opts.resume {
        return Err(campaign_err(
            dir,
            "is not empty: to continue the campaign there, add --resume; to start a new one, choose another --out",
        ));
    } else if !entries.iter().any(|n| n == CAMPAIGN_FILE) {
        if entries.iter().all(|n| own(n)) {
            true // a start that was cut short before campaign.json
        } else {
            return Err(campaign_err(
                dir,
                "is not the folder of an hst sweep (no campaign.json): choose another --out",
            ));
        }
    } else {
        let found = CampaignFile::read(dir)?;
        if found.spec_fnv1a64 != expected.spec_fnv1a64 || found.total_runs != expected.total_runs {
            return Err(campaign_err(
                dir,
                format!(
                    "was started with another spec (its copy is {}): --resume needs the same spec; to run this one, choose another --out",
                    dir.join(SPEC_FILE).display()
                ),
            ));
        }
        if found.scenario_fnv1a64 != expected.scenario_fnv1a64 {
            return Err(campaign_err(
                dir,
                format!(
                    "the spec resolves to another scenario than when the campaign started (see {}): a scenario file, the shipped gains or hst changed; start a new campaign with another --out",
                    dir.join(SCENARIO_FILE).display()
                ),
            ));
        }
        if found.shard != expected.shard {
            return Err(campaign_err(
                dir,
                format!(
                    "holds shard {} of the campaign, not {}: resume it with --shard {}",
                    found.shard, expected.shard, found.shard
                ),
            ));
        }
        if found != expected {
            return Err(campaign_err(
                dir,
                format!(
                    "was written by another version of hst (campaign.json: {found:?}); start a new campaign with another --out"
                ),
            ));
        }
        false
    };
    if fresh {
        fs::create_dir_all(dir).map_err(io_err("create", dir))?;
        write_atomic(&dir.join(SPEC_FILE), sweep.text.as_bytes())?;
        write_atomic(&dir.join(SCENARIO_FILE), sweep.centre_toml.as_bytes())?;
        write_atomic(&dir.join(CAMPAIGN_FILE), expected.text().as_bytes())?;
    } else {
        for (file, text) in [
            (SPEC_FILE, &sweep.text),
            (SCENARIO_FILE, &sweep.centre_toml),
        ] {
            if !dir.join(file).exists() {
                write_atomic(&dir.join(file), text.as_bytes())?;
            }
        }
    }
    let total = sweep.total;
    let shard_total = shard.len(total);
    let existing = if runs_path.exists() {
        let found = read_runs(&runs_path, layout, shard, total)?;
        if found.partial {
            // Cut the partial last line before appending to the file.
            let mut rows = found.rows.clone();
            rows.sort_by_key(|r| r.index);
            write_atomic(&runs_path, &runs_bytes(layout, &rows))?;
        }
        found.rows
    } else {
        write_atomic(&runs_path, &runs_bytes(layout, &[]))?;
        Vec::new()
    };
    let mut have = vec![false; shard_total as usize];
    let mut failed = 0;
    for r in &existing {
        have[shard.slot(r.index)] = true;
        failed += u64::from(r.status != RunStatus::Ok);
    }
    let missing: Vec<u64> = shard
        .indices(total)
        .filter(|&i| !have[shard.slot(i)])
        .collect();
    let done = AtomicU64::new(existing.len() as u64);
    let failed = AtomicU64::new(failed);
    let report = || {
        if let Some(p) = opts.progress {
            p(SweepProgress {
                done: done.load(Ordering::Relaxed),
                total: shard_total,
                failed: failed.load(Ordering::Relaxed),
            });
        }
    };
    report();

    enum Stop {
        Cancelled,
        Io(io::Error),
    }
    let file = OpenOptions::new()
        .append(true)
        .open(&runs_path)
        .map_err(io_err("open", &runs_path))?;
    let file = Mutex::new(file);
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::SeqCst));
    let outcome = missing.par_iter().try_for_each(|&i| {
        if cancelled() {
            return Err(Stop::Cancelled);
        }
        let row = sweep.run_one(i);
        let line = row.csv_line();
        {
            let mut f = file.lock().unwrap_or_else(|p| p.into_inner());
            // One write of a whole line: a kill leaves at most a partial last line.
            f.write_all(&line).map_err(Stop::Io)?;
        }
        failed.fetch_add(u64::from(row.status != RunStatus::Ok), Ordering::Relaxed);
        done.fetch_add(1, Ordering::Relaxed);
        report();
        Ok(())
    });
    let file = file.into_inner().unwrap_or_else(|p| p.into_inner());
    file.sync_all().map_err(io_err("write", &runs_path))?;
    drop(file);
    match outcome {
        Err(Stop::Io(e)) => return Err(io_err("write", &runs_path)(e)),
        Err(Stop::Cancelled) => {
            return Ok(SweepOutcome::Interrupted {
                done: done.load(Ordering::Relaxed),
                total: shard_total,
            })
        }
        Ok(()) => {}
    }
    let runs = finish(dir, layout, shard, total)?;
    let summary = Summary::of(&runs);
    write_atomic(&dir.join(SUMMARY_FILE), summary.json().as_bytes())?;
    Ok(SweepOutcome::Complete {
        runs,
        summary,
        ran: missing.len() as u64,
    })
}

/// Reads a complete `runs.csv` back and rewrites it sorted by index.
fn finish(dir: &Path, layout: &Layout, shard: Shard, total: u64) -> Result<SweepRuns, SweepError> {
    let path = dir.join(RUNS_FILE);
    let found = read_runs(&path, layout, shard, total)?;
    let expected = shard.len(total);
    if found.partial || found.rows.len() as u64 != expected {
        return Err(campaign_err(
            dir,
            format!(
                "{} of {expected} runs in {RUNS_FILE}{}: continue with --resume",
                found.rows.len(),
                if found.partial {
                    " and a partial line"
                } else {
                    ""
                }
            ),
        ));
    }
    let mut rows = found.rows;
    rows.sort_by_key(|r| r.index);
    write_atomic(&path, &runs_bytes(layout, &rows))?;
    Ok(SweepRuns {
        layout: layout.clone(),
        rows,
    })
}

/// Reads the finished campaign in `dir` (any shard), without running anything.
pub fn read_campaign(dir: &Path) -> Result<(SweepSpec, SweepRuns, Shard), SweepError> {
    let cf = CampaignFile::read(dir)?;
    let spec_path = dir.join(SPEC_FILE);
    let text = fs::read_to_string(&spec_path).map_err(io_err("read", &spec_path))?;
    if fnv1a64(text.as_bytes()) != cf.spec_fnv1a64 {
        return Err(campaign_err(
            dir,
            format!("{SPEC_FILE} does not match {CAMPAIGN_FILE} (edited?)"),
        ));
    }
    let spec = SweepSpec::from_toml(&text, &spec_path.display().to_string())?;
    let layout = Layout::of(&spec);
    let shard = Shard::parse(&cf.shard).map_err(|m| SweepError::Corrupt {
        path: dir.join(CAMPAIGN_FILE).display().to_string(),
        line: 1,
        message: m,
    })?;
    let runs_path = dir.join(RUNS_FILE);
    let found = read_runs(&runs_path, &layout, shard, cf.total_runs)?;
    let expected = shard.len(cf.total_runs);
    if found.partial || found.rows.len() as u64 != expected {
        return Err(campaign_err(
            dir,
            format!(
                "is not complete: {} of the {expected} runs of shard {shard} in {RUNS_FILE}; finish it with `hst sweep {} --out {} --shard {shard} --resume`",
                found.rows.len(),
                SPEC_FILE,
                dir.display()
            ),
        ));
    }
    let mut rows = found.rows;
    rows.sort_by_key(|r| r.index);
    Ok((spec, SweepRuns { layout, rows }, shard))
}

/// Combines the folders of shards `1/N` … `N/N` of one campaign into `out`
/// (missing or empty): the folder an unsharded run writes, byte for byte.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(SweepRuns, Summary), SweepError> {
    let Some(first) = shards.first() else {
        return Err(campaign_err(out, "no shard folders to merge"));
    };
    if !dir_entries(out)?.is_empty() {
        return Err(campaign_err(
            out,
            "is not empty: merge writes a new campaign folder; choose another --out",
        ));
    }
    let reference = CampaignFile::read(first)?;
    let mut seen: BTreeMap<u64, &PathBuf> = BTreeMap::new();
    let mut rows: Vec<RunRow> = Vec::new();
    let mut layout = None;
    let mut count = 0;
    for dir in shards {
        let cf = CampaignFile::read(dir)?;
        let same = CampaignFile {
            shard: reference.shard.clone(),
            ..cf.clone()
        };
        if same != reference {
            return Err(campaign_err(
                dir,
                format!(
                    "is not a shard of the same campaign as {} (another spec, scenario, size or hst version)",
                    first.display()
                ),
            ));
        }
        let (_, runs, shard) = read_campaign(dir)?;
        if count == 0 {
            count = shard.count;
        } else if shard.count != count {
            return Err(campaign_err(
                dir,
                format!("holds shard {shard}, but another folder holds a shard of {count}"),
            ));
        }
        if let Some(other) = seen.insert(shard.index, dir) {
            return Err(campaign_err(
                dir,
                format!("holds shard {shard}, as does {}", other.display()),
            ));
        }
        layout.get_or_insert(runs.layout);
        rows.extend(runs.rows);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(campaign_err(
            out,
            format!("shards {} are missing", missing.join(", ")),
        ));
    }
    let layout = layout.unwrap_or(Layout {
        keys: Vec::new(),
        bounds: Vec::new(),
    });
    rows.sort_by_key(|r| r.index);
    if rows.len() as u64 != reference.total_runs
        || rows.iter().enumerate().any(|(i, r)| r.index != i as u64)
    {
        return Err(campaign_err(
            out,
            "the shards do not add up to every run exactly once",
        ));
    }
    fs::create_dir_all(out).map_err(io_err("create", out))?;
    for file in [SPEC_FILE, SCENARIO_FILE] {
        let src = first.join(file);
        let bytes = fs::read(&src).map_err(io_err("read", &src))?;
        write_atomic(&out.join(file), &bytes)?;
    }
    let whole = CampaignFile {
        shard: Shard::WHOLE.to_string(),
        ..reference
    };
    write_atomic(&out.join(CAMPAIGN_FILE), whole.text().as_bytes())?;
    write_atomic(&out.join(RUNS_FILE), &runs_bytes(&layout, &rows))?;
    let runs = SweepRuns { layout, rows };
    let summary = Summary::of(&runs);
    write_atomic(&out.join(SUMMARY_FILE), summary.json().as_bytes())?;
    Ok((runs, summary))
}

// ---------------------------------------------------------------------------
// The summary.

/// A map serialised in the order of its entries.
#[derive(Clone, Debug, PartialEq)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

/// One metric over the `ok` runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricStats {
    /// Smallest.
    pub min: f64,
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// 95th percentile (linear interpolation between order statistics).
    pub p95: f64,
    /// Largest.
    pub max: f64,
    /// The run with the largest value (the first such).
    pub worst_index: u64,
}

/// Runs within a bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoundStats {
    /// The bound.
    pub bound: f64,
    /// Runs with metric ≤ bound.
    pub within: u64,
    /// `within` / all runs (failed runs count as outside); none without runs.
    pub fraction: Option<f64>,
}

/// Runs within every bound.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WithinAll {
    /// Runs within every bound.
    pub within: u64,
    /// As a fraction of all runs.
    pub fraction: Option<f64>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// All runs.
    pub runs: u64,
    /// Runs that ended `ok`.
    pub ok: u64,
    /// Runs that did not.
    pub failed: u64,
    /// Runs per status.
    pub status: Ordered<u64>,
    /// Per metric over the ok runs (none without ok runs).
    pub metrics: Ordered<Option<MetricStats>>,
    /// Per bound of the spec.
    pub bounds: Ordered<BoundStats>,
    /// Runs within every bound (none without bounds).
    pub within_all_bounds: Option<WithinAll>,
}

/// The `p`-quantile of sorted values, linear between order statistics.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

impl Summary {
    /// The summary of a campaign's rows.
    pub fn of(runs: &SweepRuns) -> Self {
        let n = runs.rows.len() as u64;
        let ok_rows: Vec<(&RunRow, &[f64; N_METRICS])> = runs
            .rows
            .iter()
            .filter_map(|r| r.metrics.as_ref().map(|m| (r, m)))
            .collect();
        let ok = ok_rows.len() as u64;
        let status = Ordered(
            RunStatus::ALL
                .iter()
                .map(|s| {
                    (
                        s.name().to_string(),
                        runs.rows.iter().filter(|r| r.status == *s).count() as u64,
                    )
                })
                .collect(),
        );
        let metrics = Ordered(
            METRIC_NAMES
                .iter()
                .enumerate()
                .map(|(j, name)| {
                    let mut v: Vec<f64> = ok_rows.iter().map(|(_, m)| m[j]).collect();
                    let stats = (!v.is_empty()).then(|| {
                        let mean = v.iter().sum::<f64>() / v.len() as f64;
                        let worst = ok_rows
                            .iter()
                            .fold(None::<(u64, f64)>, |acc, (r, m)| match acc {
                                Some((_, w)) if m[j].total_cmp(&w).is_le() => acc,
                                _ => Some((r.index, m[j])),
                            })
                            .map(|(i, _)| i)
                            .unwrap_or(0);
                        v.sort_by(f64::total_cmp);
                        MetricStats {
                            min: v[0],
                            median: quantile(&v, 0.5),
                            mean,
                            p95: quantile(&v, 0.95),
                            max: v[v.len() - 1],
                            worst_index: worst,
                        }
                    });
                    (name.to_string(), stats)
                })
                .collect(),
        );
        let fraction = |k: u64| (n > 0).then(|| k as f64 / n as f64);
        let within = |m: &[f64; N_METRICS], name: &str, bound: f64| {
            metric_index(name).is_some_and(|j| m[j] <= bound)
        };
        let bounds = Ordered(
            runs.layout
                .bounds
                .iter()
                .map(|(name, bound)| {
                    let k = ok_rows
                        .iter()
                        .filter(|(_, m)| within(m, name, *bound))
                        .count() as u64;
                    (
                        name.clone(),
                        BoundStats {
                            bound: *bound,
                            within: k,
                            fraction: fraction(k),
                        },
                    )
                })
                .collect(),
        );
        let within_all_bounds = (!runs.layout.bounds.is_empty()).then(|| {
            let k = ok_rows
                .iter()
                .filter(|(_, m)| {
                    runs.layout
                        .bounds
                        .iter()
                        .all(|(name, b)| within(m, name, *b))
                })
                .count() as u64;
            WithinAll {
                within: k,
                fraction: fraction(k),
            }
        });
        Summary {
            runs: n,
            ok,
            failed: n - ok,
            status,
            metrics,
            bounds,
            within_all_bounds,
        }
    }

    /// `summary.json` as text.
    pub fn json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// A table for the terminal: the main metrics, the bounds.
    pub fn table(&self) -> String {
        let mut s = format!(
            "{} runs: {} ok, {} failed ({})\n",
            self.runs,
            self.ok,
            self.failed,
            self.status
                .0
                .iter()
                .skip(1)
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        s.push_str(&format!(
            "  {:<22} {:>11} {:>11} {:>11} {:>11}  worst run\n",
            "metric", "min", "median", "p95", "max"
        ));
        for (name, stats) in &self.metrics.0 {
            if let Some(m) = stats {
                s.push_str(&format!(
                    "  {:<22} {:>11.4e} {:>11.4e} {:>11.4e} {:>11.4e}  {}\n",
                    name, m.min, m.median, m.p95, m.max, m.worst_index
                ));
            }
        }
        let pct = |f: Option<f64>| {
            f.map(|f| format!("{:.1} %", 100.0 * f))
                .unwrap_or("-".into())
        };
        for (name, b) in &self.bounds.0 {
            s.push_str(&format!(
                "  within {name} <= {}: {} runs, {}\n",
                b.bound,
                b.within,
                pct(b.fraction)
            ));
        }
        if let Some(w) = &self.within_all_bounds {
            s.push_str(&format!(
                "  within every bound: {} runs, {}\n",
                w.within,
                pct(w.fraction)
            ));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Metrics;

    #[test]
    fn metric_names_are_the_fields_of_metrics_json_but_from_s() {
        let v = serde_json::to_value(Metrics::default()).unwrap();
        let mut fields: Vec<&str> = v
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .filter(|k| *k != "from_s")
            .collect();
        fields.sort();
        let mut names = METRIC_NAMES.to_vec();
        names.sort();
        assert_eq!(fields, names);
        let m = Metrics {
            omega_iae: 3.0,
            tau_u_err_rms_nm: 12.0,
            ..Default::default()
        };
        let vals = metric_values(&m);
        assert_eq!(vals[metric_index("omega_iae").unwrap()], 3.0);
        assert_eq!(vals[metric_index("tau_u_err_rms_nm").unwrap()], 12.0);
    }

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), 3.0);
        assert_eq!(quantile(&v, 0.95), 4.8);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 5.0);
        assert_eq!(quantile(&[7.0], 0.95), 7.0);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn shards_partition_the_indices() {
        for total in [0u64, 1, 7, 10] {
            for n in 1..5u64 {
                let mut all: Vec<u64> = (1..=n)
                    .flat_map(|k| {
                        let s = Shard { index: k, count: n };
                        let idx: Vec<u64> = s.indices(total).collect();
                        assert_eq!(idx.len() as u64, s.len(total));
                        assert!(idx.iter().all(|&i| s.contains(i)));
                        idx
                    })
                    .collect();
                all.sort();
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
        assert!(Shard::parse("0/2").is_err());
        assert!(Shard::parse("3/2").is_err());
        assert!(Shard::parse("x").is_err());
        assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
    }

    #[test]
    fn floats_in_runs_csv_round_trip() {
        for v in [0.0, 1.0, 0.1, 1e-12, 1.5e-5, 123456.789, 2e20, -3.25e-7] {
            let t = float_text(v);
            assert_eq!(t.parse::<f64>().unwrap(), v, "{t}");
        }
        assert_eq!(float_text(1.5e-12), "1.5e-12");
        assert_eq!(float_text(0.25), "0.25");
    }

    #[test]
    fn seeds_depend_on_seed_and_index_only() {
        assert_eq!(run_seed(7, 3), run_seed(7, 3));
        assert_ne!(run_seed(7, 3), run_seed(7, 4));
        assert_ne!(run_seed(7, 3), run_seed(8, 3));
        // SplitMix64 reference value (seed 0, first output).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    }
}
