//! Running campaigns: one run ([`Sweep::run_one`]), a campaign or a shard of
//! it in a folder ([`run_sweep`]: the missing runs in parallel on the current
//! rayon pool, resume, cancel, progress), and the merge of the folders of
//! its shards ([`merge_shards`]). What resume and merge check is described
//! in `docs/campaigns.md`.

use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use super::runs_csv::value_text;
use super::store::{self, Appender, CampaignFile};
use super::{
    campaign_err, metric_values, RunRow, RunStatus, Shard, Summary, Sweep, SweepError, SweepRuns,
};
use crate::metrics::MetricsAccumulator;
use crate::runner::{run_with, RunError};

impl Sweep {
    /// Runs run `index` (metrics only, no trace). Never fails: a failure is
    /// a row with its status and error.
    pub fn run_one(&self, index: u64) -> RunRow {
        let inputs = self.run_inputs(index);
        let mut row = RunRow {
            index,
            seed: inputs.sensors_seed,
            values: inputs.values.iter().map(value_text).collect(),
            status: RunStatus::Ok,
            metrics: None,
            error: String::new(),
        };
        let sc = match self.scenario_for(&inputs) {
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
    /// Continue the campaign in `out`; without it a folder that is not
    /// empty is refused (`docs/campaigns.md`).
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
    let (dir, shard) = (opts.out, opts.shard);
    let total = sweep.total_runs();
    let shard_total = shard.len(total);
    let existing = store::open(sweep, dir, shard, opts.resume)?;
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
        Write(SweepError),
    }
    let runs_csv = Appender::open(dir)?;
    let cancelled = || opts.cancel.is_some_and(|c| c.load(Ordering::SeqCst));
    let outcome = missing.par_iter().try_for_each(|&i| {
        if cancelled() {
            return Err(Stop::Cancelled);
        }
        let row = sweep.run_one(i);
        runs_csv.append(&row).map_err(Stop::Write)?;
        failed.fetch_add(u64::from(row.status != RunStatus::Ok), Ordering::Relaxed);
        done.fetch_add(1, Ordering::Relaxed);
        report();
        Ok(())
    });
    runs_csv.close()?;
    match outcome {
        Err(Stop::Write(e)) => return Err(e),
        Err(Stop::Cancelled) => {
            return Ok(SweepOutcome::Interrupted {
                done: done.load(Ordering::Relaxed),
                total: shard_total,
            })
        }
        Ok(()) => {}
    }
    let runs = store::finish(dir, sweep.layout(), shard, total)?;
    let summary = Summary::of(&runs);
    store::write_summary(dir, &summary)?;
    Ok(SweepOutcome::Complete {
        runs,
        summary,
        ran: missing.len() as u64,
    })
}

/// Combines the folders of shards `1/N` … `N/N` of one campaign, in any
/// order, into `out` (missing or empty): the folder an unsharded run
/// writes, byte for byte.
pub fn merge_shards(out: &Path, shards: &[PathBuf]) -> Result<(SweepRuns, Summary), SweepError> {
    let Some((first, others)) = shards.split_first() else {
        return Err(campaign_err(out, "no shard folders to merge", None));
    };
    store::check_merge_folder(out)?;
    let campaign = CampaignFile::read(first)?;
    let (_, mut runs, shard) = store::read_finished(first, &campaign)?;
    let count = shard.count;
    let mut seen: BTreeMap<u64, &PathBuf> = BTreeMap::from([(shard.index, first)]);
    for dir in others {
        let cf = CampaignFile::read(dir)?;
        if !cf.same_campaign(&campaign) {
            return Err(campaign_err(
                dir,
                format!(
                    "is not a shard of the same campaign as {} (another spec, scenario, size or hst version)",
                    first.display()
                ),
                None,
            ));
        }
        let (_, part, shard) = store::read_finished(dir, &cf)?;
        if shard.count != count {
            return Err(campaign_err(
                dir,
                format!("holds shard {shard}, but another folder holds a shard of {count}"),
                None,
            ));
        }
        if let Some(other) = seen.insert(shard.index, dir) {
            return Err(campaign_err(
                dir,
                format!("holds shard {shard}, as does {}", other.display()),
                None,
            ));
        }
        runs.rows.extend(part.rows);
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(campaign_err(
            out,
            format!("shards {} are missing", missing.join(", ")),
            None,
        ));
    }
    runs.rows.sort_by_key(|r| r.index);
    if runs.rows.len() as u64 != campaign.total_runs()
        || runs
            .rows
            .iter()
            .enumerate()
            .any(|(i, r)| r.index != i as u64)
    {
        return Err(campaign_err(
            out,
            "the shards do not add up to every run exactly once",
            None,
        ));
    }
    let summary = Summary::of(&runs);
    store::write_merged(out, first, &campaign, &runs, &summary)?;
    Ok((runs, summary))
}
