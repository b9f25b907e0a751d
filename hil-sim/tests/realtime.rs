//! Real-time runs against the real `mmt-host` binary over pseudo-terminal
//! pairs, with link faults injected (`hil-sim realtime`).
//!
//! Every run here is paced by the wall clock, so it is `#[ignore]`d in the
//! default suite and runs as its own step (see `tests/common`). Its
//! assertions are what load cannot change: the fault stages' own counts,
//! what the boards' decoders take and refuse, the firmware's reaction on
//! the boards' clock, the processes' fates. What load does change (the
//! control metrics, their agreement with lockstep, timing) is measured and
//! printed. A refusal that needs no run stays in the default suite.
//!
//! `mmt-host` must exist next to the test binary's directory
//! (`target/<profile>/mmt-host`); `cargo test --workspace` builds it. When
//! it is missing (`cargo test -p hil-sim` alone) the first test builds it
//! with `cargo build -p host --bin mmt-host` in the same profile, or set
//! `MMT_HOST_BIN`. Pty pair creation is not thread-safe, so every test
//! holds `PTY` for its whole run.

use std::path::PathBuf;
use std::sync::Mutex;

use hil_sim::link::PerDir;
use hil_sim::metrics;
use hil_sim::realtime::{run_realtime, RealtimeOptions, RealtimeRun, RealtimeScenario};
use hil_sim::runner::run_lockstep;

mod common;
mod recorded;
use common::{host_bin, print_comparison, scenario};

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
        mcap: true,
        foxglove: None,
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
            recorded::assert_recorded_like_logs(h);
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

/// Whether the ptys carried every byte written to them: a loaded machine
/// can stall `mmt-host` until a line's buffer overflows, and only then may
/// a frame go missing or arrive damaged without the fault stage's doing.
fn lines_lossless(r: &RealtimeRun) -> bool {
    let l = &r.link;
    let ok = l.pty_tx_dropped == 0 && l.pty_errors == 0;
    if !ok {
        eprintln!(
            "{}: the ptys dropped {} bytes ({} errors); frame counts across them not checked",
            r.trace.info.id, l.pty_tx_dropped, l.pty_errors
        );
    }
    ok
}

/// The control metrics of a run, printed.
fn print_control(r: &RealtimeRun) -> metrics::Metrics {
    let m = metrics::compute(&r.trace);
    eprintln!(
        "{}: stable {}, force_scale {:?}, detections {}, removals {}",
        r.trace.info.id, m.stable, m.force_scale, m.detections, m.removals
    );
    m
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
#[ignore = "wall clock: run with --ignored"]
fn clean_link_loses_nothing_and_is_compared_with_lockstep() {
    // With --rt-priority (granted when run as root, a warning otherwise).
    let rs = scenario("rt-clean", 5.0);
    let r = run_with(&rs, Some(10));
    assert_eq!(r.trace.samples.len(), 5000, "one sample per board tick");
    let l = &r.link;
    for d in [l.dirs.up, l.dirs.slave_up] {
        assert!(d.received <= d.sent, "{d:?}");
    }
    if lines_lossless(&r) {
        for d in l.dirs.iter() {
            assert_eq!((d.lost, d.bad), (0, 0), "{d:?}");
        }
        // Every frame written reached the other side, except those still
        // on the line when the run stopped.
        assert!(l.dirs.up.sent - l.dirs.up.received <= 3, "{:?}", l.dirs.up);
        let su = l.dirs.slave_up;
        assert!(su.sent - su.received <= 3, "{su:?}");
    }
    let m = print_control(&r);
    let lm = metrics::compute(&run_lockstep(&rs.scenario).expect("lockstep run"));
    print_comparison("rt-clean against lockstep", &m, &lm);
}

/// The 3-D corner (a table and a wall, normals estimated, no centering)
/// in real time: one sample per tick, every frame across when the lines
/// lost no byte; its agreement with lockstep is printed.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn corner_3d_loses_nothing_and_is_compared_with_lockstep() {
    let rs = scenario("rt-corner", 7.5);
    let r = run(&rs);
    assert_eq!(r.trace.samples.len(), 7500, "one sample per board tick");
    if lines_lossless(&r) {
        for d in r.link.dirs.iter() {
            assert_eq!((d.lost, d.bad), (0, 0), "{d:?}");
        }
    }
    let m = print_control(&r);
    let lm = metrics::compute(&run_lockstep(&rs.scenario).expect("lockstep run"));
    print_comparison("rt-corner against lockstep", &m, &lm);
}

/// 10% frame loss and 0.1% corrupted bytes each way on the master link:
/// the stages drop and damage what they are set to, and each receiver
/// decodes exactly the frames the fault stage left intact, so no corrupted
/// frame is taken as valid. Stability and force scale are printed.
fn loss10(duration: f64) {
    let rs = scenario("rt-loss10", duration);
    let r = run(&rs);
    print_control(&r);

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
    if lines_lossless(&r) {
        let intact = up.frames_intact;
        assert!(intact - got <= 3, "{got} of {intact} intact");
    }
    assert!(r.link.dirs.up.bad > 0);
    // Frames lost to the stage show up as sequence gaps at the receivers.
    assert!(
        r.link.dirs.up.lost >= up.dropped_random,
        "{:?}",
        r.link.dirs.up
    );
}

#[test]
#[ignore = "wall clock: run with --ignored"]
fn loss10_short_corruption_rejected() {
    loss10(5.0);
}

/// The full two-cycle scenario (10 s).
#[test]
#[ignore = "wall clock: run with --ignored"]
fn loss10_long_corruption_rejected() {
    loss10(10.0);
}

/// A 200 ms cut of the host-to-master link: the firmware's watchdog trips
/// and fades the force out on the board's own clock, whatever the load;
/// the recovery (the host's next frames) is measured and printed.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn cut_fades_master_force_to_zero_then_resumes() {
    let rs = scenario("rt-cut200", 4.0);
    let t_fade = rs.scenario.controller.t_fade;
    let wd = rs.scenario.controller.watchdog_ms * 1e-3;
    let [cut0, cut1] = rs.faults.down.cut[0];
    let r = run(&rs);
    let smp = &r.trace.samples;
    let before = smp.iter().find(|s| s.t >= cut0).map_or(0.0, |s| -s.f_m);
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
    // The hand, which fell into the object while the force was off, is
    // held by the rendered wall again.
    let held: Vec<f64> = smp
        .iter()
        .filter(|s| s.t >= back.t + 0.5 && s.t <= back.t + 1.0)
        .map(|s| -s.f_m)
        .collect();
    let mean = held.iter().sum::<f64>() / held.len().max(1) as f64;
    let kp_m = rs.scenario.controller.kp_m;
    let step = max_step(&r, kp_m, cut0 - 0.1, back.t + 2.0 * t_fade);
    eprintln!(
        "rt-cut200: {before:.2} N displayed at the cut, recovered {:.3} s after it, then \
         {mean:.2} N displayed; \
         largest 1 ms force step {step:.3} N; detections {:?}",
        back.t - cut1,
        smp.last().map(|s| s.detections)
    );
}

/// `mmt-host` killed and restarted: the new process handshakes on both
/// lines and drives the arm; the force step, the rendered object's motion
/// and the new detection are measured and printed.
#[test]
#[ignore = "wall clock: run with --ignored"]
fn host_restart_resynchronises() {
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

    let step = max_step(&r, rs.scenario.controller.kp_m, kill - 0.1, last.t);
    let jump = smp
        .windows(2)
        .filter_map(|w| Some((w[1].x_obj_master? - w[0].x_obj_master?).abs()))
        .fold(0.0, f64::max);
    let off = last.x_env.zip(last.x_obj_slave).map(|(e, o)| o - e);
    eprintln!(
        "rt-host-restart: largest 1 ms force step {step:.3} N, rendered object moved at most \
         {:.2} mm in 1 ms, watchdog at the end {}, detections {}, removals {}, model - surface \
         {off:?} m",
        jump * 1e3,
        last.watchdog,
        last.detections,
        last.removals
    );
}

#[test]
#[ignore = "wall clock: run with --ignored"]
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
    assert!(json["link"]["up"]["lost"].is_u64(), "{}", json["link"]);
    assert!(json["faults"]["slave_down"]["frames_in"].is_u64());
    assert_eq!(json["metrics"]["sim_time"], 2.0);
    assert!(out.join("rt-clean.png").is_file());
    assert!(out.join("rt-clean-host0.csv").is_file());
    // The run's samples as MCAP beside their CSV, the same values.
    let csv = std::fs::File::open(out.join("rt-clean.csv")).expect("rt-clean.csv");
    let from_csv = hil_sim::csv::read(csv).expect("the CSV reads");
    let from_mcap =
        hil_sim::recording::read_file(&out.join("rt-clean.mcap")).expect("rt-clean.mcap");
    let text = |s: &[hil_sim::trace::Sample]| {
        let mut v = Vec::new();
        hil_sim::csv::write(&mut v, s).expect("CSV in memory");
        v
    };
    assert_eq!(text(&from_mcap), text(&from_csv));
    let _ = std::fs::remove_dir_all(&out);
}

/// 1 kHz for 30 s without faults; prints the timing figures.
#[test]
#[ignore = "wall clock: run with --ignored"]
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
    if lines_lossless(&r) {
        for d in l.dirs.iter() {
            assert_eq!((d.lost, d.bad), (0, 0), "{d:?}");
        }
    }
    assert_eq!(r.trace.samples.len(), 30_000);
}

#[test]
#[ignore = "wall clock: run with --ignored"]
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
    let l = &r.link.dirs;
    assert!(l.up.bad > 0 && l.slave_up.bad > 0);
    if lines_lossless(&r) {
        assert!(up.frames_intact - l.up.received <= 3, "{:?}", l.up);
        assert!(slave_up.frames_intact - l.slave_up.received <= 3);
        for d in l.iter() {
            assert_eq!(d.lost, 0, "{d:?}");
        }
    }
    print_control(&r);
}

#[test]
#[ignore = "wall clock: run with --ignored"]
fn burst_loss_is_counted() {
    let rs = scenario("rt-burst", 4.0);
    let r = run(&rs);
    let PerDir { up, down, .. } = r.faults;
    assert!(
        up.dropped_burst > 20 && down.dropped_burst > 20,
        "{up:?} {down:?}"
    );
    // Every frame lost in a burst is a sequence gap at the receiver, but
    // for a burst still running when the run stops: no later frame shows
    // its gap, in either direction.
    assert!(
        r.link.dirs.up.lost >= up.dropped_burst.saturating_sub(3),
        "{:?} {up:?}",
        r.link.dirs.up
    );
    assert!(r.link.dirs.down.lost >= down.dropped_burst.saturating_sub(3));
    print_control(&r);
}

#[test]
#[ignore = "wall clock: run with --ignored"]
fn jitter_keeps_order_so_nothing_is_lost() {
    let rs = scenario("rt-jitter", 3.0);
    let jitter_us = rs.faults.down.jitter_ms * 1e3;
    let r = run(&rs);
    if lines_lossless(&r) {
        for d in [r.link.dirs.up, r.link.dirs.down] {
            assert_eq!((d.lost, d.bad), (0, 0), "{d:?}");
        }
    }
    // The jitter shows in the round trip (load only adds to it).
    let p99 = r.link.round_trip.p99_us.expect("round trips");
    assert!(p99 > jitter_us, "round trip p99 {p99} us");
    print_control(&r);
}

#[test]
fn a_missing_host_binary_is_a_clear_error() {
    let _guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let rs = scenario("rt-clean", 1.0);
    let opts = RealtimeOptions {
        host_bin: PathBuf::from("/nonexistent/mmt-host"),
        work_dir: std::env::temp_dir().join(format!("hil-sim-rt-missing-{}", std::process::id())),
        rt_priority: None,
        mcap: true,
        foxglove: None,
    };
    let e = run_realtime(&rs, &opts).expect_err("no host to run");
    let msg = e.to_string();
    assert!(msg.contains("cannot start /nonexistent/mmt-host"), "{msg}");
    let _ = std::fs::remove_dir_all(&opts.work_dir);
}

/// Every shipped real-time scenario through `hil-sim realtime`, full
/// length (about 70 s); the reports go to `$HIL_SIM_RT_OUT` (default: a
/// temporary directory, removed).
#[test]
#[ignore = "wall clock: run with --ignored"]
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
        eprintln!("{id}: stable {}", json["metrics"]["stable"]);
    }
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&root);
    }
}
