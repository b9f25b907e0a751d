//! A stranger floods the slave site's socket on 127.0.0.1 while the master
//! site streams at 1 kHz: garbage, a captured handshake replayed, and
//! datagrams with bad tags on the live session's identity. Nothing of it
//! is accepted, the honest stream goes on, and each poll reads a bounded
//! number of datagrams. The default test is bounded by a deadline, not
//! timed; the ignored one measures poll time and tick lateness, quiet and
//! flooded, side by side, and prints them.

use host::net::udp::RX_BUDGET;
use host::net::{Config, Endpoint, Role, UdpLink};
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

/// Send the three kinds in turn as fast as one socket can until `stop`.
fn flood(
    to: SocketAddr,
    hello: Vec<u8>,
    session: u32,
    stop: Arc<AtomicBool>,
    sent: Arc<AtomicU64>,
) {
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

/// Stream at 1 kHz for `ms` ticks; returns (packets at the slave site,
/// each poll's duration in us, each tick's lateness in us).
fn stream(
    m: &mut UdpLink,
    s: &mut UdpLink,
    seq0: u16,
    ms: u16,
) -> (Vec<Packet>, Vec<u64>, Vec<u64>) {
    let (mut got, mut ignored) = (Vec::new(), Vec::new());
    let (mut poll_us, mut late_us) = (Vec::new(), Vec::new());
    let t0 = Instant::now();
    for k in 0..ms {
        let due = t0 + Duration::from_millis(k as u64);
        while Instant::now() < due {
            std::hint::spin_loop();
        }
        late_us.push(due.elapsed().as_micros() as u64);
        m.send(&up(seq0.wrapping_add(k))).unwrap();
        m.poll(&mut ignored).unwrap();
        let t = Instant::now();
        s.poll(&mut got).unwrap();
        poll_us.push(t.elapsed().as_micros() as u64);
    }
    (got, poll_us, late_us)
}

fn flooded(ms: u16) -> (Vec<Packet>, Vec<u64>, Vec<u64>, u64, UdpLink) {
    let (mut m, mut s, hello) = established();
    let to = s.local_addr().unwrap();
    let session = s.endpoint().session().unwrap();
    let (stop, sent) = (
        Arc::new(AtomicBool::new(false)),
        Arc::new(AtomicU64::new(0)),
    );
    let (st, se) = (stop.clone(), sent.clone());
    let th = std::thread::spawn(move || flood(to, hello, session, st, se));
    let (got, poll_us, late_us) = stream(&mut m, &mut s, 0, ms);
    stop.store(true, Ordering::SeqCst);
    th.join().unwrap();
    (got, poll_us, late_us, sent.load(Ordering::SeqCst), s)
}

#[test]
fn a_flood_gets_nothing_accepted_and_the_honest_stream_goes_on() {
    let (got, _, _, sent, s) = flooded(500);
    let c = s.counters();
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
        read <= 1_000 * RX_BUDGET as u64 + 2_000,
        "{read} read in 1000 polls"
    );
}

fn p99(v: &mut [u64]) -> u64 {
    v.sort_unstable();
    v[(v.len() * 99 / 100).min(v.len() - 1)]
}

#[test]
#[ignore = "measures timing; run alone: cargo test --release --test net_flood -- --ignored"]
fn flood_against_quiet_poll_time_and_tick_lateness() {
    let (mut m, mut s, _) = established();
    let (quiet_got, mut q_poll, mut q_late) = stream(&mut m, &mut s, 0, 10_000);
    let (flood_got, mut f_poll, mut f_late, sent, s) = flooded(10_000);
    println!(
        "quiet: {} of 10000 delivered, poll p99 {} us max {} us, tick lateness p99 {} us",
        quiet_got.len(),
        p99(&mut q_poll),
        q_poll.last().unwrap(),
        p99(&mut q_late)
    );
    println!(
        "flood: {sent} datagrams in 10 s, {} of 10000 delivered, poll p99 {} us max {} us, \
         tick lateness p99 {} us max {} us; slave site: {}",
        flood_got.len(),
        p99(&mut f_poll),
        f_poll.last().unwrap(),
        p99(&mut f_late),
        f_late.last().unwrap(),
        s.counters().key_values()
    );
}
