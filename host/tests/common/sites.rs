//! Both two-site roles of the real `mmt-host` over 127.0.0.1, each with a
//! scripted board on a pseudo-terminal, optionally with an in-process UDP
//! relay between them that captures the master site's handshakes and can
//! drop datagrams. Each run lasts until what its test claims has arrived
//! (bounded by a generous deadline), never a fixed time, so the claims
//! hold on a loaded machine.
//!
//! A module of the test binaries that run both roles (`#[path]`), beside
//! `common`.

use std::collections::HashMap;
use std::io::{Read, Write};
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::{AsRawFd, FromRawFd, IntoRawFd, OwnedFd};
use std::path::PathBuf;
use std::process::{Child, Command, Output};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use protocol::datagram::Kind;
use protocol::frame::{Decoder, Frame};
use protocol::{DeviceKind, HelloAck, Packet, PROTOCOL_VERSION};
use serialport::{SerialPort, TTYPort};

use crate::common::{periodic_packet, start_host, summary_line, wait_host, BIN};

/// Pty pair creation is not thread-safe: one run at a time.
static PTY: Mutex<()> = Mutex::new(());

pub struct Board {
    stop: Arc<AtomicBool>,
    /// The host's periodic packets received so far (models or commands).
    pub periodic: Arc<AtomicUsize>,
    handle: JoinHandle<Vec<Packet>>,
    _keep: OwnedFd,
    path: String,
}

/// A pty pair: our end as a port, the far end's path and descriptor.
fn pty() -> (TTYPort, String, OwnedFd) {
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
    (port, path, theirs)
}

/// A board on a pty that answers every Hello and then sends its periodic
/// packet each millisecond; returns every packet it received.
pub fn spawn_board(kind: DeviceKind) -> Board {
    let (mut port, path, theirs) = pty();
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
            let new = &got[seen..];
            let hellos = new.iter().filter(|p| matches!(p, Packet::Hello(_))).count();
            let host_periodic = new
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
            if session {
                seq = seq.wrapping_add(1);
                let p = periodic_packet(kind, seq, seq as u32 * 1000);
                let _ = port.write_all(Frame::encode(&p).as_bytes());
            }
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
    pub fn finish(self) -> Vec<Packet> {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.join().expect("board thread")
    }

    pub fn count(&self) -> usize {
        self.periodic.load(Ordering::SeqCst)
    }
}

/// The `key=value` summary line of `role` (`slave-site`, `master-site`).
pub fn summary(stderr: &str, role: &str) -> HashMap<String, String> {
    summary_line(stderr, &format!("mmt-host {role}: summary "))
}

/// A fresh work directory named after the test.
pub fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("mmt-net-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn keygen(path: &std::path::Path) -> Output {
    Command::new(BIN).arg("keygen").arg(path).output().unwrap()
}

pub fn free_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Wait until `done` (or fail after a minute, naming `what`).
pub fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !done() {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "no {what} within 60 s"
        );
        thread::sleep(Duration::from_millis(20));
    }
}

/// The rows of the slave site's `--link-log` (written and flushed once a
/// second), each column by name; empty before the first row.
pub fn link_log_rows(path: &str) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return Vec::new();
    };
    let names: Vec<&str> = header.split(',').collect();
    lines
        .filter(|l| l.split(',').count() == names.len())
        .map(|l| {
            names
                .iter()
                .zip(l.split(','))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

/// A counter of the newest row of the slave site's `--link-log`; 0 before
/// the first row.
pub fn link_log_count(path: &str, column: &str) -> u64 {
    link_log_rows(path)
        .last()
        .and_then(|r| r.get(column)?.parse().ok())
        .unwrap_or(0)
}

/// Stop a role with Ctrl-C, as an operator would.
fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
}

/// What a two-site run gives its test.
pub struct Finished {
    pub slave_stderr: String,
    pub master_stderr: String,
    pub master_rx: Vec<Packet>,
    pub slave_rx: Vec<Packet>,
}

/// Both roles running, each on its board.
pub struct Sites {
    pub master_board: Board,
    pub slave_board: Board,
    /// The slave site's `--listen` address.
    pub listen: SocketAddr,
    slave: Child,
    slave_args: Vec<String>,
    master: Child,
    _pty: MutexGuard<'static, ()>,
}

/// How a run is set up: each role's `--key` and `--peer-key`, the slave
/// site's `--link-log`, and flags both roles get.
pub struct Setup<'a> {
    pub slave_keys: [&'a str; 2],
    pub master_keys: [&'a str; 2],
    pub link_log: &'a str,
    pub both: &'a [&'a str],
}

impl Sites {
    /// Start both roles; `peer` maps the slave site's `--listen` address to
    /// the master site's `--peer` (a relay's address, or itself).
    pub fn start(s: &Setup<'_>, peer: impl FnOnce(SocketAddr) -> SocketAddr) -> Sites {
        let guard = PTY.lock().unwrap_or_else(|e| e.into_inner());
        let (mb, sb) = (
            spawn_board(DeviceKind::Master),
            spawn_board(DeviceKind::Slave),
        );
        let listen: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
        let (l, p) = (listen.to_string(), peer(listen).to_string());
        let [sk, sp] = s.slave_keys;
        let [mk, mp] = s.master_keys;
        let mut a = vec!["slave-site", "--slave", &sb.path, "--listen", &l];
        a.extend(["--key", sk, "--peer-key", sp, "--link-log", s.link_log]);
        let slave_args: Vec<String> = [&a[..], s.both]
            .concat()
            .iter()
            .map(|a| a.to_string())
            .collect();
        let slave = start_host(&[&a[..], s.both].concat());
        let mut a = vec!["master-site", "--master", &mb.path, "--peer", &p];
        a.extend(["--key", mk, "--peer-key", mp]);
        let master = start_host(&[&a[..], s.both].concat());
        Sites {
            master_board: mb,
            slave_board: sb,
            listen,
            slave,
            slave_args,
            master,
            _pty: guard,
        }
    }

    /// Stop the slave site with Ctrl-C and start it again with the same
    /// flags (a fresh process: nothing of the old one's state); returns the
    /// old one's output.
    pub fn restart_slave(&mut self) -> Output {
        interrupt(&self.slave);
        let args: Vec<&str> = self.slave_args.iter().map(String::as_str).collect();
        // The old one first lets go of the port and the board's line.
        let t0 = Instant::now();
        while self.slave.try_wait().expect("wait").is_none() {
            assert!(
                t0.elapsed() < Duration::from_secs(30),
                "slave site did not stop"
            );
            thread::sleep(Duration::from_millis(10));
        }
        let old = std::mem::replace(&mut self.slave, start_host(&args));
        wait_host(old, Duration::from_secs(30))
    }

    /// Ctrl-C both roles; both must exit cleanly.
    pub fn finish(self) -> Finished {
        interrupt(&self.master);
        interrupt(&self.slave);
        let (mo, so) = (
            wait_host(self.master, Duration::from_secs(30)),
            wait_host(self.slave, Duration::from_secs(30)),
        );
        let (master_rx, slave_rx) = (self.master_board.finish(), self.slave_board.finish());
        let text = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(
            so.status.success() && mo.status.success(),
            "{}\n{}",
            text(&so),
            text(&mo)
        );
        Finished {
            slave_stderr: text(&so),
            master_stderr: text(&mo),
            master_rx,
            slave_rx,
        }
    }
}

/// Run both roles until `done(master board, slave board)`.
pub fn two_sites(s: &Setup<'_>, mut done: impl FnMut(&Board, &Board) -> bool) -> Finished {
    let sites = Sites::start(s, |l| l);
    wait_until("end of the run", || {
        done(&sites.master_board, &sites.slave_board)
    });
    sites.finish()
}

/// A UDP relay on 127.0.0.1 between the two roles: it keeps the master
/// site's `Hello`s as sent (genuine handshakes to replay) and drops each
/// datagram with probability `loss`, each direction.
pub struct Relay {
    /// The master site's `--peer`.
    pub addr: SocketAddr,
    /// The master site's handshake first messages, in order.
    pub hellos: Arc<Mutex<Vec<Vec<u8>>>>,
    /// While set, every datagram is dropped (a cut between the sites).
    pub cut: Arc<AtomicBool>,
    /// Data datagrams passed on toward the slave site.
    pub data_up: Arc<AtomicUsize>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl Relay {
    pub fn start(slave: SocketAddr, loss: f64, seed: u64) -> Relay {
        let facing = UdpSocket::bind("127.0.0.1:0").unwrap();
        let toward = UdpSocket::bind("127.0.0.1:0").unwrap();
        for s in [&facing, &toward] {
            s.set_nonblocking(true).unwrap();
        }
        let addr = facing.local_addr().unwrap();
        let hellos = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let cut = Arc::new(AtomicBool::new(false));
        let data_up = Arc::new(AtomicUsize::new(0));
        let (h, s, c, up) = (hellos.clone(), stop.clone(), cut.clone(), data_up.clone());
        let handle = thread::spawn(move || {
            let (mut buf, mut master, mut rng) = ([0u8; 2048], None, seed | 1);
            // xorshift64: a fixed, seeded loss pattern.
            let mut lost = move || {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                c.load(Ordering::SeqCst) || (rng >> 11) as f64 / (1u64 << 53) as f64 <= loss
            };
            while !s.load(Ordering::SeqCst) {
                while let Ok((n, from)) = facing.recv_from(&mut buf) {
                    master = Some(from);
                    if buf[0] == Kind::Hello as u8 {
                        h.lock().unwrap().push(buf[..n].to_vec());
                    }
                    if !lost() {
                        if buf[0] == Kind::Data as u8 {
                            up.fetch_add(1, Ordering::SeqCst);
                        }
                        let _ = toward.send_to(&buf[..n], slave);
                    }
                }
                while let Ok((n, _)) = toward.recv_from(&mut buf) {
                    if let (Some(m), false) = (master, lost()) {
                        let _ = facing.send_to(&buf[..n], m);
                    }
                }
                thread::sleep(Duration::from_micros(100));
            }
        });
        Relay {
            addr,
            hellos,
            cut,
            data_up,
            stop,
            handle: Some(handle),
        }
    }

    /// The first `Hello` the master site sent, once it has.
    pub fn first_hello(&self) -> Option<Vec<u8>> {
        self.hellos.lock().unwrap().first().cloned()
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
