//! The two-site link without sockets: key file rules, the handshake, the
//! replay window, nonce uniqueness across the end of the counter range,
//! restarts, wrong keys, strangers, tampering, reordering and the clock
//! estimate, on a simulated network with its own true time.

use host::net::clock::{ClockFilter, Sample};
use host::net::replay::{Refused, ReplayWindow, WIDTH};
use host::net::seal;
use host::net::{keygen, load, Config, Endpoint, Entropy, KeyError, Psk, Role, Rx, SendError};
use protocol::datagram::{self, Kind, MAX_DATAGRAM};
use protocol::{Architecture, Force, HostToMaster, MasterToHost, Model, Packet, Pos, Vel};
use std::collections::HashSet;

/// Deterministic randoms (splitmix64), distinct per seed.
struct TestEntropy(u64);

impl Entropy for TestEntropy {
    fn fill(&mut self, buf: &mut [u8]) -> Result<(), String> {
        for b in buf.iter_mut() {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            *b = (z ^ (z >> 31)) as u8;
        }
        Ok(())
    }
}

fn psk(b: u8) -> Psk {
    Psk([b; 32])
}

fn endpoint(role: Role, key: Psk, seed: u64, cfg: Config) -> Endpoint {
    Endpoint::new(role, key, cfg, Box::new(TestEntropy(seed)))
}

fn up(seq: u16) -> Packet {
    Packet::MasterToHost(MasterToHost {
        seq,
        t_master_us: 1_000 * seq as u32,
        x_task: Pos::from_si(0.0123),
        f_task: Force::from_si(1.5),
        x_m: Pos::from_si(0.0124),
        v_m: Vel::from_si(-0.02),
        architecture: Architecture::ModelMediated,
    })
}

fn down(seq: u16) -> Packet {
    Packet::HostToMaster(HostToMaster {
        seq,
        t_echo_us: 1_000 * seq as u32,
        model: Model::Wall {
            x_obj: Pos::from_si(0.05),
        },
        jump_epoch: 3,
        x_s: Pos::from_si(0.012),
        v_s: Vel::from_si(-0.019),
        f_e: Force::from_si(2.25),
    })
}

/// Two endpoints on a simulated network: a datagram sent at true time t
/// arrives at t + the delay of its direction. The master site's clock reads
/// true time + `master_offset_us`; the slave site's reads true time.
struct Net {
    t_us: u64,
    m: Endpoint,
    s: Endpoint,
    master_offset_us: u64,
    delay_to_slave_us: u64,
    delay_to_master_us: u64,
    /// (arrival true time, to the slave site?, bytes)
    in_flight: Vec<(u64, bool, Vec<u8>)>,
    /// Every datagram sent: (to the slave site?, bytes).
    tap: Vec<(bool, Vec<u8>)>,
    at_master: Vec<Packet>,
    at_slave: Vec<Packet>,
    seq: u16,
    /// Drop everything sent while set (a cut link).
    cut: bool,
    /// Per-datagram impairment: (loss, duplication) probabilities and the
    /// largest extra delay, us, drawn per datagram (reordering).
    impair: Option<(f64, f64, u64)>,
    rng: TestEntropy,
}

impl Net {
    fn new(m: Endpoint, s: Endpoint) -> Self {
        Net {
            t_us: 1_000_000,
            m,
            s,
            master_offset_us: 0,
            delay_to_slave_us: 0,
            delay_to_master_us: 0,
            in_flight: Vec::new(),
            tap: Vec::new(),
            at_master: Vec::new(),
            at_slave: Vec::new(),
            seq: 0,
            cut: false,
            impair: None,
            rng: TestEntropy(99),
        }
    }

    fn pair() -> Self {
        Net::new(
            endpoint(
                Role::MasterSite,
                psk(7),
                1,
                Config::for_role(Role::MasterSite),
            ),
            endpoint(
                Role::SlaveSite,
                psk(7),
                2,
                Config::for_role(Role::SlaveSite),
            ),
        )
    }

    fn clock(&self, slave: bool) -> u64 {
        if slave {
            self.t_us
        } else {
            self.t_us + self.master_offset_us
        }
    }

    fn send(&mut self, to_slave: bool, bytes: Vec<u8>) {
        let d = if to_slave {
            self.delay_to_slave_us
        } else {
            self.delay_to_master_us
        };
        self.tap.push((to_slave, bytes.clone()));
        if self.cut {
            return;
        }
        let mut copies = 1;
        let mut extra = [0u64; 2];
        if let Some((loss, dup, spread_us)) = self.impair {
            if self.uniform() < loss {
                return;
            }
            if self.uniform() < dup {
                copies = 2;
            }
            for e in &mut extra {
                *e = (self.uniform() * spread_us as f64) as u64;
            }
        }
        for e in &extra[..copies] {
            self.in_flight
                .push((self.t_us + d + e, to_slave, bytes.clone()));
        }
    }

    fn uniform(&mut self) -> f64 {
        let mut b = [0u8; 8];
        self.rng.fill(&mut b).unwrap();
        (u64::from_le_bytes(b) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Hand `bytes` to one side now; returns what it made of them.
    fn deliver(&mut self, to_slave: bool, bytes: &[u8]) -> Rx {
        let now = self.clock(to_slave);
        let mut reply = [0u8; MAX_DATAGRAM];
        let ep = if to_slave { &mut self.s } else { &mut self.m };
        let rx = ep.receive(now, bytes, &mut reply);
        match rx {
            Rx::Packet(p) if to_slave => self.at_slave.push(p),
            Rx::Packet(p) => self.at_master.push(p),
            Rx::Reply(n) => self.send(!to_slave, reply[..n].to_vec()),
            _ => {}
        }
        rx
    }

    /// One millisecond: deliver what is due, control datagrams, and (if
    /// `data`) one data packet each way.
    fn step(&mut self, data: bool) {
        self.t_us += 1_000;
        let t = self.t_us;
        let (due, later): (Vec<_>, Vec<_>) = self.in_flight.drain(..).partition(|d| d.0 <= t);
        self.in_flight = later;
        for (_, to_slave, bytes) in due {
            self.deliver(to_slave, &bytes);
        }
        if data {
            self.seq = self.seq.wrapping_add(1);
        }
        for to_slave in [true, false] {
            let now = self.clock(!to_slave);
            let mut out = [0u8; MAX_DATAGRAM];
            loop {
                let ep = if to_slave { &mut self.m } else { &mut self.s };
                let Some(n) = ep.poll_transmit(now, &mut out) else {
                    break;
                };
                self.send(to_slave, out[..n].to_vec());
            }
            if data {
                let (ep, p) = if to_slave {
                    (&mut self.m, up(self.seq))
                } else {
                    (&mut self.s, down(self.seq))
                };
                if let Ok(n) = ep.seal_packet(now, &p, &mut out) {
                    self.send(to_slave, out[..n].to_vec());
                }
            }
        }
    }

    fn run(&mut self, ms: u64, data: bool) {
        for _ in 0..ms {
            self.step(data);
        }
    }

    /// Seal one packet from a side now (not sent).
    fn seal_from(&mut self, master: bool, p: &Packet) -> Vec<u8> {
        let now = self.clock(!master);
        let ep = if master { &mut self.m } else { &mut self.s };
        let mut out = [0u8; MAX_DATAGRAM];
        let n = ep.seal_packet(now, p, &mut out).expect("session up");
        out[..n].to_vec()
    }
}

fn key_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mmt-net-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn keygen_writes_32_private_bytes_and_load_refuses_shared_or_short_files() {
    use std::os::unix::fs::PermissionsExt;
    let dir = key_dir("keys");
    let path = dir.join("link.key");
    let made = keygen(&path).unwrap();
    let meta = std::fs::metadata(&path).unwrap();
    assert_eq!(meta.len(), 32);
    assert_eq!(meta.permissions().mode() & 0o777, 0o600);
    assert_eq!(load(&path).unwrap(), made);
    let other = keygen(&dir.join("other.key")).unwrap();
    assert_ne!(other, made, "two keys from the OS source differ");

    assert!(matches!(keygen(&path), Err(KeyError::Exists(_))));
    assert_eq!(
        load(&path).unwrap(),
        made,
        "a refused keygen left the key alone"
    );

    for mode in [0o640, 0o604, 0o620, 0o644] {
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).unwrap();
        let err = load(&path).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, KeyError::Permissions { .. }), "{msg}");
        assert!(
            msg.contains(&format!("{mode:04o}")) && msg.contains("chmod 600"),
            "{msg}"
        );
    }
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o400)).unwrap();
    assert_eq!(load(&path).unwrap(), made, "owner-only read is fine");

    let short = dir.join("short.key");
    std::fs::write(&short, [1u8; 31]).unwrap();
    std::fs::set_permissions(&short, std::fs::Permissions::from_mode(0o600)).unwrap();
    let msg = load(&short).unwrap_err().to_string();
    assert!(msg.contains("31 bytes") && msg.contains("32"), "{msg}");
    assert!(matches!(
        load(&dir.join("none.key")),
        Err(KeyError::Io { .. })
    ));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn handshake_then_packets_flow_both_ways_and_nothing_is_refused() {
    let mut net = Net::pair();
    net.run(50, true);
    let id = net.m.session().expect("master site has a session");
    assert_eq!(net.s.session(), Some(id), "both ends agree on the session");
    assert!(net.at_slave.len() >= 45 && net.at_master.len() >= 45);
    // Zero delay: a datagram arrives at the next millisecond step.
    assert_eq!(net.at_slave.last(), Some(&up(49)));
    for ep in [&net.m, &net.s] {
        let c = ep.counters();
        assert_eq!(
            c.tampered + c.replayed + c.stale + c.unauthenticated + c.malformed + c.wrong_key,
            0,
            "{}",
            ep.status_line()
        );
        assert_eq!(c.sessions, 1);
    }
}

#[test]
fn datagram_size_is_header_payload_and_tag() {
    let mut net = Net::pair();
    net.run(5, false);
    for (master, p) in [(true, up(500)), (false, down(500))] {
        let d = net.seal_from(master, &p);
        let mut buf = [0u8; 64];
        let plain = postcard::to_slice(&p, &mut buf).unwrap().to_vec();
        let payload = plain.len();
        assert_eq!(
            d.len(),
            datagram::HEADER_LEN + payload + datagram::TAG_LEN,
            "{p:?}"
        );
        assert!(d.len() <= MAX_DATAGRAM);
        assert!(
            !d.windows(plain.len()).any(|w| w == plain.as_slice()),
            "the packet is not in the clear"
        );
    }
}

#[test]
fn replay_window_edges_follow_rfc_4303() {
    let mut w = ReplayWindow::new();
    assert_eq!(w.check(0), Err(Refused::TooOld), "0 is never sealed");
    w.mark(5000);
    assert_eq!(w.check(5000), Err(Refused::Duplicate));
    assert_eq!(w.check(5001), Ok(()));
    assert_eq!(
        w.check(5000 - WIDTH + 1),
        Ok(()),
        "oldest slot inside the window"
    );
    assert_eq!(w.check(5000 - WIDTH), Err(Refused::TooOld), "first outside");
    w.mark(5000 - WIDTH + 1);
    assert_eq!(w.check(5000 - WIDTH + 1), Err(Refused::Duplicate));
    // Reordering inside the window: every counter once, in any order.
    for c in (4001..5000).rev() {
        assert_eq!(w.check(c), Ok(()), "{c}");
        w.mark(c);
        assert_eq!(w.check(c), Err(Refused::Duplicate));
    }
    // A step of exactly WIDTH leaves only the new top marked.
    w.mark(5000 + WIDTH);
    assert_eq!(w.top(), 5000 + WIDTH);
    assert_eq!(w.check(5000), Err(Refused::TooOld));
    for c in 5001..5000 + WIDTH {
        assert_eq!(w.check(c), Ok(()), "{c} was never marked");
    }
    // One more step: the old top is still inside, 5001 just fell out.
    w.mark(5000 + WIDTH + 1);
    assert_eq!(w.check(5000 + WIDTH), Err(Refused::Duplicate));
    assert_eq!(w.check(5002), Ok(()));
    assert_eq!(w.check(5001), Err(Refused::TooOld));
    // A huge jump clears everything; the top is still a duplicate.
    w.mark(u64::MAX);
    assert_eq!(w.check(u64::MAX), Err(Refused::Duplicate));
    assert_eq!(w.check(u64::MAX - 1), Ok(()));
}

#[test]
fn duplicates_are_counted_replayed_and_never_delivered() {
    let mut net = Net::pair();
    net.run(5, false);
    let d = net.seal_from(true, &up(9));
    assert_eq!(net.deliver(true, &d), Rx::Packet(up(9)));
    for _ in 0..10 {
        assert_eq!(net.deliver(true, &d), Rx::Refused);
    }
    assert_eq!(net.s.counters().replayed, 10);
    // Our own datagram reflected back at us is a replay, not a packet.
    let back = net.seal_from(false, &down(1));
    assert_eq!(net.deliver(false, &back), Rx::Packet(down(1)));
    assert_eq!(net.deliver(true, &back), Rx::Refused);
    assert_eq!(net.s.counters().replayed, 11);
}

#[test]
fn reordering_within_the_window_is_accepted_and_older_is_stale() {
    let mut net = Net::pair();
    net.run(5, false);
    let held = net.seal_from(true, &up(0));
    let batch: Vec<Vec<u8>> = (1..=200).map(|i| net.seal_from(true, &up(i))).collect();
    for (i, d) in batch.iter().enumerate().rev() {
        assert_eq!(net.deliver(true, d), Rx::Packet(up(i as u16 + 1)));
    }
    assert_eq!(net.deliver(true, &held), Rx::Packet(up(0)), "201 back");
    let late = net.seal_from(true, &up(1));
    for i in 0..WIDTH as u16 {
        let d = net.seal_from(true, &up(i));
        net.deliver(true, &d);
    }
    assert_eq!(net.deliver(true, &late), Rx::Refused, "{} back", WIDTH);
    let c = net.s.counters();
    assert_eq!((c.stale, c.replayed, c.tampered), (1, 0, 0));
}

#[test]
fn every_altered_byte_is_refused_and_counted() {
    let mut net = Net::pair();
    net.run(5, false);
    let good = net.seal_from(true, &up(3));
    let before = net.s.counters();
    for i in 0..good.len() {
        for bit in [0x01u8, 0x80] {
            let mut bad = good.clone();
            bad[i] ^= bit;
            assert_eq!(
                net.deliver(true, &bad),
                Rx::Refused,
                "byte {i} bit {bit:#x}"
            );
        }
    }
    let c = net.s.counters();
    let n = 2 * good.len() as u64;
    let refused = (c.tampered - before.tampered)
        + (c.malformed - before.malformed)
        + (c.unauthenticated - before.unauthenticated)
        + (c.replayed - before.replayed);
    assert_eq!(refused, n);
    // Counter, body and tag bytes (all but kind, direction, session) fail the tag.
    assert!(
        c.tampered - before.tampered >= n - 2 * 6,
        "{}",
        net.s.status_line()
    );
    assert_eq!(c.accepted, before.accepted, "nothing altered was accepted");
    assert_eq!(
        net.deliver(true, &good),
        Rx::Packet(up(3)),
        "the original still opens"
    );
    for cut in [0, 1, 13, 14, 29, good.len() - 1] {
        assert_eq!(net.deliver(true, &good[..cut]), Rx::Refused);
    }
}

#[test]
fn a_wrong_key_is_reported_once_and_never_gets_a_session() {
    let mut net = Net::new(
        endpoint(
            Role::MasterSite,
            psk(8),
            1,
            Config::for_role(Role::MasterSite),
        ),
        endpoint(
            Role::SlaveSite,
            psk(7),
            2,
            Config::for_role(Role::SlaveSite),
        ),
    );
    net.run(3_000, true);
    assert_eq!(net.s.session(), None);
    assert_eq!(net.m.session(), None);
    let c = net.s.counters();
    assert!(c.wrong_key >= 10, "{}", net.s.status_line());
    assert_eq!(c.accepted, 0);
    let notices = net.s.take_notices();
    assert_eq!(notices.len(), 1, "{notices:?}");
    assert!(notices[0].contains("key file"), "{}", notices[0]);
    net.run(1_000, true);
    assert!(net.s.take_notices().is_empty(), "said once, then counted");
    assert!(net.at_slave.is_empty() && net.at_master.is_empty());
}

#[test]
fn a_stranger_with_another_key_gets_nothing_accepted() {
    let mut net = Net::pair();
    net.run(20, true);
    let mut other = Net::new(
        endpoint(
            Role::MasterSite,
            psk(9),
            3,
            Config::for_role(Role::MasterSite),
        ),
        endpoint(
            Role::SlaveSite,
            psk(9),
            4,
            Config::for_role(Role::SlaveSite),
        ),
    );
    other.run(20, true);
    let id = net.s.session().unwrap();
    let before = net.s.counters();
    let n_before = net.at_slave.len();
    let stranger: Vec<(bool, Vec<u8>)> = other.tap.clone();
    for (to_slave, mut d) in stranger {
        if !to_slave {
            continue;
        }
        assert_eq!(net.deliver(true, &d), Rx::Refused, "as captured");
        if d[0] != Kind::Hello as u8 {
            d[2..6].copy_from_slice(&id.to_le_bytes());
            assert_eq!(net.deliver(true, &d), Rx::Refused, "on our session id");
        }
    }
    let c = net.s.counters();
    assert!(c.wrong_key > before.wrong_key, "its hello: wrong key");
    assert!(
        c.unauthenticated > before.unauthenticated,
        "its session: unknown"
    );
    assert!(c.tampered > before.tampered, "on our id: tag fails");
    assert_eq!(net.at_slave.len(), n_before);
    assert_eq!(net.s.session(), Some(id), "our session untouched");
    net.run(10, true);
    assert_eq!(net.at_slave.last(), Some(&up(net.seq - 1)));
}

#[test]
fn nonces_never_repeat_when_a_session_reaches_the_end_of_its_counter() {
    let mut cfg_m = Config::for_role(Role::MasterSite);
    let mut cfg_s = Config::for_role(Role::SlaveSite);
    cfg_m.first_counter = u64::MAX - 20;
    // A spent slave-site counter shows as silence; keep the test short.
    cfg_m.silence_us = 50_000;
    cfg_s.first_counter = u64::MAX - 20;
    let mut net = Net::new(
        endpoint(Role::MasterSite, psk(7), 1, cfg_m),
        endpoint(Role::SlaveSite, psk(7), 2, cfg_s),
    );
    net.run(3, false);
    let first = net.m.session().unwrap();
    // Spend the master site's counter: it stops at u64::MAX, never wraps.
    let mut sealed = 0;
    let mut out = [0u8; MAX_DATAGRAM];
    loop {
        let now = net.clock(false) + 1;
        match net.m.seal_packet(now, &up(sealed), &mut out) {
            Ok(n) => {
                net.send(true, out[..n].to_vec());
                sealed += 1;
            }
            Err(e) => {
                assert_eq!(e, SendError::Exhausted);
                break;
            }
        }
    }
    assert!(sealed > 0 && sealed <= 21, "{sealed}");
    assert_eq!(net.m.counters().exhausted, 1);
    // The master site re-handshakes on its own; the slave site's counter
    // runs out too (probes, data), and a new session follows each time.
    net.run(600, true);
    let mut sessions = HashSet::new();
    let mut nonces = HashSet::new();
    for (to_slave, d) in &net.tap {
        let p = datagram::parse(d).unwrap();
        if matches!(p.header.kind, Kind::Hello | Kind::HelloReply) {
            continue;
        }
        assert_ne!(p.header.counter, 0, "0 is never sealed");
        let dir = p.header.direction;
        assert_eq!(*to_slave, dir == datagram::Direction::MasterToSlave);
        let n = seal::nonce(dir, p.header.session, p.header.counter);
        assert!(
            nonces.insert((p.header.session, n)),
            "nonce reused: {:?}",
            p.header
        );
        sessions.insert(p.header.session);
    }
    assert!(sessions.len() >= 3, "{} sessions", sessions.len());
    assert!(net.m.session() != Some(first));
    assert_eq!(net.m.session(), net.s.session());
    assert!(net.m.counters().exhausted >= 2 && net.s.counters().exhausted >= 1);
    assert_eq!(net.s.counters().tampered, 0);
}

#[test]
fn a_restarted_slave_site_is_found_again_without_operator_action() {
    let mut net = Net::pair();
    net.run(100, true);
    let old = net.m.session().unwrap();
    net.s = endpoint(
        Role::SlaveSite,
        psk(7),
        22,
        Config::for_role(Role::SlaveSite),
    );
    net.at_master.clear();
    // Default silence 1.5 s before the master site asks again.
    net.run(1_000, true);
    assert_eq!(net.m.session(), Some(old), "not yet silent long enough");
    assert!(
        net.at_master.len() <= 1,
        "only what was in flight at the restart"
    );
    net.run(600, true);
    let new = net.m.session().unwrap();
    assert_ne!(new, old);
    assert_eq!(net.s.session(), Some(new));
    assert!(
        net.s.counters().unauthenticated > 0,
        "the old session's data: unknown"
    );
    let n = net.at_master.len();
    net.run(100, true);
    assert_eq!(
        net.at_master.len(),
        n + 100,
        "one packet a millisecond again"
    );
}

#[test]
fn a_restarted_master_site_is_taken_and_its_old_session_goes_stale() {
    let mut net = Net::pair();
    net.run(100, true);
    let old = net.s.session().unwrap();
    let old_datagram = net.seal_from(true, &up(77));
    net.m = endpoint(
        Role::MasterSite,
        psk(7),
        33,
        Config::for_role(Role::MasterSite),
    );
    net.run(20, true);
    let new = net.s.session().unwrap();
    assert_ne!(new, old);
    assert_eq!(net.m.session(), Some(new));
    assert_eq!(net.deliver(true, &old_datagram), Rx::Refused);
    assert_eq!(net.s.counters().stale, 1);
    let n = net.at_slave.len();
    net.run(50, true);
    assert_eq!(net.at_slave.len(), n + 50);
}

#[test]
fn a_replayed_hello_does_not_cut_the_live_session() {
    let mut net = Net::pair();
    net.run(10, true);
    let hello = net
        .tap
        .iter()
        .find(|(_, d)| d[0] == Kind::Hello as u8)
        .unwrap()
        .1
        .clone();
    let id = net.s.session().unwrap();
    assert_eq!(
        net.deliver(true, &hello),
        Rx::Refused,
        "the live session's hello"
    );
    assert_eq!(net.s.counters().replayed, 1);
    // A hello of an older session (after a master-site restart) is
    // answered, but the live session stays until the other is confirmed.
    net.m = endpoint(
        Role::MasterSite,
        psk(7),
        44,
        Config::for_role(Role::MasterSite),
    );
    net.tap.clear();
    net.run(10, true);
    let old_hello = net
        .tap
        .iter()
        .find(|(_, d)| d[0] == Kind::Hello as u8)
        .unwrap()
        .1
        .clone();
    let live = net.s.session().unwrap();
    assert_ne!(live, id);
    for _ in 0..8 {
        assert!(matches!(
            net.deliver(true, &old_hello),
            Rx::Refused | Rx::Reply(_)
        ));
    }
    let n = net.at_slave.len();
    net.run(20, true);
    assert_eq!(net.s.session(), Some(live));
    assert_eq!(net.at_slave.len(), n + 20);
}

#[test]
fn four_timestamps_give_offset_biased_by_half_the_delay_asymmetry() {
    let offset = 12_345_000u64; // server clock minus client clock, us
    let (d_out, d_back, dwell) = (3_000u64, 1_000u64, 250u64);
    let t1 = 5_000_000u64;
    let t2 = t1 + d_out + offset;
    let t3 = t2 + dwell;
    let t4 = t3 - offset + d_back;
    let s = Sample {
        t1_us: t1,
        t2_us: t2,
        t3_us: t3,
        t4_us: t4,
    };
    assert_eq!(s.round_trip_us(), (d_out + d_back) as i64);
    let bias = (d_out as f64 - d_back as f64) / 2.0;
    assert_eq!(
        s.offset_us(),
        offset as f64 + bias,
        "RFC 5905: half the asymmetry"
    );
    // Negative offset (server behind) through the same wrapping arithmetic.
    let s2 = Sample {
        t1_us: t1,
        t2_us: t1 + d_out - 700,
        t3_us: t1 + d_out - 700 + dwell,
        t4_us: t1 + d_out + dwell + d_back,
    };
    assert_eq!(s2.offset_us(), -700.0 + bias);
    assert_eq!(s2.round_trip_us(), (d_out + d_back) as i64);
}

#[test]
fn the_clock_filter_trusts_the_least_delayed_sample() {
    let offset = 40_000i64;
    let mut f = ClockFilter::new(8);
    // Symmetric base delay 2 ms; every other sample queued 5 ms outbound.
    let mut t = 1_000_000u64;
    for k in 0..16u64 {
        let q = if k % 2 == 1 { 5_000 } else { 0 };
        let t2 = (t as i64 + 2_000 + q + offset) as u64;
        let t3 = t2 + 100;
        let t4 = (t3 as i64 - offset + 2_000) as u64;
        f.push(Sample {
            t1_us: t,
            t2_us: t2,
            t3_us: t3,
            t4_us: t4,
        });
        t += 20_000;
    }
    let e = f.estimate().unwrap();
    assert_eq!(e.samples, 8);
    assert_eq!(
        e.offset_us, offset as f64,
        "the queued samples are not trusted"
    );
    assert_eq!(e.round_trip_us, 4_000.0);
    // Newest sample was queued outbound: the extra 5 ms shows on that side.
    assert_eq!(e.delay_out_us, 7_000.0);
    assert_eq!(e.delay_back_us, 2_000.0);
    assert_eq!(e.last_round_trip_us, 9_000.0);
    // Half the samples 2.5 ms off: jitter sqrt(4 * 2.5^2 / 7) ms.
    let expect = (4.0 * 2_500.0f64.powi(2) / 7.0).sqrt();
    assert!((e.jitter_us - expect).abs() < 1e-9, "{}", e.jitter_us);
    // A clock step between stamps (negative round trip) is dropped.
    f.push(Sample {
        t1_us: t,
        t2_us: t,
        t3_us: t,
        t4_us: t - 1,
    });
    assert_eq!(f.rejected(), 1);
}

#[test]
fn the_slave_site_measures_round_trip_and_offset_over_the_link() {
    let mut net = Net::pair();
    net.master_offset_us = 7_000_000;
    net.delay_to_slave_us = 30_000;
    net.delay_to_master_us = 10_000;
    net.run(500, true);
    let e = net.s.clock().expect("probes came back");
    // Simulated time advances in 1 ms steps: a datagram is received at the
    // first step at or after its arrival, so each stamp is exact here.
    assert_eq!(e.round_trip_us, 40_000.0);
    let bias = (10_000.0 - 30_000.0) / 2.0; // out = slave -> master
    assert_eq!(e.offset_us, 7_000_000.0 + bias);
    assert_eq!(e.delay_out_us, 20_000.0);
    assert_eq!(e.delay_back_us, 20_000.0);
    assert!(net.m.clock().is_none(), "the master site does not probe");
}

#[test]
fn loss_reordering_and_duplication_deliver_each_packet_at_most_once() {
    let mut net = Net::pair();
    net.delay_to_slave_us = 20_000;
    net.delay_to_master_us = 20_000;
    net.run(100, true);
    // 10% loss, 10% duplicated, up to 30 ms extra delay per datagram.
    net.impair = Some((0.10, 0.10, 30_000));
    let first = net.at_slave.len();
    net.run(2_000, true);
    net.impair = None;
    net.run(100, true);
    let seqs: Vec<u16> = net.at_slave[first..]
        .iter()
        .filter_map(|p| p.periodic_seq())
        .collect();
    let unique: HashSet<u16> = seqs.iter().copied().collect();
    assert_eq!(unique.len(), seqs.len(), "no packet delivered twice");
    let reordered = seqs.windows(2).filter(|w| w[1] < w[0]).count();
    assert!(
        reordered > 100,
        "{reordered} out of order (accepted in the window)"
    );
    let sent = 2_100.0;
    let got = seqs.len() as f64;
    assert!(
        (0.85 * sent..0.95 * sent).contains(&got),
        "{got} of {sent} delivered at 10% loss"
    );
    let c = net.s.counters();
    assert!(
        c.replayed > 100,
        "duplicates counted: {}",
        net.s.status_line()
    );
    assert_eq!(c.tampered + c.stale + c.unauthenticated + c.malformed, 0);
    assert_eq!(
        net.s.counters().sessions,
        1,
        "no re-handshake for loss alone"
    );
}

#[test]
fn after_a_link_cut_longer_than_the_silence_timeout_the_link_resumes_itself() {
    let mut net = Net::pair();
    net.run(100, true);
    let old = net.m.session().unwrap();
    net.cut = true;
    net.run(3_000, true);
    net.cut = false;
    let n = net.at_slave.len();
    net.run(600, true);
    let new = net.m.session().unwrap();
    assert_ne!(
        new, old,
        "a silent peer: new handshake once the link is back"
    );
    assert_eq!(net.s.session(), Some(new));
    assert!(net.at_slave.len() > n + 500, "data flows again");
}
