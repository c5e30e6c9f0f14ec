//! Time series from CSV files: a test-rig log, a measured drive cycle, an
//! open-loop input table. One streaming reader ([`SeriesReader`]) for all
//! of them, so that every such file is read and checked the same way:
//!
//! * a header line names the columns, units in the names as everywhere in
//!   hst (`t_s`, `dp_bar`, `omega_m_rad_s`); `t_s` is required;
//! * the caller asks for the columns it knows; a column it does not know is
//!   ignored and listed ([`SeriesReader::ignored`]); a column named twice is
//!   an error;
//! * every value the caller asked for must be a finite number, and `t_s`
//!   must increase strictly from row to row; anything else is an error
//!   naming the file, the line and the column ([`SeriesError`]);
//! * lines starting with `#` are comments; spaces around values are
//!   ignored;
//! * the file is read row by row: memory does not grow with its length
//!   (a log of hours, 10⁷ rows, streams), and a line is at most
//!   [`MAX_LINE_BYTES`] long, the header at most [`MAX_COLUMNS`] columns,
//!   so that no single line can take unbounded memory either. Only
//!   regular files are opened ([`crate::input::open_regular`]).

use crate::input::{open_regular, printable};
use std::fmt;
use std::io::{self, BufReader, Read};
use std::path::Path;

/// The longest line a series file may have, in bytes (64 KiB).
pub const MAX_LINE_BYTES: usize = 64 << 10;

/// The most columns a series file may have.
pub const MAX_COLUMNS: usize = 1024;

/// The name of the time column.
pub const TIME_COLUMN: &str = "t_s";

/// What is wrong with a series file: `FILE, line L, column `c`: message`
/// (line and column where known).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeriesError {
    /// The file as the user named it.
    pub path: String,
    /// 1-based line of the file, where known.
    pub line: Option<u64>,
    /// The column, where the error is about one.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SeriesError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path)?;
        if let Some(line) = self.line {
            write!(f, ", line {line}")?;
        }
        if let Some(column) = &self.column {
            write!(f, ", column `{column}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SeriesError {}

/// The most rows a caller takes from a series file it holds in memory (an
/// input table, a smoothed cycle), and the setting that says so, for the
/// error: the reader itself streams any length.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowLimit<'a> {
    /// The most rows (or values made of them).
    pub max: u64,
    /// The setting that gives it, as the user names it (`limits.max_samples`).
    pub setting: &'a str,
}

impl RowLimit<'_> {
    /// Ok while `count` ≤ [`Self::max`]; else the error of `reader`'s file:
    /// more `what` than the limit, named by its setting.
    pub fn check(&self, reader: &SeriesReader, count: u64, what: &str) -> Result<(), SeriesError> {
        if count <= self.max {
            return Ok(());
        }
        Err(reader.error(
            None,
            None,
            format!(
                "more than {} {what}, the limit of {} (raise it for a longer file)",
                self.max, self.setting
            ),
        ))
    }
}

/// A reader that refuses a line longer than [`MAX_LINE_BYTES`], so that the
/// CSV parser never buffers more than that for one record.
struct LineLimited<R> {
    inner: R,
    since_newline: usize,
}

impl<R: Read> Read for LineLimited<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        for &b in buf.get(..n).unwrap_or_default() {
            if b == b'\n' {
                self.since_newline = 0;
            } else {
                self.since_newline += 1;
                if self.since_newline > MAX_LINE_BYTES {
                    return Err(io::Error::new(io::ErrorKind::InvalidData, LINE_TOO_LONG));
                }
            }
        }
        Ok(n)
    }
}

const LINE_TOO_LONG: &str = "a line longer than 64 KiB, the limit of a series file";

/// Reads a series file row by row (module docs).
pub struct SeriesReader {
    path: String,
    reader: csv::Reader<LineLimited<Box<dyn Read>>>,
    header: Vec<String>,
    /// For each wanted column, its index in the header.
    columns: Vec<Option<usize>>,
    wanted: Vec<String>,
    time: usize,
    record: csv::StringRecord,
    last: Option<(f64, u64)>,
}

impl fmt::Debug for SeriesReader {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SeriesReader")
            .field("path", &self.path)
            .field("header", &self.header)
            .finish_non_exhaustive()
    }
}

impl SeriesReader {
    /// Opens `path` (a regular file) and reads its header; `wanted` are the
    /// columns the caller knows besides `t_s`, in the order
    /// [`Self::next_row`] fills them.
    pub fn open(path: &Path, wanted: &[&str]) -> Result<Self, SeriesError> {
        let name = path.display().to_string();
        let file = open_regular(path).map_err(|e| SeriesError {
            path: name.clone(),
            line: None,
            column: None,
            message: e.to_string(),
        })?;
        Self::from_reader(&name, Box::new(BufReader::new(file)), wanted)
    }

    /// As [`Self::open`], from any reader; `name` names it in errors.
    pub fn from_reader(
        name: &str,
        reader: Box<dyn Read>,
        wanted: &[&str],
    ) -> Result<Self, SeriesError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(LineLimited {
                inner: reader,
                since_newline: 0,
            });
        let err = |line: Option<u64>, column: Option<&str>, message: String| SeriesError {
            path: name.to_string(),
            line,
            column: column.map(str::to_string),
            message,
        };
        let header: Vec<String> = match reader.headers() {
            Ok(h) => h.iter().map(str::to_string).collect(),
            Err(e) => return Err(err(Some(1), None, csv_message(&e))),
        };
        if header.iter().all(String::is_empty) {
            return Err(err(None, None, "empty: no header line".into()));
        }
        if header.len() > MAX_COLUMNS {
            return Err(err(
                Some(1),
                None,
                format!(
                    "{} columns, more than the {MAX_COLUMNS} a series file may have",
                    header.len()
                ),
            ));
        }
        for (i, h) in header.iter().enumerate() {
            if header[..i].contains(h) {
                return Err(err(
                    Some(1),
                    Some(&short(h)),
                    "named twice in the header".into(),
                ));
            }
        }
        let index = |c: &str| header.iter().position(|h| h == c);
        let time = index(TIME_COLUMN).ok_or_else(|| {
            err(
                Some(1),
                Some(TIME_COLUMN),
                format!(
                    "missing: the header must name the time column `{TIME_COLUMN}` \
                     (it names {})",
                    list(&header)
                ),
            )
        })?;
        Ok(Self {
            path: name.to_string(),
            columns: wanted.iter().map(|c| index(c)).collect(),
            wanted: wanted.iter().map(|c| c.to_string()).collect(),
            header,
            reader,
            time,
            record: csv::StringRecord::new(),
            last: None,
        })
    }

    /// The file as the user named it.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// Whether the file has column `name`.
    pub fn has(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// The columns of the header that are neither `t_s` nor wanted.
    pub fn ignored(&self) -> Vec<&str> {
        self.header
            .iter()
            .filter(|h| *h != TIME_COLUMN && !self.wanted.contains(h))
            .map(String::as_str)
            .collect()
    }

    /// An error about this file at `line`, column `column`.
    pub fn error(&self, line: Option<u64>, column: Option<&str>, message: String) -> SeriesError {
        SeriesError {
            path: self.path.clone(),
            line,
            column: column.map(str::to_string),
            message,
        }
    }

    /// The next row: its time, and in `values` the wanted columns in the
    /// order given to [`Self::open`] (NaN for a column the file does not
    /// have); `None` at the end of the file. `values` must be as long as
    /// the wanted columns.
    pub fn next_row(&mut self, values: &mut [f64]) -> Result<Option<f64>, SeriesError> {
        let ok = match self.reader.read_record(&mut self.record) {
            Ok(ok) => ok,
            Err(e) => {
                let line = e.position().map(|p| p.line());
                return Err(self.error(line, None, csv_message(&e)));
            }
        };
        if !ok {
            return Ok(None);
        }
        let line = self.record.position().map_or(0, |p| p.line());
        let t = self.value(line, self.time, TIME_COLUMN)?;
        if let Some((previous, previous_line)) = self.last {
            if t <= previous {
                return Err(self.error(
                    Some(line),
                    Some(TIME_COLUMN),
                    format!(
                        "{t} does not come after {previous} (line {previous_line}): the \
                         time must increase strictly"
                    ),
                ));
            }
        }
        self.last = Some((t, line));
        for (i, slot) in values.iter_mut().enumerate() {
            *slot = match self.columns.get(i).copied().flatten() {
                Some(index) => {
                    let name = self.wanted.get(i).cloned().unwrap_or_default();
                    self.value(line, index, &name)?
                }
                None => f64::NAN,
            };
        }
        Ok(Some(t))
    }

    /// The finite number in column `index` of the current record.
    fn value(&self, line: u64, index: usize, name: &str) -> Result<f64, SeriesError> {
        let text = self.record.get(index).unwrap_or_default();
        let bad =
            |why: &str| self.error(Some(line), Some(name), format!("`{}` {why}", short(text)));
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(bad("is not a finite number")),
            Err(_) if text.is_empty() => Err(self.error(
                Some(line),
                Some(name),
                "empty: every row needs a value".into(),
            )),
            Err(_) => Err(bad("is not a number")),
        }
    }
}

/// The CSV parser's error in hst's words (the limit of a line as such).
fn csv_message(e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::Io(io) if io.to_string() == LINE_TOO_LONG => LINE_TOO_LONG.into(),
        csv::ErrorKind::Io(io) => io.to_string(),
        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".into(),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields where the header has {expected_len}"),
        _ => e.to_string(),
    }
}

/// At most 40 characters of `text`, on one line, for an error to quote.
fn short(text: &str) -> String {
    let head: String = text.chars().take(40).collect();
    let mut s = printable(&head).into_owned();
    if head.len() < text.len() {
        s.push('…');
    }
    s
}

/// `a`, `b`, `c` (at most the first 8).
fn list(names: &[String]) -> String {
    let mut s: Vec<String> = names
        .iter()
        .take(8)
        .map(|n| format!("`{}`", short(n)))
        .collect();
    if names.len() > 8 {
        s.push(format!("… ({} in all)", names.len()));
    }
    s.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader(text: &str, wanted: &[&str]) -> Result<SeriesReader, SeriesError> {
        SeriesReader::from_reader(
            "log.csv",
            Box::new(io::Cursor::new(text.to_string())),
            wanted,
        )
    }

    fn rows(text: &str, wanted: &[&str]) -> Result<Vec<(f64, Vec<f64>)>, SeriesError> {
        let mut r = reader(text, wanted)?;
        let mut out = Vec::new();
        let mut v = vec![0.0; wanted.len()];
        while let Some(t) = r.next_row(&mut v)? {
            out.push((t, v.clone()));
        }
        Ok(out)
    }

    #[test]
    fn columns_are_found_by_name_absent_ones_are_nan_unknown_ones_listed() {
        let text = "# a comment\nfoo, t_s ,dp_bar\n1, 0.0, 2.5\n2, 0.001 ,3\n";
        let r = reader(text, &["dp_bar", "u_p"]).unwrap();
        assert_eq!(r.ignored(), ["foo"]);
        assert!(r.has("dp_bar") && !r.has("u_p"));
        let got = rows(text, &["dp_bar", "u_p"]).unwrap();
        assert_eq!(got.len(), 2);
        assert_eq!((got[1].0, got[1].1[0]), (0.001, 3.0));
        assert!(got[0].1[1].is_nan());
    }

    #[test]
    fn bad_values_name_the_line_and_the_column() {
        let cases = [
            ("t_s,dp_bar\n0,1\n1,abc\n", "log.csv, line 3, column `dp_bar`: `abc` is not a number"),
            ("t_s,dp_bar\n0,NaN\n", "log.csv, line 2, column `dp_bar`: `NaN` is not a finite number"),
            ("t_s,dp_bar\n0,\n", "log.csv, line 2, column `dp_bar`: empty"),
            ("t_s,dp_bar\n0,1\n0,2\n", "log.csv, line 3, column `t_s`: 0 does not come after 0 (line 2)"),
            ("t_s,dp_bar\n1,1\n0.5,2\n", "line 3, column `t_s`: 0.5 does not come after 1"),
            ("t_s,dp_bar\n0,1,2\n", "log.csv, line 2: 3 fields where the header has 2"),
            ("dp_bar\n1\n", "column `t_s`: missing: the header must name the time column `t_s` (it names `dp_bar`)"),
            ("t_s,a,a\n", "column `a`: named twice"),
            ("", "empty"),
        ];
        for (text, want) in cases {
            let e = rows(text, &["dp_bar"]).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn an_unwanted_column_may_hold_anything() {
        let got = rows("t_s,note,dp_bar\n0,hello,1\n", &["dp_bar"]).unwrap();
        assert_eq!(got[0].1, [1.0]);
    }

    #[test]
    fn a_line_beyond_the_limit_is_refused_not_buffered() {
        let mut text = String::from("t_s,dp_bar\n0,");
        text.push_str(&"1".repeat(MAX_LINE_BYTES + 10));
        text.push('\n');
        let e = rows(&text, &["dp_bar"]).unwrap_err().to_string();
        assert!(e.contains("longer than 64 KiB"), "{e}");
        let header = format!("t_s,{}\n", "c,".repeat(MAX_COLUMNS));
        let e = rows(&header, &[]).unwrap_err().to_string();
        assert!(e.contains("columns, more than"), "{e}");
    }

    #[test]
    fn a_long_file_streams() {
        // 200 000 rows through a reader that never holds more than a line
        struct Gen(u64, Vec<u8>);
        impl Read for Gen {
            fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
                if self.1.is_empty() {
                    if self.0 >= 200_000 {
                        return Ok(0);
                    }
                    self.1 = format!("{},{}\n", self.0, self.0 % 7).into_bytes();
                    self.0 += 1;
                }
                let n = buf.len().min(self.1.len());
                buf[..n].copy_from_slice(&self.1[..n]);
                self.1.drain(..n);
                Ok(n)
            }
        }
        let mut r = SeriesReader::from_reader("gen", Box::new(Gen(0, b"t_s,x\n".to_vec())), &["x"])
            .unwrap();
        let (mut n, mut v) = (0u64, [0.0]);
        while let Some(t) = r.next_row(&mut v).unwrap() {
            assert_eq!(t, n as f64);
            n += 1;
        }
        assert_eq!(n, 200_000);
    }
}
