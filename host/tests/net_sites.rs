//! The two-site roles of the real `mmt-host` binary: `keygen`, then a
//! `slave-site` and a `master-site` process over 127.0.0.1, each with a
//! scripted board on a pseudo-terminal. The master board's handshake comes
//! from the slave site through the relay, its task packets reach the slave
//! controller, the model comes back; a master site with another key gets
//! nothing and is reported once. Each run lasts until what it claims has
//! arrived (bounded by a generous deadline), never a fixed time, so the
//! claims hold on a loaded machine.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, FromRawFd, IntoRawFd, OwnedFd};
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use protocol::frame::{Decoder, Frame};
use protocol::{
    Architecture, DeviceKind, Force, HelloAck, MasterToHost, Packet, Pos, SlaveState, Vel,
    PROTOCOL_VERSION,
};
use serialport::{SerialPort, TTYPort};

mod common;
use common::{num, start_host, wait_host, BIN};

static PTY: Mutex<()> = Mutex::new(());

struct Board {
    stop: Arc<AtomicBool>,
    /// The host's periodic packets received so far (models or commands).
    periodic: Arc<AtomicUsize>,
    handle: JoinHandle<Vec<Packet>>,
    _keep: OwnedFd,
    path: String,
}

/// A board on a pty that answers every Hello and then sends its periodic
/// packet each millisecond; returns every packet it received.
fn spawn_board(kind: DeviceKind) -> Board {
    let (ours, theirs) = TTYPort::pair().expect("pty pair");
    // pair() descriptors lack O_CLOEXEC: duplicate them so children do not
    // inherit them (see tests/pty.rs).
    // SAFETY: into_raw_fd released each descriptor; nothing else owns it.
    let ours = unsafe { OwnedFd::from_raw_fd(ours.into_raw_fd()) }
        .try_clone()
        .unwrap();
    let theirs = unsafe { OwnedFd::from_raw_fd(theirs.into_raw_fd()) }
        .try_clone()
        .unwrap();
    let path = std::fs::read_link(format!("/proc/self/fd/{}", theirs.as_raw_fd()))
        .unwrap()
        .to_string_lossy()
        .into_owned();
    // SAFETY: we own `ours` and hand it over.
    let mut port = unsafe { TTYPort::from_raw_fd(ours.into_raw_fd()) };
    port.set_timeout(Duration::ZERO).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let periodic = Arc::new(AtomicUsize::new(0));
    let (s, count) = (stop.clone(), periodic.clone());
    let handle = thread::spawn(move || {
        let (mut dec, mut got, mut buf) = (Decoder::new(), Vec::new(), [0u8; 4096]);
        let (mut session, mut seq, mut seen) = (false, 0u16, 0);
        while !s.load(Ordering::SeqCst) {
            thread::sleep(Duration::from_millis(1));
            while let Ok(n @ 1..) = port.read(&mut buf) {
                dec.feed(&buf[..n], |r| got.extend(r.ok()));
            }
            let hellos = got[seen..]
                .iter()
                .filter(|p| matches!(p, Packet::Hello(_)))
                .count();
            let host_periodic = got[seen..]
                .iter()
                .filter(|p| matches!(p, Packet::HostToMaster(_) | Packet::SlaveCommand(_)))
                .count();
            count.fetch_add(host_periodic, Ordering::SeqCst);
            seen = got.len();
            for _ in 0..hellos {
                let ack = Packet::HelloAck(HelloAck {
                    version: PROTOCOL_VERSION,
                    device: kind,
                    device_id: 7,
                    firmware: 0x0100,
                    accepted: true,
                });
                let _ = port.write_all(Frame::encode(&ack).as_bytes());
                session = true;
            }
            if !session {
                continue;
            }
            seq = seq.wrapping_add(1);
            let p = match kind {
                DeviceKind::Master => Packet::MasterToHost(MasterToHost {
                    seq,
                    t_master_us: seq as u32 * 1000,
                    x_task: Pos::from_si(0.01),
                    f_task: Force::ZERO,
                    x_m: Pos::from_si(0.01),
                    v_m: Vel::ZERO,
                    architecture: Architecture::ModelMediated,
                }),
                DeviceKind::Slave => Packet::SlaveState(SlaveState {
                    seq,
                    t_slave_us: seq as u32 * 1000,
                    x_s: Pos::from_si(0.01),
                    v_s: Vel::ZERO,
                    f_sensor: Force::ZERO,
                }),
            };
            let _ = port.write_all(Frame::encode(&p).as_bytes());
        }
        got
    });
    Board {
        stop,
        periodic,
        handle,
        _keep: theirs,
        path,
    }
}

impl Board {
    fn finish(self) -> Vec<Packet> {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.join().expect("board thread")
    }
}

fn summary(stderr: &str, role: &str) -> HashMap<String, String> {
    common::summary_line(stderr, &format!("mmt-host {role}: summary "))
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmt-net-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn keygen(path: &std::path::Path) -> Output {
    Command::new(BIN).arg("keygen").arg(path).output().unwrap()
}

fn free_port() -> u16 {
    std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Wait until `done` (or fail after a minute, naming `what`).
fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no {what} within 60 s"
        );
        thread::sleep(Duration::from_millis(20));
    }
}

/// A counter of the newest row of the slave site's `--link-log` (written
/// and flushed once a second); 0 before the first row.
fn link_log_count(path: &str, column: &str) -> u64 {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut lines = text.lines();
    let Some(i) = lines
        .next()
        .and_then(|h| h.split(',').position(|c| c == column))
    else {
        return 0;
    };
    lines
        .rev()
        .find(|l| l.split(',').count() > i)
        .and_then(|l| l.split(',').nth(i)?.parse().ok())
        .unwrap_or(0)
}

/// Stop a role with Ctrl-C, as an operator would.
fn interrupt(child: &std::process::Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
}

/// Run both sites until `done(master board, slave board)`; returns
/// (slave-site stderr, master-site stderr, master board rx, slave board rx).
fn two_sites(
    [slave_key, slave_peer]: [&str; 2],
    [master_key, master_peer]: [&str; 2],
    link_log: &str,
    mut done: impl FnMut(&Board, &Board) -> bool,
) -> (String, String, Vec<Packet>, Vec<Packet>) {
    let _g = PTY.lock().unwrap_or_else(|e| e.into_inner());
    let (mb, sb) = (
        spawn_board(DeviceKind::Master),
        spawn_board(DeviceKind::Slave),
    );
    let listen = format!("127.0.0.1:{}", free_port());
    let s = start_host(&[
        "slave-site",
        "--slave",
        &sb.path,
        "--listen",
        &listen,
        "--key",
        slave_key,
        "--peer-key",
        slave_peer,
        "--link-log",
        link_log,
    ]);
    let m = start_host(&[
        "master-site",
        "--master",
        &mb.path,
        "--peer",
        &listen,
        "--key",
        master_key,
        "--peer-key",
        master_peer,
    ]);
    wait_until("end of the run", || done(&mb, &sb));
    interrupt(&m);
    interrupt(&s);
    let (mo, so) = (
        wait_host(m, Duration::from_secs(30)),
        wait_host(s, Duration::from_secs(30)),
    );
    let (mrx, srx) = (mb.finish(), sb.finish());
    assert!(so.status.success() && mo.status.success());
    let text = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
    (text(&so), text(&mo), mrx, srx)
}

#[test]
fn keygen_then_two_sites_carry_the_handshake_tasks_and_models() {
    let d = dir("sites");
    let (sk, mk) = (d.join("slave.key"), d.join("master.key"));
    let made = keygen(&sk);
    assert!(made.status.success() && keygen(&mk).status.success());
    let slave_public = String::from_utf8_lossy(&made.stdout).trim().to_string();
    let pub_file = std::fs::read_to_string(d.join("slave.key.pub")).unwrap();
    assert_eq!(
        pub_file.trim(),
        slave_public,
        "keygen prints the public key"
    );
    let again = keygen(&sk);
    assert!(!again.status.success(), "keygen never overwrites");
    assert!(String::from_utf8_lossy(&again.stderr).contains("refusing to overwrite"));
    let link_log = d.join("link.csv");
    let log = link_log.to_str().unwrap();
    let m_pub = d.join("master.key.pub");
    // The slave site is given the master's FILE.pub, the master site the
    // slave's public key as printed.
    let slave = [sk.to_str().unwrap(), m_pub.to_str().unwrap()];
    let master = [mk.to_str().unwrap(), slave_public.as_str()];
    let (s_err, m_err, master_rx, slave_rx) = two_sites(slave, master, log, |mb, sb| {
        mb.periodic.load(Ordering::SeqCst) > 500
            && sb.periodic.load(Ordering::SeqCst) > 1000
            && link_log_count(log, "accepted") > 500
    });
    let s = summary(&s_err, "slave-site");
    let m = summary(&m_err, "master-site");
    for l in s_err.lines().chain(m_err.lines()) {
        if l.contains("summary") || l.contains("round trip") {
            println!("{l}");
        }
    }
    assert!(
        master_rx.iter().any(|p| matches!(p, Packet::Hello(_))),
        "relayed handshake"
    );
    let models = master_rx
        .iter()
        .filter(|p| matches!(p, Packet::HostToMaster(_)))
        .count();
    let commands = slave_rx
        .iter()
        .filter(|p| matches!(p, Packet::SlaveCommand(_)))
        .count();
    assert!(
        models > 500,
        "{models} models reached the master board:\n{s_err}\n{m_err}"
    );
    assert!(commands > 1000, "{commands} commands");
    for sum in [&s, &m] {
        assert_eq!(num(sum, "sessions"), 1.0);
        for k in [
            "tampered",
            "replayed",
            "stale",
            "unauthenticated",
            "malformed",
            "wrong_key",
        ] {
            assert_eq!(num(sum, k), 0.0, "{k}: {sum:?}");
        }
    }
    assert!(num(&s, "accepted") > 500.0, "{s:?}\n{s_err}\n{m_err}");
    // The loopback round trip depends on the machine's load: printed above.
    assert!(num(&s, "rtt_min_us") >= 0.0, "a round trip measured: {s:?}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_master_site_with_a_strangers_static_key_gets_nothing_and_is_reported_once() {
    let d = dir("wrong-key");
    let (sk, mk, stranger) = (d.join("s.key"), d.join("m.key"), d.join("x.key"));
    for k in [&sk, &mk, &stranger] {
        assert!(keygen(k).status.success());
    }
    let link_log = d.join("link.csv");
    let log = link_log.to_str().unwrap();
    let path = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (m_pub, s_pub) = (path(&d.join("m.key.pub")), path(&d.join("s.key.pub")));
    // The stranger knows the slave site's public key; the slave site
    // expects the master site's.
    let slave = [sk.to_str().unwrap(), m_pub.as_str()];
    let master = [stranger.to_str().unwrap(), s_pub.as_str()];
    let (s_err, _m_err, master_rx, _) = two_sites(slave, master, log, |_, _| {
        link_log_count(log, "wrong_key") >= 2
    });
    let s = summary(&s_err, "slave-site");
    assert!(num(&s, "wrong_key") >= 2.0, "{s:?}");
    assert_eq!(num(&s, "accepted"), 0.0);
    assert_eq!(num(&s, "sessions"), 0.0);
    assert_eq!(
        s_err.matches("other than the configured").count(),
        1,
        "{s_err}"
    );
    assert!(!master_rx.iter().any(|p| matches!(p, Packet::Hello(_))));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_pre_shared_key_file_is_refused_with_how_to_move_to_key_pairs() {
    use std::os::unix::fs::PermissionsExt;
    let d = dir("old-key");
    let old = d.join("link.key");
    std::fs::write(&old, [0x5a; 32]).unwrap();
    std::fs::set_permissions(&old, std::fs::Permissions::from_mode(0o600)).unwrap();
    let out = Command::new(BIN)
        .args([
            "slave-site",
            "--slave",
            "/dev/null",
            "--listen",
            "127.0.0.1:0",
        ])
        .arg("--key")
        .arg(&old)
        .args(["--peer-key", "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA="])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("pre-shared") && err.contains("mmt-host keygen") && err.contains("--peer-key"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
