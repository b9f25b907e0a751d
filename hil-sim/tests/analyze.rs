//! `hil-sim analyze` (DESIGN.md section 12) on the logs that real-time SIL
//! runs write: the metrics it computes from `mmt-host` logs alone agree
//! with the lockstep metrics of the same scenario, within the bounds the
//! real-time runs meet (`hil_sim::realtime::compare`), and what the logs
//! cannot give is null with a reason. `mmt-host` is found as in
//! `tests/realtime.rs` (built if missing).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use hil_sim::analyze::{analyze, Analysis};
use hil_sim::metrics::{self, Metrics};
use hil_sim::realtime::cli::lockstep_scenario;
use hil_sim::realtime::{compare, run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use host::log::{LogRow, LogWriter, MasterSiteRow};

mod common;
use common::{host_bin, scenario};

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
    metrics::compute(&run_lockstep(&lockstep_scenario(rs)).expect("lockstep"))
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
/// PC: from the host's log alone, one detection, one removal, the force
/// scale, free-space force, position error and detection lag as in
/// lockstep; the hand force, the true surface and the rendered model's
/// energy are null with their reasons.
#[test]
fn one_pc_log_of_the_removal_run_gives_the_lockstep_metrics() {
    let rs = paper_in_real_time("fig2d", 9.5);
    let r = run(&rs);
    let an = analyzed(&rs, &[&r.hosts[0].log]);
    let m = &an.metrics;
    eprintln!(
        "{}",
        hil_sim::report::metrics_text_except(m, &an.not_available)
    );
    let ls = lockstep(&rs);
    assert_eq!((m.detections, m.removals), (1, 1));
    assert!(m.free_space_samples > 500, "{}", m.free_space_samples);
    assert!(m.contact_windows > 20, "{}", m.contact_windows);
    agree(m, &ls, "fig2d analyzed vs lockstep");
    // Against the same run as the simulator saw it (true contact force,
    // every master sample), the logs give the felt stiffness, the force
    // peak and the free-motion position error closely.
    let truth = metrics::compute(&r.trace);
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
    // The host never acts on the packets that reach it two to a read, and
    // the gap is filled on a straight line: a force step that fell there
    // reads spread out (296 against 429 N/s seen), never steeper.
    assert!(
        m.max_force_rate <= truth.max_force_rate * 1.05,
        "max_force_rate {} vs {}",
        m.max_force_rate,
        truth.max_force_rate
    );
    near(
        "position_error_rms",
        m.position_error_rms,
        truth.position_error_rms,
        0.05,
    );
    // The measured round trip, against the configured 150 ms.
    assert!(
        (m.round_trip_delay - 0.150).abs() < 0.002,
        "{}",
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
    cleanup(&rs);
}

/// Two sites over 150 ms: the slave site's log merged with the master
/// site's on the measured clock offset, and the slave site's log alone,
/// each agree with lockstep.
#[test]
fn two_site_logs_merged_on_the_clock_offset_give_the_lockstep_metrics() {
    let rs = scenario("two-site-150ms", 6.0);
    let r = run(&rs);
    let slave_log = &r.hosts[0].log;
    let master_log = &r.network.as_ref().expect("two sites").master_site.log;
    let ls = lockstep(&rs);
    let both = analyzed(&rs, &[master_log, slave_log]);
    assert!(both.notes.iter().any(|n| n.contains("link_offset_us")));
    agree(&both.metrics, &ls, "two sites, both logs, vs lockstep");
    let alone = analyzed(&rs, &[slave_log]);
    agree(&alone.metrics, &ls, "slave-site log alone vs lockstep");
    assert!((both.metrics.round_trip_delay - 0.150).abs() < 0.002);
    cleanup(&rs);
}

/// Position-position (paper fig. 2(a)): the board does not send F_m, so
/// every metric of the master force is null with the reason; the position
/// error still agrees with lockstep.
#[test]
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
    let (a, b) = (an.metrics.position_error_rms, ls.position_error_rms);
    assert!(
        matches!((a, b), (Some(a), Some(b)) if (a - b).abs() < 0.002),
        "{a:?} vs {b:?}"
    );
    cleanup(&rs);
}

fn write_log<R: host::log::CsvRow>(path: &Path, rows: &[R]) {
    let mut w = LogWriter::new(std::fs::File::create(path).unwrap()).unwrap();
    for r in rows {
        w.write(r).unwrap();
    }
    w.flush().unwrap();
}

/// Bad input is refused with an error that names the problem.
#[test]
fn bad_inputs_are_refused_by_name() {
    let dir = work_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = host::config::Config::default();
    let host = dir.join("host.csv");
    let master = dir.join("master.csv");
    let other = dir.join("other.csv");
    write_log(&host, &[LogRow::default(), LogRow::default()]);
    write_log(&master, &[MasterSiteRow::default()]);
    std::fs::write(&other, "a,b\n1,2\n").unwrap();
    let err = |paths: &[&Path]| {
        let v: Vec<PathBuf> = paths.iter().map(|p| p.to_path_buf()).collect();
        analyze(&v, &cfg, "x").expect_err("refused")
    };
    assert!(err(&[&dir.join("missing.csv")]).contains("no such log file"));
    assert!(err(&[&other]).contains("neither an mmt-host log"));
    assert!(err(&[&host, &host]).contains("both mmt-host logs"));
    assert!(err(&[&master]).contains("no mmt-host log given"));
    // A one-PC log measures no clock offset to merge a master site on.
    assert!(err(&[&host, &master]).contains("link_offset_us"));
    // A log whose master link never came up.
    assert!(err(&[&host]).contains("no master packet"));
    let _ = std::fs::remove_dir_all(dir);
}
