//! A stranger floods the slave site's socket on 127.0.0.1 while the master
//! site streams at 1 kHz: garbage, a captured handshake replayed, and
//! datagrams with bad tags on the live session's identity. Nothing of it
//! is accepted, the honest stream goes on, and each poll reads a bounded
//! number of datagrams. A flood of `Hello`s from many source addresses
//! gets cookie replies, and the genuine master site still gets its
//! session. The default tests is bounded by a deadline, not
//! timed; the ignored one measures poll time and tick lateness, quiet and
//! flooded, side by side, with the tick under SCHED_FIFO where the process
//! may (as the sites run it) and the flood at normal priority, and prints
//! them.

use host::net::udp::RX_BUDGET;
use host::net::{Config, Endpoint, Role, UdpLink};
use host::pacing::Pacer;
use protocol::datagram::{Direction, Header, Kind, MAX_DATAGRAM};
use protocol::Packet;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

mod simnet;
use simnet::{keys, up, MASTER as M, SLAVE as S};

/// Both sites on loopback with a session, and a genuine `Hello` of the
/// master site's key pair (the slave site accepts it once).
fn established() -> (UdpLink, UdpLink, Vec<u8>) {
    let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let mut s = UdpLink::slave_site(any, keys(S, M), Config::for_role(Role::SlaveSite)).unwrap();
    let to = s.local_addr().unwrap();
    let mut m = UdpLink::master_site(to, keys(M, S), Config::for_role(Role::MasterSite)).unwrap();
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while s.endpoint().session().is_none() || m.endpoint().session() != s.endpoint().session() {
        assert!(Instant::now() < deadline, "no session");
        m.poll(&mut got).unwrap();
        s.poll(&mut got).unwrap();
        std::thread::sleep(Duration::from_micros(200));
    }
    let mut twin = Endpoint::new(
        Role::MasterSite,
        keys(M, S),
        Config::for_role(Role::MasterSite),
    );
    let mut hello = [0u8; MAX_DATAGRAM];
    let n = twin.poll_transmit(0, &mut hello).unwrap();
    (m, s, hello[..n].to_vec())
}

/// Send the three kinds in turn as fast as one socket can until `stop`,
/// at normal priority whatever the tick runs under.
fn flood(
    to: SocketAddr,
    hello: Vec<u8>,
    session: u32,
    stop: Arc<AtomicBool>,
    sent: Arc<AtomicU64>,
) {
    host::pacing::clear_realtime_priority();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut bad = Header {
        kind: Kind::Data,
        direction: Direction::MasterToSlave,
        session,
        counter: 1 << 40,
    }
    .to_bytes()
    .to_vec();
    bad.extend_from_slice(&[0xA5; 20 + 16]);
    let garbage = [0x77u8; 40];
    let mut i = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let d: &[u8] = match i % 3 {
            0 => &garbage,
            1 => &hello,
            _ => {
                bad[6..14].copy_from_slice(&((1u64 << 40) + i).to_le_bytes());
                &bad
            }
        };
        if sock.send_to(d, to).is_ok() {
            i += 1;
        }
    }
    sent.store(i, Ordering::SeqCst);
}

/// What a stretch of the 1 kHz stream saw.
struct Stream {
    /// Packets delivered at the slave site.
    got: Vec<Packet>,
    /// Each slave site poll's duration, us.
    poll_us: Vec<u64>,
    /// The ticks' pacing: lateness, late and missed ticks.
    pacer: Pacer,
}

/// Stream at 1 kHz for `ms` ticks, paced as the sites pace their loop.
fn stream(m: &mut UdpLink, s: &mut UdpLink, seq0: u16, ms: u16) -> Stream {
    let (mut got, mut ignored) = (Vec::new(), Vec::new());
    let mut poll_us = Vec::new();
    let mut pacer = Pacer::new(Duration::from_millis(1), Instant::now());
    for k in 0..ms {
        pacer.wait();
        m.send(&up(seq0.wrapping_add(k))).unwrap();
        m.poll(&mut ignored).unwrap();
        let t = Instant::now();
        s.poll(&mut got).unwrap();
        poll_us.push(t.elapsed().as_micros() as u64);
    }
    Stream {
        got,
        poll_us,
        pacer,
    }
}

/// Stream `ms` ticks under a flood; also the datagrams the flood sent and
/// the slave site's link.
fn flooded(m: &mut UdpLink, mut s: UdpLink, hello: Vec<u8>, ms: u16) -> (Stream, u64, UdpLink) {
    let to = s.local_addr().unwrap();
    let session = s.endpoint().session().unwrap();
    let (stop, sent) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicU64::new(0)),
    );
    let (st, se) = (stop.clone(), sent.clone());
    let th = std::thread::spawn(move || flood(to, hello, session, st, se));
    let run = stream(m, &mut s, 0, ms);
    stop.store(true, Ordering::SeqCst);
    th.join().unwrap();
    (run, sent.load(Ordering::SeqCst), s)
}

#[test]
fn a_flood_gets_nothing_accepted_and_the_honest_stream_goes_on() {
    let (mut m, s, hello) = established();
    let (run, sent, s) = flooded(&mut m, s, hello, 500);
    let (got, c) = (run.got, s.counters());
    assert!(sent > 1_000, "the flood sent {sent}");
    assert!(!got.is_empty(), "honest packets arrived during the flood");
    assert!(got.iter().all(|p| matches!(p, Packet::MasterToHost(_))));
    assert!(c.accepted as usize >= got.len());
    assert!(c.malformed > 0 && c.tampered > 0, "{c:?}");
    assert!(c.replayed + c.rate_limited > 0, "{c:?}");
    assert_eq!(c.sessions, 1, "the flood made no session");
    assert_eq!(c.wrong_key, 0, "the replayed hello is ours, only old");
    let read = c.accepted + c.malformed + c.tampered + c.replayed + c.rate_limited;
    assert!(
        read <= 500 * RX_BUDGET as u64 + 2_000,
        "{read} read in 500 polls"
    );
}

/// Source addresses of the spoofed-source flood: each a loopback address
/// of its own, as a sender forging source addresses would use.
const SPOOFED: u8 = 200;

/// The slave site over its handshake budget under a flood of `Hello`s from
/// many addresses (each with a valid `mac1`: the flood knows the slave
/// site's public key) answers them with cookies; the genuine master site
/// takes its cookie, proves its address with `mac2` and gets its session.
#[test]
fn under_a_spoofed_source_handshake_flood_a_genuine_initiator_gets_a_session() {
    let any: SocketAddr = "127.0.0.1:0".parse().unwrap();
    let mut s = UdpLink::slave_site(any, keys(S, M), Config::for_role(Role::SlaveSite)).unwrap();
    let to = s.local_addr().unwrap();
    let mut stranger = Endpoint::new(
        Role::MasterSite,
        keys(0x33, S),
        Config::for_role(Role::MasterSite),
    );
    let mut hello = [0u8; MAX_DATAGRAM];
    let n = stranger.poll_transmit(0, &mut hello).unwrap();
    let hello = hello[..n].to_vec();
    let socks: Vec<UdpSocket> = (0..SPOOFED)
        .map(|i| UdpSocket::bind((std::net::Ipv4Addr::new(127, 0, 1, i + 2), 0)).unwrap())
        .collect();
    let stop = Arc::new(AtomicBool::new(false));
    let st = stop.clone();
    let th = std::thread::spawn(move || {
        while !st.load(Ordering::Relaxed) {
            for sock in &socks {
                let _ = sock.send_to(&hello, to);
            }
        }
    });
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while s.counters().rate_limited < 100 {
        assert!(Instant::now() < deadline, "{}", s.endpoint().status_line());
        s.poll(&mut got).unwrap();
        std::thread::sleep(Duration::from_micros(200));
    }
    let mut m = UdpLink::master_site(to, keys(M, S), Config::for_role(Role::MasterSite)).unwrap();
    while s.endpoint().session().is_none() || m.endpoint().session() != s.endpoint().session() {
        assert!(Instant::now() < deadline, "{}", s.endpoint().status_line());
        m.poll(&mut got).unwrap();
        s.poll(&mut got).unwrap();
        std::thread::sleep(Duration::from_micros(200));
    }
    stop.store(true, Ordering::SeqCst);
    th.join().unwrap();
    let c = s.counters();
    assert_eq!(c.sessions, 1, "only the genuine master site's: {c:?}");
    assert!(c.rate_limited >= 100 && c.accepted >= 1, "{c:?}");
}

fn p99(v: &mut [u64]) -> u64 {
    v.sort_unstable();
    v[(v.len() * 99 / 100).min(v.len() - 1)]
}

/// SCHED_FIFO priority of the tick in the timed run (below the kernel's
/// own threads at 50 and up).
const TICK_PRIORITY: u8 = 40;

#[test]
#[ignore = "measures timing; run alone: cargo test --release --test net_flood -- --ignored"]
fn flood_against_quiet_poll_time_and_tick_lateness() {
    let (mut m, s, hello) = established();
    let fifo = host::pacing::set_realtime_priority(TICK_PRIORITY);
    let mut s = s;
    let mut quiet = stream(&mut m, &mut s, 0, 10_000);
    let (mut flood, sent, s) = flooded(&mut m, s, hello, 10_000);
    host::pacing::clear_realtime_priority();
    let late = |p: &Pacer| p.lateness.percentile(0.99).unwrap_or(0);
    let (q99, f99) = (late(&quiet.pacer), late(&flood.pacer));
    match &fifo {
        Ok(()) => println!("tick under SCHED_FIFO {TICK_PRIORITY}"),
        Err(e) => println!("tick at normal priority: {e}"),
    }
    println!(
        "quiet: {} of 10000 delivered, poll p99 {} us, tick lateness p99 {q99} us max {} us, \
         {} late, {} missed",
        quiet.got.len(),
        p99(&mut quiet.poll_us),
        quiet.pacer.lateness.max(),
        quiet.pacer.late,
        quiet.pacer.skipped
    );
    println!(
        "flood: {sent} datagrams in 10 s, {} of 10000 delivered, poll p99 {} us, \
         tick lateness p99 {f99} us max {} us, {} late, {} missed; slave site: {} \
         rate_limited={}",
        flood.got.len(),
        p99(&mut flood.poll_us),
        flood.pacer.lateness.max(),
        flood.pacer.late,
        flood.pacer.skipped,
        s.counters().key_values(),
        s.counters().rate_limited
    );
    println!(
        "tick lateness p99 flood / quiet: {:.2}",
        f99 as f64 / q99.max(1) as f64
    );
    assert_eq!(s.counters().sessions, 1, "the flood made no session");
    if fifo.is_ok() {
        assert_eq!(flood.pacer.skipped, 0, "a tick was missed under the flood");
    }
}
