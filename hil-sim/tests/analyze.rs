//! `hil-sim analyze` on the logs of a real run (`mmt-host --log`, and
//! `--master-log` or the master site's log): bad input is refused by name,
//! and on the logs that real-time SIL runs write the metrics computed from
//! the logs alone agree with the same run as the simulator measured it
//! (within the bounds of `hil_sim::realtime::compare`), and what the logs
//! cannot give is null with a reason. Those runs are on the wall clock,
//! `#[ignore]`d in the default suite (see `tests/common`); their agreement
//! with lockstep depends on the machine's load and is printed.
//! `mmt-host` is found as in `tests/realtime.rs` (built if missing).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use hil_sim::analyze::{analyze, Analysis};
use hil_sim::metrics::{self, Metrics};
use hil_sim::realtime::{compare, run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use slave_core::log::{LogRow, LogWriter, MasterLogRow};

mod common;
use common::{host_bin, print_comparison, scenario};

static PTY: Mutex<()> = Mutex::new(());

fn work_dir(id: &str) -> PathBuf {
    std::env::temp_dir().join(format!("hil-sim-analyze-{id}-{}", std::process::id()))
}

fn run(rs: &RealtimeScenario) -> RealtimeRun {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let opts = RealtimeOptions {
        host_bin: host_bin(),
        work_dir: work_dir(&rs.scenario.id),
        rt_priority: None,
        mcap: true,
        foxglove: None,
    };
    run_realtime(rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", rs.scenario.id))
}

fn cleanup(rs: &RealtimeScenario) {
    if std::env::var_os("HIL_SIM_RT_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(work_dir(&rs.scenario.id));
    }
}

/// A lockstep scenario of the paper run in real time on one PC.
fn paper_in_real_time(id: &str, duration: f64) -> RealtimeScenario {
    let (_, text) = Scenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == id)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"));
    let mut rs = RealtimeScenario::from_toml_str(text).expect("a lockstep scenario");
    rs.scenario.duration = rs.scenario.duration.min(duration);
    rs
}

fn lockstep(rs: &RealtimeScenario) -> Metrics {
    metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"))
}

fn analyzed(rs: &RealtimeScenario, logs: &[&Path]) -> Analysis {
    let paths: Vec<PathBuf> = logs.iter().map(|p| p.to_path_buf()).collect();
    analyze(&paths, &rs.scenario.controller, &rs.scenario.id).expect("analyze")
}

/// Every row of the real-time comparison holds.
fn agree(a: &Metrics, b: &Metrics, what: &str) {
    for row in compare(a, b) {
        assert!(row.held, "{what}: {row:?}");
    }
}

/// Whether the run kept its 1 kHz on the wall clock: no tick skipped and
/// at most one in a thousand late. Only then do the logs' timestamps place
/// every packet where the run had it; on a loaded machine the late ticks
/// shift arrivals by milliseconds (a detection lag read 4 ms long, the
/// contact force error 0.4 N off), which says nothing of the analysis.
fn kept_its_clock(r: &RealtimeRun) -> bool {
    let ticks = r.trace.samples.len() as u64;
    let kept = r.link.skipped_ticks == 0 && r.link.late_ticks * 1000 <= ticks;
    if !kept {
        eprintln!(
            "the run fell behind the wall clock ({} late and {} skipped of {ticks} ticks): \
             the logs' agreement with it is printed, not asserted",
            r.link.late_ticks, r.link.skipped_ticks
        );
    }
    kept
}

/// The analysis of a run's logs agrees with the run as the simulator
/// measured it (every row of the real-time comparison) when the run kept
/// its clock; both are printed against the run and against lockstep.
fn agree_with_run(an: &Metrics, r: &RealtimeRun, run: &Metrics, ls: &Metrics, what: &str) {
    print_comparison(&format!("{what}: the logs against the run"), an, run);
    if kept_its_clock(r) {
        agree(an, run, &format!("{what}: logs vs the run"));
    }
    print_comparison(&format!("{what}: the logs against lockstep"), an, ls);
    print_comparison(&format!("{what}: the run against lockstep"), run, ls);
}

/// `key` is null in the JSON and listed as not available.
fn not_available(an: &Analysis, key: &str) {
    let json = an.to_json();
    assert!(json[key].is_null(), "{key}: {}", json[key]);
    assert!(
        json["not_available"][key].is_string(),
        "{key} has no reason"
    );
}

/// Paper fig. 2(d) (150 ms round trip, the object removed at 7 s) on one
/// PC, from the host's log and its master log: the run's detections and
/// removals, and the force scale, free-space force, position error and
/// detection lag as in the run; the hand force, the true surface and the
/// rendered model's energy are null with their reasons. Against the same
/// run as the simulator saw it (true contact force, every master sample),
/// the felt stiffness, the force peak and rate and the position error come
/// out within a few percent. From the host log alone the run still agrees,
/// and its force rate never reads steeper than the run's (the packets the
/// host never acted on are filled on a straight line).
#[test]
#[ignore = "wall clock: run with --ignored"]
fn one_pc_logs_of_the_removal_run_give_the_runs_metrics() {
    let rs = paper_in_real_time("fig2d", 9.5);
    let r = run(&rs);
    let master_log = r.hosts[0].master_log.clone().expect("one-PC master log");
    let an = analyzed(&rs, &[&r.hosts[0].log, &master_log]);
    let m = &an.metrics;
    eprintln!(
        "{}",
        hil_sim::report::metrics_text_except(m, &an.not_available)
    );
    let ls = lockstep(&rs);
    let truth = metrics::compute(&r.trace);
    // The run's own jumps, however many the run made.
    assert_eq!(
        (m.detections, m.removals),
        (truth.detections, truth.removals)
    );
    assert!(m.detections >= 1 && m.removals >= 1);
    assert!(m.free_space_samples > 0 && m.contact_windows > 0, "{m:?}");
    agree_with_run(m, &r, &truth, &ls, "fig2d");
    if kept_its_clock(&r) {
        // How much of a run is free motion and contact depends on its
        // timing (a run that falls behind moves differently): counted
        // only when it kept its clock.
        assert!(m.free_space_samples > 500, "{}", m.free_space_samples);
        assert!(m.contact_windows > 20, "{}", m.contact_windows);
        let near = |key: &str, a: Option<f64>, b: Option<f64>, rel: f64| match (a, b) {
            (Some(a), Some(b)) => assert!((a - b).abs() <= rel * b.abs(), "{key}: {a} vs {b}"),
            _ => panic!("{key}: {a:?} vs {b:?}"),
        };
        near(
            "felt_stiffness",
            m.felt_stiffness,
            truth.felt_stiffness,
            0.02,
        );
        let (f, ft) = (Some(m.max_master_force), Some(truth.max_master_force));
        near("max_master_force", f, ft, 0.01);
        let (r_a, r_t) = (Some(m.max_force_rate), Some(truth.max_force_rate));
        near("max_force_rate", r_a, r_t, 0.05);
        near(
            "position_error_rms",
            m.position_error_rms,
            truth.position_error_rms,
            0.05,
        );
    }
    // The round trip measured from the logs (load adds to the 150 ms).
    eprintln!(
        "fig2d: round trip {:.4} s from the logs",
        m.round_trip_delay
    );
    for key in [
        "force_scale_hand",
        "objects_removed",
        "detection_surface_error",
        "model_energy_jumps",
        "sim_speed",
    ] {
        not_available(&an, key);
    }
    assert!(an.to_json()["force_scale"].is_number());

    let alone = analyzed(&rs, &[&r.hosts[0].log]).metrics;
    agree_with_run(&alone, &r, &truth, &ls, "fig2d, host log alone");
    if kept_its_clock(&r) {
        assert!(
            alone.max_force_rate <= truth.max_force_rate * 1.05,
            "max_force_rate {} vs {}",
            alone.max_force_rate,
            truth.max_force_rate
        );
    }
    cleanup(&rs);
}

/// Two sites over 150 ms: the slave site's log merged with the master
/// site's on the measured clock offset, and the slave site's log alone,
/// each agree with the run.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn two_site_logs_merged_on_the_clock_offset_give_the_runs_metrics() {
    let rs = scenario("two-site-150ms", 6.0);
    let r = run(&rs);
    let slave_log = &r.hosts[0].log;
    let master_log = &r.network.as_ref().expect("two sites").master_site.log;
    let ls = lockstep(&rs);
    let truth = metrics::compute(&r.trace);
    let both = analyzed(&rs, &[master_log, slave_log]);
    assert!(both.notes.iter().any(|n| n.contains("link_offset_us")));
    agree_with_run(&both.metrics, &r, &truth, &ls, "two sites, both logs");
    let alone = analyzed(&rs, &[slave_log]);
    agree_with_run(&alone.metrics, &r, &truth, &ls, "slave-site log alone");
    eprintln!(
        "two sites: round trip {:.4} s from the logs",
        both.metrics.round_trip_delay
    );
    cleanup(&rs);
}

/// Position-position (paper fig. 2(a)): the board does not send F_m, so
/// every metric of the master force is null with the reason; the position
/// error is the run's (and is printed beside lockstep's).
#[test]
#[ignore = "wall clock: run with --ignored"]
fn baseline_log_has_no_master_force_metrics() {
    let rs = paper_in_real_time("fig2a", 9.5);
    let r = run(&rs);
    let an = analyzed(&rs, &[&r.hosts[0].log]);
    for key in [
        "force_scale",
        "free_space_force_rms",
        "max_master_force",
        "stable",
    ] {
        not_available(&an, key);
    }
    let why = an.to_json()["not_available"]["force_scale"].to_string();
    assert!(why.contains("F_m"), "{why}");
    let ls = lockstep(&rs);
    let run_m = metrics::compute(&r.trace);
    let (a, b) = (an.metrics.position_error_rms, run_m.position_error_rms);
    assert!(
        matches!((a, b), (Some(a), Some(b)) if (a - b).abs() < 0.002),
        "{a:?} vs {b:?}"
    );
    eprintln!(
        "fig2a: position_error_rms {:?} m from the log, {:?} m in the run, {:?} m in lockstep",
        an.metrics.position_error_rms, run_m.position_error_rms, ls.position_error_rms
    );
    cleanup(&rs);
}

fn write_log<R: slave_core::log::CsvRow>(path: &Path, rows: &[R]) {
    let mut w = LogWriter::new(std::fs::File::create(path).unwrap()).unwrap();
    for r in rows {
        w.write(r).unwrap();
    }
    w.flush().unwrap();
}

/// Bad input is refused with an error that names the problem: a missing
/// file, a file that is no log, two host logs, a master log alone, logs of
/// two runs, a host log whose master link never came up, logs on two
/// clocks with no offset between them.
#[test]
fn bad_inputs_are_refused_by_name() {
    let dir = work_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = slave_core::config::Config::default();
    let host = dir.join("host.csv");
    let master = dir.join("master.csv");
    let other = dir.join("other.csv");
    write_log(&host, &[LogRow::default(), LogRow::default()]);
    write_log(&master, &[MasterLogRow::default()]);
    std::fs::write(&other, "a,b\n1,2\n").unwrap();
    let err = |paths: &[&Path]| {
        let v: Vec<PathBuf> = paths.iter().map(|p| p.to_path_buf()).collect();
        analyze(&v, &cfg, "x").expect_err("refused")
    };
    assert!(err(&[&dir.join("missing.csv")]).contains("no such log file"));
    assert!(err(&[&other]).contains("neither an mmt-host log"));
    assert!(err(&[&host, &host]).contains("both mmt-host logs"));
    assert!(err(&[&master]).contains("no mmt-host log given"));
    // A master log whose packets are not those the host acted on.
    assert!(err(&[&host, &master]).contains("not of one run"));
    // A log whose master link never came up.
    assert!(err(&[&host]).contains("no master packet"));
    // The packets match but the clocks do not: a slave site's log from
    // before any clock probe came back (no link_offset_us), beside the
    // master site's log, 3 s apart. Without an offset they cannot merge.
    let stamps = 0..50u32;
    let host_rows: Vec<LogRow> = stamps
        .clone()
        .map(|k| LogRow {
            t: 1.0 + f64::from(k) * 1e-3,
            master_age_us: Some(0),
            t_master_us: Some(k * 1000),
            ..LogRow::default()
        })
        .collect();
    let master_rows: Vec<MasterLogRow> = stamps
        .map(|k| MasterLogRow {
            t: 4.0 + f64::from(k) * 1e-3,
            t_master_us: k * 1000,
            ..MasterLogRow::default()
        })
        .collect();
    write_log(&host, &host_rows);
    write_log(&master, &master_rows);
    let e = err(&[&host, &master]);
    assert!(
        e.contains("clock is not the host's") && e.contains("3000.0 ms"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(dir);
}
