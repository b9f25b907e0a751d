//! The logs `hil-sim analyze` reads: one `mmt-host` log (`--log` of the
//! one-PC mode or of `slave-site`) and, optionally, the master log beside
//! it (`mmt-host --master-log` or `mmt-host master-site --log`), told apart
//! by their headers.

use std::path::{Path, PathBuf};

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

/// Read one file as whichever of the two logs its header names.
fn read_one(path: &Path) -> Result<Log, String> {
    if !path.is_file() {
        return Err(format!("{}: no such log file", path.display()));
    }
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
/// either order.
pub fn load(paths: &[PathBuf]) -> Result<RunLogs, String> {
    let mut host: Option<(Vec<LogRow>, PathBuf)> = None;
    let mut master: Option<(Vec<MasterLogRow>, PathBuf)> = None;
    for p in paths {
        match read_one(p)? {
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
