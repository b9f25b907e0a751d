//! What recording and serving cost `mmt-host`: the clean real-time run,
//! alternately without and with `--mcap` and `--foxglove` (one viewer
//! subscribed to every channel, reading throughout), side by side in one
//! test run; printed: tick lateness p50/p99/max, the control thread's CPU
//! per tick, the whole process's CPU per tick. A wall-clock measurement:
//! `#[ignore]`d, run by CI as its own step; it asserts only that both
//! kinds of run completed and the viewer was served.
//!
//! The target is judged on each kind's mean p99 over the rounds. On a
//! shared machine a run now and then reads a p99 of 100-1,000 us where its
//! neighbours read 0, so the median and the number of such runs of each
//! kind are printed beside it, and every run.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use hil_sim::realtime::{run_realtime, RealtimeOptions, RealtimeRun};
use serde_json::{json, Value};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

#[allow(dead_code)]
mod common;
use common::{host_bin, scenario};

/// Seconds of each run, and runs of each kind.
const RUN_S: f64 = 4.0;
const ROUNDS: usize = 5;

/// The target: p99 tick lateness with the taps and a viewer at most this
/// much above the run without them (relative).
const P99_TOLERANCE: f64 = 0.10;

/// A free loopback port.
fn free_addr() -> SocketAddr {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
}

/// A viewer that connects to `addr` once the host serves, subscribes to
/// every channel advertised and reads until `stop`; it returns the
/// messages it got.
fn viewer(addr: SocketAddr, stop: Arc<AtomicBool>) -> JoinHandle<u64> {
    std::thread::spawn(move || {
        let mut ws = loop {
            if stop.load(Ordering::Relaxed) {
                return 0;
            }
            if let Ok(s) = TcpStream::connect(addr) {
                s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
                let mut req = format!("ws://{addr}").into_client_request().unwrap();
                let proto = "foxglove.websocket.v1".parse().unwrap();
                req.headers_mut().insert("Sec-WebSocket-Protocol", proto);
                if let Ok((ws, _)) = tungstenite::client(req, s) {
                    break ws;
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut got = 0u64;
        let mut next_sub = 0u32;
        while !stop.load(Ordering::Relaxed) {
            match ws.read() {
                Ok(Message::Binary(_)) => got += 1,
                Ok(Message::Text(t)) => {
                    let v: Value = serde_json::from_str(t.as_str()).unwrap_or_default();
                    let Some(chans) = v["channels"].as_array() else {
                        continue;
                    };
                    let subs: Vec<Value> = chans
                        .iter()
                        .map(|c| {
                            next_sub += 1;
                            json!({"id": next_sub, "channelId": c["id"]})
                        })
                        .collect();
                    let op = json!({"op": "subscribe", "subscriptions": subs});
                    let _ = ws.send(Message::text(op.to_string()));
                }
                Ok(_) | Err(_) => {}
            }
        }
        got
    })
}

/// One clean run, with the taps and a viewer or without, `mmt-host` at
/// real-time priority `rt` or not; the run and the viewer's message count.
fn one(taps: bool, rt: Option<u8>) -> (RealtimeRun, u64) {
    let rs = scenario("rt-clean", RUN_S);
    let dir = std::env::temp_dir().join(format!("hil-sim-rt-cost-{}", std::process::id()));
    let addr = free_addr();
    let opts = RealtimeOptions {
        host_bin: host_bin(),
        work_dir: dir.clone(),
        rt_priority: rt,
        mcap: taps,
        foxglove: taps.then_some(addr),
    };
    let stop = Arc::new(AtomicBool::new(false));
    let v = taps.then(|| viewer(addr, stop.clone()));
    let r = run_realtime(&rs, &opts).expect("the clean run");
    stop.store(true, Ordering::Relaxed);
    let got = v.map_or(0, |v| v.join().expect("viewer"));
    let _ = std::fs::remove_dir_all(dir);
    (r, got)
}

/// The figures of one run: p50, p99, max lateness (us), the control
/// thread's and the process's CPU per tick (us).
fn figures(r: &RealtimeRun) -> [f64; 5] {
    let h = &r.hosts[0];
    let s = h.summary.expect("the host's summary");
    let ticks = s.ticks.max(1) as f64;
    let cpu = h.cpu.unwrap_or_default();
    [
        s.lateness_p50_us.unwrap_or(0) as f64,
        s.lateness_p99_us.unwrap_or(0) as f64,
        s.lateness_max_us as f64,
        cpu.main_thread_s * 1e6 / ticks,
        cpu.process_s * 1e6 / ticks,
    ]
}

#[test]
#[ignore = "wall clock: run with --ignored"]
fn recording_and_serving_cost_of_mmt_host_side_by_side() {
    // At normal priority, and as deployed next to a robot: the 1 kHz loop
    // under SCHED_FIFO (`--rt-priority`, granted to root), where the
    // writer's and the viewer's threads cannot preempt it.
    for rt in [None, Some(10)] {
        side_by_side(rt);
    }
}

/// `ROUNDS` runs of each kind, alternated, at priority `rt`; printed.
fn side_by_side(rt: Option<u8>) {
    let mut rows: Vec<(bool, [f64; 5], u64)> = Vec::new();
    for _ in 0..ROUNDS {
        for taps in [false, true] {
            let (r, got) = one(taps, rt);
            rows.push((taps, figures(&r), got));
        }
    }
    let priority = rt.map_or("normal priority".to_string(), |p| {
        format!("--rt-priority {p}")
    });
    eprintln!(
        "mmt-host cost at {priority}, {ROUNDS} x {RUN_S} s each (us): lateness p50 / p99 / max, \
         control-thread CPU per tick, process CPU per tick, viewer messages"
    );
    for (taps, f, got) in &rows {
        let what = if *taps {
            "--mcap --foxglove + 1 viewer"
        } else {
            "plain"
        };
        eprintln!(
            "  {what:30} {:6.0} {:6.0} {:6.0}   {:6.1} {:6.1}   {got}",
            f[0], f[1], f[2], f[3], f[4]
        );
    }
    summarise(&rows);
    for (taps, _, got) in &rows {
        if *taps {
            assert!(*got > 1000, "the viewer got {got} messages");
        }
    }
}

/// Each kind's mean figures over the rounds and the target's verdict.
fn summarise(rows: &[(bool, [f64; 5], u64)]) {
    let of = |taps: bool, i: usize| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.0 == taps)
            .map(|r| r.1[i])
            .collect()
    };
    let mean = |taps: bool, i: usize| {
        let v = of(taps, i);
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (plain, taps) = (mean(false, 1), mean(true, 1));
    let held = taps <= plain * (1.0 + P99_TOLERANCE);
    let above_0 = |taps: bool| of(taps, 1).iter().filter(|&&p| p > 0.0).count();
    eprintln!(
        "  mean p99 lateness: plain {plain:.0} us, with both {taps:.0} us: {} (at most {:.0}% \
         more); median: plain {:.0} us, with both {:.0} us; runs with a p99 above 0: plain {} \
         of {ROUNDS}, with both {} of {ROUNDS}",
        if held { "held" } else { "NOT HELD" },
        P99_TOLERANCE * 100.0,
        median(of(false, 1)),
        median(of(true, 1)),
        above_0(false),
        above_0(true),
    );
    eprintln!(
        "  control-thread CPU per tick: plain {:.1} us, with both {:.1} us; process CPU per \
         tick: plain {:.1} us, with both {:.1} us",
        mean(false, 3),
        mean(true, 3),
        mean(false, 4),
        mean(true, 4)
    );
}

/// The middle value (the mean of the two middle ones for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}
