//! `mmt-host --mcap`'s recorder: both logs' rows read back from the file
//! equal to those handed over, a schema on every channel, one message per
//! row on each topic; and a writer that cannot keep up drops rows (counted)
//! instead of holding up the caller.

use std::time::{Duration, Instant};

use host::mcap::rows::{HostRecorder, Row, HOST, MASTER};
use host::mcap::{channels, read_rows, Recorder, Recording};
use host::pacing::ThreadPolicy;
use protocol::Architecture;
use slave_core::executor::Mode;
use slave_core::log::{LogRow, MasterLogRow};

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mcap-tests");
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn host_row(k: u32) -> LogRow {
    let t = f64::from(k) * 1e-3;
    LogRow {
        t,
        x_s: (k > 3).then_some(0.1 + t / 3.0),
        f_cmd: -t / 7.0,
        architecture: (k > 5).then_some(Architecture::ModelMediated),
        mode: (k > 5).then_some(Mode::Force),
        t_master_us: Some(u32::MAX - k),
        jump_epoch: (k / 40) as u8,
        in_contact: k.is_multiple_of(3),
        master_in: u64::from(k) * 11,
        rtt_us: Some(150_000 + u64::from(k)),
        link_offset_us: Some(-1234.5 + t),
        ..LogRow::default()
    }
}

fn master_row(k: u32) -> MasterLogRow {
    MasterLogRow {
        t: f64::from(k) * 1e-3 + 0.0004,
        seq: k as u16,
        t_master_us: k * 1000,
        architecture: Some(Architecture::PositionForce),
        x_task: 0.01 * f64::from(k).sin(),
        x_obj: (k > 50).then_some(0.03),
        jump_epoch: (k > 50).then_some(1),
        ..MasterLogRow::default()
    }
}

#[test]
fn both_logs_read_back_row_for_row_on_typed_channels() {
    let path = tmp("host.mcap");
    let mut rec = HostRecorder::start(Some(&path), ThreadPolicy::Inherited)
        .unwrap()
        .unwrap();
    let host: Vec<LogRow> = (0..200).map(host_row).collect();
    let master: Vec<MasterLogRow> = (0..150).map(master_row).collect();
    for (k, h) in host.iter().enumerate() {
        rec.push(Row::Host(*h));
        if let Some(m) = master.get(k) {
            rec.push(Row::Master(*m));
        }
    }
    rec.finish("test").unwrap();

    assert_eq!(read_rows::<LogRow>(&path, HOST.row).unwrap(), host);
    assert_eq!(
        read_rows::<MasterLogRow>(&path, MASTER.row).unwrap(),
        master
    );
    let chans = channels(&path).unwrap();
    let count = |t: &str| chans.iter().find(|c| c.topic == t).map(|c| c.messages);
    for t in ["/master", "/slave", "/task", "/model", "/link"] {
        assert_eq!(count(t), Some(200), "{t}");
    }
    // jump_epoch 0 -> 1 -> 2 -> 3 -> 4 at rows 40, 80, 120, 160.
    assert_eq!(count("/jumps"), Some(4));
    for t in [
        "/master_log/master",
        "/master_log/task",
        "/master_log/model",
    ] {
        assert_eq!(count(t), Some(150), "{t}");
    }
    assert_eq!(count("/master_log/jumps"), Some(1));
    for c in &chans {
        assert_eq!(c.schema_encoding.as_deref(), Some("jsonschema"), "{c:?}");
    }
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_writer_that_cannot_keep_up_drops_rows_and_counts_them() {
    let path = tmp("slow.mcap");
    let mut file = Recording::create(&path).unwrap();
    let id = file.add_stream::<LogRow>(&HOST).unwrap();
    let mut rec = Recorder::spawn(file, 8, ThreadPolicy::Inherited, move |f, row: LogRow| {
        std::thread::sleep(Duration::from_millis(2));
        f.write(id, &row)
    });
    let start = Instant::now();
    for k in 0..500 {
        rec.push(host_row(k));
    }
    // 500 rows at 2 ms each would take a second: the caller never waited.
    assert!(start.elapsed() < Duration::from_millis(500));
    let (stats, result) = rec.finish();
    result.unwrap();
    assert!(stats.dropped > 0, "{stats:?}");
    assert_eq!(stats.written + stats.dropped, 500);
    let back = read_rows::<LogRow>(&path, HOST.row).unwrap();
    assert_eq!(back.len() as u64, stats.written);
    let _ = std::fs::remove_file(path);
}
