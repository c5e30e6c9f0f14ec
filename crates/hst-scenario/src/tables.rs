//! What a scenario's file keys hold once read: a file's contents tied to
//! its path ([`Loaded`], [`NotLoaded`] when the key has changed since), and
//! the open-loop input tables ([`InputTables`], [`InputTable`],
//! [`table_value`]) that `controller.inputs_csv` and the inline
//! `controller.u_p`, `controller.u_m` are.

use hst_io::input::printable;
use hst_io::timeseries::{RowLimit, SeriesError, SeriesReader};
use std::fmt;
use std::path::Path;
use std::sync::Arc;

/// A file's contents as read from `path` (absolute).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Loaded<T> {
    pub(super) path: String,
    pub(super) data: Arc<T>,
}

/// A scenario names a file (`key` = `path`) that it has not read as it now
/// stands: built from TOML it always has, so only a scenario changed in
/// code meets this.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{key}` = \"{}\": the file is not read (a scenario changed in code reads its files \
     again with Scenario::load_files)",
    printable(.path)
)]
pub struct NotLoaded {
    /// The key that names the file.
    pub key: &'static str,
    /// The path it names.
    pub path: String,
}

/// The input tables of an open-loop run read from a file
/// (`controller.inputs_csv`): columns `t_s`, `u_p`, `u_m` (others ignored),
/// each row a point of both tables, used exactly as the inline tables
/// `controller.u_p`, `controller.u_m` (piecewise linear, held beyond the
/// ends: [`table_value`]).
#[derive(Clone, PartialEq)]
pub struct InputTables {
    /// u_P over time, `[t_s, value]`.
    pub u_p: Vec<[f64; 2]>,
    /// u_M over time, `[t_s, value]`.
    pub u_m: Vec<[f64; 2]>,
}

impl fmt::Debug for InputTables {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("InputTables")
            .field("points", &self.u_p.len())
            .finish()
    }
}

/// An input table: `[t_s, value]` points in time order, piecewise linear
/// and held beyond its ends ([`table_value`]).
pub type InputTable = [[f64; 2]];

/// An [`InputTable`]'s value at `t`: piecewise linear, held beyond its
/// ends (0 for an empty table).
pub fn table_value(table: &[[f64; 2]], t: f64) -> f64 {
    match table {
        [] => 0.0,
        [first, ..] if t <= first[0] => first[1],
        [.., last] if t >= last[0] => last[1],
        _ => {
            let i = table.partition_point(|p| p[0] <= t);
            let (a, b) = (table[i - 1], table[i]);
            a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
        }
    }
}

/// The columns of an input file besides `t_s`.
const INPUT_COLUMNS: [&str; 2] = ["u_p", "u_m"];

impl InputTables {
    /// Reads `path`: at least one row, at most `limit.max`.
    pub fn read(path: &Path, limit: RowLimit) -> Result<Self, SeriesError> {
        Self::from_reader(SeriesReader::open(path, &INPUT_COLUMNS)?, limit)
    }

    /// As [`Self::read`], from an open reader whose wanted columns are
    /// `u_p`, `u_m`.
    pub fn from_reader(mut reader: SeriesReader, limit: RowLimit) -> Result<Self, SeriesError> {
        for column in INPUT_COLUMNS {
            if !reader.has(column) {
                return Err(reader.error(
                    Some(1),
                    Some(column),
                    "missing: an input file's header names `t_s`, `u_p` and `u_m`".into(),
                ));
            }
        }
        let no_rows = "no rows: open loop needs at least one [t_s, u_p, u_m]";
        let [u_p, u_m] = read_tables(&mut reader, INPUT_COLUMNS, limit, no_rows)?;
        Ok(Self { u_p, u_m })
    }
}

/// Every row of `reader` as one `[t_s, value]` table per column of
/// `columns` (its wanted columns; empty for one the file does not have),
/// at most `limit.max` rows; a file without any is an error, `no_rows`.
pub(super) fn read_tables<const N: usize>(
    reader: &mut SeriesReader,
    columns: [&str; N],
    limit: RowLimit,
    no_rows: &str,
) -> Result<[Vec<[f64; 2]>; N], SeriesError> {
    let has = columns.map(|c| reader.has(c));
    let mut tables = [(); N].map(|()| Vec::new());
    let mut values = [0.0; N];
    let mut rows = 0;
    while let Some(t) = reader.next_row(&mut values)? {
        rows += 1;
        limit.check(reader, rows, "rows")?;
        for ((table, value), has) in tables.iter_mut().zip(values).zip(has) {
            if has {
                table.push([t, value]);
            }
        }
    }
    if rows == 0 {
        return Err(reader.error(None, None, no_rows.into()));
    }
    Ok(tables)
}
