//! The two-site deployment of `hil-sim realtime`: the emulated boards on
//! ptys, `mmt-host master-site` and `mmt-host slave-site` as child
//! processes, and the in-process UDP relay on loopback between them. Each
//! run is 4 s of the shipped scenarios, the 3-D corner's whole 7.5 s (the
//! full 30 s runs: `hil-sim realtime
//! hil-sim/scenarios/realtime/two-site-*.toml`).
//!
//! The runs are on the wall clock, `#[ignore]`d in the default suite (see
//! `tests/common`). Asserted is what load cannot change: what the relay
//! injects, what each site accepts and refuses, the processes' fates, and
//! that each run re-keys without a master force step.
//! The clock estimates, the frame counts across loopback and the agreement
//! with lockstep depend on the load and are printed.
//!
//! `mmt-host` is found as in `tests/realtime.rs` (built if missing).

use std::path::PathBuf;
use std::sync::Mutex;

use hil_sim::metrics::{self, Metrics};
use hil_sim::realtime::{run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;

mod common;
mod recorded;
use common::{host_bin, print_comparison, scenario};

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
        mcap: true,
        foxglove: None,
    };
    let r = run_realtime(rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", rs.scenario.id));
    let n = r.network.as_ref().expect("a two-site run has a network");
    for h in r.hosts.iter().chain([&n.master_site]) {
        let err = std::fs::read_to_string(&h.stderr).unwrap_or_default();
        assert!(!err.contains("panicked"), "mmt-host panicked:\n{err}");
        assert!(h.exit.contains("exit status: 0"), "exit {}:\n{err}", h.exit);
        assert!(h.summary.is_some_and(|s| s.site.is_some()), "{h:?}");
        recorded::assert_recorded_like_logs(h);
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

/// No datagram refused at either site; the periodic packets missing
/// (sequence gaps counted by the slave site's engine and the master board)
/// are printed, as loopback under load may drop a datagram.
fn nothing_refused(r: &RealtimeRun) {
    let n = r.network.as_ref().unwrap();
    let (rx, rx_m) = n.kind("received");
    let (acc, acc_m) = n.kind("accepted");
    assert_eq!((rx, rx_m), (acc, acc_m), "{:?}", n.kinds);
    print_lost(r);
}

/// The periodic packets missing on the master link, printed.
fn print_lost(r: &RealtimeRun) {
    let l = &r.link.dirs;
    eprintln!(
        "{}: {} packets missing up, {} down",
        r.trace.info.id, l.up.lost, l.down.lost
    );
}

/// The clock figures of a run: the measured round trip and offset beside
/// the injected and the true ones.
fn print_clock(r: &RealtimeRun) {
    let n = r.network.as_ref().unwrap();
    eprintln!(
        "{}: round trip {:?} us measured, {} us injected; offset {:?} us estimated, {:?} us true",
        r.trace.info.id,
        n.round_trip_measured_us,
        n.round_trip_injected_us,
        n.offset_estimate_us,
        n.offset_true_us
    );
}

/// The re-keys inside the run (the scenarios re-key every 2 s): at least
/// one, each a new session at the master site, and no master force step
/// across one larger than between any two other ticks (when and the steps
/// are in the printed report). Printed: the sites' skipped and late ticks.
fn rekeyed(r: &RealtimeRun) {
    let n = r.network.as_ref().unwrap();
    let k = &n.rekeys;
    assert!(!k.at_s.is_empty(), "no re-key inside the run: {k:?}");
    let sessions = n
        .master_site
        .summary
        .and_then(|s| s.site)
        .map(|s| s.sessions);
    assert!(
        sessions.is_some_and(|s| s > k.at_s.len() as u64),
        "{sessions:?} sessions at the master site, {} re-keys",
        k.at_s.len()
    );
    assert!(k.held(), "{k:?}");
    let skipped = |h: &hil_sim::realtime::HostRun| h.summary.map(|s| (s.skipped, s.late));
    eprintln!(
        "{}: skipped and late ticks: slave site {:?}, master site {:?}",
        r.trace.info.id,
        skipped(&r.hosts[0]),
        skipped(&n.master_site)
    );
}

/// Clean loopback: the relay drops nothing and no datagram is refused; the
/// slave site's clock estimate (RFC 5905 section 8) is in its log's
/// columns. Printed: the estimate against the injected round trip (none)
/// and the true offset (the two processes' clock origins on this machine's
/// one wall clock), and every metric against lockstep.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn clean_link_refuses_nothing_and_measures_the_clock() {
    let rs = scenario("two-site-clean", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    assert_eq!(n.relay.up.dropped() + n.relay.down.dropped(), 0);
    nothing_refused(&r);
    rekeyed(&r);
    print_clock(&r);
    let log = slave_core::log::read_log(&r.hosts[0].log).expect("slave-site log");
    let last = log.last().expect("log rows");
    let logged = last.link_offset_us.expect("clock columns filled");
    assert!(last.link_round_trip_us.is_some() && last.link_jitter_us.is_some());
    eprintln!("two-site-clean: offset {logged} us in the slave-site log");

    let lm = metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"));
    print_comparison("two-site clean against lockstep", &metrics_of(&r), &lm);
    cleanup(dir);
}

/// 75 ms each way in the relay: the run's round trip is the network's, as
/// its lockstep twin's; the slave site's measured round trip and the
/// agreement with lockstep at the same delays are printed. (With jitter
/// the relay reorders, see `two-site-loss10`.)
#[test]
#[ignore = "wall clock: run with --ignored"]
fn injected_150ms_round_trip_is_the_runs() {
    let rs = scenario("two-site-150ms", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    nothing_refused(&r);
    assert!(n.round_trip_measured_us.is_some(), "a probe came back");
    assert_eq!(n.round_trip_injected_us, 150_000.0);
    print_clock(&r);
    let lm = metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"));
    assert_eq!(metrics_of(&r).round_trip_delay, 0.150);
    print_comparison("two-site 150 ms against lockstep", &metrics_of(&r), &lm);
    cleanup(dir);
}

/// The 3-D corner over the two-site link, 75 ms each way: nothing
/// refused, the run's round trip is the network's; the agreement with
/// lockstep at the same delays is printed.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn corner_3d_over_two_sites_is_compared_with_lockstep() {
    let rs = scenario("two-site-corner", 7.5);
    let (r, dir) = run(&rs);
    nothing_refused(&r);
    assert_eq!(
        r.network.as_ref().unwrap().round_trip_injected_us,
        150_000.0
    );
    let lm = metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"));
    assert_eq!(metrics_of(&r).round_trip_delay, 0.150);
    print_comparison("two-site corner against lockstep", &metrics_of(&r), &lm);
    cleanup(dir);
}

/// An attacker on the path (forged, tampered, replayed and stranger
/// datagrams both ways): each site refuses exactly the injected datagrams
/// (counted by kind, none accepted, no genuine one refused); the run's
/// agreement with lockstep is printed beside the clean run's.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn attack_datagrams_are_all_refused() {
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
    // Forged datagrams (new counters) fail the tag of the live session;
    // tampered copies of datagrams already received and replays fail the
    // window, which is checked before the tag; the stranger's handshake
    // fails on its static key.
    // A forgery made in the millisecond before a re-key carries the old
    // session's identity and is stale once the new one is confirmed.
    let (tampered, stale) = (n.kind("tampered").0, n.kind("stale").0);
    let rekeys = n.rekeys.at_s.len() as u64;
    assert!(
        tampered <= iu.forged && tampered + rekeys >= iu.forged,
        "{tampered} tampered, {} forged",
        iu.forged
    );
    assert_eq!(
        tampered + n.kind("replayed").0 + stale,
        iu.forged + iu.tampered + iu.replayed
    );
    assert_eq!(n.kind("wrong_key").0, iu.stranger);
    assert_eq!(n.kind("rate_limited"), (0, 0), "{:?}", n.kinds);
    rekeyed(&r);
    print_lost(&r);
    let lm = metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"));
    print_comparison("two-site attack against lockstep", &metrics_of(&r), &lm);
    cleanup(dir);
}

/// 10% loss, 3 ms jitter and 1% duplicates each way, re-keying every 2 s:
/// a lost `Hello` or answer is retried, the stream goes on through each
/// re-key. Nothing is accepted but the sites' own datagrams (duplicates
/// are refused as replayed, reordered old-session ones as stale); the
/// agreement with lockstep is printed.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn lossy_link_rekeys_without_a_gap() {
    let rs = scenario("two-site-loss10", 4.0);
    let (r, dir) = run(&rs);
    let n = r.network.as_ref().unwrap();
    assert!(n.relay.up.dropped() > 0 && n.relay.down.dropped() > 0);
    for k in ["tampered", "unauthenticated", "malformed", "wrong_key"] {
        assert_eq!(n.kind(k), (0, 0), "{k}: {:?}", n.kinds);
    }
    rekeyed(&r);
    print_lost(&r);
    let lm = metrics::compute(&run_lockstep(&rs.lockstep_twin()).expect("lockstep"));
    print_comparison("two-site loss10 against lockstep", &metrics_of(&r), &lm);
    cleanup(dir);
}
