//! The residuals of a fit: the log's inputs drive the plant at θ, its
//! outputs are compared with the log's, and the Jacobian of that.
//!
//! # The problem
//!
//! The log's inputs drive the plant ([`crate::plant`], single shooting
//! from the log's first row: its Δp and ω_M, and where the commands drive
//! and the log has the angles, α̃_P and α̃_M, estimated from the first rows
//! and offset by nuisance parameters fitted with θ); the residuals are r_{c,k} = (ŷ_{c,k} −
//! y_{c,k})/s_c for every channel c ([`crate::channels`]) and row k with a
//! measured value, s_c the standard deviation of the measured channel (so
//! that bar and rad/s weigh alike, as NRMSE does). The Jacobian is by
//! central differences (each column two simulations, in parallel). A
//! simulation that diverges, or a value the scenario refuses, gives
//! residuals of [`PENALTY`] from where it stopped, so the search turns
//! back.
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

use super::params::FitParam;
use crate::channels::{initial_state, Channel, Comparator, FitStats, INITIAL_WINDOW_ROWS};
use crate::log::LogRow;
use crate::plant::{LogPlant, LogSimulator, Simulated};
use crate::replay::LogScan;
use hst_scenario::ScenarioSource;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The most shooting segments.
pub const MAX_SEGMENTS: usize = 200;

/// The fewest rows of a shooting segment.
pub const MIN_SEGMENT_ROWS: usize = 50;

/// The residual of a row the simulation did not reach.
pub const PENALTY: f64 = 10.0;

/// Why a simulation stopped where the caller cancelled the fit (the words
/// of [`super::FitError::Cancelled`]).
pub(super) const CANCELLED: &str = "the fit was cancelled";

/// A count of shooting segments the log cannot be cut into.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "between 1 (single shooting) and {most} for this log ({rows} rows, at least \
     {MIN_SEGMENT_ROWS} per segment, at most {MAX_SEGMENTS} segments)"
)]
pub struct SegmentsError {
    /// The count asked for.
    pub segments: usize,
    /// The most this log allows.
    pub most: usize,
    /// The log's rows.
    pub rows: usize,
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

/// What a [`Problem`] is set up from.
pub(super) struct Setup<'a> {
    /// The scenario, built anew at each θ.
    pub source: &'a ScenarioSource,
    /// Its overrides, before θ's.
    pub overrides: &'a [String],
    /// The parameters.
    pub params: &'a [FitParam],
    /// The log's scan.
    pub scan: &'a LogScan,
    /// The log's rows in the window.
    pub rows: &'a [LogRow],
    /// The encoder's counts per revolution.
    pub counts_per_rev: f64,
    /// Shooting segments.
    pub segments: usize,
    /// Called after every evaluation of the residuals.
    pub progress: &'a (dyn Fn(usize, f64) + Sync),
    /// Once set, every simulation stops at its next row and the search ends.
    pub cancel: Option<&'a AtomicBool>,
}

/// The log in memory and what a simulation of it needs.
pub(super) struct Problem<'a> {
    /// What the fit was given (its `segments` give the `bounds`).
    pub(super) setup: Setup<'a>,
    channels: Vec<Channel>,
    /// The measured value of each residual, channel-major: (channel, row).
    pub(super) measured: Vec<Vec<f64>>,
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
    simulations: AtomicUsize,
}

impl<'a> Problem<'a> {
    /// The problem of `setup`'s log with the channels `channels`: the
    /// measured values through the same comparator as the simulation,
    /// their spreads, the shooting segments.
    pub(super) fn new(setup: Setup<'a>, channels: &[Channel]) -> Result<Self, SegmentsError> {
        let Setup {
            scan,
            rows,
            counts_per_rev,
            segments: count,
            ..
        } = setup;
        let mut measured = vec![Vec::with_capacity(rows.len()); channels.len()];
        let mut compare = Comparator::new(channels.to_vec(), scan.columns.speed, counts_per_rev);
        let dummy = Simulated::default();
        for r in rows {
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
        let (bounds, starts) = segments(count, rows, scan, counts_per_rev)?;
        let defect_weight = ((rows.len() / starts.len()) as f64).sqrt();
        Ok(Self {
            setup,
            channels: channels.to_vec(),
            measured,
            scale,
            bounds,
            starts,
            defect_weight,
            // the angles are compared (and so fitted) only where the commands drive
            fit_angles: channels.contains(&Channel::AlphaP),
            simulations: AtomicUsize::new(0),
        })
    }

    /// Whether the caller has cancelled the fit.
    pub(super) fn cancelled(&self) -> bool {
        self.setup.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Simulations of the log so far.
    pub(super) fn simulations(&self) -> usize {
        self.simulations.load(Ordering::Relaxed)
    }

    /// Tells the caller the simulations so far and the best ½Σr².
    pub(super) fn progress(&self, best: f64) {
        (self.setup.progress)(self.simulations(), best);
    }

    /// The shooting segments.
    pub(super) fn segments(&self) -> usize {
        self.starts.len()
    }

    /// The length of w: the parameters and the nuisance offsets.
    pub(super) fn dimension(&self) -> usize {
        self.setup.params.len()
            + OFFSETS_PER_SEGMENT * self.starts.len()
            + if self.fit_angles { ANGLE_OFFSETS } else { 0 }
    }

    /// The state segment `k` starts from at w.
    fn start_of(&self, k: usize, w: &[f64]) -> LogRow {
        let at = self.setup.params.len() + OFFSETS_PER_SEGMENT * k;
        let mut x = self.starts[k];
        let dp_offset_pa = w.get(at).copied().unwrap_or(0.0) * 1e5;
        x.dp_pa += dp_offset_pa;
        x.p_a_pa += 0.5 * dp_offset_pa;
        x.p_b_pa -= 0.5 * dp_offset_pa;
        x.omega_m_rad_s += w.get(at + 1).copied().unwrap_or(0.0);
        if k == 0 && self.fit_angles {
            let at = self.setup.params.len() + OFFSETS_PER_SEGMENT * self.starts.len();
            x.alpha_p += w.get(at).copied().unwrap_or(0.0);
            x.alpha_m += w.get(at + 1).copied().unwrap_or(0.0);
        }
        x
    }

    /// The simulated channels at w, channel-major (NaN where the simulation
    /// did not get); the state (Δp in Pa, ω_M) each segment but the last
    /// ends in at the next one's first row; and why a segment stopped (it
    /// diverged, or the scenario refused θ).
    pub(super) fn simulate(&self, w: &[f64]) -> Simulation {
        self.simulations.fetch_add(1, Ordering::Relaxed);
        let n = self.setup.rows.len();
        let segments = self.starts.len();
        let mut out = Simulation {
            values: vec![vec![f64::NAN; n]; self.channels.len()],
            ends: vec![None; segments - 1],
            stopped: None,
        };
        let mut overrides = self.setup.overrides.to_vec();
        overrides.extend(
            self.setup
                .params
                .iter()
                .zip(w)
                .map(|(p, u)| format!("{}={:e}", p.key, u.exp())),
        );
        let scenario = match self.setup.source.build(&overrides) {
            Ok(s) => s,
            Err(e) => {
                out.stopped = Some(e.to_string());
                return out;
            }
        };
        let plant = LogPlant::of(&scenario);
        let mut compare = Comparator::new(
            self.channels.clone(),
            self.setup.scan.columns.speed,
            self.setup.counts_per_rev,
        );
        let mut sim = LogSimulator::new(&plant, self.setup.scan.drive, &self.start_of(0, w));
        for k in 0..segments {
            let (a, b) = (self.bounds[k], self.bounds[k + 1]);
            if k > 0 {
                sim.restart(&self.start_of(k, w));
            }
            let mut y = sim.outputs();
            let mut failed = None;
            for i in a..b {
                if self.cancelled() {
                    failed = Some(CANCELLED.to_string());
                    break;
                }
                if i > a {
                    match sim.advance(&self.setup.rows[i - 1], &self.setup.rows[i]) {
                        Ok(next) => y = next,
                        Err(e) => {
                            failed = Some(e.to_string());
                            break;
                        }
                    }
                }
                let values = compare.compare(&self.setup.rows[i], &y);
                for (c, (_, v)) in values.iter().take(self.channels.len()).enumerate() {
                    out.values[c][i] = *v;
                }
            }
            if failed.is_none() && k + 1 < segments {
                match sim.advance(&self.setup.rows[b - 1], &self.setup.rows[b]) {
                    Ok(end) => out.ends[k] = Some((end.dp_pa(), end.omega_m_rad_s)),
                    Err(e) => failed = Some(e.to_string()),
                }
            }
            if let Some(why) = failed {
                out.stopped.get_or_insert(why);
                // the next segment from a fresh plant (this one left physics)
                if k + 1 < segments {
                    sim =
                        LogSimulator::new(&plant, self.setup.scan.drive, &self.start_of(k + 1, w));
                    compare = Comparator::new(
                        self.channels.clone(),
                        self.setup.scan.columns.speed,
                        self.setup.counts_per_rev,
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
    pub(super) fn residuals_at(&self, w: &[f64]) -> DVector<f64> {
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
    pub(super) fn jacobian_in_w(&self, w: &[f64]) -> DMatrix<f64> {
        self.jacobian_and_stop(w).0
    }

    /// [`Self::jacobian_in_w`], and why a simulation of a column stopped
    /// (the first column's that did), if one did.
    pub(super) fn jacobian_and_stop(&self, w: &[f64]) -> (DMatrix<f64>, Option<String>) {
        let k = self.setup.params.len();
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
pub(super) struct Simulation {
    /// The simulated channels, channel-major (NaN where there is none).
    pub(super) values: Vec<Vec<f64>>,
    /// Where each segment but the last ends: (Δp in Pa, ω_M).
    ends: Vec<Option<(f64, f64)>>,
    /// Why a segment stopped, if one did.
    pub(super) stopped: Option<String>,
}

/// The shooting segments of `rows`: their first rows (and the log's length
/// last), and the state each starts from (the first: the scan's; the others
/// estimated from their own first rows as the scan estimates the first).
fn segments(
    segments: usize,
    rows: &[LogRow],
    scan: &LogScan,
    counts_per_rev: f64,
) -> Result<(Vec<usize>, Vec<LogRow>), SegmentsError> {
    let n = rows.len();
    let most = (n / MIN_SEGMENT_ROWS).clamp(1, MAX_SEGMENTS);
    if segments == 0 || segments > most {
        return Err(SegmentsError {
            segments,
            most,
            rows: n,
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
