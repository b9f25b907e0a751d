//! One CSV file per run: a header row, then one row per [`Sample`], every
//! field, SI units in the column names. Numbers are written in Rust's
//! shortest round-trip form, so reading the file back gives the same bits;
//! `None` is an empty cell, booleans are 0/1.

use std::fmt;
use std::io::{self, BufRead, Write};
use std::path::Path;

use crate::trace::Sample;

/// `(Sample field, column name with unit)`, in file order.
pub const COLUMNS: [(&str, &str); 21] = [
    ("t", "t_s"),
    ("x_hand_ref", "x_hand_ref_m"),
    ("f_hand", "f_hand_N"),
    ("x_m", "x_m_m"),
    ("v_m", "v_m_m_per_s"),
    ("f_m", "f_m_N"),
    ("x_proxy", "x_proxy_m"),
    ("x_obj_master", "x_obj_master_m"),
    ("x_s", "x_s_m"),
    ("v_s", "v_s_m_per_s"),
    ("f_e", "f_e_N"),
    ("f_sensor", "f_sensor_N"),
    ("x_obj_slave", "x_obj_slave_m"),
    ("x_env", "x_env_m"),
    ("x_task", "x_task_m"),
    ("f_task", "f_task_N"),
    ("force_mode", "force_mode"),
    ("f_cmd", "f_cmd_N"),
    ("detections", "detections"),
    ("removals", "removals"),
    ("watchdog", "watchdog"),
];

/// The header row (without the line end).
pub fn header() -> String {
    COLUMNS.map(|(_, c)| c).join(",")
}

/// Write the header and one row per sample.
pub fn write<W: Write>(mut w: W, samples: &[Sample]) -> io::Result<()> {
    writeln!(w, "{}", header())?;
    for p in samples {
        let o = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
        let b = |v: bool| u8::from(v);
        writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            p.t,
            p.x_hand_ref,
            p.f_hand,
            p.x_m,
            p.v_m,
            p.f_m,
            p.x_proxy,
            o(p.x_obj_master),
            p.x_s,
            p.v_s,
            p.f_e,
            p.f_sensor,
            o(p.x_obj_slave),
            o(p.x_env),
            p.x_task,
            p.f_task,
            b(p.force_mode),
            p.f_cmd,
            p.detections,
            p.removals,
            b(p.watchdog),
        )?;
    }
    w.flush()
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
        line: usize,
        column: &'static str,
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

/// Read a file written by [`write`] back into samples.
pub fn read<R: BufRead>(r: R) -> Result<Vec<Sample>, CsvError> {
    let mut lines = r.lines();
    let head = lines.next().transpose()?.unwrap_or_default();
    if head.trim_end() != header() {
        return Err(CsvError::Header(head));
    }
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let line = line?;
        if line.is_empty() {
            continue;
        }
        out.push(parse_row(&line, k + 2)?);
    }
    Ok(out)
}

fn parse_row(line: &str, lineno: usize) -> Result<Sample, CsvError> {
    let cells: Vec<&str> = line.trim_end().split(',').collect();
    if cells.len() != COLUMNS.len() {
        return Err(CsvError::Cell {
            line: lineno,
            column: COLUMNS[cells.len().min(COLUMNS.len() - 1)].1,
            reason: format!("{} cells, expected {}", cells.len(), COLUMNS.len()),
        });
    }
    let err = |i: usize, reason: String| CsvError::Cell {
        line: lineno,
        column: COLUMNS[i].1,
        reason,
    };
    let f = |i: usize| -> Result<f64, CsvError> {
        cells[i]
            .parse::<f64>()
            .map_err(|e| err(i, format!("`{}`: {e}", cells[i])))
    };
    let o = |i: usize| -> Result<Option<f64>, CsvError> {
        if cells[i].is_empty() {
            Ok(None)
        } else {
            f(i).map(Some)
        }
    };
    let u = |i: usize| -> Result<u32, CsvError> {
        cells[i]
            .parse::<u32>()
            .map_err(|e| err(i, format!("`{}`: {e}", cells[i])))
    };
    let b = |i: usize| -> Result<bool, CsvError> {
        match cells[i] {
            "0" => Ok(false),
            "1" => Ok(true),
            c => Err(err(i, format!("`{c}` is not 0 or 1"))),
        }
    };
    Ok(Sample {
        t: f(0)?,
        x_hand_ref: f(1)?,
        f_hand: f(2)?,
        x_m: f(3)?,
        v_m: f(4)?,
        f_m: f(5)?,
        x_proxy: f(6)?,
        x_obj_master: o(7)?,
        x_s: f(8)?,
        v_s: f(9)?,
        f_e: f(10)?,
        f_sensor: f(11)?,
        x_obj_slave: o(12)?,
        x_env: o(13)?,
        x_task: f(14)?,
        f_task: f(15)?,
        force_mode: b(16)?,
        f_cmd: f(17)?,
        detections: u(18)?,
        removals: u(19)?,
        watchdog: b(20)?,
    })
}
