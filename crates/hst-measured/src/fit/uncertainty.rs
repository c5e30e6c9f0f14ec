//! The estimate's uncertainty, and where the log does not determine a
//! parameter.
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

use super::params::FitParam;
use super::problem::Problem;
use nalgebra::{DMatrix, DVector};

/// The longest Newey–West lag, rows.
pub const MAX_LAG_ROWS: usize = 2000;

/// A standard error of ln θ beyond which a parameter is not identified.
pub const MAX_RELATIVE_SE: f64 = 0.5;

/// A correlation beyond which two parameters are not told apart.
pub const MAX_CORRELATION: f64 = 0.95;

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
    /// Why the log may not determine it (empty: it does): [`Self::issues`]
    /// in words.
    pub warnings: Vec<String>,
    /// The same, as facts, for a caller that words them itself.
    pub issues: Vec<ParamWarning>,
}

/// Why the log may not determine a fitted parameter (module docs,
/// "Identifiability").
#[derive(Clone, Debug, PartialEq)]
pub enum ParamWarning {
    /// A direction of J that is flat carries it (or its standard error is
    /// not finite).
    Flat,
    /// Its standard error of ln θ is above [`MAX_RELATIVE_SE`].
    Wide {
        /// The factor its 95 % interval spans, e^{2·1.96·se}.
        factor: f64,
    },
    /// Its correlation with another is beyond [`MAX_CORRELATION`].
    Correlated {
        /// The other's key.
        other: String,
        /// The correlation.
        rho: f64,
    },
    /// The estimate is at a bound.
    AtBound {
        /// Its key.
        key: String,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
}

impl std::fmt::Display for ParamWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Flat => {
                f.write_str("not identifiable from this log: the fit is flat in this parameter")
            }
            Self::Wide { factor } => write!(
                f,
                "not identifiable from this log: its 95 % interval spans a factor of {factor:.1}"
            ),
            Self::Correlated { other, rho } => write!(
                f,
                "strongly correlated with {other} (ρ = {rho:.3}): the log determines a \
                 combination of the two, not each"
            ),
            Self::AtBound { key, lower, upper } => write!(
                f,
                "at its bound [{lower:e}, {upper:e}]: widen the bounds ({key}=LO:HI)"
            ),
        }
    }
}

/// The estimate's uncertainty and warnings, the correlation matrix (of the
/// parameters; the initial offsets are marginalised), the lag L and the
/// number of residuals.
pub(super) fn uncertainty(problem: &Problem, w: &[f64]) -> Uncertainty {
    let p = w.len();
    let n = problem.setup.params.len();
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
    let rows = problem.setup.rows.len();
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
        .setup
        .params
        .iter()
        .enumerate()
        .map(|(i, param)| {
            let value = w[i].exp();
            let mut issues = Vec::new();
            if flat[i] || !se[i].is_finite() {
                issues.push(ParamWarning::Flat);
            } else if se[i] > MAX_RELATIVE_SE {
                issues.push(ParamWarning::Wide {
                    factor: (2.0 * 1.96 * se[i]).exp(),
                });
            }
            for (k, other) in problem.setup.params.iter().enumerate() {
                if k != i && correlation[i][k].abs() > MAX_CORRELATION {
                    issues.push(ParamWarning::Correlated {
                        other: other.key.clone(),
                        rho: correlation[i][k],
                    });
                }
            }
            let (lo, hi) = (param.lower, param.upper);
            if (value / lo).ln() < 1e-3 * (hi / lo).ln()
                || (hi / value).ln() < 1e-3 * (hi / lo).ln()
            {
                issues.push(ParamWarning::AtBound {
                    key: param.key.clone(),
                    lower: lo,
                    upper: hi,
                });
            }
            let half = 1.96 * se[i];
            FittedParam {
                param: param.clone(),
                value,
                standard_error: value * se[i],
                interval_95: (value * (-half).exp(), value * half.exp()),
                warnings: issues.iter().map(ToString::to_string).collect(),
                issues,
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
pub(super) struct Uncertainty {
    /// The parameters, their estimates, intervals and warnings.
    pub params: Vec<FittedParam>,
    /// Correlations of ln θ̂ (row-major, params × params).
    pub correlation: Vec<Vec<f64>>,
    /// The Newey–West lag L, rows.
    pub lag_rows: usize,
    /// Residuals.
    pub residuals: usize,
    /// Why a simulation next to the estimate stopped, if one did.
    pub edge: Option<String>,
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
