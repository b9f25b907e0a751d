//! The two-site link endpoint without I/O: the
//! handshake, the session, the replay window, the per-kind counters and
//! the clock probes. Bytes and the time in, bytes and packets out; the
//! UDP socket lives in the `udp` module.
//!
//! Handshake: the master site (client) sends `Hello` with a fresh random,
//! the slave site (server) answers `HelloReply` with the client's random
//! and its own, both MACed under the key file. The session key and
//! identity derive from both randoms, so no datagram of an earlier session
//! or of another key's peer opens under it. The server keeps its current
//! session until the client's first sealed datagram on the new one proves
//! the client holds it, so a replayed `Hello` cannot cut a live link. The
//! client re-handshakes when the server has been silent for
//! [`Config::silence_us`] (a restarted server) or its counter is spent.

use super::clock::{ClockFilter, Estimate, Sample};
use super::key::{os_random, Psk};
use super::replay::{Refused, ReplayWindow};
use super::seal::{self, SessionSecret};
use protocol::datagram::{
    self, Direction, Header, Kind, Parts, HEADER_LEN, MAX_DATAGRAM, PROBE_REPLY_BODY_LEN,
    RANDOM_LEN, TAG_LEN,
};
use protocol::{Packet, PROTOCOL_VERSION};

/// Which end of the link this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Next to the haptic device; starts handshakes.
    MasterSite,
    /// Next to the robot; answers handshakes, measures the clock.
    SlaveSite,
}

impl Role {
    fn direction(self) -> Direction {
        match self {
            Role::MasterSite => Direction::MasterToSlave,
            Role::SlaveSite => Direction::SlaveToMaster,
        }
    }
}

/// Timings of the link, us.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    /// Client: re-handshake after this long without an authentic datagram.
    /// Must exceed the longest round trip (2 x 500 ms in the SIL).
    pub silence_us: u64,
    /// Client: resend `Hello` this often until answered.
    pub hello_interval_us: u64,
    /// Send a keepalive after this long without sending anything.
    pub keepalive_us: u64,
    /// Send a clock probe this often (0: never).
    pub probe_interval_us: u64,
    /// Samples the clock filter keeps.
    pub clock_window: usize,
    /// Counter of each session's first sealed datagram. Always 1 in use;
    /// tests start near `u64::MAX` to reach the end of the range.
    pub first_counter: u64,
}

impl Config {
    /// Defaults of `role`: only the slave site probes the clock, 50 Hz
    /// over a 2 s window.
    pub fn for_role(role: Role) -> Self {
        Config {
            silence_us: 1_500_000,
            hello_interval_us: 250_000,
            keepalive_us: 100_000,
            probe_interval_us: if role == Role::SlaveSite { 20_000 } else { 0 },
            clock_window: 100,
            first_counter: 1,
        }
    }
}

/// Datagrams received, by what became of them. None but `accepted` is
/// ever acted on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Authentic and new: used.
    pub accepted: u64,
    /// Of a known session, but the tag fails: altered in flight or forged.
    pub tampered: u64,
    /// Authentic but seen before (or reflected back at us).
    pub replayed: u64,
    /// Of an ended session, below the replay window, or a handshake
    /// answer to a `Hello` no longer in flight.
    pub stale: u64,
    /// Of no session known here: cannot be authenticated.
    pub unauthenticated: u64,
    /// Not a datagram of this protocol (size, kind, body).
    pub malformed: u64,
    /// Handshakes whose MAC fails under our key.
    pub wrong_key: u64,
    /// Sessions established (client) or confirmed (server).
    pub sessions: u64,
    /// Sessions ended because their counter was spent.
    pub exhausted: u64,
}

impl Counters {
    /// The datagrams received, by kind, in the order every report uses.
    pub fn by_kind(&self) -> [(&'static str, u64); 7] {
        [
            ("accepted", self.accepted),
            ("tampered", self.tampered),
            ("replayed", self.replayed),
            ("stale", self.stale),
            ("unauthenticated", self.unauthenticated),
            ("malformed", self.malformed),
            ("wrong_key", self.wrong_key),
        ]
    }

    /// `kind=count` for each kind, space-separated (summary lines).
    pub fn key_values(&self) -> String {
        let kv: Vec<String> = self
            .by_kind()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        kv.join(" ")
    }
}

/// What became of one received datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rx {
    /// An authentic packet for the application.
    Packet(Packet),
    /// Authentic; send `reply[..n]` back to the datagram's sender.
    Reply(usize),
    /// Authentic, nothing to hand on (keepalive, probe answer, handshake).
    Authentic,
    /// Refused and counted.
    Refused,
}

/// Why a packet was not sealed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SendError {
    /// No session yet (handshake under way).
    NoSession,
    /// The session's counter is spent; a new handshake is under way.
    Exhausted,
    /// The packet does not fit a datagram.
    TooLong,
}

/// Source of fresh randoms for handshakes.
pub trait Entropy {
    fn fill(&mut self, buf: &mut [u8]) -> Result<(), String>;
}

/// The OS random source.
pub struct OsEntropy;

impl Entropy for OsEntropy {
    fn fill(&mut self, buf: &mut [u8]) -> Result<(), String> {
        os_random(buf).map_err(|e| e.to_string())
    }
}

struct Session {
    secret: SessionSecret,
    client_random: [u8; RANDOM_LEN],
    /// Next counter to seal with; `None` once `u64::MAX` was used.
    send_next: Option<u64>,
    window: ReplayWindow,
    last_rx_us: u64,
    last_tx_us: u64,
}

impl Session {
    fn new(secret: SessionSecret, client_random: [u8; RANDOM_LEN], first: u64, now: u64) -> Self {
        Session {
            secret,
            client_random,
            send_next: Some(first.max(1)),
            window: ReplayWindow::new(),
            last_rx_us: now,
            last_tx_us: now,
        }
    }
}

/// A handshake the server answered but the client has not yet confirmed.
struct Pending {
    session: Session,
    reply: [u8; MAX_DATAGRAM],
    reply_len: usize,
}

/// Sessions ended here, remembered so their datagrams count as stale.
const RETIRED: usize = 8;
/// Unconfirmed handshakes the server keeps (replayed `Hello`s rotate
/// through these without displacing a genuine one at once).
const PENDING: usize = 4;

/// One end of the two-site link.
pub struct Endpoint {
    role: Role,
    cfg: Config,
    psk: Psk,
    entropy: Box<dyn Entropy + Send>,
    current: Option<Session>,
    /// Client: the random of the `Hello` in flight, and when it was sent.
    hello: Option<([u8; RANDOM_LEN], Option<u64>)>,
    /// Server: answered, unconfirmed handshakes.
    pending: [Option<Pending>; PENDING],
    pending_next: usize,
    retired: [u32; RETIRED],
    retired_next: usize,
    confirm_due: bool,
    last_probe_us: Option<u64>,
    /// Send times (`t1`) of the probes not answered yet, oldest first.
    probes_out: std::collections::VecDeque<u64>,
    clock: ClockFilter,
    counters: Counters,
    notices: Vec<String>,
    wrong_key_noted: bool,
    version_noted: bool,
}

/// Where a sealed datagram's session was found.
#[derive(Clone, Copy)]
enum Slot {
    Current,
    Pending(usize),
}

impl Endpoint {
    /// A fresh endpoint with no session.
    pub fn new(role: Role, psk: Psk, cfg: Config, entropy: Box<dyn Entropy + Send>) -> Self {
        Endpoint {
            role,
            cfg,
            psk,
            entropy,
            current: None,
            hello: None,
            pending: Default::default(),
            pending_next: 0,
            retired: [0; RETIRED],
            retired_next: 0,
            confirm_due: false,
            last_probe_us: None,
            probes_out: std::collections::VecDeque::new(),
            clock: ClockFilter::new(cfg.clock_window),
            counters: Counters::default(),
            notices: Vec::new(),
            wrong_key_noted: false,
            version_noted: false,
        }
    }

    /// This end's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// Identity of the session in use, if any.
    pub fn session(&self) -> Option<u32> {
        self.current.as_ref().map(|s| s.secret.session)
    }

    /// The per-kind counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// A clock probe's answer may arrive now, so it is worth stamping on
    /// arrival: a probe is out, sent within the last second (older ones
    /// count as lost), and its answer is due (1 ms before the smallest
    /// round trip seen on; at once before any answer came back).
    pub fn probe_answer_due(&self, now_us: u64) -> bool {
        let early_us = self
            .clock
            .estimate()
            .map_or(0, |e| (e.round_trip_us as u64).saturating_sub(1000));
        self.probes_out.iter().any(|&t1| {
            let age = now_us.saturating_sub(t1);
            age >= early_us && age < 1_000_000
        })
    }

    /// The clock estimate (from this end's probes), once one came back.
    pub fn clock(&self) -> Option<Estimate> {
        self.clock.estimate()
    }

    /// Messages for the operator, each given once (a wrong key, a version
    /// mismatch, a failing random source).
    pub fn take_notices(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notices)
    }

    /// One line of link state for a status display.
    pub fn status_line(&self) -> String {
        let session = match self.session() {
            Some(id) => format!("session {id:08x}"),
            None => "no session".to_string(),
        };
        let kinds: Vec<String> = self
            .counters
            .by_kind()
            .iter()
            .map(|(k, v)| format!("{} {v}", k.replace('_', "-")))
            .collect();
        format!("{session}: {}", kinds.join(" "))
    }

    /// Take in one datagram received at `now_us`. A reply to its sender,
    /// if any, is written to `reply`.
    pub fn receive(&mut self, now_us: u64, bytes: &[u8], reply: &mut [u8]) -> Rx {
        let parts = match datagram::parse(bytes) {
            Ok(p) => p,
            Err(_) => return self.refuse(|c| &mut c.malformed),
        };
        match (parts.header.kind, self.role) {
            (Kind::Hello, Role::SlaveSite) => self.on_hello(now_us, &parts, reply),
            (Kind::HelloReply, Role::MasterSite) => self.on_hello_reply(now_us, &parts),
            (Kind::Hello | Kind::HelloReply, _) => self.refuse(|c| &mut c.malformed),
            _ => self.on_sealed(now_us, &parts, reply),
        }
    }

    fn refuse(&mut self, which: impl FnOnce(&mut Counters) -> &mut u64) -> Rx {
        *which(&mut self.counters) += 1;
        Rx::Refused
    }

    fn note(&mut self, msg: String) {
        self.notices.push(msg);
    }

    /// MAC and version of a handshake datagram; counts and notes failures.
    fn handshake_valid(&mut self, parts: &Parts<'_>) -> bool {
        if !seal::handshake_ok(&self.psk, parts.header_bytes, parts.body, parts.tag) {
            self.counters.wrong_key += 1;
            if !self.wrong_key_noted {
                self.wrong_key_noted = true;
                self.note(
                    "link: a handshake failed authentication under our key: the peer's key \
                     file differs from ours (or a stranger is sending); copy the same key file \
                     to both sites. Further ones are only counted (wrong-key)."
                        .to_string(),
                );
            }
            return false;
        }
        let version = u16::from_le_bytes([parts.body[0], parts.body[1]]);
        if version != PROTOCOL_VERSION {
            if !self.version_noted {
                self.version_noted = true;
                self.note(format!(
                    "link: the peer speaks protocol version {version}, we speak \
                     {PROTOCOL_VERSION}; run the same mmt-host release on both sites"
                ));
            }
            self.counters.malformed += 1;
            return false;
        }
        true
    }

    fn random(&mut self) -> Option<[u8; RANDOM_LEN]> {
        let mut r = [0u8; RANDOM_LEN];
        match self.entropy.fill(&mut r) {
            Ok(()) => Some(r),
            Err(e) => {
                self.note(format!("link: no handshake, the random source failed: {e}"));
                None
            }
        }
    }

    /// Server: answer a `Hello` (the same answer again if it is a resend).
    fn on_hello(&mut self, now_us: u64, parts: &Parts<'_>, reply: &mut [u8]) -> Rx {
        if !self.handshake_valid(parts) {
            return Rx::Refused;
        }
        let mut client = [0u8; RANDOM_LEN];
        client.copy_from_slice(&parts.body[2..2 + RANDOM_LEN]);
        if self
            .current
            .as_ref()
            .is_some_and(|s| s.client_random == client)
        {
            return self.refuse(|c| &mut c.replayed);
        }
        let resend = self
            .pending
            .iter()
            .flatten()
            .find(|p| p.session.client_random == client);
        if let Some(p) = resend {
            return copy_reply(&p.reply[..p.reply_len], reply);
        }
        let Some(server) = self.random() else {
            return Rx::Refused;
        };
        let secret = seal::derive_session(&self.psk, &client, &server);
        let header = Header {
            kind: Kind::HelloReply,
            direction: Direction::SlaveToMaster,
            session: secret.session,
            counter: 0,
        };
        let mut bytes = [0u8; MAX_DATAGRAM];
        let mut body = [0u8; datagram::HELLO_REPLY_BODY_LEN];
        body[..2].copy_from_slice(&PROTOCOL_VERSION.to_le_bytes());
        body[2..2 + RANDOM_LEN].copy_from_slice(&client);
        body[2 + RANDOM_LEN..].copy_from_slice(&server);
        let Some(n) = handshake_datagram(&self.psk, &header, &body, &mut bytes) else {
            return Rx::Refused;
        };
        let session = Session::new(secret, client, self.cfg.first_counter, now_us);
        self.pending[self.pending_next] = Some(Pending {
            session,
            reply: bytes,
            reply_len: n,
        });
        self.pending_next = (self.pending_next + 1) % PENDING;
        copy_reply(&bytes[..n], reply)
    }

    /// Client: take the answer to the `Hello` in flight.
    fn on_hello_reply(&mut self, now_us: u64, parts: &Parts<'_>) -> Rx {
        if !self.handshake_valid(parts) {
            return Rx::Refused;
        }
        let body = parts.body;
        let mut client = [0u8; RANDOM_LEN];
        client.copy_from_slice(&body[2..2 + RANDOM_LEN]);
        let mut server = [0u8; RANDOM_LEN];
        server.copy_from_slice(&body[2 + RANDOM_LEN..]);
        if self.hello.is_none_or(|(r, _)| r != client) {
            return self.refuse(|c| &mut c.stale);
        }
        let secret = seal::derive_session(&self.psk, &client, &server);
        if secret.session != parts.header.session {
            return self.refuse(|c| &mut c.malformed);
        }
        let session = Session::new(secret, client, self.cfg.first_counter, now_us);
        self.install(session);
        self.hello = None;
        self.confirm_due = true;
        Rx::Authentic
    }

    /// Make `session` the current one; the old one's datagrams become stale.
    fn install(&mut self, session: Session) {
        if let Some(old) = self.current.replace(session) {
            self.retired[self.retired_next] = old.secret.session;
            self.retired_next = (self.retired_next + 1) % RETIRED;
        }
        self.last_probe_us = None;
        self.counters.sessions += 1;
    }

    fn find(&self, id: u32) -> Option<Slot> {
        if self
            .current
            .as_ref()
            .is_some_and(|s| s.secret.session == id)
        {
            return Some(Slot::Current);
        }
        self.pending
            .iter()
            .position(|p| p.as_ref().is_some_and(|p| p.session.secret.session == id))
            .map(Slot::Pending)
    }

    fn slot_mut(&mut self, slot: Slot) -> Option<&mut Session> {
        match slot {
            Slot::Current => self.current.as_mut(),
            Slot::Pending(i) => self.pending[i].as_mut().map(|p| &mut p.session),
        }
    }

    /// A datagram sealed under a session key: authenticate, then the
    /// replay window, then act.
    fn on_sealed(&mut self, now_us: u64, parts: &Parts<'_>, reply: &mut [u8]) -> Rx {
        let h = parts.header;
        let Some(slot) = self.find(h.session) else {
            return if self.retired.contains(&h.session) {
                self.refuse(|c| &mut c.stale)
            } else {
                self.refuse(|c| &mut c.unauthenticated)
            };
        };
        if h.direction != self.role.direction().reverse() {
            return self.refuse(|c| &mut c.replayed);
        }
        let mut plain = [0u8; MAX_DATAGRAM];
        let Some(session) = self.slot_mut(slot) else {
            return Rx::Refused;
        };
        let opened = seal::open(
            &session.secret.cipher,
            &h,
            parts.header_bytes,
            parts.body,
            parts.tag,
            &mut plain,
        );
        let Some(text) = opened else {
            return self.refuse(|c| &mut c.tampered);
        };
        let len = text.len();
        match session.window.check(h.counter) {
            Err(Refused::Duplicate) => return self.refuse(|c| &mut c.replayed),
            Err(Refused::TooOld) => return self.refuse(|c| &mut c.stale),
            Ok(()) => {}
        }
        session.window.mark(h.counter);
        session.last_rx_us = now_us;
        if let Slot::Pending(i) = slot {
            if let Some(p) = self.pending[i].take() {
                self.install(p.session);
            }
        }
        self.act(now_us, h.kind, &plain[..len], reply)
    }

    /// Act on an authentic, new datagram's plaintext.
    fn act(&mut self, now_us: u64, kind: Kind, text: &[u8], reply: &mut [u8]) -> Rx {
        match kind {
            Kind::Data => match postcard::from_bytes::<Packet>(text) {
                Ok(p) => {
                    self.counters.accepted += 1;
                    Rx::Packet(p)
                }
                Err(_) => self.refuse(|c| &mut c.malformed),
            },
            Kind::Probe => {
                self.counters.accepted += 1;
                let mut body = [0u8; PROBE_REPLY_BODY_LEN];
                body[..8].copy_from_slice(&text[..8]);
                body[8..16].copy_from_slice(&now_us.to_le_bytes());
                body[16..].copy_from_slice(&now_us.to_le_bytes());
                match self.seal_kind(now_us, Kind::ProbeReply, &body, reply) {
                    Ok(n) => Rx::Reply(n),
                    Err(_) => Rx::Authentic,
                }
            }
            Kind::ProbeReply => {
                self.counters.accepted += 1;
                let t1 = datagram::probe_time(text, 0);
                self.probes_out.retain(|&t| t != t1);
                self.clock.push(Sample {
                    t1_us: datagram::probe_time(text, 0),
                    t2_us: datagram::probe_time(text, 1),
                    t3_us: datagram::probe_time(text, 2),
                    t4_us: now_us,
                });
                Rx::Authentic
            }
            Kind::Keepalive | Kind::Hello | Kind::HelloReply => {
                self.counters.accepted += 1;
                Rx::Authentic
            }
        }
    }

    /// Seal `packet` for the peer; returns the datagram's length in `out`.
    pub fn seal_packet(
        &mut self,
        now_us: u64,
        packet: &Packet,
        out: &mut [u8],
    ) -> Result<usize, SendError> {
        let mut body = [0u8; protocol::frame::MAX_PAYLOAD];
        let n = postcard::to_slice(packet, &mut body)
            .map_err(|_| SendError::TooLong)?
            .len();
        self.seal_kind(now_us, Kind::Data, &body[..n], out)
    }

    fn seal_kind(
        &mut self,
        now_us: u64,
        kind: Kind,
        body: &[u8],
        out: &mut [u8],
    ) -> Result<usize, SendError> {
        let direction = self.role.direction();
        let s = self.current.as_mut().ok_or(SendError::NoSession)?;
        let counter = s.send_next.ok_or(SendError::Exhausted)?;
        let header = Header {
            kind,
            direction,
            session: s.secret.session,
            counter,
        };
        let n = seal::seal(&s.secret.cipher, &header, body, out).map_err(|_| SendError::TooLong)?;
        s.send_next = counter.checked_add(1);
        s.last_tx_us = now_us;
        if s.send_next.is_none() {
            self.counters.exhausted += 1;
        }
        Ok(n)
    }

    /// The next control datagram due at `now_us` (hello, confirmation,
    /// clock probe, keepalive), written to `out`. Call until `None`.
    pub fn poll_transmit(&mut self, now_us: u64, out: &mut [u8]) -> Option<usize> {
        if self.role == Role::MasterSite {
            if let Some(n) = self.hello_due(now_us, out) {
                return Some(n);
            }
        }
        let s = self.current.as_ref()?;
        s.send_next?;
        let idle = now_us.saturating_sub(s.last_tx_us) >= self.cfg.keepalive_us;
        if std::mem::take(&mut self.confirm_due) || idle {
            return self.seal_kind(now_us, Kind::Keepalive, &[], out).ok();
        }
        let probe_due = self.cfg.probe_interval_us > 0
            && self
                .last_probe_us
                .is_none_or(|t| now_us.saturating_sub(t) >= self.cfg.probe_interval_us);
        if probe_due {
            self.last_probe_us = Some(now_us);
            // At most a second of probes is worth waiting for.
            let keep = (1_000_000 / self.cfg.probe_interval_us.max(1)) as usize + 1;
            while self.probes_out.len() >= keep {
                self.probes_out.pop_front();
            }
            self.probes_out.push_back(now_us);
            return self
                .seal_kind(now_us, Kind::Probe, &now_us.to_le_bytes(), out)
                .ok();
        }
        None
    }

    /// Client: a `Hello` if a handshake is needed and one is due.
    fn hello_due(&mut self, now_us: u64, out: &mut [u8]) -> Option<usize> {
        let needed = match &self.current {
            None => true,
            Some(s) => {
                s.send_next.is_none() || now_us.saturating_sub(s.last_rx_us) >= self.cfg.silence_us
            }
        };
        if !needed {
            return None;
        }
        let (random, sent) = match self.hello {
            Some(h) => h,
            None => (self.random()?, None),
        };
        if sent.is_some_and(|t| now_us.saturating_sub(t) < self.cfg.hello_interval_us) {
            self.hello = Some((random, sent));
            return None;
        }
        self.hello = Some((random, Some(now_us)));
        let header = Header {
            kind: Kind::Hello,
            direction: Direction::MasterToSlave,
            session: 0,
            counter: 0,
        };
        let mut body = [0u8; datagram::HELLO_BODY_LEN];
        body[..2].copy_from_slice(&PROTOCOL_VERSION.to_le_bytes());
        body[2..].copy_from_slice(&random);
        handshake_datagram(&self.psk, &header, &body, out)
    }
}

/// `header ++ body ++ MAC` into `out`; `None` if `out` is too short.
fn handshake_datagram(psk: &Psk, header: &Header, body: &[u8], out: &mut [u8]) -> Option<usize> {
    let h = header.to_bytes();
    let tag = seal::handshake_tag(psk, &h, body);
    let n = HEADER_LEN + body.len() + TAG_LEN;
    let out = out.get_mut(..n)?;
    out[..HEADER_LEN].copy_from_slice(&h);
    out[HEADER_LEN..HEADER_LEN + body.len()].copy_from_slice(body);
    out[HEADER_LEN + body.len()..].copy_from_slice(&tag);
    Some(n)
}

fn copy_reply(bytes: &[u8], reply: &mut [u8]) -> Rx {
    match reply.get_mut(..bytes.len()) {
        Some(r) => {
            r.copy_from_slice(bytes);
            Rx::Reply(bytes.len())
        }
        None => Rx::Refused,
    }
}
