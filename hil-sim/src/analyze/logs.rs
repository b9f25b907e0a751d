//! The logs `hil-sim analyze` reads: one `mmt-host` log (`--log` of the
//! one-PC mode or of `slave-site`) and, optionally, the master log beside
//! it (`mmt-host --master-log` or `mmt-host master-site --log`), told apart
//! by their headers; or the same rows from `mmt-host --mcap` recordings
//! (an MCAP file, told by its magic bytes, may hold both logs).

use std::path::{Path, PathBuf};

use host::mcap::rows::{HOST, MASTER};
use slave_core::log::{read_rows, CsvRow, LogRow, MasterLogRow};

/// The logs of one real run.
#[derive(Debug, Clone)]
pub struct RunLogs {
    /// The host log: slave state and controller, master packets acted on.
    pub host: Vec<LogRow>,
    pub host_path: PathBuf,
    /// The master board's task packets as they came off it (the one-PC
    /// `--master-log`, or the master site's `--log` on its own clock).
    pub master: Option<(Vec<MasterLogRow>, PathBuf)>,
}

enum Log {
    Host(Vec<LogRow>),
    MasterSite(Vec<MasterLogRow>),
}

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Whether the file at `path` is an MCAP recording.
fn is_mcap(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| head == MCAP_MAGIC)
}

/// The logs an `mmt-host --mcap` recording holds (one or both).
fn read_mcap(path: &Path) -> Result<Vec<Log>, String> {
    let host = host::mcap::read_rows::<LogRow>(path, HOST.row)?;
    let master = host::mcap::read_rows::<MasterLogRow>(path, MASTER.row)?;
    let mut logs = Vec::new();
    if !host.is_empty() {
        logs.push(Log::Host(host));
    }
    if !master.is_empty() {
        logs.push(Log::MasterSite(master));
    }
    if logs.is_empty() {
        return Err(format!(
            "{}: the recording holds no mmt-host log (no `{}` or `{}` channels with messages)",
            path.display(),
            HOST.row,
            MASTER.row
        ));
    }
    Ok(logs)
}

/// Read one file: an MCAP recording's logs, or the CSV log its header
/// names.
fn read_file(path: &Path) -> Result<Vec<Log>, String> {
    if !path.is_file() {
        return Err(format!("{}: no such log file", path.display()));
    }
    if is_mcap(path) {
        return read_mcap(path);
    }
    read_one(path).map(|l| vec![l])
}

/// Read one CSV file as whichever of the two logs its header names.
fn read_one(path: &Path) -> Result<Log, String> {
    let host = read_rows::<LogRow>(path);
    let log =
        match host {
            Ok(rows) => Log::Host(rows),
            Err(host_err) => {
                match read_rows::<MasterLogRow>(path) {
                    Ok(rows) => Log::MasterSite(rows),
                    Err(_) if !host_err.contains("not this kind of log") => return Err(host_err),
                    Err(_) => {
                        return Err(format!(
                    "{}: neither an mmt-host log (its header has {} columns: `{}`...) nor a \
                     master log (`{}`)",
                    path.display(),
                    LogRow::csv_header().split(',').count(),
                    LogRow::csv_header().split(',').take(4).collect::<Vec<_>>().join(","),
                    MasterLogRow::csv_header()
                ))
                    }
                }
            }
        };
    let empty = match &log {
        Log::Host(r) => r.is_empty(),
        Log::MasterSite(r) => r.is_empty(),
    };
    if empty {
        return Err(format!("{}: the log has no rows", path.display()));
    }
    Ok(log)
}

/// Read `paths`: exactly one host log and at most one master log, in
/// either order, in CSV files or MCAP recordings.
pub fn load(paths: &[PathBuf]) -> Result<RunLogs, String> {
    let mut host: Option<(Vec<LogRow>, PathBuf)> = None;
    let mut master: Option<(Vec<MasterLogRow>, PathBuf)> = None;
    for (p, log) in paths
        .iter()
        .map(|p| read_file(p).map(|logs| logs.into_iter().map(move |l| (p, l))))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
    {
        match log {
            Log::Host(rows) => {
                if let Some((_, first)) = &host {
                    return Err(format!(
                        "{} and {} are both mmt-host logs; give one host log (one-PC or \
                         slave-site) and at most one master log",
                        first.display(),
                        p.display()
                    ));
                }
                host = Some((rows, p.clone()));
            }
            Log::MasterSite(rows) => {
                if let Some((_, first)) = &master {
                    return Err(format!(
                        "{} and {} are both master logs; give one of them beside the host \
                         log of the same run",
                        first.display(),
                        p.display()
                    ));
                }
                master = Some((rows, p.clone()));
            }
        }
    }
    let Some((host, host_path)) = host else {
        return Err(
            "no mmt-host log given: a master log alone has no slave side; give the host's \
             --log (one PC or slave site) beside it"
                .to_string(),
        );
    };
    Ok(RunLogs {
        host,
        host_path,
        master,
    })
}
