//! The rows of `runs.csv` ([`RunRow`]): one per run, how they are written
//! (one complete line each, floats in their shortest round-trip form) and
//! read back with every check resume and merge rely on. The columns are
//! described in `docs/campaigns.md`.

use std::fs;
use std::path::Path;

use super::{io_err, Layout, Shard, SweepError, METRIC_NAMES, N_METRICS};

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

    /// The line of `runs.csv`, with its newline.
    pub fn csv_line(&self) -> Vec<u8> {
        csv_line(&self.fields())
    }

    /// Parses a record of `runs.csv` laid out as `layout`.
    fn parse(rec: &csv::StringRecord, layout: &Layout) -> Result<Self, String> {
        let nk = layout.keys.len();
        let expected = nk + N_METRICS + 4;
        if rec.len() != expected {
            return Err(format!("{} fields, expected {expected}", rec.len()));
        }
        let index: u64 = rec[0]
            .parse()
            .map_err(|_| format!("index `{}` is not a run index", &rec[0]))?;
        let seed: u64 = rec[1]
            .parse()
            .map_err(|_| format!("seed `{}` is not a seed", &rec[1]))?;
        let values = (0..nk).map(|j| rec[2 + j].to_string()).collect();
        let status = RunStatus::from_name(&rec[2 + nk])
            .ok_or_else(|| format!("status `{}` is unknown", &rec[2 + nk]))?;
        let metrics = if status == RunStatus::Ok {
            let mut m = [0.0; N_METRICS];
            for (j, v) in m.iter_mut().enumerate() {
                let s = &rec[3 + nk + j];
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
            error: rec[expected - 1].to_string(),
        })
    }
}

/// A finished campaign (or shard) as read back from `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRuns {
    /// Keys and bounds.
    pub layout: Layout,
    /// Every row, sorted by index.
    pub rows: Vec<RunRow>,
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

fn csv_line(fields: &[String]) -> Vec<u8> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::with_capacity(256));
    // Writing into a Vec cannot fail.
    let _ = w.write_record(fields);
    w.into_inner().unwrap_or_default()
}

/// `runs.csv` with `rows` in the given order: the header, one line each.
pub(super) fn runs_bytes(layout: &Layout, rows: &[RunRow]) -> Vec<u8> {
    let mut out = csv_line(&layout.header());
    for r in rows {
        out.extend(r.csv_line());
    }
    out
}

/// The complete rows of a `runs.csv`, in the order of the file, and whether
/// a partial last line was left out.
pub(super) struct ReadRuns {
    pub(super) rows: Vec<RunRow>,
    pub(super) partial: bool,
}

/// Reads `runs.csv`: its header must be the layout's; rows must belong to
/// the shard of a campaign of `total`; a duplicate index must repeat the
/// same row (it is kept once).
pub(super) fn read_runs(
    path: &Path,
    layout: &Layout,
    shard: Shard,
    total: u64,
) -> Result<ReadRuns, SweepError> {
    let bytes = fs::read(path).map_err(io_err("read", path))?;
    let complete = bytes
        .iter()
        .rposition(|&b| b == b'\n')
        .map(|p| p + 1)
        .unwrap_or(0);
    let corrupt = |line: u64, message: String| SweepError::Corrupt {
        path: path.display().to_string(),
        line,
        message,
    };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(&bytes[..complete]);
    let mut records = reader.records();
    let header: Vec<String> = match records.next() {
        Some(Ok(h)) => h.iter().map(str::to_string).collect(),
        Some(Err(e)) => return Err(corrupt(1, e.to_string())),
        None => return Err(corrupt(1, "no header".into())),
    };
    if header != layout.header() {
        return Err(corrupt(
            1,
            format!(
                "the header is `{}`, expected `{}` (written by another spec or version?)",
                header.join(","),
                layout.header().join(",")
            ),
        ));
    }
    let mut seen: Vec<Option<usize>> = vec![None; shard.len(total) as usize];
    let mut rows: Vec<RunRow> = Vec::new();
    for rec in records {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            corrupt(line, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let row = RunRow::parse(&rec, layout).map_err(|m| corrupt(line, m))?;
        if row.index >= total || !shard.contains(row.index) {
            return Err(corrupt(
                line,
                format!(
                    "run {} is not in {} of a campaign of {total} runs",
                    row.index,
                    if shard == Shard::WHOLE {
                        "the runs".to_string()
                    } else {
                        format!("shard {shard}")
                    }
                ),
            ));
        }
        let slot = shard.slot(row.index);
        match seen[slot] {
            Some(i) if rows[i] == row => {}
            Some(_) => {
                return Err(corrupt(
                    line,
                    format!("run {} appears twice, with different results", row.index),
                ))
            }
            None => {
                seen[slot] = Some(rows.len());
                rows.push(row);
            }
        }
    }
    Ok(ReadRuns {
        rows,
        partial: complete < bytes.len(),
    })
}

#[cfg(test)]
mod tests {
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

    fn layout() -> Layout {
        Layout {
            keys: vec![KeyAxis {
                name: "controller.smc.switching".into(),
                scale: AxisScale::Categories(vec!["sign".into()]),
            }],
            bounds: Vec::new(),
        }
    }

    fn row(index: u64, status: RunStatus) -> RunRow {
        RunRow {
            index,
            seed: 40 + index,
            values: vec!["a, \"quoted\" value".into()],
            status,
            metrics: (status == RunStatus::Ok).then_some([0.5e-7; N_METRICS]),
            error: if status == RunStatus::Ok {
                String::new()
            } else {
                "line one\nline two".into()
            },
        }
    }

    #[test]
    fn rows_read_back_as_written_and_a_partial_last_line_is_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        let rows = [row(2, RunStatus::Ok), row(0, RunStatus::Invalid)];
        let mut bytes = runs_bytes(&layout(), &rows);
        bytes.extend(row(0, RunStatus::Invalid).csv_line()); // a repeated run
        std::fs::write(&path, &bytes).unwrap();
        let read = read_runs(&path, &layout(), Shard { index: 1, count: 2 }, 4).unwrap();
        let mut expected = rows.to_vec();
        expected[1].error = "line one line two".into();
        assert!(!read.partial);
        assert_eq!(read.rows, expected);

        bytes.extend(&row(3, RunStatus::Ok).csv_line()[..10]);
        std::fs::write(&path, &bytes).unwrap();
        let read = read_runs(&path, &layout(), Shard::WHOLE, 4).unwrap();
        assert!(read.partial);
        assert_eq!(read.rows.len(), 2);
    }

    #[test]
    fn rows_that_do_not_fit_are_corrupt_naming_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("runs.csv");
        let cases: [(Vec<u8>, u64, &str); 5] = [
            (b"index,seed\n".to_vec(), 1, "the header is `index,seed`"),
            (Vec::new(), 1, "no header"),
            (
                [runs_bytes(&layout(), &[row(1, RunStatus::Ok)])].concat(),
                2,
                "run 1 is not in shard 1/2 of a campaign of 4 runs",
            ),
            (
                [
                    runs_bytes(&layout(), &[row(0, RunStatus::Ok)]),
                    row(0, RunStatus::Failed).csv_line(),
                ]
                .concat(),
                3,
                "run 0 appears twice, with different results",
            ),
            (
                [runs_bytes(&layout(), &[]), b"0,1,x,ok,1\n".to_vec()].concat(),
                2,
                "5 fields, expected",
            ),
        ];
        for (bytes, line, needle) in cases {
            std::fs::write(&path, &bytes).unwrap();
            match read_runs(&path, &layout(), Shard { index: 1, count: 2 }, 4) {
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
