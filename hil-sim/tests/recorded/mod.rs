//! The check of an `mmt-host --mcap` recording against the CSV logs the
//! same process wrote beside it.

use hil_sim::realtime::HostRun;
use host::mcap::rows::{HOST, MASTER};
use slave_core::log::{read_rows, LogRow, MasterLogRow};

/// The host's recording holds its CSV logs' rows (the tick log, or the
/// master site's packet log), a schema on every channel and one message
/// per row on each of the log's topics.
pub fn assert_recorded_like_logs(h: &HostRun) {
    let mcap = h.mcap.as_deref().expect("the run gave the host --mcap");
    let chans = host::mcap::channels(mcap).expect("the recording reads");
    assert!(!chans.is_empty(), "{} is empty", mcap.display());
    for c in &chans {
        assert_eq!(c.schema_encoding.as_deref(), Some("jsonschema"), "{c:?}");
    }
    let count = |row: &str| {
        chans
            .iter()
            .filter(|c| c.row.as_deref() == Some(row) && !c.topic.ends_with("/jumps"))
            .map(|c| c.messages)
            .collect::<Vec<_>>()
    };
    let host_csv = read_rows::<LogRow>(&h.log);
    let master_csv = match (&h.master_log, host_csv.is_ok()) {
        (Some(p), _) => Some(read_rows::<MasterLogRow>(p).expect("master log")),
        (None, false) => Some(read_rows::<MasterLogRow>(&h.log).expect("master-site log")),
        (None, true) => None,
    };
    if let Ok(rows) = host_csv {
        let back: Vec<LogRow> = host::mcap::read_rows(mcap, HOST.row).unwrap();
        assert_eq!(back, rows, "{}", mcap.display());
        assert!(count(HOST.row).iter().all(|n| *n == rows.len() as u64));
    }
    if let Some(rows) = master_csv {
        let back: Vec<MasterLogRow> = host::mcap::read_rows(mcap, MASTER.row).unwrap();
        assert_eq!(back, rows, "{}", mcap.display());
        assert!(count(MASTER.row).iter().all(|n| *n == rows.len() as u64));
    }
}
