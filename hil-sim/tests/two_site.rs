//! The two-site deployment of `hil-sim realtime` (DESIGN.md section 12):
//! the emulated boards on ptys, `mmt-host master-site` and `mmt-host
//! slave-site` as child processes, and the in-process UDP relay on
//! loopback between them. Each run is 4 s of the shipped scenarios (the
//! full 30 s runs: `hil-sim realtime hil-sim/scenarios/realtime/two-site-*.toml`).
//!
//! `mmt-host` is found as in `tests/realtime.rs` (built if missing).

use std::path::PathBuf;
use std::sync::Mutex;

use hil_sim::metrics::{self, Metrics};
use hil_sim::realtime::cli::lockstep_scenario;
use hil_sim::realtime::{compare, run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;

mod common;
use common::{host_bin, scenario};

static PTY: Mutex<()> = Mutex::new(());

/// Run `rs`; the work directory is kept for the caller (and removed by
/// [`cleanup`]).
fn run(rs: &RealtimeScenario) -> (RealtimeRun, PathBuf) {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let dir = std::env::temp_dir().join(format!(
        "hil-sim-2site-{}-{}",
        rs.scenario.id,
        std::process::id()
    ));
    let opts = RealtimeOptions {
        host_bin: host_bin(),
        work_dir: dir.clone(),
        rt_priority: None,
    };
    let r = run_realtime(rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", rs.scenario.id));
    let n = r.network.as_ref().expect("a two-site run has a network");
    for h in r.hosts.iter().chain([&n.master_site]) {
        let err = std::fs::read_to_string(&h.stderr).unwrap_or_default();
        assert!(!err.contains("panicked"), "mmt-host panicked:\n{err}");
        assert!(h.exit.contains("exit status: 0"), "exit {}:\n{err}", h.exit);
        assert!(h.summary.is_some_and(|s| s.site.is_some()), "{h:?}");
    }
    eprintln!("{}: {}", rs.scenario.id, n.markdown());
    (r, dir)
}

fn cleanup(dir: PathBuf) {
    if std::env::var_os("HIL_SIM_RT_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(dir);
    }
}

fn metrics_of(r: &RealtimeRun) -> Metrics {
    metrics::compute(&r.trace)
}

/// Every row of `compare(a, b)` holds.
fn agree(a: &Metrics, b: &Metrics, what: &str) {
    for row in compare(a, b) {
        assert!(row.held, "{what}: {row:?}");
    }
}

/// No datagram refused at either site, and no periodic packet missing
/// (sequence gaps counted by the slave site's engine and the master board).
fn nothing_refused_or_lost(r: &RealtimeRun) {
    let n = r.network.as_ref().unwrap();
    let (rx, rx_m) = n.kind("received");
    let (acc, acc_m) = n.kind("accepted");
    assert_eq!((rx, rx_m), (acc, acc_m), "{:?}", n.kinds);
    assert_eq!((r.link.up.lost, r.link.down.lost), (0, 0), "{:?}", r.link);
}

/// Clean loopback: no datagram lost or refused, the slave site's clock
/// estimate (RFC 5905 section 8) within 1 ms of the injected round trip
/// (none) and 0.5 ms of the true offset (the two processes' clock origins
/// on this machine's one wall clock), the same estimate in the slave-site
/// log's columns, and every metric as in lockstep.
#[test]
fn clean_link_loses_nothing_measures_the_clock_and_agrees_with_lockstep() {
    let rs = scenario("two-site-clean", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    assert_eq!(n.relay.up.dropped() + n.relay.down.dropped(), 0);
    nothing_refused_or_lost(&r);
    // Released by the relay but not received: at most a `Hello` sent
    // before the slave site listened and the last ones at the stop.
    assert!(n.relay.up.frames_released - n.kind("accepted").0 <= 3);
    assert!(n.kind("accepted").0 > 3900, "{:?}", n.kinds);
    let rtt = n.round_trip_measured_us.expect("a probe came back");
    assert!((rtt - n.round_trip_injected_us).abs() < 1000.0, "{rtt} us");
    let truth = n.offset_true_us.expect("both clock origins");
    let est = n.offset_estimate_us.expect("an offset estimate");
    assert!(
        (est - truth).abs() < 500.0,
        "offset {est} us, true {truth} us"
    );
    let log = slave_core::log::read_log(&r.hosts[0].log).expect("slave-site log");
    let last = log.last().expect("log rows");
    let logged = last.link_offset_us.expect("clock columns filled");
    assert!(
        (logged - truth).abs() < 500.0,
        "logged {logged}, true {truth}"
    );
    assert!(last.link_round_trip_us.is_some() && last.link_jitter_us.is_some());

    let lm = metrics::compute(&run_lockstep(&lockstep_scenario(&rs)).expect("lockstep"));
    agree(&metrics_of(&r), &lm, "two-site clean vs lockstep");
    cleanup(dir);
}

/// 75 ms each way in the relay: the slave site measures a 150 ms round trip
/// within 1 ms, and the run agrees with lockstep at the same delays.
/// (With jitter the relay reorders, see `two-site-loss10`.)
#[test]
fn injected_150ms_round_trip_is_measured_within_1ms() {
    let rs = scenario("two-site-150ms", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    nothing_refused_or_lost(&r);
    let rtt = n.round_trip_measured_us.expect("a probe came back");
    assert_eq!(n.round_trip_injected_us, 150_000.0);
    assert!((rtt - 150_000.0).abs() < 1000.0, "{rtt} us");
    let lm = metrics::compute(&run_lockstep(&lockstep_scenario(&rs)).expect("lockstep"));
    // The run's round trip is the network's, as its lockstep twin's.
    assert_eq!(metrics_of(&r).round_trip_delay, 0.150);
    agree(&metrics_of(&r), &lm, "two-site 150 ms vs lockstep");
    cleanup(dir);
}

/// An attacker on the path (forged, tampered, replayed and stranger
/// datagrams both ways): each site refuses exactly the injected datagrams
/// (counted by kind, none accepted, no genuine one refused), and the run
/// agrees with lockstep within the bounds the clean run meets (the test
/// above): the attack moves nothing beyond real time's run-to-run noise.
#[test]
fn attack_datagrams_are_all_refused_and_change_nothing() {
    let rs = scenario("two-site-attack", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    let (iu, id) = (n.relay.injected_up, n.relay.injected_down);
    for inj in [iu, id] {
        assert!(
            inj.forged > 30 && inj.tampered > 30 && inj.replayed > 30,
            "{inj:?}"
        );
        assert!(inj.stranger > 5, "{inj:?}");
    }
    let (rx, rx_m) = n.kind("received");
    let (acc, acc_m) = n.kind("accepted");
    assert_eq!(rx - acc, iu.total(), "{:?}", n.kinds);
    assert_eq!(rx_m - acc_m, id.total(), "{:?}", n.kinds);
    // Forged and tampered fail the tag of the live session, replays the
    // window, the stranger's handshake our key.
    assert_eq!(n.kind("tampered").0, iu.forged + iu.tampered);
    assert_eq!(n.kind("replayed").0 + n.kind("stale").0, iu.replayed);
    assert_eq!(n.kind("wrong_key").0, iu.stranger);
    assert_eq!((r.link.up.lost, r.link.down.lost), (0, 0), "{:?}", r.link);
    let lm = metrics::compute(&run_lockstep(&lockstep_scenario(&rs)).expect("lockstep"));
    agree(&metrics_of(&r), &lm, "two-site attack vs lockstep");
    cleanup(dir);
}
