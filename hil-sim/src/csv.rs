//! One CSV file per run: a header row, then one row per [`Sample`], every
//! field, SI units in the column names (the serde names of [`Sample`], so
//! a column cannot drift from its field). Header and writer are those of
//! the `mmt-host` log ([`slave_core::log::CsvRow`]): numbers in the
//! shortest form that reads back to the same bits, `None` an empty cell,
//! booleans 0/1. Reading back is strict: the exact header, and an error
//! naming the line and column of a bad cell.

use std::fmt;
use std::io::{self, Read, Write};
use std::path::Path;

use slave_core::log::{CsvRow, LogWriter};

use crate::trace::Sample;

impl CsvRow for Sample {}

/// The header row (without the line end).
pub fn header() -> String {
    Sample::csv_header()
}

/// Write the header and one row per sample.
pub fn write<W: Write>(w: W, samples: &[Sample]) -> io::Result<()> {
    let mut log = LogWriter::<W, Sample>::new(w)?;
    for s in samples {
        log.write(s)?;
    }
    log.flush()
}

/// Write `samples` to a file at `path`.
pub fn write_file(path: &Path, samples: &[Sample]) -> io::Result<()> {
    let f = std::fs::File::create(path)?;
    write(io::BufWriter::new(f), samples)
}

/// What went wrong reading a CSV back.
#[derive(Debug)]
pub enum CsvError {
    Io(io::Error),
    /// The header is not [`header`].
    Header(String),
    /// Line number (1-based), column name, reason.
    Cell {
        line: u64,
        column: String,
        reason: String,
    },
}

impl fmt::Display for CsvError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CsvError::Io(e) => write!(f, "{e}"),
            CsvError::Header(h) => write!(f, "unexpected header `{h}`, expected `{}`", header()),
            CsvError::Cell {
                line,
                column,
                reason,
            } => write!(f, "line {line}, column `{column}`: {reason}"),
        }
    }
}

impl std::error::Error for CsvError {}

impl From<io::Error> for CsvError {
    fn from(e: io::Error) -> Self {
        CsvError::Io(e)
    }
}

/// The error of one row, with its line and, where known, its column.
fn cell_error(e: csv::Error, columns: &[String]) -> CsvError {
    let line = e.position().map_or(0, |p| p.line());
    match e.into_kind() {
        csv::ErrorKind::Io(e) => CsvError::Io(e),
        csv::ErrorKind::Deserialize { err, .. } => CsvError::Cell {
            line,
            column: err
                .field()
                .and_then(|i| columns.get(i as usize))
                .cloned()
                .unwrap_or_else(|| "?".into()),
            reason: err.kind().to_string(),
        },
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => CsvError::Cell {
            line,
            column: columns
                .get((len as usize).min(columns.len().saturating_sub(1)))
                .cloned()
                .unwrap_or_default(),
            reason: format!("{len} cells, expected {expected_len}"),
        },
        other => CsvError::Cell {
            line,
            column: "?".into(),
            reason: format!("{other:?}"),
        },
    }
}

/// Read a file written by [`write`] back into samples.
pub fn read<R: Read>(r: R) -> Result<Vec<Sample>, CsvError> {
    let mut rd = csv::Reader::from_reader(r);
    let head = rd
        .headers()
        .map_err(|e| cell_error(e, &[]))?
        .iter()
        .collect::<Vec<_>>()
        .join(",");
    if head != header() {
        return Err(CsvError::Header(head));
    }
    let columns: Vec<String> = header().split(',').map(str::to_owned).collect();
    rd.deserialize()
        .map(|r| r.map_err(|e| cell_error(e, &columns)))
        .collect()
}
