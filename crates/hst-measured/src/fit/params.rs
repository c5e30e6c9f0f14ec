//! The fitted keys: each a numeric `[plant]` key of the scenario, its
//! bounds, and the map that keeps the search within them.
//!
//! # Bounds
//!
//! A parameter θ ∈ [lo, hi] (default [θ₀/10, 10 θ₀]) is searched as x with
//! θ = exp(a + (b − a) σ(x)), a = ln lo, b = ln hi, σ the logistic
//! function: every x is a θ within its bounds, positive. (The search's
//! coordinate z is x shifted, [`super::search`].)

use hst_scenario::value_of;
use hst_scenario::Scenario;

/// The most parameters fitted at once.
pub const MAX_PARAMS: usize = 16;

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

impl FitParam {
    /// ln θ at x: within [ln lower, ln upper] for every x (module docs).
    pub(super) fn ln_at(&self, x: f64) -> f64 {
        let (a, b) = (self.lower.ln(), self.upper.ln());
        a + (b - a) * logistic(x)
    }

    /// The x of ln θ ([`Self::ln_at`] inverted; a θ at or beyond a bound is
    /// taken just within it).
    pub(super) fn x_at(&self, ln: f64) -> f64 {
        let (a, b) = (self.lower.ln(), self.upper.ln());
        let s = ((ln - a) / (b - a)).clamp(1e-12, 1.0 - 1e-12);
        (s / (1.0 - s)).ln()
    }

    /// d(ln θ)/dx at x: (b − a) σ(x)(1 − σ(x)).
    pub(super) fn d_ln_dx(&self, x: f64) -> f64 {
        let s = logistic(x);
        (self.upper.ln() - self.lower.ln()) * s * (1.0 - s)
    }
}

fn logistic(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// Why an entry of the parameters to fit is refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamReason {
    /// Not of the form `plant.<key>`.
    NotAPlantKey,
    /// `plant.model`.
    NotANumber,
    /// The scenario has no such numeric key.
    NoSuchKey,
    /// The scenario's value is not positive: there is no start.
    NotPositive {
        /// The key (`plant.<key>`).
        key: String,
        /// The scenario's value.
        value: f64,
    },
    /// The bounds are not `LO:HI` with 0 < LO < HI.
    BadBounds,
    /// The scenario's value lies outside the bounds.
    StartOutside {
        /// The scenario's value.
        start: f64,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// The key is named twice.
    Twice,
    /// No parameter is named.
    NoParams,
    /// More than [`MAX_PARAMS`].
    TooMany {
        /// How many are named.
        count: usize,
    },
}

impl std::fmt::Display for ParamReason {
    /// What is wrong (the remedy, where one is said, is [`ParamError`]'s).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotAPlantKey => {
                f.write_str("a fitted parameter is a numeric [plant] key, `plant.<key>`")
            }
            Self::NotANumber => f.write_str("plant.model is not a number"),
            Self::NoSuchKey => f.write_str(
                "no such numeric key in the scenario (`hst show` lists the [plant] keys)",
            ),
            Self::NotPositive { value, .. } => write!(
                f,
                "its value in the scenario is {value}: a fit starts from a positive value"
            ),
            Self::BadBounds => f.write_str("bounds are `LO:HI`, two numbers with 0 < LO < HI"),
            Self::StartOutside {
                start,
                lower,
                upper,
            } => write!(
                f,
                "the start {start} (the scenario's value) must lie strictly within the \
                 bounds [{lower}, {upper}]"
            ),
            Self::Twice => f.write_str("named twice"),
            Self::NoParams => f.write_str("no parameter to fit"),
            Self::TooMany { count } => {
                write!(f, "{count} parameters, at most {MAX_PARAMS} at once")
            }
        }
    }
}

/// An entry of the parameters to fit that is refused: the entry (all of
/// them, joined by commas, for [`ParamReason::TooMany`]; empty for
/// [`ParamReason::NoParams`]) and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ParamError {
    /// As given.
    pub entry: String,
    /// Why.
    pub reason: ParamReason,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let Self { entry, reason } = self;
        match reason {
            ParamReason::NoParams => write!(f, "{reason}"),
            ParamReason::TooMany { .. } => write!(f, "parameters `{entry}`: {reason}"),
            ParamReason::NotPositive { key, .. } => write!(
                f,
                "parameter `{entry}`: {reason} (set one with the override `{key}=…`)"
            ),
            _ => write!(f, "parameter `{entry}`: {reason}"),
        }
    }
}

/// Parses the entries of the parameters to fit (`KEY` or `KEY=LO:HI`, a
/// comma-separated list in each) against the scenario.
pub fn parse_params(entries: &[String], scenario: &Scenario) -> Result<Vec<FitParam>, ParamError> {
    let mut out: Vec<FitParam> = Vec::new();
    for entry in entries.iter().flat_map(|e| e.split(',')) {
        let entry = entry.trim();
        let bad = |reason: ParamReason| ParamError {
            entry: entry.to_string(),
            reason,
        };
        let (key, bounds) = match entry.split_once('=') {
            Some((k, b)) => (k.trim(), Some(b)),
            None => (entry, None),
        };
        if !key.starts_with("plant.") || key.matches('.').count() != 1 {
            return Err(bad(ParamReason::NotAPlantKey));
        }
        if key == "plant.model" {
            return Err(bad(ParamReason::NotANumber));
        }
        let Some(start) = value_of(scenario, key) else {
            return Err(bad(ParamReason::NoSuchKey));
        };
        if !(start > 0.0 && start.is_finite()) {
            return Err(bad(ParamReason::NotPositive {
                key: key.to_string(),
                value: start,
            }));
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
                    _ => return Err(bad(ParamReason::BadBounds)),
                }
            }
        };
        if !(lower < start && start < upper) {
            return Err(bad(ParamReason::StartOutside {
                start,
                lower,
                upper,
            }));
        }
        if out.iter().any(|p| p.key == key) {
            return Err(bad(ParamReason::Twice));
        }
        out.push(FitParam {
            key: key.to_string(),
            start,
            lower,
            upper,
        });
    }
    if out.is_empty() {
        return Err(ParamError {
            entry: String::new(),
            reason: ParamReason::NoParams,
        });
    }
    if out.len() > MAX_PARAMS {
        return Err(ParamError {
            entry: entries.join(","),
            reason: ParamReason::TooMany { count: out.len() },
        });
    }
    Ok(out)
}
