//! The rows of `runs.csv` ([`RunRow`]): one per run, how they are written
//! (one complete line each, floats in their shortest round-trip form, a
//! checksum at the end) and read back, streaming, with every check of a
//! single row ([`RowFormat`], [`RowReader`]). [`RowSource`] is what the
//! summary and the figures read: the rows in memory ([`SweepRuns`]) or a
//! finished file ([`RunsFile`]), never all of a file at once. The columns
//! are described in `docs/campaigns.md`.

use std::fs::File;
use std::io::{self, BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::{fnv1a64, io_err, Layout, SweepError, METRIC_NAMES, N_METRICS};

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
    /// The fields of its line but the checksum.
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
}

/// The rows of a campaign (or shard) in index order, readable more than
/// once: what [`super::Summary::of`] and the figures read, pass by pass,
/// without holding the rows of a file in memory.
pub trait RowSource {
    /// The varied keys and the bounds.
    fn layout(&self) -> &Layout;

    /// Calls `f` with every row, in index order; stops at the first error
    /// (of reading, or of `f`).
    fn for_each_row(
        &self,
        f: &mut dyn FnMut(&RunRow) -> Result<(), SweepError>,
    ) -> Result<(), SweepError>;
}

/// The rows of a campaign (or shard) in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRuns {
    /// Keys and bounds.
    pub layout: Layout,
    /// Every row, sorted by index.
    pub rows: Vec<RunRow>,
}

impl RowSource for SweepRuns {
    fn layout(&self) -> &Layout {
        &self.layout
    }

    fn for_each_row(
        &self,
        f: &mut dyn FnMut(&RunRow) -> Result<(), SweepError>,
    ) -> Result<(), SweepError> {
        self.rows.iter().try_for_each(f)
    }
}

/// A finished `runs.csv`: every row of its campaign (or shard) once, sorted
/// by index, read from the disk on each pass.
#[derive(Clone, Debug, PartialEq)]
pub struct RunsFile {
    path: PathBuf,
    format: RowFormat,
    rows: u64,
}

impl RunsFile {
    /// A sorted file of `rows` rows that [`RowReader`] has checked.
    pub(super) fn new(path: PathBuf, format: &RowFormat, rows: u64) -> Self {
        RunsFile {
            path,
            format: format.clone(),
            rows,
        }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its rows.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Its rows, read in order.
    pub(super) fn reader(&self) -> Result<RowReader<'_>, SweepError> {
        RowReader::open(&self.path, &self.format)
    }
}

impl RowSource for RunsFile {
    fn layout(&self) -> &Layout {
        &self.format.layout
    }

    fn for_each_row(
        &self,
        f: &mut dyn FnMut(&RunRow) -> Result<(), SweepError>,
    ) -> Result<(), SweepError> {
        for placed in self.reader()? {
            f(&placed?.1)?;
        }
        Ok(())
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
pub(super) fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => one_line(s),
        toml::Value::Float(f) => float_text(*f),
        other => other.to_string(),
    }
}

fn one_line(s: &str) -> String {
    s.replace(['\n', '\r'], " ")
}

/// The fields as one CSV line, with its newline.
fn csv_line<I: IntoIterator<Item = T>, T: AsRef<[u8]>>(fields: I) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::with_capacity(256));
    // Writing into a Vec cannot fail.
    let _ = w.write_record(fields);
    w.into_inner().unwrap_or_default()
}

/// A row placed in its file: the 1-based line it was read from, for errors.
pub(super) type Placed = (u64, RunRow);

/// How the rows of one campaign are written and read: the columns of its
/// layout, and the campaign that the checksum of every row binds it to (so
/// that neither an edited row nor a row of another campaign is taken).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct RowFormat {
    layout: Layout,
    campaign: String,
}

impl RowFormat {
    /// The rows of `layout` in the campaign named by `campaign` (the hashes
    /// of its spec and scenario, as in `campaign.json`).
    pub(super) fn new(layout: &Layout, campaign: String) -> Self {
        RowFormat {
            layout: layout.clone(),
            campaign,
        }
    }

    /// The header line.
    pub(super) fn header_line(&self) -> Vec<u8> {
        csv_line(self.layout.header())
    }

    /// The checksum of a line's text before its checksum field (without
    /// the comma): FNV-1a over the campaign, a newline and that text.
    fn checksum(&self, body: &[u8]) -> String {
        fnv1a64(&[self.campaign.as_bytes(), b"\n", body])
    }

    /// The row's line, its checksum last, with its newline.
    pub(super) fn line(&self, row: &RunRow) -> Vec<u8> {
        let mut line = csv_line(row.fields());
        line.pop(); // the newline
        let sum = self.checksum(&line);
        line.push(b',');
        line.extend_from_slice(sum.as_bytes());
        line.push(b'\n');
        line
    }

    /// Parses a record whose row starts at field `first`; its checksum must
    /// match.
    pub(super) fn parse(&self, rec: &csv::StringRecord, first: usize) -> Result<RunRow, String> {
        let nk = self.layout.keys.len();
        let expected = nk + N_METRICS + 5;
        let f = |j: usize| &rec[first + j];
        if rec.len() != first + expected {
            return Err(format!(
                "{} fields, expected {expected}",
                rec.len() - first.min(rec.len())
            ));
        }
        let index: u64 = f(0)
            .parse()
            .map_err(|_| format!("index `{}` is not a run index", f(0)))?;
        let body = csv_line(rec.iter().skip(first).take(expected - 1));
        if self.checksum(&body[..body.len() - 1]) != f(expected - 1) {
            return Err(format!(
                "run {index}: the row does not match its checksum `{}` (edited, or from another campaign?)",
                f(expected - 1)
            ));
        }
        let seed: u64 = f(1)
            .parse()
            .map_err(|_| format!("seed `{}` is not a seed", f(1)))?;
        let values = (0..nk).map(|j| f(2 + j).to_string()).collect();
        let status = RunStatus::from_name(f(2 + nk))
            .ok_or_else(|| format!("status `{}` is unknown", f(2 + nk)))?;
        let metrics = if status == RunStatus::Ok {
            let mut m = [0.0; N_METRICS];
            for (j, v) in m.iter_mut().enumerate() {
                let s = f(3 + nk + j);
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
            error: f(expected - 2).to_string(),
        })
    }
}

/// The complete lines of a file (up to its last newline) and its length.
fn complete_len(file: &mut File) -> io::Result<(u64, u64)> {
    let len = file.seek(SeekFrom::End(0))?;
    let mut end = len;
    let mut block = [0u8; 4096];
    while end > 0 {
        let start = end.saturating_sub(block.len() as u64);
        let part = &mut block[..(end - start) as usize];
        file.seek(SeekFrom::Start(start))?;
        file.read_exact(part)?;
        if let Some(p) = part.iter().rposition(|&b| b == b'\n') {
            return Ok((start + p as u64 + 1, len));
        }
        end = start;
    }
    Ok((0, len))
}

/// The rows of a `runs.csv`, read one at a time in the order of the file:
/// its header must be the format's, every row must parse and match its
/// checksum. A partial last line (a killed process) is left out and
/// [`RowReader::partial`] says so; the checks that need more than one row
/// are the caller's.
pub(super) struct RowReader<'a> {
    path: &'a Path,
    format: &'a RowFormat,
    records: csv::StringRecordsIntoIter<io::Take<BufReader<File>>>,
    partial: bool,
}

impl<'a> RowReader<'a> {
    /// Opens `path` and checks its header.
    pub(super) fn open(path: &'a Path, format: &'a RowFormat) -> Result<Self, SweepError> {
        let mut file = File::open(path).map_err(io_err("read", path))?;
        let (complete, len) = complete_len(&mut file).map_err(io_err("read", path))?;
        file.seek(SeekFrom::Start(0))
            .map_err(io_err("read", path))?;
        let mut records = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .from_reader(BufReader::new(file).take(complete))
            .into_records();
        let corrupt = |message: String| SweepError::Corrupt {
            path: path.display().to_string(),
            line: 1,
            message,
        };
        let header: Vec<String> = match records.next() {
            Some(Ok(h)) => h.iter().map(str::to_string).collect(),
            Some(Err(e)) => return Err(corrupt(e.to_string())),
            None => return Err(corrupt("no header".into())),
        };
        let expected = format.layout.header();
        if header != expected {
            return Err(corrupt(format!(
                "the header is `{}`, expected `{}` (written by another spec or version?)",
                header.join(","),
                expected.join(",")
            )));
        }
        Ok(RowReader {
            path,
            format,
            records,
            partial: complete < len,
        })
    }

    /// Whether the file ends in a partial line, which is left out.
    pub(super) fn partial(&self) -> bool {
        self.partial
    }

    /// A [`SweepError::Corrupt`] of this file.
    fn corrupt(&self, line: u64, message: String) -> SweepError {
        SweepError::Corrupt {
            path: self.path.display().to_string(),
            line,
            message,
        }
    }
}

impl Iterator for RowReader<'_> {
    type Item = Result<Placed, SweepError>;

    fn next(&mut self) -> Option<Self::Item> {
        let rec = match self.records.next()? {
            Ok(rec) => rec,
            Err(e) => {
                let line = e.position().map(|p| p.line()).unwrap_or(0);
                return Some(Err(self.corrupt(line, e.to_string())));
            }
        };
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        Some(
            self.format
                .parse(&rec, 0)
                .map(|row| (line, row))
                .map_err(|m| self.corrupt(line, m)),
        )
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::sweep::{AxisScale, KeyAxis};

    #[test]
    fn floats_in_runs_csv_round_trip() {
        for v in [0.0, 1.0, 0.1, 1e-12, 1.5e-5, 123456.789, 2e20, -3.25e-7] {
            let t = float_text(v);
            assert_eq!(t.parse::<f64>().unwrap(), v, "{t}");
        }
        assert_eq!(float_text(1.5e-12), "1.5e-12");
        assert_eq!(float_text(0.25), "0.25");
    }

    pub(in crate::sweep) fn layout() -> Layout {
        Layout {
            keys: vec![KeyAxis {
                name: "controller.smc.switching".into(),
                scale: AxisScale::Categories(vec!["sign".into()]),
            }],
            bounds: Vec::new(),
        }
    }

    pub(in crate::sweep) fn format() -> RowFormat {
        RowFormat::new(&layout(), "0123456789abcdef,fedcba9876543210".into())
    }

    pub(in crate::sweep) fn row(index: u64, status: RunStatus) -> RunRow {
        RunRow {
            index,
            seed: 40 + index,
            values: vec!["a, \"quoted\" value".into()],
            status,
            metrics: (status == RunStatus::Ok).then_some([0.5e-7 * (index + 1) as f64; N_METRICS]),
            error: if status == RunStatus::Ok {
                String::new()
            } else {
                "line one line two".into()
            },
        }
    }

    /// `runs.csv` of `rows` in the given order.
    pub(in crate::sweep) fn file(format: &RowFormat, rows: &[RunRow]) -> Vec<u8> {
        let mut out = format.header_line();
        for r in rows {
            out.extend(format.line(r));
        }
        out
    }

    fn read(path: &Path, format: &RowFormat) -> Result<(Vec<Placed>, bool), SweepError> {
        let reader = RowReader::open(path, format)?;
        let partial = reader.partial();
        Ok((reader.collect::<Result<_, _>>()?, partial))
    }

    #[test]
    fn rows_read_back_as_written_and_a_partial_last_line_is_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        let rows = [row(2, RunStatus::Ok), row(0, RunStatus::Invalid)];
        let mut bytes = file(&format(), &rows);
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with("index,seed,controller.smc.switching,status,"));
        assert!(text.lines().next().unwrap().ends_with(",error,checksum"));
        std::fs::write(&path, &bytes).unwrap();
        let (read_rows, partial) = read(&path, &format()).unwrap();
        assert!(!partial);
        assert_eq!(read_rows, vec![(2, rows[0].clone()), (3, rows[1].clone())]);

        bytes.extend(&format().line(&row(3, RunStatus::Ok))[..10]);
        std::fs::write(&path, &bytes).unwrap();
        let (read_rows, partial) = read(&path, &format()).unwrap();
        assert!(partial);
        assert_eq!(read_rows.len(), 2);
        // a file of a header cut short has no complete line
        std::fs::write(&path, b"index,se").unwrap();
        assert!(read(&path, &format()).is_err());
    }

    #[test]
    fn rows_that_do_not_fit_are_corrupt_naming_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        let good = format().line(&row(1, RunStatus::Ok));
        let edit = |from: &str, to: &str| {
            let line = String::from_utf8(good.clone()).unwrap();
            assert!(line.contains(from), "{line}");
            [
                file(&format(), &[]),
                line.replacen(from, to, 1).into_bytes(),
            ]
            .concat()
        };
        let other_campaign = RowFormat::new(&layout(), "another".into());
        let cases: [(Vec<u8>, u64, &str); 7] = [
            (b"index,seed\n".to_vec(), 1, "the header is `index,seed`"),
            (Vec::new(), 1, "no header"),
            (
                [file(&format(), &[]), b"0,1,x,ok,1\n".to_vec()].concat(),
                2,
                "5 fields, expected 27",
            ),
            (
                edit(",41,", ",42,"),
                2,
                "run 1: the row does not match its checksum",
            ),
            (edit(",ok,", ",failed,"), 2, "does not match its checksum"),
            (edit("1e-7,", "2e-7,"), 2, "does not match its checksum"),
            (
                file(&other_campaign, &[row(1, RunStatus::Ok)]),
                2,
                "from another campaign?",
            ),
        ];
        for (bytes, line, needle) in cases {
            std::fs::write(&path, &bytes).unwrap();
            match read(&path, &format()) {
                Err(SweepError::Corrupt {
                    line: l, message, ..
                }) => {
                    assert!(l == line && message.contains(needle), "{l}: {message}")
                }
                Err(e) => panic!("{e}"),
                Ok(_) => panic!("accepted: {needle}"),
            }
        }
    }
}
