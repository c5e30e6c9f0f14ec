//! The output folder of a campaign: its file names, its lock
//! ([`FolderLock`]), `campaign.json` (what resume and merge check),
//! `runs.csv` appended run by run and rewritten sorted in bounded memory
//! (with every row checked), the runs still to do read lazily from it
//! ([`Pending`]), a finished folder read back, and merge's folder written
//! in whole ([`write_folder`]). The files are described in
//! `docs/campaigns.md`. Every file but the appended `runs.csv` is written
//! through [`hst_io::atomic`]; the folder, its lock, the appends and the
//! removal of stale temporary files go through [`hst_io::files`].

use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{self, BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use super::runs_csv::{RowFormat, RowReader};
use super::sort::{self, Input, Sorted, Sorter};
use super::{
    campaign_err, fnv1a64, io_err, DrawFigures, Layout, Remedy, RunRow, RunStatus, RunsFile, Shard,
    Summary, Sweep, SweepError, SweepSpec,
};
use hst_io::atomic::{AtomicFile, FolderKind, StagingFolder};
use hst_io::files::{self, AppendFile, LockError};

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

/// The version of the layout of the folder, in `campaign.json` (2: the
/// `checksum` column of `runs.csv`; 3: its `arrival_delay_s` column).
const FORMAT: u32 = 3;

/// `campaign.json`: what resume and merge check.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CampaignFile {
    format: u32,
    /// hst's version (its crates are versioned together; the key is named
    /// for the crate that held the campaigns when it was introduced).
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
            spec_fnv1a64: fnv1a64(&[sweep.spec_text().as_bytes()]),
            scenario_fnv1a64: fnv1a64(&[sweep.centre_toml().as_bytes()]),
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

    /// How its rows are written: each row's checksum binds it to the
    /// campaign's spec and scenario.
    fn row_format(&self, layout: &Layout) -> RowFormat {
        RowFormat::new(
            layout,
            format!("{},{}", self.spec_fnv1a64, self.scenario_fnv1a64),
        )
    }
}

/// [`hst_io::atomic::write_atomic`], the error naming the file.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    hst_io::atomic::write_atomic(path, bytes).map_err(io_err("write", path))
}

/// The names in `dir`, sorted; none if it is missing.
fn dir_entries(dir: &Path) -> Result<Vec<String>, SweepError> {
    files::entry_names(dir).map_err(io_err("read", dir))
}

/// A campaign folder held by this process while the value lives:
/// exclusively by a campaign that runs or resumes there, shared by the
/// merges that read it ([`hst_io::files::FolderLock`]: the operating
/// system's advisory lock on the folder itself, no lock file).
pub(super) struct FolderLock {
    _lock: files::FolderLock,
}

impl FolderLock {
    /// For a campaign that runs in `dir`.
    pub(super) fn exclusive(dir: &Path) -> Result<Self, SweepError> {
        Self::take(dir, true)
    }

    /// For a merge that reads `dir`.
    pub(super) fn shared(dir: &Path) -> Result<Self, SweepError> {
        Self::take(dir, false)
    }

    fn take(dir: &Path, exclusive: bool) -> Result<Self, SweepError> {
        let taken = if exclusive {
            files::FolderLock::try_exclusive(dir)
        } else {
            files::FolderLock::try_shared(dir)
        };
        match taken {
            Ok(lock) => Ok(FolderLock { _lock: lock }),
            Err(LockError::InUse) => Err(campaign_err(
                dir,
                "is in use by another hst process (a campaign that runs there, or a merge that reads it); try again when it has ended",
                None,
            )),
            Err(LockError::Io { action, source }) => Err(io_err(action, dir)(source)),
        }
    }
}

/// The cancel flag of a campaign, checked row by row in the long passes.
#[derive(Clone, Copy)]
pub(super) struct Cancel<'a>(pub(super) Option<&'a AtomicBool>);

impl Cancel<'_> {
    /// Whether the flag is set.
    pub(super) fn is_set(&self) -> bool {
        self.0.is_some_and(|c| c.load(Ordering::SeqCst))
    }

    /// [`SweepError::Cancelled`] once the flag is set.
    pub(super) fn check(&self) -> Result<(), SweepError> {
        if self.is_set() {
            Err(SweepError::Cancelled)
        } else {
            Ok(())
        }
    }
}

/// A campaign folder prepared by [`open`], held until this is dropped.
pub(super) struct Opened {
    _lock: FolderLock,
    /// How its rows are written.
    pub(super) format: RowFormat,
    /// The runs found in `runs.csv` (each once).
    pub(super) done: u64,
    /// Of those, the runs that did not end `ok`.
    pub(super) failed: u64,
    /// The bytes of `runs.csv` that hold them, sorted: what [`Pending`] reads.
    sorted_len: u64,
}

/// Prepares `dir` for shard `shard` of `sweep` (creating it if missing) and
/// holds it. A missing or empty folder starts the campaign: `spec.toml`,
/// `scenario.toml`, `campaign.json` and the header of `runs.csv`. Else the
/// folder must hold this campaign and `resume` be asked for
/// ([`check_folder`]); `runs.csv` is then checked row by row (each row's
/// checksum, its seed and varied values against the plan, its shard),
/// rewritten sorted with each run once, a partial last line cut.
pub(super) fn open(
    sweep: &Sweep,
    dir: &Path,
    shard: Shard,
    resume: bool,
    cancel: Cancel,
) -> Result<Opened, SweepError> {
    let expected = CampaignFile::of(sweep, shard);
    files::create_dir_all(dir).map_err(io_err("create", dir))?;
    let lock = FolderLock::exclusive(dir)?;
    let fresh = check_folder(dir, &expected, resume)?;
    remove_stale_temporaries(dir)?;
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
    let format = expected.row_format(sweep.layout());
    let path = dir.join(RUNS_FILE);
    let found = if path.exists() {
        rewrite_sorted(dir, &format, shard, sweep.total_runs(), Some(sweep), cancel)?
    } else {
        let header = format.header_line();
        write_atomic(&path, &header)?;
        SortedRows {
            rows: 0,
            failed: 0,
            bytes: header.len() as u64,
        }
    };
    Ok(Opened {
        _lock: lock,
        format,
        done: found.rows,
        failed: found.failed,
        sorted_len: found.bytes,
    })
}

/// Removes the temporary files that a process killed while writing left
/// in `dir` (`.{file}.tmp-{pid}` of [`hst_io::atomic`], `.runs.csv.sort-…`
/// of the sorting): `dir` is held, so none of them is in use.
fn remove_stale_temporaries(dir: &Path) -> Result<(), SweepError> {
    let sorting = format!(".{RUNS_FILE}.sort-");
    for name in dir_entries(dir)? {
        let path = dir.join(&name);
        let ours = name.starts_with('.') && (name.contains(".tmp-") || name.starts_with(&sorting));
        if ours && path.is_file() {
            files::remove_file(&path).map_err(io_err("remove", &path))?;
        }
    }
    Ok(())
}

/// What resume checks: whether `dir` starts a new campaign (empty, or a
/// start cut short before `campaign.json`); else it must hold the campaign
/// of `expected` (same spec text, size, resolved scenario, shard, format
/// and hst), and `resume` be asked for.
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

/// `runs.csv` open for appending, one complete line per run, from any
/// thread ([`AppendFile`]).
pub(super) struct Appender {
    path: PathBuf,
    format: RowFormat,
    file: AppendFile,
}

impl Appender {
    /// `dir/runs.csv`, which [`open`] has prepared.
    pub(super) fn open(dir: &Path, format: &RowFormat) -> Result<Self, SweepError> {
        let path = dir.join(RUNS_FILE);
        let file = AppendFile::open(&path).map_err(io_err("open", &path))?;
        Ok(Appender {
            path,
            format: format.clone(),
            file,
        })
    }

    /// Appends the row's line in one write to the kernel: a killed process
    /// leaves at most a partial last line.
    pub(super) fn append(&self, row: &RunRow) -> Result<(), SweepError> {
        let line = self.format.line(row);
        self.file.append(&line).map_err(io_err("write", &self.path))
    }

    /// Syncs the file to the disk.
    pub(super) fn close(self) -> Result<(), SweepError> {
        self.file.sync().map_err(io_err("write", &self.path))
    }
}

/// The indices of a shard that are not among the sorted rows at the start
/// of `runs.csv` (as [`open`] left it), in order. They are found by reading
/// those rows alongside, so no list of indices is ever held.
pub(super) struct Pending {
    path: PathBuf,
    done: io::Split<io::Take<BufReader<File>>>,
    next_done: Option<u64>,
    line: u64,
    next: u64,
    step: u64,
    end: u64,
}

impl Pending {
    /// The runs of `shard` of a campaign of `total` that `opened` lacks.
    pub(super) fn new(
        dir: &Path,
        opened: &Opened,
        shard: Shard,
        total: u64,
    ) -> Result<Self, SweepError> {
        let path = dir.join(RUNS_FILE);
        let file = File::open(&path).map_err(io_err("read", &path))?;
        let mut done = BufReader::new(file).take(opened.sorted_len).split(b'\n');
        done.next(); // the header
        let mut pending = Pending {
            done,
            next_done: None,
            line: 1,
            next: shard.index - 1,
            step: shard.count,
            end: total,
            path,
        };
        pending.advance()?;
        Ok(pending)
    }

    /// Reads the index of the next sorted row.
    fn advance(&mut self) -> Result<(), SweepError> {
        self.line += 1;
        self.next_done = match self.done.next() {
            None => None,
            Some(line) => {
                let line = line.map_err(io_err("read", &self.path))?;
                let field = line.split(|&b| b == b',').next().unwrap_or_default();
                let index = std::str::from_utf8(field).ok().and_then(|s| s.parse().ok());
                Some(index.ok_or_else(|| SweepError::Corrupt {
                    path: self.path.display().to_string(),
                    line: self.line,
                    message: "no run index".into(),
                })?)
            }
        };
        Ok(())
    }
}

impl Iterator for Pending {
    type Item = Result<u64, SweepError>;

    fn next(&mut self) -> Option<Self::Item> {
        'index: while self.next < self.end {
            let i = self.next;
            self.next += self.step;
            while let Some(d) = self.next_done.filter(|&d| d <= i) {
                if let Err(e) = self.advance() {
                    return Some(Err(e));
                }
                if d == i {
                    continue 'index;
                }
            }
            return Some(Ok(i));
        }
        None
    }
}

/// Rows sorted into `runs.csv` by [`rewrite_sorted`].
struct SortedRows {
    rows: u64,
    failed: u64,
    /// The file's bytes.
    bytes: u64,
}

/// Reads `dir/runs.csv` (each row checked by its checksum, its shard, and
/// by `sweep`'s plan if given), and rewrites it sorted by index, each run
/// once (a run that appears twice must repeat the same row); a partial
/// last line is left out. In bounded memory, through [`Sorter`].
fn rewrite_sorted(
    dir: &Path,
    format: &RowFormat,
    shard: Shard,
    total: u64,
    sweep: Option<&Sweep>,
    cancel: Cancel,
) -> Result<SortedRows, SweepError> {
    let path = dir.join(RUNS_FILE);
    let corrupt = |line: u64, message: String| SweepError::Corrupt {
        path: path.display().to_string(),
        line,
        message,
    };
    let mut sorter = Sorter::new(dir, format);
    for placed in RowReader::open(&path, format)? {
        cancel.check()?;
        let (line, row) = placed?;
        check_row(&row, shard, total, sweep).map_err(|m| corrupt(line, m))?;
        sorter.push((line, row))?;
    }
    let mut out = AtomicFile::create(&path).map_err(io_err("write", &path))?;
    let header = format.header_line();
    out.write_all(&header).map_err(io_err("write", &path))?;
    let mut found = SortedRows {
        rows: 0,
        failed: 0,
        bytes: header.len() as u64,
    };
    let mut last: Option<RunRow> = None;
    for placed in sorter.finish()? {
        cancel.check()?;
        let (line, row) = placed?;
        if let Some(prev) = last.as_ref().filter(|p| p.index == row.index) {
            if *prev == row {
                continue;
            }
            return Err(corrupt(
                line,
                format!("run {} appears twice, with different results", row.index),
            ));
        }
        let text = format.line(&row);
        out.write_all(&text).map_err(io_err("write", &path))?;
        found.rows += 1;
        found.failed += u64::from(row.status != RunStatus::Ok);
        found.bytes += text.len() as u64;
        last = Some(row);
    }
    out.commit().map_err(io_err("write", &path))?;
    Ok(found)
}

/// The checks of one row beyond its checksum: its shard, and the seed and
/// varied values that `sweep`'s plan gives its index.
fn check_row(row: &RunRow, shard: Shard, total: u64, sweep: Option<&Sweep>) -> Result<(), String> {
    if row.index >= total || !shard.contains(row.index) {
        return Err(format!(
            "run {} is not in {} of a campaign of {total} runs",
            row.index,
            if shard == Shard::WHOLE {
                "the runs".to_string()
            } else {
                format!("shard {shard}")
            }
        ));
    }
    sweep.map_or(Ok(()), |s| s.check_row(row))
}

/// Rewrites the complete `runs.csv` of `dir` sorted by index; a campaign
/// that is not complete is refused.
pub(super) fn finish(
    dir: &Path,
    format: &RowFormat,
    shard: Shard,
    total: u64,
    cancel: Cancel,
) -> Result<RunsFile, SweepError> {
    let found = rewrite_sorted(dir, format, shard, total, None, cancel)?;
    if found.rows != shard.len(total) {
        return Err(incomplete(dir, found.rows, shard, total, false));
    }
    Ok(RunsFile::new(dir.join(RUNS_FILE), format, found.rows))
}

/// "is not complete": `rows` of the runs of `shard` are in `runs.csv`.
fn incomplete(dir: &Path, rows: u64, shard: Shard, total: u64, partial: bool) -> SweepError {
    campaign_err(
        dir,
        format!(
            "is not complete: {rows} of the {} runs{} in {RUNS_FILE}{}",
            shard.len(total),
            if shard == Shard::WHOLE {
                String::new()
            } else {
                format!(" of shard {shard}")
            },
            if partial {
                ", and a partial last line"
            } else {
                ""
            }
        ),
        Some(Remedy::Resume(shard)),
    )
}

/// `dir/summary.json`.
pub(super) fn write_summary(dir: &Path, summary: &Summary) -> Result<(), SweepError> {
    write_atomic(&dir.join(SUMMARY_FILE), summary.json().as_bytes())
}

/// Reads the finished campaign (or shard) in `dir` back, without running
/// anything: its spec, its rows (checked as merge checks them) and its
/// shard. The folder is held while it is read.
pub fn read_campaign(dir: &Path) -> Result<(SweepSpec, RunsFile, Shard), SweepError> {
    let _lock = FolderLock::shared(dir)?;
    let cf = CampaignFile::read(dir)?;
    let sweep = folder_sweep(dir, &cf)?;
    let (runs, shard) = read_finished(dir, &cf, &sweep)?;
    Ok((sweep.spec().clone(), runs, shard))
}

/// The campaign of the folder `dir` (whose `campaign.json` is `cf`) as its
/// own files give it: `spec.toml`, which must be the one hashed there, on
/// `scenario.toml`. What the rows of its `runs.csv` are checked against.
pub(super) fn folder_sweep(dir: &Path, cf: &CampaignFile) -> Result<Sweep, SweepError> {
    if cf.format != FORMAT {
        return Err(campaign_err(
            dir,
            format!(
                "was written by another version of hst (its folder format is {}, this hst reads {FORMAT})",
                cf.format
            ),
            None,
        ));
    }
    // A file of the folder, which must be the one hashed in campaign.json.
    let read = |file: &str, hash: &str| {
        let path = dir.join(file);
        let text = fs::read_to_string(&path).map_err(io_err("read", &path))?;
        if fnv1a64(&[text.as_bytes()]) != hash {
            return Err(campaign_err(
                dir,
                format!("{file} does not match {CAMPAIGN_FILE} (edited?)"),
                None,
            ));
        }
        Ok(text)
    };
    let text = read(SPEC_FILE, &cf.spec_fnv1a64)?;
    let scenario = read(SCENARIO_FILE, &cf.scenario_fnv1a64)?;
    Sweep::from_folder(&text, &dir.join(SPEC_FILE).display().to_string(), &scenario)
}

/// The rows of the finished campaign (or shard) in `dir`, whose
/// `campaign.json` is `cf`: every run of its shard once, sorted, each row
/// checked by its checksum and by `sweep`'s plan. A folder that is not
/// complete (or not sorted: its last step did not run) is refused.
pub(super) fn read_finished(
    dir: &Path,
    cf: &CampaignFile,
    sweep: &Sweep,
) -> Result<(RunsFile, Shard), SweepError> {
    let shard = Shard::parse(&cf.shard).map_err(|m| SweepError::Corrupt {
        path: dir.join(CAMPAIGN_FILE).display().to_string(),
        line: 1,
        message: m,
    })?;
    let path = dir.join(RUNS_FILE);
    let format = cf.row_format(sweep.layout());
    let reader = RowReader::open(&path, &format)?;
    let partial = reader.partial();
    let mut rows = 0u64;
    let mut sorted = true;
    for placed in reader {
        let (line, row) = placed?;
        check_row(&row, shard, cf.total_runs, Some(sweep)).map_err(|message| {
            SweepError::Corrupt {
                path: path.display().to_string(),
                line,
                message,
            }
        })?;
        sorted &= row.index == shard.index - 1 + rows * shard.count;
        rows += 1;
    }
    if partial || rows < shard.len(cf.total_runs) {
        return Err(incomplete(dir, rows, shard, cf.total_runs, partial));
    }
    if !sorted {
        return Err(campaign_err(
            dir,
            format!("is not finished: {RUNS_FILE} is not sorted or holds a run twice (the campaign stopped before its last step)"),
            Some(Remedy::Resume(shard)),
        ));
    }
    Ok((RunsFile::new(path, &format, rows), shard))
}

/// Writes the folder of the whole campaign into `out` (missing or empty)
/// from the finished shards `parts` of `campaign` (laid out as `layout`), in whole
/// ([`write_folder`]): `spec.toml` and `scenario.toml` copied from the
/// shard folder `first`, `campaign.json` of the whole, `runs.csv` with the
/// rows of every shard interleaved by index, the figures (by `figures`)
/// and `summary.json` last.
pub(super) fn write_merged(
    out: &Path,
    first: &Path,
    campaign: &CampaignFile,
    layout: &Layout,
    parts: &[RunsFile],
    figures: Option<DrawFigures>,
) -> Result<(RunsFile, Summary), SweepError> {
    let format = campaign.row_format(layout);
    let summary = write_folder(out, |staging| {
        let tmp = staging.path();
        let write = |file: &str, bytes: &[u8]| {
            staging
                .write(file, bytes)
                .map_err(io_err("write", &tmp.join(file)))
        };
        for file in [SPEC_FILE, SCENARIO_FILE] {
            let src = first.join(file);
            let bytes = fs::read(&src).map_err(io_err("read", &src))?;
            write(file, &bytes)?;
        }
        let whole = CampaignFile {
            shard: Shard::WHOLE.to_string(),
            ..campaign.clone()
        };
        write(CAMPAIGN_FILE, whole.text().as_bytes())?;
        let inputs: Vec<Input> = parts
            .iter()
            .map(|p| Box::new(move || Ok(Box::new(p.reader()?) as Sorted)) as Input)
            .collect();
        let path = tmp.join(RUNS_FILE);
        let mut file = AtomicFile::create(&path).map_err(io_err("write", &path))?;
        file.write_all(&format.header_line())
            .map_err(io_err("write", &path))?;
        let not_once = || {
            campaign_err(
                out,
                "the shards do not add up to every run exactly once",
                None,
            )
        };
        let mut rows = 0u64;
        for placed in sort::merge(inputs, tmp, &format)? {
            let (_, row) = placed?;
            if row.index != rows {
                return Err(not_once());
            }
            file.write_all(&format.line(&row))
                .map_err(io_err("write", &path))?;
            rows += 1;
        }
        file.commit().map_err(io_err("write", &path))?;
        if rows != campaign.total_runs() {
            return Err(not_once());
        }
        let runs = RunsFile::new(path, &format, rows);
        let summary = Summary::of(&runs)?;
        if let Some(draw) = figures {
            draw(tmp, &runs, &summary).map_err(|source| SweepError::Figures {
                dir: out.display().to_string(),
                source,
            })?;
        }
        write_summary(tmp, &summary)?;
        Ok(summary)
    })?;
    let runs = RunsFile::new(out.join(RUNS_FILE), &format, campaign.total_runs());
    Ok((runs, summary))
}

/// What a merged campaign's folder may replace: only an empty folder (a
/// non-empty one is refused before, by [`check_merge_folder`]).
const MERGED_FOLDER: FolderKind = FolderKind {
    writer: "hst merge",
    owns: |_| false,
};

/// Writes the new folder `out` in whole ([`hst_io::atomic::write_folder`]):
/// `fill` writes its files into a temporary folder beside it, which then
/// takes the place of the missing or empty `out`; on any error `out` is left
/// as it was.
fn write_folder<T>(
    out: &Path,
    fill: impl FnOnce(&StagingFolder) -> Result<T, SweepError>,
) -> Result<T, SweepError> {
    hst_io::atomic::write_folder(out, &MERGED_FOLDER, fill)
}
