//! The two-site roles of the real `mmt-host` binary: `keygen`, then a
//! `slave-site` and a `master-site` process over 127.0.0.1, each with a
//! scripted board on a pseudo-terminal (`common/sites.rs`). The master
//! board's handshake comes from the slave site, its task packets reach the
//! slave controller, the model comes back; a master site with another key
//! gets nothing and is reported once. Through an in-process relay: a
//! genuine handshake replayed and a flood of handshake initiations are
//! refused and counted while the live session streams on, and re-keys go
//! through 20% loss; after a slave-site restart a replayed handshake is
//! answered once and opens nothing. Each run lasts until what it claims
//! has arrived (bounded by a generous deadline), never a fixed time, so
//! the claims hold on a loaded machine.

use std::net::UdpSocket;
use std::process::Command;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use protocol::Packet;

mod common;
use common::{num, BIN};
#[path = "common/sites.rs"]
mod sites;
use sites::{
    dir, keygen, link_log_count, link_log_rows, summary, two_sites, wait_until, Relay, Setup, Sites,
};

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
    let setup = Setup {
        slave_keys: slave,
        master_keys: master,
        link_log: log,
        both: &[],
    };
    let run = two_sites(&setup, |mb, sb| {
        mb.periodic.load(Ordering::SeqCst) > 500
            && sb.periodic.load(Ordering::SeqCst) > 1000
            && link_log_count(log, "accepted") > 500
    });
    let (s_err, m_err) = (&run.slave_stderr, &run.master_stderr);
    let (master_rx, slave_rx) = (&run.master_rx, &run.slave_rx);
    let s = summary(s_err, "slave-site");
    let m = summary(m_err, "master-site");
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
    let setup = Setup {
        slave_keys: slave,
        master_keys: master,
        link_log: log,
        both: &[],
    };
    let run = two_sites(&setup, |_, _| link_log_count(log, "wrong_key") >= 2);
    let (s_err, master_rx) = (&run.slave_stderr, &run.master_rx);
    let s = summary(s_err, "slave-site");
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

/// A fresh pair of key pairs in `d`: (slave-site flags, master-site flags)
/// as `[--key, --peer-key]`, and the slave site's public key file.
fn pairs(d: &std::path::Path) -> ([String; 2], [String; 2], String) {
    let (sk, mk) = (d.join("s.key"), d.join("m.key"));
    assert!(keygen(&sk).status.success() && keygen(&mk).status.success());
    let p = |p: std::path::PathBuf| p.to_str().unwrap().to_string();
    let s_pub = p(d.join("s.key.pub"));
    (
        [p(sk), p(d.join("m.key.pub"))],
        [p(mk), s_pub.clone()],
        s_pub,
    )
}

/// Both roles with fresh key pairs in `d`, through a relay dropping `loss`
/// of the datagrams each way, `both` passed to both roles and the slave
/// site's link log in `d/link.csv`: the sites, the relay, the link log's
/// path and the slave site's public key file.
fn relayed(d: &std::path::Path, loss: f64, both: &[&str]) -> (Sites, Relay, String, String) {
    let (slave, master, s_pub) = pairs(d);
    let log = d.join("link.csv").to_str().unwrap().to_string();
    let setup = Setup {
        slave_keys: [&slave[0], &slave[1]],
        master_keys: [&master[0], &master[1]],
        link_log: &log,
        both,
    };
    let mut relay = None;
    let sites = Sites::start(&setup, |listen| {
        let r = Relay::start(listen, loss, 0x5eed);
        let addr = r.addr;
        relay = Some(r);
        addr
    });
    (sites, relay.expect("relay started"), log, s_pub)
}

/// An attacker's socket on another loopback address than the sites'.
fn attacker() -> UdpSocket {
    let s = UdpSocket::bind("127.0.0.2:0").expect("127.0.0.2 on loopback");
    s.set_nonblocking(true).unwrap();
    s
}

/// The session identities the slave site's link log shows, in order,
/// each once.
fn logged_sessions(log: &str) -> Vec<String> {
    let mut ids: Vec<String> = Vec::new();
    for r in link_log_rows(log) {
        match r.get("session") {
            Some(id) if !id.is_empty() && ids.last() != Some(id) => ids.push(id.clone()),
            _ => {}
        }
    }
    ids
}

/// The refusals an attacker could cause, none of which may happen on an
/// honest link.
const FORGERIES: [&str; 4] = ["tampered", "unauthenticated", "malformed", "wrong_key"];

/// A genuine first handshake message, captured on the way from a real
/// master site, replayed at the slave site from another address: each copy
/// is refused on its stamp and counted `replayed`, nothing answers it, and
/// the live session streams on untouched.
#[test]
fn a_replayed_genuine_handshake_is_refused_and_counted_and_the_session_streams_on() {
    const REPLAYS: u64 = 5;
    let d = dir("replay");
    let (sites, relay, log, _) = relayed(&d, 0.0, &[]);
    let log = log.as_str();
    wait_until("the stream", || {
        sites.master_board.count() > 300 && link_log_count(log, "accepted") > 300
    });
    let hello = relay.first_hello().expect("the master site's handshake");
    // At start-up the master site's first `Hello`s may wait in the socket
    // together, and all but one of a poll are dropped unread.
    let rate_limited = link_log_count(log, "rate_limited");
    let a = attacker();
    // Spaced out, so no copy is dropped unread by the rate limit: each
    // one costs the slave site the Noise work and is refused on its stamp.
    for _ in 0..REPLAYS {
        a.send_to(&hello, sites.listen).unwrap();
        std::thread::sleep(Duration::from_millis(300));
    }
    wait_until("the replays counted", || {
        link_log_count(log, "replayed") >= REPLAYS
    });
    let streamed = sites.master_board.count();
    wait_until("the stream after the replays", || {
        sites.master_board.count() > streamed + 300
    });
    let mut buf = [0u8; 256];
    assert!(a.recv_from(&mut buf).is_err(), "a replay was answered");
    let run = sites.finish();
    let s = summary(&run.slave_stderr, "slave-site");
    let m = summary(&run.master_stderr, "master-site");
    assert_eq!(num(&s, "replayed"), REPLAYS as f64, "{s:?}");
    assert_eq!(num(&s, "rate_limited"), rate_limited as f64, "{s:?}");
    for k in FORGERIES {
        assert_eq!(num(&s, k), 0.0, "{k}: {s:?}");
    }
    assert_eq!((num(&s, "sessions"), num(&m, "sessions")), (1.0, 1.0));
    assert_eq!(logged_sessions(log).len(), 1, "the session changed");
    let _ = std::fs::remove_dir_all(&d);
}

/// A `Hello` from a stranger's key pair made for the slave site's public
/// key: it passes `mac1`, so it costs the slave site the Noise work unless
/// the rate limit drops it first.
fn stranger_hello(slave_public: &str) -> Vec<u8> {
    use host::net::{key, Config, Endpoint, PrivateKey, Role, SiteKeys};
    let peer = key::load_peer(slave_public).unwrap();
    let keys = SiteKeys::new(PrivateKey::generate().unwrap(), peer).unwrap();
    let mut ep = Endpoint::new(Role::MasterSite, keys, Config::for_role(Role::MasterSite));
    let mut out = [0u8; protocol::datagram::MAX_DATAGRAM];
    let n = ep.poll_transmit(0, &mut out).expect("a Hello");
    out[..n].to_vec()
}

/// A flood of handshake initiations (strangers' and a captured genuine one
/// replayed) from one socket on another address, in bursts, for 2 s, while a real master site streams: no handshake of it is accepted
/// (one session at each site all along), the honest stream goes on, and
/// the slave site's counters show the refusals (`wrong_key`, `replayed`,
/// and the ones the rate limit dropped unread, `rate_limited`).
#[test]
fn a_handshake_flood_is_refused_and_counted_while_the_honest_stream_goes_on() {
    const FLOOD: Duration = Duration::from_secs(2);
    // Bursts of 32 every half millisecond (up to 64,000 a second): the
    // sender leaves the sites' loops a core on a loaded machine; the
    // highest rate one sender reaches is `net_flood`'s.
    const BURST: usize = 32;
    let d = dir("hs-flood");
    let (sites, relay, log, s_pub) = relayed(&d, 0.0, &[]);
    let log = log.as_str();
    wait_until("the stream", || {
        sites.master_board.count() > 300 && link_log_count(log, "accepted") > 300
    });
    // The replay first, as the rate limit's first token goes to it; then
    // the kinds take turns.
    let mut flood = vec![relay.first_hello().expect("the master site's handshake")];
    flood.extend((0..8).map(|_| stranger_hello(&s_pub)));
    let a = attacker();
    let (models, commands) = (sites.master_board.count(), sites.slave_board.count());
    let (t0, mut sent, mut refused_sends) = (Instant::now(), 0u64, 0u64);
    while t0.elapsed() < FLOOD {
        for _ in 0..BURST {
            // A full socket buffer refuses some: only those sent count.
            let d = &flood[(sent + refused_sends) as usize % flood.len()];
            match a.send_to(d, sites.listen) {
                Ok(_) => sent += 1,
                Err(_) => refused_sends += 1,
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    let during = (
        sites.master_board.count() - models,
        sites.slave_board.count() - commands,
    );
    wait_until("the flood counted", || {
        link_log_count(log, "rate_limited") > 0
    });
    let run = sites.finish();
    let s = summary(&run.slave_stderr, "slave-site");
    let m = summary(&run.master_stderr, "master-site");
    let refused = ["wrong_key", "replayed", "rate_limited"].map(|k| num(&s, k));
    println!(
        "handshake flood: {sent} sent in {FLOOD:?}; slave site refused wrong_key {} \
         replayed {} rate_limited {}; honest stream during it: {} models, {} commands",
        refused[0], refused[1], refused[2], during.0, during.1
    );
    assert!(refused.iter().all(|&n| n > 0.0), "{s:?}");
    assert!(refused.iter().sum::<f64>() <= sent as f64, "{s:?}");
    for k in ["tampered", "unauthenticated", "malformed"] {
        assert_eq!(num(&s, k), 0.0, "{k}: {s:?}");
    }
    assert_eq!((num(&s, "sessions"), num(&m, "sessions")), (1.0, 1.0));
    assert_eq!(logged_sessions(log).len(), 1, "the session changed");
    // 1 kHz for 2 s each way; what a loaded machine loses is printed.
    assert!(during.0 > 100 && during.1 > 100, "{during:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// 20% of the datagrams lost each way while the sites re-key every second:
/// lost `Hello`s and answers are retried, every re-key completes, nothing
/// but the sites' own datagrams is accepted, and the stream goes on.
#[test]
fn rekeys_go_through_20_percent_loss() {
    let d = dir("rekey-loss");
    let (sites, relay, log, _) = relayed(&d, 0.2, &["--rekey-interval", "1"]);
    let log = log.as_str();
    wait_until("three sessions and the stream", || {
        logged_sessions(log).len() >= 3
            && relay.hellos.lock().unwrap().len() >= 5
            && sites.master_board.count() > 2000
            && relay.data_up.load(Ordering::SeqCst) > 1200
    });
    let hellos = relay.hellos.lock().unwrap().len();
    let run = sites.finish();
    let s = summary(&run.slave_stderr, "slave-site");
    let m = summary(&run.master_stderr, "master-site");
    println!(
        "20% loss, re-key every 1 s: {hellos} Hellos sent, sessions slave {} master {}; \
         slave site {s:?}",
        num(&s, "sessions"),
        num(&m, "sessions")
    );
    for sum in [&s, &m] {
        assert!(num(sum, "sessions") >= 3.0, "{sum:?}");
        for k in FORGERIES {
            assert_eq!(num(sum, k), 0.0, "{k}: {sum:?}");
        }
    }
    assert!(num(&s, "accepted") > 1000.0, "{s:?}");
    let _ = std::fs::remove_dir_all(&d);
}

/// `--rekey-interval` outside 1 to 3600 s is refused by both roles before
/// anything is opened, naming the flag.
#[test]
fn a_rekey_interval_out_of_range_is_refused_naming_the_flag() {
    let roles = [
        [
            "slave-site",
            "--slave",
            "/dev/null",
            "--listen",
            "127.0.0.1:0",
        ],
        [
            "master-site",
            "--master",
            "/dev/null",
            "--peer",
            "127.0.0.1:9",
        ],
    ];
    for args in roles {
        let role = args[0];
        for bad in ["0.5", "4000", "nan"] {
            let out = Command::new(BIN)
                .args(args)
                .args(["--key", "/nonexistent"])
                .args(["--peer-key", "AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA="])
                .args(["--rekey-interval", bad])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!out.status.success(), "{role} {bad}");
            assert!(err.contains("--rekey-interval: "), "{role} {bad}: {err}");
        }
    }
}

/// The newest handshake stamp is kept in memory only: after a slave-site
/// restart a captured genuine `Hello` is answered once more (what the
/// README says a replay then can do), but the session it opens is never
/// confirmed, a second copy is refused, and once the link is back the
/// master site's own handshake is the one session of the new process.
#[test]
fn a_handshake_replayed_after_a_slave_site_restart_is_answered_once_and_opens_nothing() {
    let d = dir("replay-restart");
    let (mut sites, relay, log, _) = relayed(&d, 0.0, &[]);
    let log = log.as_str();
    wait_until("the stream", || sites.master_board.count() > 300);
    let hello = relay.first_hello().expect("the master site's handshake");
    // The link cut while the slave site restarts, so the master site's
    // own handshake cannot come first.
    relay.cut.store(true, Ordering::SeqCst);
    let old = sites.restart_slave();
    assert!(old.status.success());
    let a = attacker();
    let mut buf = [0u8; 256];
    let answer = |a: &UdpSocket, buf: &mut [u8]| {
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_millis(300) {
            if let Ok((n, _)) = a.recv_from(buf) {
                return Some(n);
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    };
    // Until the new process listens, copies are lost; the first it reads
    // is answered, any other is refused on its stamp.
    let mut answered = None;
    for _ in 0..100 {
        a.send_to(&hello, sites.listen).unwrap();
        answered = answer(&a, &mut buf);
        if answered.is_some() {
            break;
        }
    }
    let n = answered.expect("the restarted slave site answered the replay");
    assert_eq!((n, buf[0]), (78, 2), "a HelloReply, smaller than the Hello");
    a.send_to(&hello, sites.listen).unwrap();
    assert_eq!(answer(&a, &mut buf), None, "a second copy was answered");
    relay.cut.store(false, Ordering::SeqCst);
    let streamed = sites.master_board.count();
    wait_until("the stream after the restart", || {
        sites.master_board.count() > streamed + 500 && link_log_count(log, "accepted") > 300
    });
    let run = sites.finish();
    let s = summary(&run.slave_stderr, "slave-site");
    let m = summary(&run.master_stderr, "master-site");
    assert_eq!(
        num(&s, "sessions"),
        1.0,
        "the replay's session was confirmed: {s:?}"
    );
    assert!(num(&s, "replayed") >= 1.0, "{s:?}");
    // The master site's datagrams of the session before the restart are
    // `unauthenticated` there until it re-handshakes.
    for k in ["tampered", "malformed", "wrong_key"] {
        assert_eq!(num(&s, k), 0.0, "{k}: {s:?}");
    }
    assert!(num(&m, "sessions") >= 2.0, "{m:?}");
    let _ = std::fs::remove_dir_all(&d);
}
