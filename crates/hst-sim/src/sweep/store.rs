//! The output folder of a campaign: its file names, `campaign.json` (what
//! resume and merge check), `runs.csv` appended run by run and rewritten
//! sorted, and the finished campaign read back. The files are described in
//! `docs/campaigns.md`. Every file but the appended `runs.csv` is written
//! with [`crate::atomic::write_atomic`].

use serde::{Deserialize, Serialize};
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::runs_csv::{read_runs, runs_bytes};
use super::{
    campaign_err, io_err, Layout, Remedy, RunRow, Shard, Summary, Sweep, SweepError, SweepRuns,
    SweepSpec,
};

/// `runs.csv`: one line per run.
pub const RUNS_FILE: &str = "runs.csv";
/// `summary.json`: [`Summary`], when every run is done.
pub const SUMMARY_FILE: &str = "summary.json";
/// `spec.toml`: the spec as given.
pub const SPEC_FILE: &str = "spec.toml";
/// `scenario.toml`: the resolved scenario with every varied key at its centre.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// `campaign.json`: what identifies the campaign for resume and merge.
pub const CAMPAIGN_FILE: &str = "campaign.json";

/// The version of the layout of the folder, in `campaign.json`.
const FORMAT: u32 = 1;

/// `campaign.json`: what resume and merge check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CampaignFile {
    format: u32,
    hst_sim_version: String,
    total_runs: u64,
    shard: String,
    spec_fnv1a64: String,
    scenario_fnv1a64: String,
}

impl CampaignFile {
    fn of(sweep: &Sweep, shard: Shard) -> Self {
        CampaignFile {
            format: FORMAT,
            hst_sim_version: env!("CARGO_PKG_VERSION").to_string(),
            total_runs: sweep.total_runs(),
            shard: shard.to_string(),
            spec_fnv1a64: fnv1a64(sweep.spec_text().as_bytes()),
            scenario_fnv1a64: fnv1a64(sweep.centre_toml().as_bytes()),
        }
    }

    fn text(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// `dir/campaign.json`.
    pub(super) fn read(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(CAMPAIGN_FILE);
        let text = fs::read_to_string(&path).map_err(io_err("read", &path))?;
        serde_json::from_str(&text).map_err(|e| SweepError::Corrupt {
            path: path.display().to_string(),
            line: e.line() as u64,
            message: e.to_string(),
        })
    }

    /// Whether both describe shards of one campaign (any shards).
    pub(super) fn same_campaign(&self, other: &Self) -> bool {
        let whole = |c: &Self| CampaignFile {
            shard: Shard::WHOLE.to_string(),
            ..c.clone()
        };
        whole(self) == whole(other)
    }

    /// The number of runs of the whole campaign.
    pub(super) fn total_runs(&self) -> u64 {
        self.total_runs
    }
}

/// FNV-1a, 64 bit: to tell two texts apart, not against an adversary.
fn fnv1a64(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// [`crate::atomic::write_atomic`], the error naming the file.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    crate::atomic::write_atomic(path, bytes).map_err(io_err("write", path))
}

/// The names in `dir`, sorted; none if it is missing.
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

/// Prepares `dir` for shard `shard` of `sweep` and returns the rows already
/// there. A missing or empty folder starts the campaign: `spec.toml`,
/// `scenario.toml`, `campaign.json` and the header of `runs.csv`. Else the
/// folder must hold this campaign and `resume` be asked for ([`check_folder`]);
/// its complete rows are kept and a partial last line is cut.
pub(super) fn open(
    sweep: &Sweep,
    dir: &Path,
    shard: Shard,
    resume: bool,
) -> Result<Vec<RunRow>, SweepError> {
    let expected = CampaignFile::of(sweep, shard);
    let fresh = check_folder(dir, &expected, resume)?;
    if fresh {
        fs::create_dir_all(dir).map_err(io_err("create", dir))?;
    }
    for (file, text) in [
        (SPEC_FILE, sweep.spec_text()),
        (SCENARIO_FILE, sweep.centre_toml()),
    ] {
        if fresh || !dir.join(file).exists() {
            write_atomic(&dir.join(file), text.as_bytes())?;
        }
    }
    if fresh {
        write_atomic(&dir.join(CAMPAIGN_FILE), expected.text().as_bytes())?;
    }
    let path = dir.join(RUNS_FILE);
    let layout = sweep.layout();
    if !path.exists() {
        write_atomic(&path, &runs_bytes(layout, &[]))?;
        return Ok(Vec::new());
    }
    let mut found = read_runs(&path, layout, shard, sweep.total_runs())?;
    if found.partial {
        // Cut the partial last line before appending to the file.
        rewrite_sorted(&path, layout, &mut found.rows)?;
    }
    Ok(found.rows)
}

/// What resume checks: whether `dir` starts a new campaign (missing or
/// empty, or a start cut short before `campaign.json`); else it must hold
/// the campaign of `expected` (same spec text, size, resolved scenario,
/// shard and hst), and `resume` be asked for.
fn check_folder(dir: &Path, expected: &CampaignFile, resume: bool) -> Result<bool, SweepError> {
    let entries = dir_entries(dir)?;
    if entries.is_empty() {
        return Ok(true);
    }
    if !resume {
        return Err(campaign_err(
            dir,
            "is not empty",
            Some(Remedy::ResumeOrNewFolder),
        ));
    }
    if !entries.iter().any(|n| n == CAMPAIGN_FILE) {
        let own = |n: &str| n == SPEC_FILE || n == SCENARIO_FILE || n.starts_with('.');
        if entries.iter().all(|n| own(n)) {
            return Ok(true); // a start that was cut short before campaign.json
        }
        return Err(campaign_err(
            dir,
            format!("is not the folder of an hst sweep (no {CAMPAIGN_FILE})"),
            Some(Remedy::NewFolder),
        ));
    }
    let found = CampaignFile::read(dir)?;
    let message = if found.spec_fnv1a64 != expected.spec_fnv1a64
        || found.total_runs != expected.total_runs
    {
        format!(
            "was started with another spec (its copy is {}): resuming needs the same spec",
            dir.join(SPEC_FILE).display()
        )
    } else if found.scenario_fnv1a64 != expected.scenario_fnv1a64 {
        format!(
            "the spec resolves to another scenario than when the campaign started (see {}): a scenario file, the shipped gains or hst changed",
            dir.join(SCENARIO_FILE).display()
        )
    } else if found.shard != expected.shard {
        return Err(campaign_err(
            dir,
            format!(
                "holds shard {} of the campaign, not {}",
                found.shard, expected.shard
            ),
            Shard::parse(&found.shard).ok().map(Remedy::Resume),
        ));
    } else if found != *expected {
        format!("was written by another version of hst ({CAMPAIGN_FILE}: {found:?})")
    } else {
        return Ok(false);
    };
    Err(campaign_err(dir, message, Some(Remedy::NewFolder)))
}

/// Refuses a folder that is not missing or empty, for a merged campaign.
pub(super) fn check_merge_folder(out: &Path) -> Result<(), SweepError> {
    if dir_entries(out)?.is_empty() {
        Ok(())
    } else {
        Err(campaign_err(
            out,
            "is not empty: merge writes a new campaign folder",
            Some(Remedy::NewFolder),
        ))
    }
}

/// `runs.csv` open for appending, one complete line per run, from any thread.
pub(super) struct Appender {
    path: PathBuf,
    file: Mutex<File>,
}

impl Appender {
    /// `dir/runs.csv`, which [`open`] has prepared.
    pub(super) fn open(dir: &Path) -> Result<Self, SweepError> {
        let path = dir.join(RUNS_FILE);
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io_err("open", &path))?;
        Ok(Appender {
            path,
            file: Mutex::new(file),
        })
    }

    /// Appends the row's line in one write to the kernel: a killed process
    /// leaves at most a partial last line.
    pub(super) fn append(&self, row: &RunRow) -> Result<(), SweepError> {
        let line = row.csv_line();
        let mut f = self.file.lock().unwrap_or_else(|p| p.into_inner());
        f.write_all(&line).map_err(io_err("write", &self.path))
    }

    /// Syncs the file to the disk.
    pub(super) fn close(self) -> Result<(), SweepError> {
        let file = self.file.into_inner().unwrap_or_else(|p| p.into_inner());
        file.sync_all().map_err(io_err("write", &self.path))
    }
}

/// Rewrites `runs.csv` with `rows`, sorted by index.
fn rewrite_sorted(path: &Path, layout: &Layout, rows: &mut [RunRow]) -> Result<(), SweepError> {
    rows.sort_by_key(|r| r.index);
    write_atomic(path, &runs_bytes(layout, rows))
}

/// Every row of the shard in `dir/runs.csv`, sorted by index; a campaign
/// that is not complete is refused.
fn read_complete(
    dir: &Path,
    layout: &Layout,
    shard: Shard,
    total: u64,
) -> Result<Vec<RunRow>, SweepError> {
    let found = read_runs(&dir.join(RUNS_FILE), layout, shard, total)?;
    let expected = shard.len(total);
    if found.partial || found.rows.len() as u64 != expected {
        return Err(campaign_err(
            dir,
            format!(
                "is not complete: {} of the {expected} runs{} in {RUNS_FILE}{}",
                found.rows.len(),
                if shard == Shard::WHOLE {
                    String::new()
                } else {
                    format!(" of shard {shard}")
                },
                if found.partial {
                    ", and a partial last line"
                } else {
                    ""
                }
            ),
            Some(Remedy::Resume(shard)),
        ));
    }
    let mut rows = found.rows;
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

/// Reads the complete `runs.csv` of `dir` back and rewrites it sorted by index.
pub(super) fn finish(
    dir: &Path,
    layout: &Layout,
    shard: Shard,
    total: u64,
) -> Result<SweepRuns, SweepError> {
    let mut rows = read_complete(dir, layout, shard, total)?;
    rewrite_sorted(&dir.join(RUNS_FILE), layout, &mut rows)?;
    Ok(SweepRuns {
        layout: layout.clone(),
        rows,
    })
}

/// `dir/summary.json`.
pub(super) fn write_summary(dir: &Path, summary: &Summary) -> Result<(), SweepError> {
    write_atomic(&dir.join(SUMMARY_FILE), summary.json().as_bytes())
}

/// Reads the finished campaign in `dir` (any shard), without running anything.
pub fn read_campaign(dir: &Path) -> Result<(SweepSpec, SweepRuns, Shard), SweepError> {
    read_finished(dir, &CampaignFile::read(dir)?)
}

/// [`read_campaign`] of a folder whose `campaign.json` is `cf`: the spec
/// must be the one hashed there, and every run of the shard there.
pub(super) fn read_finished(
    dir: &Path,
    cf: &CampaignFile,
) -> Result<(SweepSpec, SweepRuns, Shard), SweepError> {
    let spec_path = dir.join(SPEC_FILE);
    let text = fs::read_to_string(&spec_path).map_err(io_err("read", &spec_path))?;
    if fnv1a64(text.as_bytes()) != cf.spec_fnv1a64 {
        return Err(campaign_err(
            dir,
            format!("{SPEC_FILE} does not match {CAMPAIGN_FILE} (edited?)"),
            None,
        ));
    }
    let spec = SweepSpec::from_toml(&text, &spec_path.display().to_string())?;
    let layout = Layout::of(&spec);
    let shard = Shard::parse(&cf.shard).map_err(|m| SweepError::Corrupt {
        path: dir.join(CAMPAIGN_FILE).display().to_string(),
        line: 1,
        message: m,
    })?;
    let rows = read_complete(dir, &layout, shard, cf.total_runs)?;
    Ok((spec, SweepRuns { layout, rows }, shard))
}

/// Writes the folder of the whole campaign into `out` from the shards of
/// `campaign`: `spec.toml` and `scenario.toml` copied from the shard folder
/// `first`, `campaign.json` of the whole, `runs.csv` of `runs` (sorted by
/// index) and `summary.json`.
pub(super) fn write_merged(
    out: &Path,
    first: &Path,
    campaign: &CampaignFile,
    runs: &SweepRuns,
    summary: &Summary,
) -> Result<(), SweepError> {
    fs::create_dir_all(out).map_err(io_err("create", out))?;
    for file in [SPEC_FILE, SCENARIO_FILE] {
        let src = first.join(file);
        let bytes = fs::read(&src).map_err(io_err("read", &src))?;
        write_atomic(&out.join(file), &bytes)?;
    }
    let whole = CampaignFile {
        shard: Shard::WHOLE.to_string(),
        ..campaign.clone()
    };
    write_atomic(&out.join(CAMPAIGN_FILE), whole.text().as_bytes())?;
    write_atomic(&out.join(RUNS_FILE), &runs_bytes(&runs.layout, &runs.rows))?;
    write_summary(out, summary)
}
