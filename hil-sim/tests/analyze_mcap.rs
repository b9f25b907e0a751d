//! `hil-sim analyze` reads `mmt-host --mcap` recordings as it reads the CSV
//! logs: a one-PC run's logs written both ways (the same rows) give the
//! same trace and the same metrics.

use std::path::{Path, PathBuf};

use hil_sim::analyze::analyze;
use host::mcap::rows::{HostStreams, Row};
use host::mcap::Recording;
use protocol::Architecture;
use slave_core::config::Config;
use slave_core::log::{LogRow, LogWriter, MasterLogRow};
use slave_core::slave::Mode;

/// Three seconds of a plausible one-PC run: the master moves in and out of
/// a wall at 2 cm, the host acts on each packet 75 ms after it came.
fn run() -> (Vec<LogRow>, Vec<MasterLogRow>) {
    let stamp = |k: usize| (u32::MAX - 400_000).wrapping_add(k as u32 * 1000);
    let x = |k: usize| 0.025 * (k as f64 * 1e-3 * 2.0).sin();
    let master: Vec<MasterLogRow> = (0..3000)
        .map(|k| MasterLogRow {
            t: k as f64 * 1e-3,
            seq: k as u16,
            t_master_us: stamp(k),
            architecture: Some(Architecture::ModelMediated),
            x_task: x(k),
            x_m: x(k),
            v_m: 0.05 * (k as f64 * 2e-3).cos(),
            x_obj: (k > 1000).then_some(0.02),
            jump_epoch: Some(u8::from(k > 1000)),
            ..MasterLogRow::default()
        })
        .collect();
    let host = (0..3000usize)
        .map(|k| {
            let m = &master[k.saturating_sub(75)];
            let contact = m.x_m > 0.02;
            LogRow {
                t: k as f64 * 1e-3,
                x_s: Some(m.x_m.min(0.02)),
                v_s: Some(m.v_m),
                f_sensor: Some(if contact {
                    2000.0 * (m.x_m - 0.02)
                } else {
                    0.0
                }),
                f_e_filtered: Some(if contact {
                    2000.0 * (m.x_m - 0.02)
                } else {
                    0.0
                }),
                x_task: Some(m.x_task),
                x_m: Some(m.x_m),
                v_m: Some(m.v_m),
                architecture: m.architecture,
                master_age_us: Some(75_000),
                t_master_us: Some(m.t_master_us),
                x_obj: (k > 1000).then_some(0.02),
                jump_epoch: u8::from(k > 1000),
                mode: Some(if contact { Mode::Force } else { Mode::Position }),
                in_contact: contact,
                detections: u32::from(k > 1000),
                master_session: true,
                slave_session: true,
                rtt_us: Some(150_000),
                ..LogRow::default()
            }
        })
        .collect();
    (host, master)
}

fn write_csv<R: slave_core::log::CsvRow>(path: &Path, rows: &[R]) {
    let mut w = LogWriter::new(std::fs::File::create(path).unwrap()).unwrap();
    for r in rows {
        w.write(r).unwrap();
    }
    w.flush().unwrap();
}

#[test]
fn a_recording_gives_the_metrics_of_the_csv_logs() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("analyze-mcap");
    std::fs::create_dir_all(&dir).unwrap();
    let (host, master) = run();
    let (host_csv, master_csv, mcap) = (
        dir.join("host.csv"),
        dir.join("master.csv"),
        dir.join("run.mcap"),
    );
    write_csv(&host_csv, &host);
    write_csv(&master_csv, &master);
    // The recorder's own file layout, written without its queue (which
    // drops what a test pushes faster than a disk takes it).
    let mut rec = Recording::create(&mcap).unwrap();
    let streams = HostStreams::add(&mut rec).unwrap();
    for (h, m) in host.iter().zip(&master) {
        streams.write(&mut rec, Row::Master(*m)).unwrap();
        streams.write(&mut rec, Row::Host(*h)).unwrap();
    }
    rec.finish().unwrap();

    let cfg = Config::default();
    let from_csv = analyze(&[host_csv, master_csv], &cfg, "run").unwrap();
    let from_mcap = analyze(&[mcap], &cfg, "run").unwrap();
    let json = |a: &hil_sim::analyze::Analysis| serde_json::to_value(&a.metrics).unwrap();
    assert_eq!(json(&from_mcap), json(&from_csv));
    let samples = |a: &hil_sim::analyze::Analysis| {
        let mut out = Vec::new();
        hil_sim::csv::write(&mut out, &a.trace.samples).unwrap();
        out
    };
    assert_eq!(samples(&from_mcap), samples(&from_csv));
    assert!(from_csv.trace.samples.len() > 2000);
    let _ = std::fs::remove_dir_all(dir);
}
