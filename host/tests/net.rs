//! The two-site link without sockets: key file rules, the handshake, the
//! replay window, nonce uniqueness across the end of the counter range,
//! restarts, wrong keys, strangers, tampering, reordering and the clock
//! estimate, on a simulated network with its own true time.

use host::net::key::{load_peer, load_private, public_of, public_path, PRIVATE_FILE_LEN};
use host::net::replay::{Refused, ReplayWindow, WIDTH};
use host::net::seal;
use host::net::{keygen, load, Config, KeyError, Role, Rx, SendError};
use protocol::datagram::{self, Kind, MAX_DATAGRAM};
use std::collections::HashSet;
mod simnet;
use simnet::*;

fn key_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mmt-net-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn keygen_writes_a_private_file_and_its_public_key_and_load_refuses_unsafe_files() {
    use std::os::unix::fs::PermissionsExt;
    let dir = key_dir("keys");
    let path = dir.join("site.key");
    let made = keygen(&path).unwrap();
    let meta = std::fs::metadata(&path).unwrap();
    assert_eq!(meta.len(), PRIVATE_FILE_LEN as u64);
    assert_eq!(meta.permissions().mode() & 0o777, 0o600);
    let pub_path = public_path(&path);
    let pub_text = std::fs::read_to_string(&pub_path).unwrap();
    assert_eq!(pub_text.trim(), made.to_string());
    let peer = load_peer(pub_path.to_str().unwrap()).unwrap();
    assert_eq!(peer, made, "FILE.pub reads back");
    assert_eq!(
        load_peer(&made.to_string()).unwrap(),
        made,
        "base64 text too"
    );
    assert_eq!(load(&path, &made.to_string()).unwrap().local_public, made);
    let other = keygen(&dir.join("other.key")).unwrap();
    assert_ne!(other, made, "two keys from the OS source differ");

    assert!(matches!(keygen(&path), Err(KeyError::Exists(_))));
    assert_eq!(
        public_of(&load_private(&path).unwrap()).unwrap(),
        made,
        "left alone"
    );

    for mode in [0o640, 0o604, 0o620, 0o644] {
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode)).unwrap();
        let err = load_private(&path).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, KeyError::Permissions { .. }), "{msg}");
        assert!(
            msg.contains(&format!("{mode:04o}")) && msg.contains("chmod 600"),
            "{msg}"
        );
    }
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o400)).unwrap();
    assert!(load_private(&path).is_ok(), "owner-only read is fine");

    let link = dir.join("link.key");
    std::os::unix::fs::symlink(&path, &link).unwrap();
    let msg = load_private(&link).unwrap_err().to_string();
    assert!(msg.contains("symbolic link"), "{msg}");
    let msg = load_private(&dir).unwrap_err().to_string();
    assert!(
        msg.contains("not a regular file") || msg.contains("directory"),
        "{msg}"
    );

    let old = dir.join("old-shared.key");
    std::fs::write(&old, [1u8; 32]).unwrap();
    std::fs::set_permissions(&old, std::fs::Permissions::from_mode(0o600)).unwrap();
    let msg = load_private(&old).unwrap_err().to_string();
    assert!(
        msg.contains("pre-shared") && msg.contains("keygen") && msg.contains("--peer-key"),
        "{msg}"
    );
    let short = dir.join("short.key");
    std::fs::write(&short, [1u8; 31]).unwrap();
    std::fs::set_permissions(&short, std::fs::Permissions::from_mode(0o600)).unwrap();
    assert!(matches!(load_private(&short), Err(KeyError::Format { .. })));
    assert!(matches!(
        load_private(&dir.join("none.key")),
        Err(KeyError::Io { .. })
    ));
    assert!(load_peer("not a key").is_err());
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
            keys(8, SLAVE),
            Config::for_role(Role::MasterSite),
        ),
        endpoint(
            Role::SlaveSite,
            keys(SLAVE, MASTER),
            Config::for_role(Role::SlaveSite),
        ),
    );
    net.run(3_000, true);
    assert_eq!(net.s.session(), None);
    assert_eq!(net.m.session(), None);
    let c = net.s.counters();
    // Attempts back off: 0, 0.25, 0.75, 1.75 s.
    assert!(c.wrong_key >= 4, "{}", net.s.status_line());
    assert_eq!(c.accepted, 0);
    let notices = net.s.take_notices();
    assert_eq!(notices.len(), 1, "{notices:?}");
    assert!(notices[0].contains("static key"), "{}", notices[0]);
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
            keys(9, 19),
            Config::for_role(Role::MasterSite),
        ),
        endpoint(
            Role::SlaveSite,
            keys(19, 9),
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
    cfg_m.rekey_counter = u64::MAX;
    // A spent slave-site counter shows as silence; keep the test short.
    cfg_m.silence_us = 50_000;
    cfg_s.first_counter = u64::MAX - 20;
    let mut net = Net::new(
        endpoint(Role::MasterSite, keys(MASTER, SLAVE), cfg_m),
        endpoint(Role::SlaveSite, keys(SLAVE, MASTER), cfg_s),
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
        keys(SLAVE, MASTER),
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
        keys(MASTER, SLAVE),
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
        keys(MASTER, SLAVE),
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
    // The slave site kept its session: its datagrams reach the master site
    // as soon as the link is back, before the backed-off next attempt.
    let now = net.m.session().unwrap();
    assert_eq!(net.s.session(), Some(now), "both ends agree");
    assert!(now == old || net.m.counters().sessions == 2);
    assert!(net.at_slave.len() > n + 500, "data flows again");
}

#[test]
fn on_the_handshake_thread_a_hello_is_queued_answered_later_and_a_full_queue_counted() {
    use host::net::handshake::Initiator;
    let mut s = endpoint(
        Role::SlaveSite,
        keys(SLAVE, MASTER),
        Config::for_role(Role::SlaveSite),
    )
    .with_handshake_thread(None)
    .unwrap();
    let master = keys(MASTER, SLAVE);
    let mut init = Initiator::new();
    let mut hello = [0u8; MAX_DATAGRAM];
    let mut reply = [0u8; MAX_DATAGRAM];
    let from: std::net::SocketAddr = "192.0.2.1:4000".parse().unwrap();
    let hellos: Vec<Vec<u8>> = (0..20u64)
        .map(|k| {
            let n = init.start(&master, 0, 1_000 + k, &mut hello).unwrap();
            hello[..n].to_vec()
        })
        .collect();
    let mut queued = 0;
    for (k, h) in hellos.iter().enumerate() {
        match s.receive_from(k as u64, h, Some(from), &mut reply) {
            Rx::Queued => queued += 1,
            Rx::Refused => {}
            other => panic!("the tick answered a hello itself: {other:?}"),
        }
    }
    assert!((1..20).contains(&queued), "{queued} queued");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    let mut answers = Vec::new();
    loop {
        while let Some((n, to)) = s.poll_handshake(30, &mut reply) {
            assert_eq!(to, Some(from), "the answer goes to the hello's source");
            answers.push((datagram::parse(&reply[..n]).unwrap().header.kind, n));
        }
        let c = s.counters();
        let replies = answers.iter().filter(|a| a.0 == Kind::HelloReply).count();
        if replies as u64 + c.rate_limited == 20 {
            break;
        }
        assert!(std::time::Instant::now() < deadline, "{c:?}");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    // The worker's budget is 5 a second: the rest were dropped (counted
    // rate-limited), those it read after the budget with a cookie reply.
    let replies = answers.iter().filter(|a| a.0 == Kind::HelloReply).count();
    assert!((1..=5).contains(&replies), "{answers:?}");
    assert!(answers.iter().all(|a| a.0 != Kind::HelloReply || a.1 == 78));
    assert!(answers.iter().all(|a| a.0 != Kind::Cookie || a.1 == 70));
    assert!(
        answers.iter().all(|a| a.1 < hellos[0].len()),
        "no amplification"
    );
    assert_eq!(s.session(), None, "answered, not confirmed");
}
