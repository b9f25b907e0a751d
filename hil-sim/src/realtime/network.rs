//! The two-site deployment's network: a UDP relay on loopback between
//! `mmt-host master-site` and `mmt-host slave-site` (one host PC per site),
//! impairing each direction with the serial links' fault model
//! ([`crate::faults::FaultStage`] in datagram mode: delay, jitter that
//! reorders, loss, bursts, duplication, tampering bytes, cuts) and, for the
//! attack scenarios, injecting what an attacker on the path can send:
//! - forged: the header of a live datagram with a counter ahead of the
//!   window and a random body and tag (counted `tampered`);
//! - tampered: a captured datagram with one byte flipped;
//! - replayed: a captured datagram sent again unchanged;
//! - stranger: a handshake from an endpoint with a static key of its own,
//!   made for the slave site's public key (counted `wrong_key`), from its
//!   own address.
//!
//! The `[network]` table of a scenario:
//! ```toml
//! [realtime]
//! deployment = "two-site"
//! [network.up]          # master site -> slave site (a faults table)
//! delay_ms = 75.0
//! [network.down]        # slave site -> master site
//! delay_ms = 75.0
//! [network.attack]      # per direction, datagrams per second
//! start = 1.0           # s, run time
//! forged_hz = 20.0
//! tampered_hz = 20.0
//! replayed_hz = 20.0
//! stranger_hz = 4.0
//! ```
//! The relay runs on its own thread, polling every [`POLL`].

use std::collections::VecDeque;
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use host::net::{self, Endpoint, PublicKey, Role};
use protocol::datagram::{Kind, HEADER_LEN, MAX_DATAGRAM};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::host_process::HostRun;
use super::rekey::RekeyFigures;
use crate::faults::{FaultError, FaultStage, FaultStats, LinkFaults};
use slave_core::log::SiteSummary;

/// Poll period of the relay: a tenth of a control tick.
pub const POLL: Duration = Duration::from_micros(100);
/// Sealed datagrams kept per direction for replays and tampering.
const CAPTURE: usize = 256;

/// Datagrams per second of each attack, per direction, from `start` on.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttackSpec {
    pub start: f64,
    pub forged_hz: f64,
    pub tampered_hz: f64,
    pub replayed_hz: f64,
    pub stranger_hz: f64,
}

/// The `[network]` table of a two-site scenario.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct NetworkSpec {
    /// Master site -> slave site.
    pub up: LinkFaults,
    /// Slave site -> master site.
    pub down: LinkFaults,
    pub attack: AttackSpec,
}

impl NetworkSpec {
    pub fn validate(&self) -> Result<(), FaultError> {
        self.up.validate("network.up")?;
        self.down.validate("network.down")?;
        for (k, d) in [("up", &self.up), ("down", &self.down)] {
            if d.delay_ms + d.jitter_ms > 500.0 {
                return Err(FaultError {
                    key: format!("network.{k}.delay_ms"),
                    reason: format!(
                        "delay_ms + jitter_ms must be at most 500 ms (got {}); the link's \
                         silence timeout is 1.5 s",
                        d.delay_ms + d.jitter_ms
                    ),
                });
            }
        }
        let a = &self.attack;
        for (k, v) in [
            ("start", a.start),
            ("forged_hz", a.forged_hz),
            ("tampered_hz", a.tampered_hz),
            ("replayed_hz", a.replayed_hz),
            ("stranger_hz", a.stranger_hz),
        ] {
            if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
                return Err(FaultError {
                    key: format!("network.attack.{k}"),
                    reason: format!("must be between 0 and 1000 (got {v})"),
                });
            }
        }
        Ok(())
    }
}

/// Datagrams injected into one direction, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct Injected {
    pub forged: u64,
    pub tampered: u64,
    pub replayed: u64,
    pub stranger: u64,
}

impl Injected {
    pub fn total(&self) -> u64 {
        self.forged + self.tampered + self.replayed + self.stranger
    }
}

/// What the relay did, per direction.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RelayStats {
    /// Impairment of master site -> slave site and back.
    pub up: FaultStats,
    pub down: FaultStats,
    pub injected_up: Injected,
    pub injected_down: Injected,
    /// Datagrams the relay could not send.
    pub send_errors: u64,
}

/// The relay thread and the addresses the two sites are given.
pub struct Relay {
    /// The master site's `--peer`.
    pub master_facing: SocketAddr,
    /// The slave site's `--listen`.
    pub slave_listen: SocketAddr,
    stop: Arc<AtomicBool>,
    t0_us: Arc<AtomicU64>,
    thread: Option<JoinHandle<(RelayStats, Vec<u64>)>>,
}

/// A free loopback UDP port (bound, then released for the slave site).
fn free_loopback() -> io::Result<SocketAddr> {
    UdpSocket::bind("127.0.0.1:0")?.local_addr()
}

impl Relay {
    /// Bind the relay's sockets and start its thread; `epoch` is the run's
    /// clock origin, `seed` its random stream.
    pub fn start(
        spec: &NetworkSpec,
        epoch: Instant,
        seed: u64,
        slave_public: PublicKey,
    ) -> io::Result<Self> {
        let facing = UdpSocket::bind("127.0.0.1:0")?;
        let toward = UdpSocket::bind("127.0.0.1:0")?;
        let stranger = UdpSocket::bind("127.0.0.1:0")?;
        for s in [&facing, &toward, &stranger] {
            s.set_nonblocking(true)?;
        }
        let slave_listen = free_loopback()?;
        let stop = Arc::new(AtomicBool::new(false));
        let t0_us = Arc::new(AtomicU64::new(u64::MAX));
        let mut st = RelayState {
            facing,
            toward,
            stranger,
            slave_listen,
            slave_public,
            master: None,
            up: FaultStage::new(spec.up.clone(), seed ^ 21, u64::MAX),
            down: FaultStage::new(spec.down.clone(), seed ^ 22, u64::MAX),
            attack: spec.attack.clone(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 23),
            captured: [VecDeque::new(), VecDeque::new()],
            next_attack_us: [[0; 4]; 2],
            stats: RelayStats::default(),
            answers_run_us: Vec::new(),
        };
        let master_facing = st.facing.local_addr()?;
        let (stop_t, t0_t) = (stop.clone(), t0_us.clone());
        let thread = std::thread::Builder::new()
            .name("udp-relay".into())
            .spawn(move || {
                let mut t0_seen = u64::MAX;
                while !stop_t.load(Ordering::SeqCst) {
                    let now = epoch.elapsed().as_micros() as u64;
                    let t0 = t0_t.load(Ordering::SeqCst);
                    if t0 != t0_seen {
                        t0_seen = t0;
                        st.up.set_t0(t0);
                        st.down.set_t0(t0);
                    }
                    st.poll(now, t0);
                    std::thread::sleep(POLL);
                }
                st.stats.up = *st.up.stats();
                st.stats.down = *st.down.stats();
                (st.stats, st.answers_run_us)
            })?;
        Ok(Relay {
            master_facing,
            slave_listen,
            stop,
            t0_us,
            thread: Some(thread),
        })
    }

    /// Run time 0 is `t0_us` on the run's clock (cuts and attacks count from it).
    pub fn set_t0(&self, t0_us: u64) {
        self.t0_us.store(t0_us, Ordering::SeqCst);
    }

    /// No more injections (the run is ending), then a few polls so every
    /// injected datagram has reached its site before the sites stop: each
    /// site then counts every injected datagram.
    pub fn end_attacks(&self) {
        self.t0_us.store(u64::MAX, Ordering::SeqCst);
        std::thread::sleep(POLL * 50);
    }

    /// Stop the thread and return what it did, and the run times (us) at
    /// which it handed the master site a handshake answer: each a new
    /// session there, so each after run time 0 a re-key.
    pub fn finish(mut self) -> (RelayStats, Vec<u64>) {
        self.stop.store(true, Ordering::SeqCst);
        self.thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default()
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct RelayState {
    /// Bound where the master site sends.
    facing: UdpSocket,
    /// Sends to the slave site and hears its answers.
    toward: UdpSocket,
    /// The stranger's own socket.
    stranger: UdpSocket,
    slave_listen: SocketAddr,
    /// The stranger's handshakes are made for this key.
    slave_public: PublicKey,
    /// Where the master site sends from (learned).
    master: Option<SocketAddr>,
    up: FaultStage,
    down: FaultStage,
    attack: AttackSpec,
    rng: ChaCha8Rng,
    /// Recent sealed datagrams, up and down.
    captured: [VecDeque<Vec<u8>>; 2],
    /// Per direction, per attack kind: run time of the next injection, us.
    next_attack_us: [[u64; 4]; 2],
    stats: RelayStats,
    /// Run times of the handshake answers delivered to the master site, us.
    answers_run_us: Vec<u64>,
}

/// A datagram of a session, not of a handshake (the attacker replays and
/// tampers with those).
fn sealed(d: &[u8]) -> bool {
    let handshake = [Kind::Hello, Kind::HelloReply, Kind::Cookie].map(|k| k as u8);
    d.len() > HEADER_LEN && !handshake.contains(&d[0])
}

impl RelayState {
    fn poll(&mut self, now: u64, t0: u64) {
        let mut buf = [0u8; 2048];
        while let Ok((n, from)) = self.facing.recv_from(&mut buf) {
            self.master = Some(from);
            self.capture(0, &buf[..n]);
            self.up.push_datagram(now, buf[..n].to_vec());
        }
        while let Ok((n, _)) = self.toward.recv_from(&mut buf) {
            self.capture(1, &buf[..n]);
            self.down.push_datagram(now, buf[..n].to_vec());
        }
        // The stranger's answers (none with a wrong key) are dropped.
        while self.stranger.recv_from(&mut buf).is_ok() {}
        while let Some(d) = self.up.pop_datagram(now) {
            self.send(0, &d);
        }
        while let Some(d) = self.down.pop_datagram(now) {
            if t0 != u64::MAX && d.first() == Some(&(Kind::HelloReply as u8)) {
                self.answers_run_us.push(now.saturating_sub(t0));
            }
            self.send(1, &d);
        }
        if t0 != u64::MAX {
            let run_us = now.saturating_sub(t0);
            if run_us as f64 >= self.attack.start * 1e6 {
                self.inject(0, run_us);
                self.inject(1, run_us);
            }
        }
    }

    fn capture(&mut self, dir: usize, d: &[u8]) {
        if !sealed(d) {
            return;
        }
        let c = &mut self.captured[dir];
        if c.len() == CAPTURE {
            c.pop_front();
        }
        c.push_back(d.to_vec());
    }

    /// Direction 0 goes to the slave site, 1 to the master site.
    fn send(&mut self, dir: usize, d: &[u8]) {
        let r = match (dir, self.master) {
            (0, _) => self.toward.send_to(d, self.slave_listen),
            (_, Some(m)) => self.facing.send_to(d, m),
            (_, None) => return,
        };
        if r.is_err() {
            self.stats.send_errors += 1;
        }
    }

    /// The attacks due in direction `dir` at run time `run_us`.
    fn inject(&mut self, dir: usize, run_us: u64) {
        let a = &self.attack;
        let rates = [a.forged_hz, a.tampered_hz, a.replayed_hz, a.stranger_hz];
        for (kind, hz) in rates.into_iter().enumerate() {
            if hz <= 0.0 || run_us < self.next_attack_us[dir][kind] {
                continue;
            }
            self.next_attack_us[dir][kind] = run_us + (1e6 / hz) as u64;
            let Some(d) = self.forge(dir, kind) else {
                continue;
            };
            if kind == 3 {
                let to = if dir == 0 {
                    Some(self.slave_listen)
                } else {
                    self.master
                };
                if let Some(to) = to {
                    if self.stranger.send_to(&d, to).is_err() {
                        self.stats.send_errors += 1;
                        continue;
                    }
                }
            } else {
                self.send(dir, &d);
            }
            let inj = if dir == 0 {
                &mut self.stats.injected_up
            } else {
                &mut self.stats.injected_down
            };
            *[
                &mut inj.forged,
                &mut inj.tampered,
                &mut inj.replayed,
                &mut inj.stranger,
            ][kind] += 1;
        }
    }

    /// The datagram of attack `kind` (0 forged, 1 tampered, 2 replayed,
    /// 3 stranger); `None` until something was captured.
    fn forge(&mut self, dir: usize, kind: usize) -> Option<Vec<u8>> {
        if kind == 3 {
            return stranger_hello(self.slave_public);
        }
        let c = &self.captured[dir];
        let pick = match kind {
            // The newest datagram: its header is the live session's.
            0 | 1 => c.back()?.clone(),
            _ => c.get(self.rng.gen_range(0..c.len().max(1)))?.clone(),
        };
        let mut d = pick;
        match kind {
            0 => {
                let ctr = u64::from_le_bytes(d[6..14].try_into().ok()?);
                d[6..14].copy_from_slice(&(ctr + 1000).to_le_bytes());
                self.rng.fill(&mut d[HEADER_LEN..]);
            }
            1 => {
                let i = self.rng.gen_range(HEADER_LEN..d.len());
                d[i] ^= self.rng.gen_range(1..=255u8);
            }
            _ => {}
        }
        Some(d)
    }
}

/// A `Hello` from an endpoint with a fresh static key of its own, made for
/// the slave site's public key: what a stranger (or a site configured with
/// the wrong key pair) sends. It passes `mac1` and costs the slave site a
/// Noise handshake before its static key is refused.
fn stranger_hello(slave_public: PublicKey) -> Option<Vec<u8>> {
    let local = net::PrivateKey::generate().ok()?;
    let keys = net::SiteKeys::new(local, slave_public).ok()?;
    let mut ep = Endpoint::new(
        Role::MasterSite,
        keys,
        net::Config::for_role(Role::MasterSite),
    );
    let mut out = [0u8; MAX_DATAGRAM];
    let n = ep.poll_transmit(0, &mut out)?;
    Some(out[..n].to_vec())
}

/// One kind of received datagram at each site.
#[derive(Debug, Clone, Serialize)]
pub struct KindRow {
    pub kind: &'static str,
    pub at_slave_site: u64,
    pub at_master_site: u64,
}

/// What the two-site network of a run did and measured.
#[derive(Debug, Clone, Serialize)]
pub struct NetworkRun {
    pub relay: RelayStats,
    /// The `master-site` process (the slave site is `RealtimeRun::hosts[0]`).
    pub master_site: HostRun,
    /// Datagrams received by each site, by what became of them
    /// (`received` first, then `accepted` and each refusal).
    pub kinds: Vec<KindRow>,
    /// Injected round trip (`network.up.delay_ms + network.down.delay_ms`) and
    /// the slave site's filtered measurement, us.
    pub round_trip_injected_us: f64,
    pub round_trip_measured_us: Option<f64>,
    /// Clock offset, master site minus slave site, us: the truth (the
    /// difference of the two processes' clock origins on this machine's
    /// wall clock) and the slave site's estimate.
    pub offset_true_us: Option<f64>,
    pub offset_estimate_us: Option<f64>,
    pub offset_jitter_us: Option<f64>,
    /// The re-keys inside the run and the master force steps across them.
    pub rekeys: RekeyFigures,
}

impl NetworkRun {
    pub fn new(
        spec: &NetworkSpec,
        relay: RelayStats,
        master_site: HostRun,
        slave_site: Option<&HostRun>,
    ) -> Self {
        let site = |h: Option<&HostRun>| h.and_then(|h| h.summary.as_ref()).and_then(|s| s.site);
        let (s, m) = (site(slave_site), site(Some(&master_site)));
        let row = |kind: &'static str, f: fn(&SiteSummary) -> u64| KindRow {
            kind,
            at_slave_site: s.as_ref().map_or(0, f),
            at_master_site: m.as_ref().map_or(0, f),
        };
        let kinds = vec![
            row("received", SiteSummary::received),
            row("accepted", |c| c.accepted),
            row("tampered", |c| c.tampered),
            row("replayed", |c| c.replayed),
            row("stale", |c| c.stale),
            row("unauthenticated", |c| c.unauthenticated),
            row("malformed", |c| c.malformed),
            row("wrong_key", |c| c.wrong_key),
            row("rate_limited", |c| c.rate_limited),
        ];
        let offset_true_us = s
            .zip(m)
            .map(|(s, m)| (s.clock_origin_unix_us - m.clock_origin_unix_us) as f64);
        NetworkRun {
            relay,
            master_site,
            kinds,
            round_trip_injected_us: (spec.up.delay_ms + spec.down.delay_ms) * 1e3,
            round_trip_measured_us: s.and_then(|s| s.round_trip_us),
            offset_true_us,
            offset_estimate_us: s.and_then(|s| s.offset_us),
            offset_jitter_us: s.and_then(|s| s.jitter_us),
            rekeys: RekeyFigures::default(),
        }
    }

    /// Datagrams of `kind` received at the slave site and the master site.
    pub fn kind(&self, kind: &str) -> (u64, u64) {
        self.kinds
            .iter()
            .find(|r| r.kind == kind)
            .map_or((0, 0), |r| (r.at_slave_site, r.at_master_site))
    }

    /// The report section: per-kind counts, what was injected, the clock.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| datagrams | at the slave site | at the master site |\n| --- | --- | --- |\n",
        );
        for r in &self.kinds {
            s += &format!(
                "| {} | {} | {} |\n",
                r.kind, r.at_slave_site, r.at_master_site
            );
        }
        let (iu, id) = (&self.relay.injected_up, &self.relay.injected_down);
        s += "\n| injected by the attacker | toward the slave site | toward the master site |\n\
              | --- | --- | --- |\n";
        for (k, a, b) in [
            ("forged", iu.forged, id.forged),
            ("tampered", iu.tampered, id.tampered),
            ("replayed", iu.replayed, id.replayed),
            ("stranger", iu.stranger, id.stranger),
        ] {
            s += &format!("| {k} | {a} | {b} |\n");
        }
        let (u, d) = (&self.relay.up, &self.relay.down);
        s += &format!(
            "\nImpairment: up {} datagrams in, {} lost, {} corrupted, {} duplicated; down {} in, \
             {} lost, {} corrupted, {} duplicated.\n",
            u.frames_in,
            u.dropped(),
            u.frames_corrupted,
            u.duplicated,
            d.frames_in,
            d.dropped(),
            d.frames_corrupted,
            d.duplicated
        );
        let ms = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.3} ms", v / 1e3));
        s += &format!(
            "\nClock (slave site, RFC 5905 section 8): round trip {} measured, {} injected; \
             offset {} estimated, {} true (clock origins), jitter {}.\n",
            ms(self.round_trip_measured_us),
            ms(Some(self.round_trip_injected_us)),
            ms(self.offset_estimate_us),
            ms(self.offset_true_us),
            ms(self.offset_jitter_us)
        );
        s + &self.rekeys.markdown()
    }
}
