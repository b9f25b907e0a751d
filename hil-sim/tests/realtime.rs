//! Real-time runs against the real `mmt-host` binary over pseudo-terminal
//! pairs, with link faults injected (issue 6).
//!
//! `mmt-host` must exist next to the test binary's directory
//! (`target/<profile>/mmt-host`); `cargo test --workspace` builds it. When
//! it is missing (`cargo test -p hil-sim` alone) the first test builds it
//! with `cargo build -p host --bin mmt-host` in the same profile, or set
//! `MMT_HOST_BIN`. Pty pair creation is not thread-safe and the runs are
//! timing-sensitive, so every test holds `PTY` for its whole run.

use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

use hil_sim::metrics;
use hil_sim::realtime::{
    compare, find_host_bin, run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario,
};
use hil_sim::runner::run_lockstep;

static PTY: Mutex<()> = Mutex::new(());

fn host_bin() -> PathBuf {
    if let Ok(p) = find_host_bin() {
        return p;
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "-p", "host", "--bin", "mmt-host"])
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    let st = cmd.status().expect("running cargo to build mmt-host");
    assert!(st.success(), "cargo build -p host --bin mmt-host failed");
    find_host_bin().expect("mmt-host after building it")
}

fn scenario(id: &str, duration: f64) -> RealtimeScenario {
    let text = RealtimeScenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == id)
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"));
    let mut rs = RealtimeScenario::from_toml_str(text).expect("shipped scenario parses");
    rs.scenario.duration = rs.scenario.duration.min(duration);
    rs
}

fn run(rs: &RealtimeScenario) -> RealtimeRun {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let bin = host_bin();
    let dir = std::env::temp_dir().join(format!(
        "hil-sim-rt-{}-{}",
        rs.scenario.id,
        std::process::id()
    ));
    let opts = RealtimeOptions {
        host_bin: bin,
        work_dir: dir,
    };
    let r = run_realtime(rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", rs.scenario.id));
    let l = &r.link;
    eprintln!(
        "{}: up {:?} down {:?} slave_up {:?} slave_down {:?} lateness {:?} rtt {:?} late {} skipped {}",
        rs.scenario.id,
        l.up,
        l.down,
        l.slave_up,
        l.slave_down,
        l.tick_lateness,
        l.round_trip,
        l.late_ticks,
        l.skipped_ticks
    );
    r
}

/// Largest change of the master motor force between two 1 ms samples in
/// `[t0, t1]`, N.
fn max_step(r: &RealtimeRun, t0: f64, t1: f64) -> f64 {
    r.trace
        .samples
        .windows(2)
        .filter(|w| w[0].t >= t0 && w[1].t <= t1)
        .map(|w| (w[1].f_m - w[0].f_m).abs())
        .fold(0.0, f64::max)
}

#[test]
fn clean_link_loses_nothing_and_agrees_with_lockstep() {
    let rs = scenario("rt-clean", 5.0);
    let r = run(&rs);
    let l = &r.link;
    for d in [l.up, l.down, l.slave_up, l.slave_down] {
        assert_eq!(d.lost, 0, "{d:?}");
        assert_eq!(d.bad, 0, "{d:?}");
        assert!(d.received > 4900, "{d:?}");
    }
    // Every frame written reached the other side, except those still on
    // the line when the run stopped.
    assert!(l.up.sent - l.up.received <= 3, "{:?}", l.up);
    assert!(
        l.slave_up.sent - l.slave_up.received <= 3,
        "{:?}",
        l.slave_up
    );

    let m = metrics::compute(&r.trace);
    let lm = metrics::compute(&run_lockstep(&rs.scenario).expect("lockstep run"));
    let rows = compare(&m, &lm);
    for a in &rows {
        assert!(a.held, "{a:?}");
    }
}
