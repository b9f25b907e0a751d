//! The link on real UDP sockets over 127.0.0.1: handshake, packets both
//! ways, the slave site following the master site's address, the clock
//! probes, a stranger's datagrams refused, and re-keying with the
//! handshakes on their worker thread. Bounded by a deadline, not timed.

use host::net::key::site_pair;
use host::net::{Config, PrivateKey, Role, SiteKeys, UdpLink};
use protocol::Packet;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};
mod simnet;
use simnet::up;

fn loopback() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

/// Poll both links until `done` or the deadline; false on the deadline.
fn pump(
    m: &mut UdpLink,
    s: &mut UdpLink,
    got_m: &mut Vec<Packet>,
    got_s: &mut Vec<Packet>,
    mut done: impl FnMut(&UdpLink, &UdpLink, &[Packet], &[Packet]) -> bool,
) -> bool {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        m.poll(got_m).unwrap();
        s.poll(got_s).unwrap();
        if done(m, s, got_m, got_s) {
            return true;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    false
}

#[test]
fn loopback_link_carries_packets_both_ways_and_refuses_a_stranger() {
    let (mk, sk) = site_pair().unwrap();
    let slave_public = sk.local_public;
    let mut s = UdpLink::slave_site(loopback(), sk, Config::for_role(Role::SlaveSite)).unwrap();
    let server = s.local_addr().unwrap();
    let mut m = UdpLink::master_site(server, mk, Config::for_role(Role::MasterSite)).unwrap();
    let (mut got_m, mut got_s) = (Vec::new(), Vec::new());
    let up_ok = pump(&mut m, &mut s, &mut got_m, &mut got_s, |m, s, _, _| {
        m.endpoint().session().is_some() && s.endpoint().session().is_some()
    });
    assert!(
        up_ok,
        "no session within 10 s: {}",
        m.endpoint().status_line()
    );

    for i in 0..200u16 {
        m.send(&up(i)).unwrap();
        s.send(&up(1000 + i)).unwrap();
    }
    let all = pump(&mut m, &mut s, &mut got_m, &mut got_s, |_, s, gm, gs| {
        gm.len() == 200 && gs.len() == 200 && s.endpoint().clock().is_some()
    });
    assert!(all, "got {} and {}", got_m.len(), got_s.len());
    assert_eq!(
        got_s,
        (0..200).map(up).collect::<Vec<_>>(),
        "loopback keeps order"
    );
    assert_eq!(got_m, (1000..1200).map(up).collect::<Vec<_>>());
    let e = s.endpoint().clock().unwrap();
    // Its size depends on the machine's load; that it is a time is the claim.
    assert!(
        e.round_trip_us.is_finite() && e.round_trip_us >= 0.0,
        "{e:?}"
    );

    // A stranger with a static key of its own, knowing the slave site's
    // public key: its hello and garbage are counted, not used.
    let stranger_keys = SiteKeys::new(PrivateKey::generate().unwrap(), slave_public).unwrap();
    let mut stranger =
        UdpLink::master_site(server, stranger_keys, Config::for_role(Role::MasterSite)).unwrap();
    let raw = UdpSocket::bind(loopback()).unwrap();
    raw.send_to(&[3u8; 40], server).unwrap();
    let mut none = Vec::new();
    let counted = pump(
        &mut stranger,
        &mut s,
        &mut none,
        &mut got_s,
        |_, s, _, _| {
            let c = s.counters();
            c.wrong_key >= 1 && c.malformed + c.unauthenticated >= 1
        },
    );
    assert!(counted, "{}", s.endpoint().status_line());
    assert_eq!(got_s.len(), 200, "nothing from the stranger was delivered");
    assert_eq!(s.take_notices().len(), 1, "the wrong key is said once");
    assert!(stranger.endpoint().session().is_none());
    m.send(&up(7)).unwrap();
    assert!(pump(
        &mut m,
        &mut s,
        &mut got_m,
        &mut got_s,
        |_, _, _, gs| gs.len() == 201
    ));
}

/// With the handshakes on the worker thread, re-keying every 200 ms keeps
/// the stream whole: each packet arrives once, in order, across re-keys.
#[test]
fn re_keying_on_the_handshake_thread_leaves_no_gap() {
    let (mk, sk) = site_pair().unwrap();
    let mut s = UdpLink::slave_site(loopback(), sk, Config::for_role(Role::SlaveSite)).unwrap();
    let mut cfg = Config::for_role(Role::MasterSite);
    cfg.rekey_us = 200_000;
    let mut m = UdpLink::master_site(s.local_addr().unwrap(), mk, cfg).unwrap();
    let (mut got_m, mut got_s) = (Vec::new(), Vec::new());
    assert!(pump(
        &mut m,
        &mut s,
        &mut got_m,
        &mut got_s,
        |m, s, _, _| {
            m.endpoint().session().is_some() && m.endpoint().session() == s.endpoint().session()
        }
    ));
    let start = Instant::now();
    let mut seq = 0u16;
    while s.counters().sessions < 4 {
        assert!(start.elapsed() < Duration::from_secs(20), "no re-keys");
        m.send(&up(seq)).unwrap();
        seq += 1;
        m.poll(&mut got_m).unwrap();
        s.poll(&mut got_s).unwrap();
        std::thread::sleep(Duration::from_micros(500));
    }
    assert!(pump(
        &mut m,
        &mut s,
        &mut got_m,
        &mut got_s,
        |_, _, _, gs| { gs.len() >= seq as usize }
    ));
    assert_eq!(got_s, (0..seq).map(up).collect::<Vec<_>>());
    assert_eq!(s.counters().tampered + s.counters().stale, 0);
}
