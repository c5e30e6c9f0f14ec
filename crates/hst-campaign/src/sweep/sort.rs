//! Rows in index order in bounded memory, whatever the size of a campaign:
//! [`Sorter`] sorts rows that come in any order (chunks of [`CHUNK_ROWS`]
//! sorted in memory, spilled to temporary files beside `runs.csv` and
//! merged at most [`FAN_IN`] at a time), and [`merge`] interleaves streams
//! that are sorted already (the shards of a campaign). Every temporary file
//! ([`hst_io::files::TempFile`]) is removed when its stream is dropped.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::Path;

use hst_io::files::TempFile;

use super::runs_csv::{Placed, RowFormat};
use super::{io_err, SweepError, RUNS_FILE};

/// Rows sorted in memory at a time (about 0.5 KB each with a few varied keys).
pub(super) const CHUNK_ROWS: usize = 50_000;
/// Sorted streams merged at a time (each an open file).
pub(super) const FAN_IN: usize = 64;

/// Rows in index order, each with the line it came from.
pub(super) type Sorted<'a> = Box<dyn Iterator<Item = Result<Placed, SweepError>> + 'a>;

/// A sorted stream not opened yet: the opening is deferred so that no more
/// than [`FAN_IN`] files are open at once.
pub(super) type Input<'a> = Box<dyn FnOnce() -> Result<Sorted<'a>, SweepError> + 'a>;

/// Sorts rows by index: [`Sorter::push`] them in any order, then
/// [`Sorter::finish`] gives them sorted (equal indices by their lines).
pub(super) struct Sorter<'a> {
    scratch: &'a Path,
    format: &'a RowFormat,
    chunk_rows: usize,
    fan_in: usize,
    chunk: Vec<Placed>,
    spilled: Vec<Input<'a>>,
}

impl<'a> Sorter<'a> {
    /// Temporary files go into `scratch` (the campaign's folder).
    pub(super) fn new(scratch: &'a Path, format: &'a RowFormat) -> Self {
        Self::with_sizes(scratch, format, CHUNK_ROWS, FAN_IN)
    }

    /// With other sizes than [`CHUNK_ROWS`] and [`FAN_IN`] (the tests).
    fn with_sizes(
        scratch: &'a Path,
        format: &'a RowFormat,
        chunk_rows: usize,
        fan_in: usize,
    ) -> Self {
        Sorter {
            scratch,
            format,
            chunk_rows,
            fan_in,
            chunk: Vec::new(),
            spilled: Vec::new(),
        }
    }

    /// Adds a row.
    pub(super) fn push(&mut self, placed: Placed) -> Result<(), SweepError> {
        self.chunk.push(placed);
        if self.chunk.len() >= self.chunk_rows {
            let chunk = sorted_chunk(std::mem::take(&mut self.chunk));
            let temp = TempRows::write(self.scratch, self.format, chunk.map(Ok))?;
            self.spilled.push(temp.input(self.format));
        }
        Ok(())
    }

    /// Every row pushed, in index order.
    pub(super) fn finish(mut self) -> Result<Sorted<'a>, SweepError> {
        if self.spilled.is_empty() {
            return Ok(Box::new(sorted_chunk(self.chunk).map(Ok)));
        }
        if !self.chunk.is_empty() {
            let chunk = sorted_chunk(std::mem::take(&mut self.chunk));
            let temp = TempRows::write(self.scratch, self.format, chunk.map(Ok))?;
            self.spilled.push(temp.input(self.format));
        }
        merge_with(self.spilled, self.scratch, self.format, self.fan_in)
    }
}

/// A chunk sorted by index, then by line.
fn sorted_chunk(mut chunk: Vec<Placed>) -> std::vec::IntoIter<Placed> {
    chunk.sort_by_key(|(line, row)| (row.index, *line));
    chunk.into_iter()
}

/// Interleaves sorted streams into one, in index order (equal indices by
/// their lines); more than [`FAN_IN`] are merged in groups
/// through temporary files in `scratch` first.
pub(super) fn merge<'a>(
    inputs: Vec<Input<'a>>,
    scratch: &'a Path,
    format: &'a RowFormat,
) -> Result<Sorted<'a>, SweepError> {
    merge_with(inputs, scratch, format, FAN_IN)
}

fn merge_with<'a>(
    mut inputs: Vec<Input<'a>>,
    scratch: &'a Path,
    format: &'a RowFormat,
    fan_in: usize,
) -> Result<Sorted<'a>, SweepError> {
    let fan_in = fan_in.max(2);
    while inputs.len() > fan_in {
        let rest = inputs.split_off(fan_in);
        let group = open_all(std::mem::replace(&mut inputs, rest))?;
        let temp = TempRows::write(scratch, format, Merge::new(group)?)?;
        inputs.push(temp.input(format));
    }
    Ok(Box::new(Merge::new(open_all(inputs)?)?))
}

fn open_all(inputs: Vec<Input<'_>>) -> Result<Vec<Sorted<'_>>, SweepError> {
    inputs.into_iter().map(|open| open()).collect()
}

/// A k-way merge by (index, line, input).
struct Merge<'a> {
    streams: Vec<Sorted<'a>>,
    heads: Vec<Option<Placed>>,
    heap: BinaryHeap<Reverse<(u64, u64, usize)>>,
}

impl<'a> Merge<'a> {
    fn new(mut streams: Vec<Sorted<'a>>) -> Result<Self, SweepError> {
        let mut heads = Vec::with_capacity(streams.len());
        let mut heap = BinaryHeap::with_capacity(streams.len());
        for (k, s) in streams.iter_mut().enumerate() {
            let head = s.next().transpose()?;
            if let Some((line, row)) = &head {
                heap.push(Reverse((row.index, *line, k)));
            }
            heads.push(head);
        }
        Ok(Merge {
            streams,
            heads,
            heap,
        })
    }
}

impl Iterator for Merge<'_> {
    type Item = Result<Placed, SweepError>;

    fn next(&mut self) -> Option<Self::Item> {
        let Reverse((_, _, k)) = self.heap.pop()?;
        let out = self.heads[k].take()?;
        match self.streams[k].next().transpose() {
            Ok(Some(next)) => {
                self.heap.push(Reverse((next.1.index, next.0, k)));
                self.heads[k] = Some(next);
            }
            Ok(None) => {}
            Err(e) => return Some(Err(e)),
        }
        Some(Ok(out))
    }
}

/// A temporary file of sorted rows, each line its row's line in the file
/// it came from and then the row as `runs.csv` writes it; removed on drop.
/// It is `.runs.csv.sort-{pid}-{n}` in the scratch folder.
struct TempRows {
    temp: TempFile,
}

impl TempRows {
    /// Writes `rows` (sorted) to a new temporary file in `scratch`.
    fn write<'a>(
        scratch: &Path,
        format: &RowFormat,
        rows: impl Iterator<Item = Result<Placed, SweepError>> + 'a,
    ) -> Result<Self, SweepError> {
        let temp = TempRows {
            temp: TempFile::in_dir(scratch, &format!(".{RUNS_FILE}.sort")),
        };
        let path = temp.path();
        let file = temp.temp.create().map_err(io_err("create", path))?;
        let mut w = BufWriter::new(file);
        for placed in rows {
            let (line, row) = placed?;
            w.write_all(format!("{line},").as_bytes())
                .and_then(|()| w.write_all(&format.line(&row)))
                .map_err(io_err("write", path))?;
        }
        w.flush().map_err(io_err("write", path))?;
        Ok(temp)
    }

    /// Where the file is.
    fn path(&self) -> &Path {
        self.temp.path()
    }

    /// The file as an input of a merge: read back, then removed.
    fn input<'a>(self, format: &'a RowFormat) -> Input<'a> {
        Box::new(move || {
            let file = File::open(self.path()).map_err(io_err("read", self.path()))?;
            let records = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .from_reader(BufReader::new(file))
                .into_records();
            Ok(Box::new(TempReader {
                temp: self,
                format,
                records,
            }) as Sorted<'a>)
        })
    }
}

/// A [`TempRows`] read back.
struct TempReader<'a> {
    temp: TempRows,
    format: &'a RowFormat,
    records: csv::StringRecordsIntoIter<BufReader<File>>,
}

impl Iterator for TempReader<'_> {
    type Item = Result<Placed, SweepError>;

    fn next(&mut self) -> Option<Self::Item> {
        let rec = self.records.next()?;
        let corrupt = |line: Option<&csv::Position>, message: String| SweepError::Corrupt {
            path: self.temp.path().display().to_string(),
            line: line.map_or(0, |p| p.line()),
            message,
        };
        Some(
            rec.map_err(|e| corrupt(e.position(), e.to_string()))
                .and_then(|rec| {
                    let line = rec.get(0).and_then(|l| l.parse().ok()).unwrap_or(0);
                    let row = self
                        .format
                        .parse(&rec, 1)
                        .map_err(|m| corrupt(rec.position(), m))?;
                    Ok((line, row))
                }),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::runs_csv::tests::{format, row};
    use crate::sweep::RunStatus;
    use hst_io::files::entry_names;

    #[test]
    fn rows_sort_through_spilled_chunks_as_in_memory_and_leave_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let format = format();
        // 23 rows in a scrambled order, two of them twice
        let mut indices: Vec<u64> = (0..21).map(|i| (i * 8) % 21).collect();
        indices.extend([5, 17]);
        let placed: Vec<Placed> = indices
            .iter()
            .enumerate()
            .map(|(line, &i)| (line as u64 + 2, row(i, RunStatus::ALL[i as usize % 4])))
            .collect();
        let mut expected = placed.clone();
        expected.sort_by_key(|(line, r)| (r.index, *line));
        for (chunk_rows, fan_in) in [(100, 64), (4, 64), (2, 2), (3, 3), (1, 2)] {
            let mut sorter = Sorter::with_sizes(dir.path(), &format, chunk_rows, fan_in);
            for p in &placed {
                sorter.push(p.clone()).unwrap();
            }
            let sorted: Vec<Placed> = sorter.finish().unwrap().map(Result::unwrap).collect();
            assert_eq!(
                sorted, expected,
                "{chunk_rows} rows a chunk, {fan_in} at a time"
            );
            let left = entry_names(dir.path()).unwrap();
            assert!(left.is_empty(), "{left:?}");
        }
        // an empty input
        let sorter = Sorter::with_sizes(dir.path(), &format, 2, 2);
        assert_eq!(sorter.finish().unwrap().count(), 0);
    }

    #[test]
    fn sorted_streams_interleave_in_groups() {
        let dir = tempfile::tempdir().unwrap();
        let format = format();
        let shards: Vec<Vec<Placed>> = (0..5u64)
            .map(|k| {
                (0..4)
                    .map(|j| (j + 2, row(j * 5 + k, RunStatus::Ok)))
                    .collect()
            })
            .collect();
        let inputs = |fan_in: usize| {
            let inputs: Vec<Input> = shards
                .iter()
                .map(|s| {
                    let s = s.clone();
                    Box::new(move || Ok(Box::new(s.into_iter().map(Ok)) as Sorted)) as Input
                })
                .collect();
            merge_with(inputs, dir.path(), &format, fan_in).unwrap()
        };
        for fan_in in [64, 2, 3] {
            let got: Vec<u64> = inputs(fan_in).map(|p| p.unwrap().1.index).collect();
            assert_eq!(got, (0..20).collect::<Vec<_>>(), "{fan_in}");
            assert!(entry_names(dir.path()).unwrap().is_empty());
        }
    }
}
