//! Real-time runs against the real `mmt-host` binary over pseudo-terminal
//! pairs, with link faults injected (DESIGN.md section 8, `hil-sim realtime`).
//!
//! `mmt-host` must exist next to the test binary's directory
//! (`target/<profile>/mmt-host`); `cargo test --workspace` builds it. When
//! it is missing (`cargo test -p hil-sim` alone) the first test builds it
//! with `cargo build -p host --bin mmt-host` in the same profile, or set
//! `MMT_HOST_BIN`. Pty pair creation is not thread-safe and the runs are
//! timing-sensitive, so every test holds `PTY` for its whole run.

use std::path::PathBuf;
use std::sync::Mutex;

use hil_sim::link::PerDir;
use hil_sim::metrics;
use hil_sim::realtime::{compare, run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;

mod common;
use common::{host_bin, scenario};

static PTY: Mutex<()> = Mutex::new(());

fn run(rs: &RealtimeScenario) -> RealtimeRun {
    run_with(rs, None)
}

fn run_with(rs: &RealtimeScenario, rt_priority: Option<u8>) -> RealtimeRun {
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
        rt_priority,
    };
    let r = run_realtime(rs, &opts).unwrap_or_else(|e| panic!("{}: {e}", rs.scenario.id));
    for h in &r.hosts {
        let err = std::fs::read_to_string(&h.stderr).unwrap_or_default();
        assert!(!err.contains("panicked"), "mmt-host panicked:\n{err}");
        if h.killed_at.is_none() {
            assert!(
                h.exit.contains("exit status: 0"),
                "mmt-host exit {}:\n{err}",
                h.exit
            );
        }
    }
    // HIL_SIM_RT_KEEP=1 keeps the host's files and adds the CSV and plot.
    if std::env::var_os("HIL_SIM_RT_KEEP").is_some() {
        let files = hil_sim::report::write_run(&opts.work_dir, &r.trace).expect("plots");
        eprintln!(
            "{}: wrote {:?} in {}",
            rs.scenario.id,
            files,
            opts.work_dir.display()
        );
    } else {
        let _ = std::fs::remove_dir_all(&opts.work_dir);
    }
    let m = metrics::compute(&r.trace);
    eprintln!(
        "{}: stable {} force_scale {:?} contact_force_error_rms {:?} detections {} removals {} \
         max_force_rate {:.0} N/s, detections at {:?}",
        rs.scenario.id,
        m.stable,
        m.force_scale,
        m.contact_force_error_rms,
        m.detections,
        m.removals,
        m.max_force_rate,
        r.trace.info.detection_events
    );
    let l = &r.link;
    eprintln!(
        "{}: up {:?} down {:?} slave_up {:?} slave_down {:?} lateness {:?} rtt {:?} up {:?} down {:?} late {} skipped {}",
        rs.scenario.id,
        l.dirs.up,
        l.dirs.down,
        l.dirs.slave_up,
        l.dirs.slave_down,
        l.tick_lateness,
        l.round_trip,
        l.up_one_way,
        l.down_one_way,
        l.late_ticks,
        l.skipped_ticks
    );
    r
}

/// Largest force step on the master in `[t0, t1]`, N: the change of the
/// motor force between two 1 ms samples beyond what the device's own motion
/// through the rendered spring explains (`Kp_m |dx_m|`). A hand hitting the
/// rendered wall fast changes the force quickly but continuously; a proxy
/// jump or a switched-on gain shows up here in full.
fn max_step(r: &RealtimeRun, kp_m: f64, t0: f64, t1: f64) -> f64 {
    r.trace
        .samples
        .windows(2)
        .filter(|w| w[0].t >= t0 && w[1].t <= t1)
        .map(|w| ((w[1].f_m - w[0].f_m).abs() - kp_m * (w[1].x_m - w[0].x_m).abs()).max(0.0))
        .fold(0.0, f64::max)
}

#[test]
fn clean_link_loses_nothing_and_agrees_with_lockstep() {
    // With --rt-priority (granted when run as root, a warning otherwise).
    let rs = scenario("rt-clean", 5.0);
    let r = run_with(&rs, Some(10));
    let l = &r.link;
    for d in [l.dirs.up, l.dirs.down, l.dirs.slave_up, l.dirs.slave_down] {
        assert_eq!(d.lost, 0, "{d:?}");
        assert_eq!(d.bad, 0, "{d:?}");
        assert!(d.received > 4900, "{d:?}");
    }
    // Every frame written reached the other side, except those still on
    // the line when the run stopped.
    assert!(l.dirs.up.sent - l.dirs.up.received <= 3, "{:?}", l.dirs.up);
    assert!(
        l.dirs.slave_up.sent - l.dirs.slave_up.received <= 3,
        "{:?}",
        l.dirs.slave_up
    );

    let m = metrics::compute(&r.trace);
    let lm = metrics::compute(&run_lockstep(&rs.scenario).expect("lockstep run"));
    let rows = compare(&m, &lm);
    for a in &rows {
        assert!(a.held, "{a:?}");
    }
}

/// Stability and force scale on the hard object with 10% frame loss and
/// 0.1% corrupted bytes each way on the master link, and the corrupted
/// frames' fate: each receiver decodes exactly the frames the fault stage
/// left intact, so no corrupted frame is taken as valid.
fn loss10(duration: f64) {
    let rs = scenario("rt-loss10", duration);
    let r = run(&rs);
    let m = metrics::compute(&r.trace);
    assert!(m.stable, "{m:?}");
    let fs = m.force_scale.expect("settled contact in the run");
    assert!((fs - 1.0).abs() < 0.15, "force scale {fs}");
    assert_eq!(
        m.detections, 1,
        "one detection; the model stays between contacts"
    );

    let PerDir { up, down, .. } = r.faults;
    for st in [up, down] {
        let lost = st.dropped_random as f64 / st.frames_in as f64;
        assert!((lost - 0.1).abs() < 0.03, "loss fraction {lost} {st:?}");
        assert!(st.frames_corrupted > 10, "{st:?}");
    }
    // Host -> master board: the firmware board's own decoder.
    assert_eq!(
        r.master_rx.frames_ok as u64, down.frames_intact,
        "{:?}",
        r.master_rx
    );
    assert!(r.master_rx.crc > 0);
    // Master board -> host: mmt-host's counters (frames still on the line
    // when it was stopped are the only allowed difference).
    let got = r.link.dirs.up.received;
    assert!(
        got <= up.frames_intact,
        "host accepted {got} > {} intact",
        up.frames_intact
    );
    assert!(
        up.frames_intact - got <= 3,
        "{got} of {} intact",
        up.frames_intact
    );
    assert!(r.link.dirs.up.bad > 0);
    // Frames lost to the stage show up as sequence gaps at the receivers.
    assert!(r.link.dirs.up.lost >= up.dropped_random, "{:?}", r.link.dirs.up);
}

#[test]
fn loss10_short_stable_and_corruption_rejected() {
    loss10(5.0);
}

/// The full two-cycle scenario (10 s); run with `--ignored`.
#[test]
#[ignore]
fn loss10_long_stable_and_corruption_rejected() {
    loss10(10.0);
}

#[test]
fn cut_fades_master_force_to_zero_then_resumes_smoothly() {
    let rs = scenario("rt-cut200", 4.0);
    let t_fade = rs.scenario.controller.t_fade;
    let wd = rs.scenario.controller.watchdog_ms * 1e-3;
    let [cut0, cut1] = rs.faults.down.cut[0];
    let r = run(&rs);
    let smp = &r.trace.samples;
    let before = smp
        .iter()
        .find(|s| s.t >= cut0)
        .expect("samples at the cut");
    assert!(before.f_m.abs() > 2.0, "in contact at the cut: {before:?}");
    let fired = smp
        .iter()
        .find(|s| s.t >= cut0 && s.watchdog)
        .expect("watchdog fires in the cut");
    // The last packet before the cut left up to one host tick before it.
    assert!(
        fired.t - cut0 <= wd + 0.01,
        "watchdog at {:.3} s",
        fired.t - cut0
    );
    let zero = smp
        .iter()
        .find(|s| s.t >= fired.t && s.f_m.abs() < 0.02)
        .expect("force faded to zero");
    assert!(
        zero.t - fired.t <= t_fade + 0.005,
        "zero {:.3} s after the watchdog",
        zero.t - fired.t
    );
    let back = smp
        .iter()
        .find(|s| s.t > cut1 && !s.watchdog)
        .expect("link recovered");
    assert!(
        back.t - cut1 < 0.05,
        "recovered {:.3} s after the cut",
        back.t - cut1
    );
    // Rendering is back: the hand, which fell into the object while the
    // force was off, is held by the rendered wall again.
    let held: Vec<f64> = smp
        .iter()
        .filter(|s| s.t >= back.t + 0.5 && s.t <= back.t + 1.0)
        .map(|s| -s.f_m)
        .collect();
    let mean = held.iter().sum::<f64>() / held.len().max(1) as f64;
    assert!(
        mean > 2.0,
        "mean displayed force {mean} N after the recovery"
    );
    assert!(smp.iter().filter(|s| s.t >= back.t).all(|s| !s.watchdog));
    let step = max_step(
        &r,
        rs.scenario.controller.kp_m,
        cut0 - 0.1,
        back.t + 2.0 * t_fade,
    );
    assert!(step < 1.0, "largest 1 ms force step {step} N");
    assert_eq!(r.trace.samples.last().map(|s| s.detections), Some(1));
}

#[test]
fn host_restart_resynchronises_without_force_step_or_model_jump() {
    let rs = scenario("rt-host-restart", 6.0);
    let kill = rs.faults.kill_host_at.expect("kill time");
    let restart = kill + rs.faults.restart_host_after.expect("restart delay");
    let r = run(&rs);
    assert_eq!(r.hosts.len(), 2);
    assert_eq!(r.hosts[0].killed_at.map(|t| t >= kill), Some(true));
    // Handshake again on both links.
    assert!(
        r.master_hellos.iter().any(|&t| t >= restart),
        "{:?}",
        r.master_hellos
    );
    assert!(
        r.slave_hellos.iter().any(|&t| t >= restart),
        "{:?}",
        r.slave_hellos
    );
    let smp = &r.trace.samples;
    let last = smp.last().expect("samples");
    assert_eq!(r.host_of_sample.last().copied().flatten(), Some(1));
    assert!(!last.watchdog);

    // No force step on the master, across the kill and the restart.
    let step = max_step(&r, rs.scenario.controller.kp_m, kill - 0.1, last.t);
    assert!(step < 1.0, "largest 1 ms force step {step} N");
    let slave_step = smp
        .windows(2)
        .filter(|w| w[0].t >= kill - 0.1)
        .map(|w| (w[1].f_cmd - w[0].f_cmd).abs())
        .fold(0.0, f64::max);
    eprintln!("master force step {step} N, largest slave command change {slave_step} N per ms");
    // The rendered object moves continuously while it exists.
    let jump = smp
        .windows(2)
        .filter_map(|w| Some((w[1].x_obj_master? - w[0].x_obj_master?).abs()))
        .fold(0.0, f64::max);
    assert!(jump < 5e-4, "rendered object moved {jump} m in 1 ms");
    // The new host finds the same object once: one more detection, no
    // removal, near the true surface.
    assert_eq!(last.detections, 2, "detections");
    assert_eq!(last.removals, 0);
    let x_env = last.x_env.expect("object");
    let x_obj = last.x_obj_slave.expect("model after restart");
    assert!(
        (x_obj - x_env).abs() < 0.006,
        "model {x_obj} vs surface {x_env}"
    );
}

#[test]
fn cli_writes_metrics_link_figures_comparison_and_plots() {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    host_bin();
    let out = std::env::temp_dir().join(format!("hil-sim-rt-cli-{}", std::process::id()));
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/realtime/clean.toml");
    hil_sim::realtime::cli_main(hil_sim::realtime::RealtimeArgs {
        file,
        duration: Some(2.0),
        out: out.clone(),
        rt_priority: None,
    })
    .expect("hil-sim realtime");
    let report = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    assert!(report.contains("## Link figures"), "{report}");
    assert!(report.contains("## Real time against lockstep"), "{report}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("rt-clean.json")).expect("json"))
            .expect("valid JSON");
    assert_eq!(json["link"]["up"]["lost"], 0);
    assert!(json["link"]["up"]["received"].as_u64() > Some(1900));
    assert_eq!(json["metrics"]["sim_time"], 2.0);
    assert!(out.join("rt-clean.png").is_file());
    assert!(out.join("rt-clean-host0.csv").is_file());
    let _ = std::fs::remove_dir_all(&out);
}

/// The target run: 1 kHz for 30 s without faults. Run it in
/// release with `cargo test --release -p hil-sim --test realtime --
/// --ignored clean_30s`; it prints the figures the report quotes.
#[test]
#[ignore]
fn clean_30s_loses_no_frame() {
    let rs = scenario("rt-clean", 30.0);
    let r = run(&rs);
    let l = &r.link;
    eprintln!(
        "30 s clean: tick lateness p50/p99/max {:?}/{:?}/{:?} us, late {} skipped {}, \
         round trip p50/p99/max {:?}/{:?}/{:?} us, host lateness p50/p99/max {:?}/{:?}/{:?} us",
        l.tick_lateness.p50_us,
        l.tick_lateness.p99_us,
        l.tick_lateness.max_us,
        l.late_ticks,
        l.skipped_ticks,
        l.round_trip.p50_us,
        l.round_trip.p99_us,
        l.round_trip.max_us,
        l.host_lateness_p50_us,
        l.host_lateness_p99_us,
        l.host_lateness_max_us
    );
    for d in [l.dirs.up, l.dirs.down, l.dirs.slave_up, l.dirs.slave_down] {
        assert_eq!(d.lost, 0, "{d:?}");
        assert_eq!(d.bad, 0, "{d:?}");
    }
    assert_eq!(r.trace.samples.len(), 30_000);
}

#[test]
fn garbage_between_frames_costs_no_frame_on_any_link() {
    let rs = scenario("rt-garbage", 3.0);
    let r = run(&rs);
    let PerDir {
        up,
        down,
        slave_up,
        slave_down,
    } = r.faults;
    for st in [up, down, slave_up, slave_down] {
        assert!(st.garbage_bursts > 50, "{st:?}");
        assert_eq!(st.frames_intact, st.frames_out, "{st:?}");
    }
    // The boards' decoders resynchronise after every burst: every real
    // frame decodes, the garbage is refused.
    assert_eq!(r.master_rx.frames_ok as u64, down.frames_intact);
    assert_eq!(r.slave_rx.frames_ok as u64, slave_down.frames_intact);
    assert!(r.master_rx.bad() > 0 && r.slave_rx.bad() > 0);
    // So does mmt-host's; frames still on the line at the stop aside.
    assert!(
        up.frames_intact - r.link.dirs.up.received <= 3,
        "{:?}",
        r.link.dirs.up
    );
    assert!(slave_up.frames_intact - r.link.dirs.slave_up.received <= 3);
    assert!(r.link.dirs.up.bad > 0 && r.link.dirs.slave_up.bad > 0);
    for d in [r.link.dirs.up, r.link.dirs.down, r.link.dirs.slave_up, r.link.dirs.slave_down] {
        assert_eq!(d.lost, 0, "{d:?}");
    }
    assert!(metrics::compute(&r.trace).stable);
}

#[test]
fn burst_loss_is_counted_and_control_stays_stable() {
    let rs = scenario("rt-burst", 4.0);
    let r = run(&rs);
    let PerDir { up, down, .. } = r.faults;
    assert!(
        up.dropped_burst > 20 && down.dropped_burst > 20,
        "{up:?} {down:?}"
    );
    // Every frame lost in a burst is a sequence gap at the receiver, but
    // for a burst still running when the run stops: no later frame shows
    // its gap (seen: 211 gaps for 212 dropped), in either direction.
    assert!(
        r.link.dirs.up.lost >= up.dropped_burst.saturating_sub(3),
        "{:?} {up:?}",
        r.link.dirs.up
    );
    assert!(r.link.dirs.down.lost >= down.dropped_burst.saturating_sub(3));
    let m = metrics::compute(&r.trace);
    assert!(m.stable, "{m:?}");
    assert_eq!(m.detections, 1);
}

#[test]
fn jitter_keeps_order_so_nothing_is_lost() {
    let rs = scenario("rt-jitter", 3.0);
    let jitter_us = rs.faults.down.jitter_ms * 1e3;
    let r = run(&rs);
    for d in [r.link.dirs.up, r.link.dirs.down] {
        assert_eq!(d.lost, 0, "{d:?}");
        assert_eq!(d.bad, 0, "{d:?}");
    }
    // The jitter shows in the round trip: both ways add up to 2 x 3 ms.
    let p99 = r.link.round_trip.p99_us.expect("round trips");
    assert!(p99 > jitter_us, "round trip p99 {p99} us");
    assert!(metrics::compute(&r.trace).stable);
}

#[test]
fn a_missing_host_binary_is_a_clear_error() {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let rs = scenario("rt-clean", 1.0);
    let opts = RealtimeOptions {
        host_bin: PathBuf::from("/nonexistent/mmt-host"),
        work_dir: std::env::temp_dir().join(format!("hil-sim-rt-missing-{}", std::process::id())),
        rt_priority: None,
    };
    let e = run_realtime(&rs, &opts).expect_err("no host to run");
    let msg = e.to_string();
    assert!(msg.contains("cannot start /nonexistent/mmt-host"), "{msg}");
    let _ = std::fs::remove_dir_all(&opts.work_dir);
}

/// Every shipped real-time scenario through `hil-sim realtime`, full
/// length (about 70 s): run with `--ignored every_shipped`; the reports go
/// to `$HIL_SIM_RT_OUT` (default: a temporary directory, removed).
#[test]
#[ignore]
fn every_shipped_scenario_runs_through_the_cli() {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    host_bin();
    let keep = std::env::var_os("HIL_SIM_RT_OUT").map(PathBuf::from);
    let root = keep.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("hil-sim-rt-all-{}", std::process::id()))
    });
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/realtime");
    for (id, _) in RealtimeScenario::builtin() {
        let file = dir.join(format!("{}.toml", id.trim_start_matches("rt-")));
        let out = root.join(id);
        hil_sim::realtime::cli_main(hil_sim::realtime::RealtimeArgs {
            file,
            duration: None,
            out: out.clone(),
            rt_priority: None,
        })
        .unwrap_or_else(|e| panic!("{id}: {e}"));
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{id}.json"))).expect("json"),
        )
        .expect("valid JSON");
        assert_eq!(json["metrics"]["stable"], true, "{id}");
    }
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
}
