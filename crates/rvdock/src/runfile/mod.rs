//! The files a run and a campaign write, as typed rows: `trajectory.csv`, `target.csv` and
//! `runs.csv`.
//!
//! Each file is one header row and one row per record, read with the `csv` crate through serde
//! and written through serde by [`csv_text`] with the bytes `csv` would write (`record`: a
//! record straight into a byte buffer, measured against the crate by `cargo bench -p rvdock
//! --bench run_files`). The columns are the field names of a row struct, and nowhere else
//! spelled:
//!
//! | file | row | one row per |
//! |---|---|---|
//! | `trajectory.csv` | [`TrajectoryRow`] | servicer and MPC step, ordered by time then id |
//! | `target.csv` | [`TargetRow`] | MPC step |
//! | `runs.csv` | [`RunRecord`](crate::mc::RunRecord): the fields of [`RunColumns`], then `s{i}_` + the fields of [`ServicerRecord`](crate::mc::ServicerRecord) per servicer, `obs{o}_min_clearance_m` per obstacle, `error` | campaign run |
//!
//! The row structs document every column, with its unit in its name. Numbers are written in a
//! fixed format per column (`{:.9e}` for states and errors, `{:.6}` for times, `{:.12}` for
//! quaternion components, `{:.6}` and `{:.9}` for the target's ECI position (m) and velocity
//! (m/s), 13 significant digits in low orbit; `runs.csv` in Rust's shortest round-trip form, so that a campaign
//! read back and written again is byte-identical), and read back as `f64` (`NaN` and `inf`
//! included).
//!
//! Reading looks columns up by header name, so their order does not matter and extra columns
//! are ignored; a column added after the format's first release may be absent
//! ([`Row::is_optional`], read as `None`); a missing column, a ragged row or a cell that does not parse is a
//! [`RunFileError`] naming the file, the line and the column.

mod columns;
mod record;
mod runs;
mod sci;
mod target;
mod trajectory;

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

pub use columns::{column_names, row_cells, Cell};
pub(crate) use columns::{exact, exact_opt};
pub use runs::RunColumns;
pub(crate) use runs::{read_runs_csv, runs_csv};
pub use sci::decimal_significand;
pub use target::TargetRow;
pub use trajectory::TrajectoryRow;

/// Why a run file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RunFileError {
    /// The file could not be opened or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The header lacks a column of the row type.
    #[error("{}: missing column `{column}`", path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
    },
    /// A row cannot be read: ragged, or a cell that does not parse.
    #[error("{}: line {line}{}: {reason}", path.display(), column.as_ref().map_or(String::new(), |c| format!(", column `{c}`")))]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line in the file.
        line: u64,
        /// The column, when one cell is at fault.
        column: Option<String>,
        /// What is wrong.
        reason: String,
    },
}

/// A row type of a run file.
pub trait Row: Serialize + DeserializeOwned {
    /// Columns that files written before they existed lack: such a file reads them as `None`
    /// (their fields are `Option`s). Every other column is required.
    const OPTIONAL_COLUMNS: &'static [&'static str] = &[];
    /// As [`Row::OPTIONAL_COLUMNS`], every column whose name starts with one of these.
    const OPTIONAL_PREFIXES: &'static [&'static str] = &[];

    /// Whether a file may lack `column` ([`Row::OPTIONAL_COLUMNS`], [`Row::OPTIONAL_PREFIXES`]).
    fn is_optional(column: &str) -> bool {
        Self::OPTIONAL_COLUMNS.contains(&column)
            || Self::OPTIONAL_PREFIXES
                .iter()
                .any(|p| column.starts_with(p))
    }
}

/// The rows of a run directory's `trajectory.csv` and `target.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFiles {
    /// `trajectory.csv`, in file order.
    pub trajectory: Vec<TrajectoryRow>,
    /// `target.csv`, in file order.
    pub target: Vec<TargetRow>,
}

impl RunFiles {
    /// Read `dir/trajectory.csv` and `dir/target.csv`.
    pub fn read(dir: &Path) -> Result<Self, RunFileError> {
        Ok(Self {
            trajectory: read_csv(&dir.join("trajectory.csv"))?,
            target: read_csv(&dir.join("target.csv"))?,
        })
    }
}

impl RunFiles {
    /// `trajectory.csv`'s rows per servicer (`[i]`: id `i + 1`, of `servicers`), each on
    /// `target.csv`'s time grid ([`servicer_rows_of`]).
    pub fn servicer_rows(
        &self,
        servicers: usize,
        dir: &Path,
    ) -> Result<Vec<Vec<&TrajectoryRow>>, RunFileError> {
        let mut out: Vec<Vec<&TrajectoryRow>> =
            vec![Vec::with_capacity(self.target.len()); servicers];
        servicer_rows_of(&self.trajectory, &self.target, servicers, dir, |i, r| {
            out[i].push(r)
        })?;
        Ok(out)
    }
}

/// The rows of `trajectory` (in file order) per servicer, each on `target`'s time grid: one
/// row per target row, at its time (to 1e-6 relative), handed to `each` as
/// `each(i, row)` for servicer id `i + 1` (of `servicers`) as they come, so that the rows
/// need not be held (a run in memory gives them one at a time). `dir` names the files in
/// errors: a row of another id, a time off the grid, a servicer with more or fewer rows than
/// the target, each with its line.
pub fn servicer_rows_of<R: std::borrow::Borrow<TrajectoryRow>>(
    trajectory: impl IntoIterator<Item = R>,
    target: &[TargetRow],
    servicers: usize,
    dir: &Path,
    mut each: impl FnMut(usize, R),
) -> Result<(), RunFileError> {
    let path = dir.join("trajectory.csv");
    let bad = |line: u64, column: Option<&str>, reason: String| RunFileError::Format {
        path: path.clone(),
        line,
        column: column.map(str::to_owned),
        reason,
    };
    let mut counts = vec![0usize; servicers];
    let mut rows = 0usize;
    for (k, item) in trajectory.into_iter().enumerate() {
        let r = item.borrow();
        // Data row k is line k + 2 (after the header).
        let line = k as u64 + 2;
        rows = k + 1;
        let Some(i) = r.id.checked_sub(1).filter(|&i| i < servicers) else {
            return Err(bad(
                line,
                Some("id"),
                format!(
                    "`{}` is not a servicer id of the scenario (1 … {servicers})",
                    r.id
                ),
            ));
        };
        let n = counts[i];
        match target.get(n) {
            Some(t) if (r.t_s - t.t_s).abs() <= 1e-6 * t.t_s.abs().max(1.0) => {}
            Some(t) => {
                return Err(bad(
                    line,
                    Some("t_s"),
                    format!(
                        "servicer {}'s sample {} is at t = {} s, target.csv's at {} s",
                        r.id,
                        n + 1,
                        r.t_s,
                        t.t_s
                    ),
                ))
            }
            None => {
                return Err(bad(
                    line,
                    None,
                    format!(
                        "servicer {} has more samples than target.csv ({})",
                        r.id,
                        target.len()
                    ),
                ))
            }
        }
        counts[i] += 1;
        each(i, item);
    }
    if let Some((i, n)) = counts.iter().enumerate().find(|(_, &n)| n != target.len()) {
        return Err(bad(
            rows as u64 + 1,
            None,
            format!(
                "servicer {} has {} samples, target.csv {}",
                i + 1,
                n,
                target.len()
            ),
        ));
    }
    Ok(())
}

/// The CSV text of `rows` under the header of `T`'s columns (written even when `rows` is
/// empty): the bytes of the `csv` crate's writer, written by `record::RecordWriter`, or by
/// `csv` itself for a row that is not flat.
pub fn csv_text<T: Serialize + DeserializeOwned>(rows: &[T]) -> String {
    csv_text_of(column_names::<T>(), rows.iter())
}

/// [`csv_text`] of rows made one at a time, under `header` ([`write_csv`] into memory).
pub fn csv_text_of<R: Serialize>(header: &[&str], rows: impl Iterator<Item = R>) -> String {
    let mut bytes = Vec::with_capacity(16 * (rows.size_hint().0 + 1) * header.len().max(1));
    write_csv(&mut bytes, header, rows).expect("writing into memory cannot fail");
    String::from_utf8(bytes).expect("the writer writes UTF-8 only")
}

/// Bytes of CSV text gathered before they go to the writer.
const CSV_CHUNK_BYTES: usize = 1 << 16;

/// Write the CSV text of `rows` under `header` (written even when there are no rows) to
/// `out`, a chunk of about 64 KiB at a time, so that a run's samples become their file
/// without the file's text or a table of rows beside them in memory. The bytes are the `csv`
/// crate's writer's ([`csv_text`]): written by `record::RecordWriter`, and by `csv` itself
/// from the first row that is not flat onwards.
pub fn write_csv<R: Serialize>(
    out: &mut impl std::io::Write,
    header: &[&str],
    mut rows: impl Iterator<Item = R>,
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(CSV_CHUNK_BYTES + 4096);
    let mut w = record::RecordWriter::new(&mut buf);
    for name in header {
        w.cell(name.as_bytes());
    }
    w.end_record();
    for row in rows.by_ref() {
        if w.row(&row).is_err() {
            w.abandon_record();
            out.write_all(w.bytes())?;
            let mut csv = writer(&mut *out);
            for r in std::iter::once(row).chain(rows) {
                csv.serialize(r).map_err(std::io::Error::other)?;
            }
            return csv.flush();
        }
        if w.bytes().len() >= CSV_CHUNK_BYTES {
            out.write_all(w.bytes())?;
            w.clear();
        }
    }
    out.write_all(w.bytes())
}

/// The rows of the CSV file `path`, columns matched by header name.
pub fn read_csv<T: Row>(path: &Path) -> Result<Vec<T>, RunFileError> {
    let file = std::fs::File::open(path).map_err(|source| RunFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut r = reader(std::io::BufReader::new(file));
    let headers = read_headers(&mut r, path)?;
    let required = column_names::<T>()
        .iter()
        .copied()
        .filter(|c| !T::is_optional(c));
    require_columns(path, &headers, required)?;
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| csv_error(path, e))?;
        let row = rec
            .deserialize(Some(&headers))
            .map_err(|e| cell_error(path, &headers, &rec, e))?;
        rows.push(row);
    }
    Ok(rows)
}

/// A CSV writer as every run file uses it: no automatic header, `\n` line ends.
fn writer<W: std::io::Write>(w: W) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

fn into_string(w: csv::Writer<Vec<u8>>) -> String {
    let bytes = w.into_inner().expect("flushing into memory cannot fail");
    String::from_utf8(bytes).expect("the writer writes UTF-8 only")
}

/// A CSV reader as every run file uses it: one header row, every row as long as the header.
fn reader<R: std::io::Read>(r: R) -> csv::Reader<R> {
    csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .from_reader(r)
}

fn read_headers<R: std::io::Read>(
    r: &mut csv::Reader<R>,
    path: &Path,
) -> Result<csv::StringRecord, RunFileError> {
    r.headers().cloned().map_err(|e| csv_error(path, e))
}

/// The first of `columns` that `headers` lacks, as an error.
fn require_columns<'a>(
    path: &Path,
    headers: &csv::StringRecord,
    columns: impl IntoIterator<Item = &'a str>,
) -> Result<(), RunFileError> {
    for c in columns {
        if !headers.iter().any(|h| h == c) {
            return Err(RunFileError::MissingColumn {
                path: path.to_path_buf(),
                column: c.to_owned(),
            });
        }
    }
    Ok(())
}

/// A reading error of the `csv` crate, with its line.
fn csv_error(path: &Path, e: csv::Error) -> RunFileError {
    let line = e.position().map_or(0, csv::Position::line);
    let reason = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields, the header has {expected_len}"),
        _ => e.to_string(),
    };
    match e.into_kind() {
        csv::ErrorKind::Io(source) => RunFileError::Io {
            path: path.to_path_buf(),
            source,
        },
        _ => RunFileError::Format {
            path: path.to_path_buf(),
            line,
            column: None,
            reason,
        },
    }
}

/// A cell of `rec` that does not deserialize, named by its header.
fn cell_error(
    path: &Path,
    headers: &csv::StringRecord,
    rec: &csv::StringRecord,
    e: csv::Error,
) -> RunFileError {
    let line = rec.position().map_or(0, csv::Position::line);
    let csv::ErrorKind::Deserialize { err, .. } = e.kind() else {
        return csv_error(path, e);
    };
    let field = err.field().map(|i| i as usize);
    let column = field.and_then(|i| headers.get(i)).map(str::to_owned);
    let cell = field.and_then(|i| rec.get(i));
    let reason = match (cell, err.kind()) {
        (Some(v), csv::DeserializeErrorKind::ParseFloat(_)) => format!("{v:?} is not a number"),
        (Some(v), csv::DeserializeErrorKind::ParseInt(_)) => {
            format!("{v:?} is not a non-negative integer")
        }
        (Some(v), csv::DeserializeErrorKind::ParseBool(_)) => {
            format!("{v:?} is not true or false")
        }
        (Some(v), kind) => format!("{v:?}: {kind}"),
        (None, kind) => kind.to_string(),
    };
    RunFileError::Format {
        path: path.to_path_buf(),
        line,
        column,
        reason,
    }
}
