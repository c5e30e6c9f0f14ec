//! Campaigns: Monte Carlo draws and grids over any scenario key (`hst sweep`,
//! `hst merge`).
//!
//! A sweep runs one scenario many times, each run with other values of some
//! of its keys, keeps the metrics of every run (never a trace), and sums them
//! up: how often does the controller stay within its bounds over a box of
//! uncertain parameters, and where in the box is it worst? Every run is a
//! pure function of the spec and its index, so the files of a campaign are
//! the same bytes whatever the thread count, interruptions or sharding.
//!
//! The spec format, the size of a campaign, the indices and seeds of its
//! runs, the files of its output folder, resume, shards and merge are
//! described in [`docs/campaigns.md`](../../../../docs/campaigns.md) (in the
//! repository).
//!
//! [`Sweep`] is a validated campaign, [`run_sweep`] runs (or resumes) it in a
//! folder, [`merge_shards`] combines the folders of its shards, and
//! [`Summary`] sums the runs up. One concern per file:
//!
//! | file | what |
//! |---|---|
//! | `spec.rs` | [`SweepSpec`] as written, [`Vary`] and its [`Variation`]s, the built-in specs |
//! | `campaign.rs` | [`Sweep`]: the spec with its scenario resolved and every key checked |
//! | `plan.rs` | run index → seed → draws and grid point; the [`Layout`] of the columns |
//! | `shard.rs` | [`Shard`]: a slice of the run indices |
//! | `runs_csv.rs` | the rows of `runs.csv`: [`RunRow`], written and read back (checksums), [`RowSource`], [`RunsFile`] |
//! | `sort.rs` | rows in index order in bounded memory (sort, merge of sorted files) |
//! | `store.rs` | the output folder: file names, the lock, `campaign.json`, what resume and merge check, merge's folder written in whole |
//! | `executor.rs` | [`Sweep::run_one`], [`run_sweep`], [`merge_shards`] |
//! | `summary.rs` | [`Summary`] (`summary.json`, exact quantiles in a few passes) and the terminal table |
//!
//! Nothing here holds all the runs of a campaign in memory: the runs still
//! to do are read lazily from the sorted `runs.csv`, sorting goes through
//! temporary files, and the summary and the figures read the rows pass by
//! pass. Memory does not grow with the number of runs.

mod campaign;
mod executor;
mod plan;
mod runs_csv;
mod shard;
mod sort;
mod spec;
mod store;
mod summary;

pub use campaign::{Sweep, MAX_RUNS};
pub use executor::{
    merge_shards, run_sweep, DrawFigures, SweepOptions, SweepOutcome, SweepProgress,
};
pub use hst_sim::metrics::{metric_values, METRIC_NAMES, N_METRICS};
pub use plan::{run_seed, splitmix64, AxisScale, KeyAxis, Layout, RunInputs};
pub use runs_csv::{float_text, RowSource, RunRow, RunStatus, RunsFile, SweepRuns};
pub use shard::Shard;
pub use spec::{builtin_sweep, SweepSpec, Variation, Vary, BUILTIN_SWEEPS};
pub use store::{read_campaign, CAMPAIGN_FILE, RUNS_FILE, SCENARIO_FILE, SPEC_FILE, SUMMARY_FILE};
pub use summary::{quantile, BoundStats, MetricStats, Ordered, Summary, WithinAll};

use std::fmt;
use std::io;
use std::path::Path;

/// The position of a metric in [`METRIC_NAMES`].
pub fn metric_index(name: &str) -> Option<usize> {
    METRIC_NAMES.iter().position(|m| *m == name)
}

/// Why a campaign could not be run or merged.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// The spec is wrong (bad input: exit status 2). One line: what it
    /// quotes is shown [`printable`](hst_io::input::printable).
    #[error(
        "{}: {}",
        hst_io::input::printable(.source_name),
        hst_io::input::printable(.message)
    )]
    Spec {
        /// The spec file or built-in name.
        source_name: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// The output folder does not fit the request: not empty without
    /// resume, another campaign, shards that do not fit (bad input: exit 2).
    #[error("{dir}: {message}{}", remedy_text(.remedy))]
    Campaign {
        /// The folder.
        dir: String,
        /// What is wrong.
        message: String,
        /// What to do about it, if anything about the folder helps.
        remedy: Option<Remedy>,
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
    /// A file of the campaign is damaged or edited (not a partial last
    /// line: that is discarded on resume).
    #[error("{path}, line {line}: {message}")]
    Corrupt {
        /// The file.
        path: String,
        /// 1-based line.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// The figures of a finished campaign could not be drawn (the
    /// [`DrawFigures`] given failed).
    #[error("{dir}: cannot draw the figures: {source}")]
    Figures {
        /// The campaign's folder.
        dir: String,
        /// What the drawing said.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The output folder could not be put in place whole.
    #[error(transparent)]
    Folder(#[from] hst_io::atomic::FolderError),
    /// The cancel flag was set while the rows were read: [`run_sweep`]
    /// reports it as [`SweepOutcome::Interrupted`].
    #[error("cancelled")]
    Cancelled,
}

impl SweepError {
    /// Whether the user's input is at fault (exit status 2).
    pub fn is_input(&self) -> bool {
        match self {
            SweepError::Spec { .. } | SweepError::Campaign { .. } => true,
            SweepError::Folder(e) => e.is_input(),
            _ => false,
        }
    }
}

/// What gets past a [`SweepError::Campaign`]. Its `Display` says it in the
/// library's words; a front end can say it in its own (the command line
/// names its flags).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Remedy {
    /// Resume the campaign in the folder, or start a new one in another
    /// folder.
    ResumeOrNewFolder,
    /// Write into another folder (missing or empty).
    NewFolder,
    /// Resume the campaign in the folder as this shard (to finish it, or
    /// because the folder holds this shard and not the one asked for).
    Resume(Shard),
}

impl fmt::Display for Remedy {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            Remedy::ResumeOrNewFolder => f.write_str(
                "to continue the campaign there, resume it; to start a new one, choose another folder",
            ),
            Remedy::NewFolder => f.write_str("choose another folder"),
            Remedy::Resume(shard) if *shard == Shard::WHOLE => {
                f.write_str("resume the campaign there")
            }
            Remedy::Resume(shard) => write!(f, "resume the campaign there as shard {shard}"),
        }
    }
}

fn remedy_text(remedy: &Option<Remedy>) -> String {
    remedy.map(|r| format!("; {r}")).unwrap_or_default()
}

/// FNV-1a, 64 bit, of the parts one after the other, as 16 lower-case hex
/// digits: to tell texts apart and to catch edits, not against an adversary.
fn fnv1a64(parts: &[&[u8]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in parts.iter().flat_map(|p| p.iter()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// An [`SweepError::Io`] naming `path`, for `map_err`.
fn io_err(action: &'static str, path: &Path) -> impl FnOnce(io::Error) -> SweepError {
    let path = path.display().to_string();
    move |source| SweepError::Io {
        action,
        path,
        source,
    }
}

/// A [`SweepError::Campaign`] about `dir`.
fn campaign_err(dir: &Path, message: impl Into<String>, remedy: Option<Remedy>) -> SweepError {
    SweepError::Campaign {
        dir: dir.display().to_string(),
        message: message.into(),
        remedy,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hst_sim::metrics::Metrics;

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
    fn campaign_errors_name_the_remedy_in_words_not_flags() {
        let e = campaign_err(
            Path::new("out/c"),
            "is not empty",
            Some(Remedy::ResumeOrNewFolder),
        );
        assert_eq!(
            e.to_string(),
            "out/c: is not empty; to continue the campaign there, resume it; to start a new one, choose another folder"
        );
        let shard = Shard { index: 2, count: 3 };
        let e = campaign_err(
            Path::new("d"),
            "is not complete",
            Some(Remedy::Resume(shard)),
        );
        assert_eq!(
            e.to_string(),
            "d: is not complete; resume the campaign there as shard 2/3"
        );
        let e = campaign_err(Path::new("d"), "shards 2/2 are missing", None);
        assert_eq!(e.to_string(), "d: shards 2/2 are missing");
        assert!(e.is_input());
    }
}
