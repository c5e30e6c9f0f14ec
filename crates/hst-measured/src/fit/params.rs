//! The fitted keys: each a numeric `[plant]` key of the scenario, its
//! bounds, and the map that keeps the search within them.
//!
//! # Bounds
//!
//! A parameter θ ∈ [lo, hi] (default [θ₀/10, 10 θ₀]) is searched as x with
//! θ = exp(a + (b − a) σ(x)), a = ln lo, b = ln hi, σ the logistic
//! function: every x is a θ within its bounds, positive. (The search's
//! coordinate z is x shifted, [`super::search`].)

use super::FitError;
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
