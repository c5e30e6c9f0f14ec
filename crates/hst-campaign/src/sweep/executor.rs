//! Running campaigns: one run ([`Sweep::run_one`]), a campaign or a shard of
//! it in a folder ([`run_sweep`]: the missing runs in parallel on the current
//! rayon pool, resume, cancel, progress, then the rows sorted, summed up and
//! drawn), and the merge of the folders of its shards ([`merge_shards`]).
//! What resume and merge check is described in `docs/campaigns.md`.

use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use super::runs_csv::value_text;
use super::store::{self, Appender, CampaignFile, Cancel, FolderLock, Pending};
use super::{
    campaign_err, metric_values, Layout, RowSource, RunRow, RunStatus, RunsFile, Shard, Summary,
    Sweep, SweepError,
};
use hst_sim::error::RunError;
use hst_sim::metrics::MetricsAccumulator;
use hst_sim::runner::run_with;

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
            let mut acc = MetricsAccumulator::for_scenario(&sc);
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

/// Draws the figures of a finished campaign into a folder from its rows
/// and summary (`hst_report::sweep_figures::write_sweep_figures`, which this
/// crate does not know). [`run_sweep`] and [`merge_shards`] call it before
/// they write `summary.json`, so that a folder with `summary.json` has its
/// figures; the rows it is given stop with [`SweepError::Cancelled`] when
/// the campaign is cancelled.
pub type DrawFigures<'a> = &'a (dyn Fn(&Path, &dyn RowSource, &Summary) -> Result<(), Box<dyn std::error::Error + Send + Sync>>
         + Sync);

/// How to run a campaign.
pub struct SweepOptions<'a> {
    /// The output folder.
    pub out: &'a Path,
    /// Continue the campaign in `out`; without it a folder that is not
    /// empty is refused (`docs/campaigns.md`).
    pub resume: bool,
    /// The slice to run.
    pub shard: Shard,
    /// Set it to stop: no run starts after it, the runs in progress are
    /// written; reading, sorting and summing up stop at the next row.
    pub cancel: Option<&'a AtomicBool>,
    /// Called once before the first run and after every run.
    pub progress: Option<&'a (dyn Fn(SweepProgress) + Sync)>,
    /// Draws the figures when every run is done.
    pub figures: Option<DrawFigures<'a>>,
}

/// How a campaign ended.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepOutcome {
    /// Every run of the shard is done; `runs.csv` is sorted, the figures
    /// drawn, `summary.json` written (the rows: [`super::read_campaign`]).
    Complete {
        /// Its summary.
        summary: Summary,
        /// Runs run by this call (the rest were there already).
        ran: u64,
    },
    /// Cancelled; continue with `resume`.
    Interrupted {
        /// Runs of the shard done and written; none when cancelled while
        /// the rows found on resume were read (before any run, with
        /// nothing changed).
        done: Option<u64>,
        /// Runs of the shard.
        total: u64,
    },
}

/// A [`RowSource`] that stops when the campaign is cancelled.
struct Cancellable<'a> {
    rows: &'a dyn RowSource,
    cancel: Cancel<'a>,
}

impl RowSource for Cancellable<'_> {
    fn layout(&self) -> &Layout {
        self.rows.layout()
    }

    fn for_each_row(
        &self,
        f: &mut dyn FnMut(&RunRow) -> Result<(), SweepError>,
    ) -> Result<(), SweepError> {
        self.rows.for_each_row(&mut |r| {
            self.cancel.check()?;
            f(r)
        })
    }
}

/// Runs (or continues) a campaign in `opts.out` on the current rayon pool.
/// The folder is held (locked, `docs/campaigns.md`) until this returns; memory
/// does not grow with the number of runs.
pub fn run_sweep(sweep: &Sweep, opts: &SweepOptions) -> Result<SweepOutcome, SweepError> {
    let (dir, shard) = (opts.out, opts.shard);
    let cancel = Cancel(opts.cancel);
    let total = sweep.total_runs();
    let shard_total = shard.len(total);
    let opened = match store::open(sweep, dir, shard, opts.resume, cancel) {
        Err(SweepError::Cancelled) => {
            return Ok(SweepOutcome::Interrupted {
                done: None,
                total: shard_total,
            })
        }
        other => other?,
    };
    let done = AtomicU64::new(opened.done);
    let failed = AtomicU64::new(opened.failed);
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
    let runs_csv = Appender::open(dir, &opened.format)?;
    let pending = Pending::new(dir, &opened, shard, total)?;
    let outcome = pending.par_bridge().try_for_each(|i| {
        if cancel.is_set() {
            return Err(Stop::Cancelled);
        }
        let row = sweep.run_one(i.map_err(Stop::Write)?);
        runs_csv.append(&row).map_err(Stop::Write)?;
        failed.fetch_add(u64::from(row.status != RunStatus::Ok), Ordering::Relaxed);
        done.fetch_add(1, Ordering::Relaxed);
        report();
        Ok(())
    });
    runs_csv.close()?;
    let interrupted = |done: u64| {
        Ok(SweepOutcome::Interrupted {
            done: Some(done),
            total: shard_total,
        })
    };
    match outcome {
        Err(Stop::Write(e)) => return Err(e),
        Err(Stop::Cancelled) => return interrupted(done.load(Ordering::Relaxed)),
        Ok(()) => {}
    }
    let ran = done.load(Ordering::Relaxed) - opened.done;
    let finished = (|| {
        let runs = store::finish(dir, &opened.format, shard, total, cancel)?;
        let rows = Cancellable {
            rows: &runs,
            cancel,
        };
        let summary = Summary::of(&rows)?;
        if let Some(draw) = opts.figures {
            draw(dir, &rows, &summary).map_err(|source| match cancel.check() {
                Err(cancelled) => cancelled,
                Ok(()) => SweepError::Figures {
                    dir: dir.display().to_string(),
                    source,
                },
            })?;
        }
        store::write_summary(dir, &summary)?;
        Ok(summary)
    })();
    match finished {
        Err(SweepError::Cancelled) => interrupted(shard_total),
        Err(e) => Err(e),
        Ok(summary) => Ok(SweepOutcome::Complete { summary, ran }),
    }
}

/// Combines the folders of shards `1/N` … `N/N` of one campaign, in any
/// order, into `out` (missing or empty): the folder an unsharded run
/// writes, byte for byte, with its figures drawn by `figures`. The shard
/// folders are held (shared) while they are read; `out` is written into a
/// temporary folder beside it and appears in whole, or not at all.
pub fn merge_shards(
    out: &Path,
    shards: &[PathBuf],
    figures: Option<DrawFigures>,
) -> Result<(RunsFile, Summary), SweepError> {
    let Some((first, others)) = shards.split_first() else {
        return Err(campaign_err(out, "no shard folders to merge", None));
    };
    store::check_merge_folder(out)?;
    let mut held = vec![FolderLock::shared(first)?];
    let campaign = CampaignFile::read(first)?;
    let sweep = store::folder_sweep(first, &campaign)?;
    let (runs, shard) = store::read_finished(first, &campaign, &sweep)?;
    let count = shard.count;
    let mut parts = vec![runs];
    let mut seen: BTreeMap<u64, &PathBuf> = BTreeMap::from([(shard.index, first)]);
    for dir in others {
        held.push(FolderLock::shared(dir)?);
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
        let (part, shard) = store::read_finished(dir, &cf, &sweep)?;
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
        parts.push(part);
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
    store::write_merged(out, first, &campaign, sweep.layout(), &parts, figures)
}
