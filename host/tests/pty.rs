//! The real `mmt-host` binary against two pseudo-terminal pairs, with a
//! scripted master board and a scripted slave board on the far ends.
//!
//! Pty pair creation is not thread-safe and the runs are timing-sensitive,
//! so every test holds `PTY` for its whole run.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, IntoRawFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use protocol::frame::{Decoder, Frame};
use protocol::seq::SeqTracker;
use protocol::Vec3;
use protocol::{Architecture, DeviceKind, Hello, HelloAck, MasterToHost, Packet, PROTOCOL_VERSION};
use serialport::{SerialPort, TTYPort};
use slave_core::config::Config;
use slave_core::log::CsvRow;
use slave_core::log::LogRow;

mod common;
use common::{num, start_host, wait_host, BIN};

static PTY: Mutex<()> = Mutex::new(());

/// Garbage written between two frames: a broken COBS group, a run of
/// junk, and a periodic frame with one data byte changed (bad CRC). Each
/// ends with a delimiter, so it costs only itself: 3 bad frames.
fn garbage(valid: &[u8]) -> Vec<u8> {
    let mut g = vec![0x13, 0x37, 0x42, 0x00];
    g.extend((1..=20u32).map(|i| (i * 13 % 251 + 1) as u8));
    g.push(0);
    let mut bad = valid.to_vec();
    let mut i = 0;
    while bad[i] == 1 {
        i += 1;
    }
    bad[i + 1] = bad[i + 1].wrapping_add(1).max(1);
    g.extend(bad);
    g
}
const BAD_PER_GARBAGE: u64 = 3;

/// What a scripted board does.
#[derive(Clone, Default)]
struct Script {
    /// Inject [`garbage`] at these times after the session opened.
    garbage_at: Vec<Duration>,
    /// Close the port (hang up the line) this long after the session opened.
    hang_up_after: Option<Duration>,
}

/// What a scripted board saw.
#[derive(Default)]
struct BoardLog {
    hellos: Vec<Hello>,
    session_at: Option<Duration>,
    /// Every packet from the host, with its arrival (since the shared epoch).
    rx: Vec<(Duration, Packet)>,
    bad_rx: u32,
    seq: SeqTracker,
    periodic_sent: u64,
    garbage_sent: u64,
}

struct Board {
    stop: Arc<AtomicBool>,
    /// Model packets from the host so far (the test waits on it).
    models: Arc<AtomicUsize>,
    handle: JoinHandle<BoardLog>,
    /// The pty end the host opens; kept open so the line never hangs up
    /// while the host reopens it.
    _keep: OwnedFd,
    path: String,
}

fn spawn_board(kind: DeviceKind, script: Script, epoch: Instant) -> Board {
    let (ours, theirs) = TTYPort::pair().expect("pty pair");
    let (ours, theirs) = (tty(cloexec(ours)), cloexec(theirs));
    // pair() sets neither TIOCEXCL nor a flock on `theirs`, so the host can
    // open it (exclusively) while we hold it; `set_exclusive(false)` would
    // take a shared flock and make that open fail.
    let path = pty_name(&theirs);
    let stop = Arc::new(AtomicBool::new(false));
    let models = Arc::new(AtomicUsize::new(0));
    let (s, n) = (stop.clone(), models.clone());
    let handle = thread::spawn(move || run_board(ours, kind, script, epoch, (&s, &n)));
    Board {
        stop,
        models,
        handle,
        _keep: theirs,
        path,
    }
}

impl Board {
    /// Wait until the host has sent this board `n` model packets (or fail
    /// after `limit`): a claim on what arrived, whatever the machine's load.
    fn wait_for_models(&self, n: usize, limit: Duration) {
        let t0 = Instant::now();
        while self.models.load(Ordering::SeqCst) < n {
            assert!(
                t0.elapsed() < limit,
                "fewer than {n} model packets in {limit:?}"
            );
            thread::sleep(Duration::from_millis(10));
        }
    }

    fn finish(self) -> BoardLog {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.join().expect("board thread")
    }
}

/// `pair()` opens its descriptors without `O_CLOEXEC`, so every mmt-host
/// child would inherit them and keep a line up after we close our end.
/// Replace one by a close-on-exec duplicate.
fn cloexec(fd: impl IntoRawFd) -> OwnedFd {
    // SAFETY: `into_raw_fd` released the descriptor; nothing else owns it.
    let fd = unsafe { OwnedFd::from_raw_fd(fd.into_raw_fd()) };
    // F_DUPFD_CLOEXEC; the inheritable original is closed on return.
    fd.try_clone().expect("dup pty descriptor")
}

fn tty(fd: OwnedFd) -> TTYPort {
    // SAFETY: we own `fd` and hand it over.
    let mut port = unsafe { TTYPort::from_raw_fd(fd.into_raw_fd()) };
    port.set_timeout(Duration::ZERO).expect("timeout");
    port
}

/// Path of the pty slave end held by `fd`.
fn pty_name(fd: &OwnedFd) -> String {
    std::fs::read_link(format!("/proc/self/fd/{}", fd.as_raw_fd()))
        .expect("pty path")
        .to_string_lossy()
        .into_owned()
}

fn frame(p: &Packet) -> Vec<u8> {
    let buf = Frame::encode(p);
    buf.as_bytes().to_vec()
}

fn run_board(
    mut port: TTYPort,
    kind: DeviceKind,
    script: Script,
    epoch: Instant,
    (stop, models): (&AtomicBool, &AtomicUsize),
) -> BoardLog {
    let mut log = BoardLog::default();
    let mut dec = Decoder::new();
    let mut next = Instant::now();
    let mut seq = 0u16;
    let mut garbage_done = 0;
    let mut buf = [0u8; 4096];
    while !stop.load(Ordering::SeqCst) {
        next += Duration::from_millis(1);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            thread::sleep(d);
        }
        loop {
            match port.read(&mut buf) {
                Ok(n) if n > 0 => {
                    // Stamped after the read: never before the bytes arrived.
                    let at = epoch.elapsed();
                    let mut pkts = Vec::new();
                    dec.feed(&buf[..n], |r| match r {
                        Ok(p) => pkts.push(p),
                        Err(_) => log.bad_rx += 1,
                    });
                    for p in pkts {
                        if let Packet::Hello(h) = p {
                            log.hellos.push(h);
                            let ack = Packet::HelloAck(HelloAck {
                                version: PROTOCOL_VERSION,
                                device: kind,
                                device_id: 42,
                                firmware: 0x0100,
                                accepted: true,
                            });
                            let _ = port.write_all(&frame(&ack));
                            // Every Hello opens a new session.
                            log.session_at = Some(at);
                            log.seq.reset();
                            seq = 0;
                        }
                        if let Some(s) = p.periodic_seq() {
                            log.seq.observe(s);
                        }
                        if matches!(p, Packet::HostToMaster(_)) {
                            models.fetch_add(1, Ordering::SeqCst);
                        }
                        log.rx.push((at, p));
                    }
                }
                _ => break,
            }
        }
        let now = epoch.elapsed();
        let Some(since) = log.session_at.map(|t| now.saturating_sub(t)) else {
            continue;
        };
        if script.hang_up_after.is_some_and(|d| since >= d) {
            break;
        }
        let t_us = now.as_micros() as u32;
        let p = common::periodic_packet(kind, seq, t_us);
        seq = seq.wrapping_add(1);
        let f = frame(&p);
        let mut out = f.clone();
        if script
            .garbage_at
            .get(garbage_done)
            .is_some_and(|&t| since >= t)
        {
            garbage_done += 1;
            log.garbage_sent += 1;
            out.extend(garbage(&f));
        }
        if port.write_all(&out).is_ok() {
            log.periodic_sent += 1;
        }
    }
    log
}

/// The `key=value` pairs of the host's summary line.
fn summary(stderr: &str) -> HashMap<String, String> {
    common::summary_line(stderr, "mmt-host: summary ")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmt-host-pty-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Rows of the CSV log, checked against the header.
fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).expect("log");
    let mut lines = text.lines();
    let header = LogRow::csv_header();
    assert_eq!(lines.next(), Some(header.as_str()));
    let cols = header.split(',').count();
    assert!(text.ends_with('\n'), "last row cut off: log not flushed");
    lines
        .map(|l| {
            let f: Vec<String> = l.split(',').map(str::to_owned).collect();
            assert_eq!(f.len(), cols, "row {l}");
            f
        })
        .collect()
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Round trips seen by the master board: arrival of each HostToMaster minus
/// the master timestamp it echoes, ms, sorted.
fn round_trips_ms(log: &BoardLog) -> Vec<f64> {
    let mut v: Vec<f64> = log
        .rx
        .iter()
        .filter_map(|(at, p)| match p {
            Packet::HostToMaster(h) => {
                Some((at.as_micros() as u32).wrapping_sub(h.t_echo_us) as f64 / 1e3)
            }
            _ => None,
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// Arrival times of the host's periodic packets at a board.
fn periodic_arrivals(log: &BoardLog) -> Vec<Duration> {
    log.rx
        .iter()
        .filter(|(_, p)| matches!(p, Packet::HostToMaster(_) | Packet::SlaveCommand(_)))
        .map(|(t, _)| *t)
        .collect()
}

fn lock() -> std::sync::MutexGuard<'static, ()> {
    PTY.lock().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn handshake_1_khz_exchange_delay_and_garbage_recovery_over_ptys() {
    let _g = lock();
    let epoch = Instant::now();
    let garbage_at = vec![Duration::from_millis(1000), Duration::from_millis(1500)];
    let script = Script {
        garbage_at: garbage_at.clone(),
        ..Script::default()
    };
    let master = spawn_board(DeviceKind::Master, script.clone(), epoch);
    let slave = spawn_board(DeviceKind::Slave, script, epoch);
    let dir = temp_dir("main");
    let log_path = dir.join("log.csv");
    let host = start_host(&[
        "--master",
        &master.path,
        "--slave",
        &slave.path,
        "--delay-ms",
        "20",
        "--duration",
        "3",
        "--log",
        log_path.to_str().unwrap(),
    ]);
    let out = wait_host(host, Duration::from_secs(60));
    let (m, s) = (master.finish(), slave.finish());
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "exit {:?}:\n{stderr}", out.status);
    let sum = summary(&stderr);

    // Handshake: the master got the protocol version, the architecture and
    // the master parameters of the (default) configuration, once.
    let params = Config::default().master_params();
    assert_eq!(m.hellos.len(), 1, "{:?}", m.hellos);
    assert_eq!(m.hellos[0].version, PROTOCOL_VERSION);
    assert_eq!(m.hellos[0].architecture, Architecture::ModelMediated);
    assert_eq!(m.hellos[0].params, params);
    assert_eq!(s.hellos.len(), 1);
    assert_eq!(
        (num(&sum, "master_sessions"), num(&sum, "slave_sessions")),
        (1.0, 1.0)
    );
    for (name, log) in [("master", &m), ("slave", &s)] {
        no_frame_lost(name, log, &sum, &stderr);
    }
    delay_line_claims(&m, &sum);
    for (name, log) in [("master", &m), ("slave", &s)] {
        garbage_claims(name, log, &sum, garbage_at[0]);
    }

    // Log: a complete row per tick; the slave is commanded zero force on exit.
    let rows = csv_rows(&log_path);
    assert_eq!(rows.len() as f64, num(&sum, "ticks"));
    let last_cmd = s.rx.iter().rev().find_map(|(_, p)| match p {
        Packet::SlaveCommand(c) => Some(c.force),
        _ => None,
    });
    assert_eq!(last_cmd, Some(Vec3::ZERO));
    let _ = std::fs::remove_dir_all(dir);
}

/// One periodic frame per host tick each way, nothing lost in either
/// direction. How many frames were still on the pty when either side
/// stopped, and the wall-clock rate, depend on the machine's load: printed,
/// not asserted.
fn no_frame_lost(name: &str, log: &BoardLog, sum: &HashMap<String, String>, stderr: &str) {
    let t = periodic_arrivals(log);
    let span = (*t.last().unwrap() - t[0]).as_secs_f64();
    let host_sent = num(sum, &format!("{name}_out"));
    let received = num(sum, &format!("{name}_in"));
    eprintln!(
        "{name} board: {} of the host's {host_sent} frames, {:.1} Hz over {span:.3} s; \
         the host got {received} of its {} periodic frames",
        t.len(),
        (t.len() - 1) as f64 / span,
        log.periodic_sent
    );
    // The host's frames out are its periodic ones and one Hello.
    assert!(
        (t.len() as f64) <= host_sent,
        "{name}: more frames than sent"
    );
    assert_eq!(log.seq.stats().lost, 0, "{name} board missed host frames");
    assert_eq!(log.bad_rx, 0);
    assert_eq!(num(sum, &format!("{name}_lost")), 0.0, "{stderr}");
    // The ack comes on top of the periodic frames.
    assert!(received <= log.periodic_sent as f64 + 1.0, "{name}");
}

/// Delay line: the echo of a master timestamp comes back after 20 ms up
/// plus 20 ms down, never sooner. The wait for a tick and the ptys add
/// about 1 ms when idle, several on a loaded machine, and a loaded machine
/// also runs fewer than the 3000 deadlines of 3 s: printed, not asserted
/// (`measure_pty_links_at_1_khz_for_10_s` measures them).
fn delay_line_claims(m: &BoardLog, sum: &HashMap<String, String>) {
    let rtt = round_trips_ms(m);
    let (min, p50) = (rtt[0], percentile(&rtt, 0.5));
    let host_rtt = num(sum, "rtt_min_us");
    let deadlines = num(sum, "ticks") + num(sum, "skipped");
    eprintln!(
        "board round trip: min {min:.2} ms, median {p50:.2} ms; host-side min \
         {host_rtt} us; {deadlines} deadlines in 3 s"
    );
    assert!(min >= 40.0, "round trip {min} ms, shorter than both delays");
    assert!(host_rtt >= 40_000.0, "host-side {host_rtt} us");
    // No deadline runs before its time.
    assert!(deadlines <= 3001.0, "{deadlines} deadlines in 3 s");
}

/// Garbage: counted exactly, and no frame of either side lost to it (the
/// sequence checks of [`no_frame_lost`]: the host decoded every board
/// frame after it, and kept sending every tick). The count in the 300 ms
/// after it depends on the machine's load: printed, not asserted.
fn garbage_claims(name: &str, log: &BoardLog, sum: &HashMap<String, String>, first: Duration) {
    assert_eq!(log.garbage_sent, 2);
    let bad = num(sum, &format!("{name}_bad"));
    assert_eq!(bad, (BAD_PER_GARBAGE * log.garbage_sent) as f64, "{name}");
    let g = log.session_at.unwrap() + first;
    let after = periodic_arrivals(log)
        .into_iter()
        .filter(|&t| t > g + Duration::from_millis(100) && t <= g + Duration::from_millis(400))
        .count();
    eprintln!("{name} board: {after} host frames in the 300 ms after the garbage");
}

#[test]
fn a_hung_up_master_port_is_reopened_and_ctrl_c_stops_cleanly() {
    let _g = lock();
    let epoch = Instant::now();
    let dir = temp_dir("reopen");
    let link = dir.join("master-port");
    let first = spawn_board(
        DeviceKind::Master,
        Script {
            hang_up_after: Some(Duration::from_millis(500)),
            ..Script::default()
        },
        epoch,
    );
    std::os::unix::fs::symlink(&first.path, &link).expect("symlink");
    let slave = spawn_board(DeviceKind::Slave, Script::default(), epoch);
    let log_path = dir.join("log.csv");
    let host = start_host(&[
        "--master",
        link.to_str().unwrap(),
        "--slave",
        &slave.path,
        "--log",
        log_path.to_str().unwrap(),
    ]);
    // The first master board hangs up 0.5 s into its session.
    let t0 = Instant::now();
    while !first.handle.is_finished() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "board never hung up"
        );
        thread::sleep(Duration::from_millis(5));
    }
    let first_log = first.finish();
    assert!(first_log.session_at.is_some());
    // A new board appears behind the same path (like a re-plugged USB port).
    let second = spawn_board(DeviceKind::Master, Script::default(), epoch);
    let tmp = dir.join("master-port.new");
    std::os::unix::fs::symlink(&second.path, &tmp).expect("symlink");
    std::fs::rename(&tmp, &link).expect("replace symlink");
    // A second host on a port in use is refused, naming the port.
    let second_host = Command::new(BIN)
        .args(["--master", &slave.path, "--slave", "/dev/null"])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&second_host.stderr);
    assert!(!second_host.status.success());
    assert!(
        err.contains(&format!("master port {}", slave.path)),
        "{err}"
    );
    // Until the new board has had its share of the host's packets, however
    // long the machine's load makes that take.
    second.wait_for_models(600, Duration::from_secs(60));

    let status = Command::new("kill")
        .args(["-INT", &host.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = wait_host(host, Duration::from_secs(30));
    let (m2, s) = (second.finish(), slave.finish());
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "Ctrl-C must stop cleanly:\n{stderr}");
    let sum = summary(&stderr);
    assert_eq!(num(&sum, "master_port_errors"), 1.0, "{stderr}");
    assert_eq!(num(&sum, "master_reopens"), 1.0, "{stderr}");
    assert_eq!(num(&sum, "master_sessions"), 2.0, "{stderr}");
    assert!(
        stderr.contains("master port") && stderr.contains("failed"),
        "{stderr}"
    );
    assert!(stderr.contains("the slave holds position"), "{stderr}");
    assert_eq!(m2.hellos.len(), 1, "the new board got a Hello");
    assert!(
        m2.rx
            .iter()
            .filter(|(_, p)| matches!(p, Packet::HostToMaster(_)))
            .count()
            > 500,
        "the new board gets the host's packets"
    );

    // The slave was commanded every tick throughout, holding while the
    // master was away, and the log was flushed at Ctrl-C.
    assert_eq!(s.seq.stats().lost, 0);
    let rows = csv_rows(&log_path);
    let mode = LogRow::column("mode").unwrap();
    let hold = rows.iter().filter(|r| r[mode] == "hold").count();
    assert!(hold > 0, "no tick in hold");
    eprintln!("{hold} ticks in hold while the master was away");
    assert_eq!(rows.last().unwrap()[mode], "position");
    assert_eq!(rows.len() as f64, num(&sum, "ticks"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn start_up_errors_name_the_problem_and_exit_non_zero() {
    let _g = lock();
    let out = Command::new(BIN)
        .args(["--master", "/nonexistent/ttyMASTER", "--slave", "/dev/null"])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("master port /nonexistent/ttyMASTER"), "{err}");

    let dir = temp_dir("config");
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, "kp_s = -5.0\n").unwrap();
    let out = Command::new(BIN)
        .args(["--master", "/dev/null", "--slave", "/dev/null", "--config"])
        .arg(&cfg)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("kp_s"), "{err}");
    let _ = std::fs::remove_dir_all(dir);

    let out = Command::new(BIN)
        .args([
            "--master",
            "/dev/null",
            "--slave",
            "/dev/null",
            "--delay-ms=-3",
        ])
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--delay-ms"));

    let out = Command::new(BIN)
        .args(["--master", "/dev/null", "--slave", "/dev/null"])
        .args(["--duration", "1e30"])
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--duration"));
}

/// Writes a stamped frame every 1 ms into one end of a pty pair and times
/// its arrival at the other end: the pty's own one-way latency, us.
fn spawn_latency_probe(epoch: Instant, stop: Arc<AtomicBool>) -> JoinHandle<(Vec<f64>, u32)> {
    let (tx, rx) = TTYPort::pair().expect("pty pair");
    let (mut tx, mut rx) = (tty(cloexec(tx)), tty(cloexec(rx)));
    rx.set_timeout(Duration::from_millis(100)).expect("timeout");
    let stop_w = stop.clone();
    let writer = thread::spawn(move || {
        let mut next = Instant::now();
        let mut seq = 0u16;
        while !stop_w.load(Ordering::SeqCst) {
            next += Duration::from_millis(1);
            if let Some(d) = next.checked_duration_since(Instant::now()) {
                thread::sleep(d);
            }
            let p = Packet::MasterToHost(MasterToHost {
                seq,
                t_master_us: epoch.elapsed().as_micros() as u32,
                x_task: Vec3::ZERO,
                f_task: Vec3::ZERO,
                x_m: Vec3::ZERO,
                v_m: Vec3::ZERO,
                architecture: Architecture::ModelMediated,
            });
            seq = seq.wrapping_add(1);
            tx.write_all(&frame(&p)).expect("probe write");
        }
        tx
    });
    thread::spawn(move || {
        let mut dec = Decoder::new();
        let mut seq = SeqTracker::new();
        let mut lat = Vec::new();
        let mut buf = [0u8; 1024];
        while !stop.load(Ordering::SeqCst) {
            let Ok(n) = rx.read(&mut buf) else { continue };
            let now = epoch.elapsed().as_micros() as u32;
            dec.feed(&buf[..n], |r| {
                if let Ok(Packet::MasterToHost(m)) = r {
                    seq.observe(m.seq);
                    lat.push(now.wrapping_sub(m.t_master_us) as f64);
                }
            });
        }
        let _tx = writer.join().expect("probe writer");
        lat.sort_by(f64::total_cmp);
        (lat, seq.stats().lost)
    })
}

fn p50_p99_max(v: &[f64]) -> String {
    format!(
        "p50 {:.0} p99 {:.0} max {:.0}",
        percentile(v, 0.5),
        percentile(v, 0.99),
        v[v.len() - 1]
    )
}

/// Over a pty pair at 1 kHz for 10 s: no frame lost; p50/p99/max of tick
/// lateness, one-way link latency and round trips reported.
#[test]
#[ignore = "10 s measurement: cargo test -p host --release --test pty -- --ignored --nocapture"]
fn measure_pty_links_at_1_khz_for_10_s() {
    let _g = lock();
    let epoch = Instant::now();
    let master = spawn_board(DeviceKind::Master, Script::default(), epoch);
    let slave = spawn_board(DeviceKind::Slave, Script::default(), epoch);
    let probe_stop = Arc::new(AtomicBool::new(false));
    let probe = spawn_latency_probe(epoch, probe_stop.clone());
    let host = start_host(&[
        "--master",
        &master.path,
        "--slave",
        &slave.path,
        "--duration",
        "10",
    ]);
    let out = wait_host(host, Duration::from_secs(20));
    probe_stop.store(true, Ordering::SeqCst);
    let (m, s) = (master.finish(), slave.finish());
    let (one_way, probe_lost) = probe.join().expect("probe");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    let sum = summary(&stderr);
    let rtt: Vec<f64> = round_trips_ms(&m).iter().map(|ms| ms * 1e3).collect();

    println!("{}", stderr.lines().last().unwrap_or_default());
    println!(
        "host ticks {} in {} s ({} Hz), late (> 200 us) {}, skipped {}",
        sum["ticks"], sum["elapsed_s"], sum["rate_hz"], sum["late"], sum["skipped"]
    );
    println!(
        "tick lateness us: p50 {} p99 {} max {}",
        sum["lateness_p50_us"], sum["lateness_p99_us"], sum["lateness_max_us"]
    );
    for (name, log) in [("master", &m), ("slave", &s)] {
        println!(
            "{name} link: board sent {} periodic, host received {} frames (bad {}, lost {}); \
             host sent {} frames, board received {} (bad {}, lost {})",
            log.periodic_sent,
            sum[&format!("{name}_in")],
            sum[&format!("{name}_bad")],
            sum[&format!("{name}_lost")],
            sum[&format!("{name}_out")],
            log.rx.len(),
            log.bad_rx,
            log.seq.stats().lost
        );
    }
    println!(
        "one-way pty latency us ({} frames, lost {probe_lost}): {}",
        one_way.len(),
        p50_p99_max(&one_way)
    );
    println!(
        "round trip master board -> mmt-host -> master board us, delay 0 ({} echoes): {}",
        rtt.len(),
        p50_p99_max(&rtt)
    );
    for (name, log) in [("master", &m), ("slave", &s)] {
        assert_eq!(
            num(&sum, &format!("{name}_lost")),
            0.0,
            "{name}: host lost frames"
        );
        assert_eq!(num(&sum, &format!("{name}_bad")), 0.0);
        assert_eq!(log.seq.stats().lost, 0, "{name} board lost host frames");
        assert_eq!(log.bad_rx, 0);
    }
    assert_eq!(probe_lost, 0);
}
