//! The two-site link endpoint without I/O: the sessions, the replay
//! windows, the per-kind counters and the clock probes. Bytes and the time
//! in, bytes and packets out; the handshake is the `handshake` module, run
//! inline or on the `worker` thread, the UDP socket the `udp` module.
//!
//! The master site (initiator) starts a handshake when it has no session,
//! when the slave site has been silent for [`Config::silence_us`] (a
//! restarted server), when the session is [`Config::rekey_us`] old, or when
//! either counter passes [`Config::rekey_counter`]. Re-keying leaves no gap:
//! the initiator sends on the new session as soon as the answer arrives and
//! still accepts the old one's datagrams for [`Config::silence_us`]; the
//! responder keeps sending on its current session until the initiator's
//! first sealed datagram on the new one proves the initiator holds it, so a
//! replayed or forged `Hello` cannot cut a live link either.

use super::clock::{ClockFilter, Estimate, Sample};
use super::handshake::{mac1_check_for, Backoff, Refusal};
use super::key::{PublicKey, SiteKeys};
use super::noise::Split;
use super::replay::{Refused, ReplayWindow};
use super::seal::{self, SessionSecret};
pub use super::types::{Config, Counters, Role, Rx, SendError};
use super::worker::{Datagram, Done, Handshaker, Job};
use protocol::datagram::{self, Header, Kind, Parts, MAX_DATAGRAM, PROBE_REPLY_BODY_LEN};
use protocol::Packet;
use std::net::{SocketAddr, UdpSocket};

struct Session {
    secret: SessionSecret,
    /// Next counter to seal with; `None` once `u64::MAX` was used.
    send_next: Option<u64>,
    window: ReplayWindow,
    started_us: u64,
    last_rx_us: u64,
    last_tx_us: u64,
}

impl Session {
    fn new(split: &Split, initiator: bool, first: u64, now: u64) -> Self {
        Session {
            secret: SessionSecret::new(split, initiator),
            send_next: Some(first.max(1)),
            window: ReplayWindow::new(),
            started_us: now,
            last_rx_us: now,
            last_tx_us: now,
        }
    }

    fn id(&self) -> u32 {
        self.secret.session
    }
}

/// Sessions ended here, remembered so their datagrams count as stale.
const RETIRED: usize = 8;

/// One end of the two-site link.
pub struct Endpoint {
    role: Role,
    cfg: Config,
    local_public: PublicKey,
    /// Unix time (us) at `now_us == 0`: the handshake stamp's clock.
    wall_origin_us: u64,
    current: Option<Session>,
    /// After a re-key: the session before, receive-only, until the time.
    previous: Option<(Session, u64)>,
    /// Server: the answered, unconfirmed handshakes, oldest first (the
    /// initiator may complete any attempt still in flight).
    pending: std::collections::VecDeque<Session>,
    handshaker: Handshaker,
    /// Client: the pace of `Hello`s.
    backoff: Backoff,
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
    stranger_noted: bool,
    local_noted: bool,
}

/// Unconfirmed handshakes the server keeps: as many as the attempts the
/// initiator keeps in flight. Replayed `Hello`s never get one (stamp).
const PENDING: usize = 3;

/// Where a sealed datagram's session was found.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Slot {
    Current,
    Previous,
    Pending(usize),
}

fn unix_now_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

impl Endpoint {
    /// A fresh endpoint with no session; its stamp clock reads the system
    /// clock at `now_us == 0`.
    pub fn new(role: Role, keys: SiteKeys, cfg: Config) -> Self {
        Endpoint {
            role,
            cfg,
            local_public: keys.local_public,
            handshaker: Handshaker::inline(keys, cfg.handshakes_per_s),
            backoff: Backoff::new(cfg.hello_interval_us),
            wall_origin_us: unix_now_us(),
            current: None,
            previous: None,
            pending: std::collections::VecDeque::new(),
            retired: [0; RETIRED],
            retired_next: 0,
            confirm_due: false,
            last_probe_us: None,
            probes_out: std::collections::VecDeque::new(),
            clock: ClockFilter::new(cfg.clock_window),
            counters: Counters::default(),
            notices: Vec::new(),
            wrong_key_noted: false,
            stranger_noted: false,
            local_noted: false,
        }
    }

    /// Do the handshakes' Diffie-Hellman work on a worker thread from now
    /// on: a handshake datagram is then queued ([`Rx::Queued`]) and its
    /// outcome comes from [`Endpoint::poll_handshake`].
    /// With `socket`, the thread sends the `Cookie`s it makes itself.
    pub fn with_handshake_thread(mut self, socket: Option<UdpSocket>) -> std::io::Result<Self> {
        self.handshaker.start_worker(socket)?;
        Ok(self)
    }

    /// Set the unix time (us) at which `now_us` reads 0.
    pub fn set_wall_origin(&mut self, unix_us: u64) {
        self.wall_origin_us = unix_us;
    }

    /// This end's role.
    pub fn role(&self) -> Role {
        self.role
    }

    /// Identity of the session in use, if any.
    pub fn session(&self) -> Option<u32> {
        self.current.as_ref().map(Session::id)
    }

    /// The per-kind counters.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Count a handshake the socket's rate limit dropped unread.
    pub fn count_rate_limited(&mut self) {
        self.counters.rate_limited += 1;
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
        self.receive_from(now_us, bytes, None, reply)
    }

    /// [`Endpoint::receive`] of a datagram from `from`, where the answer
    /// to a handshake queued on the worker thread is to go.
    pub fn receive_from(
        &mut self,
        now_us: u64,
        bytes: &[u8],
        from: Option<SocketAddr>,
        reply: &mut [u8],
    ) -> Rx {
        let parts = match datagram::parse(bytes) {
            Ok(p) => p,
            Err(_) => return self.refuse(|c| &mut c.malformed),
        };
        let job = match (parts.header.kind, self.role) {
            (Kind::Hello, Role::SlaveSite) => Datagram::of(bytes).map(|hello| Job::Answer {
                now_us,
                hello,
                from,
            }),
            (Kind::HelloReply, Role::MasterSite) => {
                Datagram::of(bytes).map(|reply| Job::Take { reply })
            }
            (Kind::Cookie, Role::MasterSite) => {
                Datagram::of(bytes).map(|cookie| Job::Cookie { now_us, cookie })
            }
            (Kind::Hello | Kind::HelloReply | Kind::Cookie, _) => {
                return self.refuse(|c| &mut c.malformed)
            }
            _ => return self.on_sealed(now_us, &parts, reply),
        };
        let macs =
            parts.header.kind == Kind::Cookie || mac1_check_for(&self.local_public, &parts).is_ok();
        if !macs {
            return self.refuse_handshake(Refusal::WrongKey);
        }
        match job {
            Some(job) => self.handshake(now_us, job, reply),
            None => self.refuse(|c| &mut c.malformed),
        }
    }

    /// Hand a handshake job over; inline, act on its outcome at once.
    fn handshake(&mut self, now_us: u64, job: Job, reply: &mut [u8]) -> Rx {
        if !self.handshaker.submit(job) {
            return self.refuse(|c| &mut c.rate_limited);
        }
        if !self.handshaker.is_inline() {
            return Rx::Queued;
        }
        match self.handshaker.take() {
            Some(Done::Refused(why)) => self.refuse_handshake(why),
            Some(done) => match self.apply(now_us, done, reply) {
                Some((n, _)) => Rx::Reply(n),
                None => Rx::Authentic,
            },
            None => Rx::Refused,
        }
    }

    /// The next outcome of the handshake work: a datagram to send, its
    /// length in `out` and where to (`None`: the peer). Call until `None`.
    pub fn poll_handshake(
        &mut self,
        now_us: u64,
        out: &mut [u8],
    ) -> Option<(usize, Option<SocketAddr>)> {
        while let Some(done) = self.handshaker.take() {
            if let Some(sent) = self.apply(now_us, done, out) {
                return Some(sent);
            }
        }
        None
    }

    /// Act on one handshake outcome; a datagram to send goes to `out`.
    fn apply(
        &mut self,
        now_us: u64,
        done: Done,
        out: &mut [u8],
    ) -> Option<(usize, Option<SocketAddr>)> {
        let send = |d: &Datagram, out: &mut [u8]| {
            let b = d.as_bytes();
            out.get_mut(..b.len())?.copy_from_slice(b);
            Some(b.len())
        };
        match done {
            Done::Answered { split, reply, from } => {
                self.answered(now_us, &split);
                send(&reply, out).map(|n| (n, from))
            }
            Done::Cookie { reply, from } => {
                self.counters.rate_limited += 1;
                send(&reply, out).map(|n| (n, from))
            }
            Done::Hello(hello) => send(&hello, out).map(|n| (n, None)),
            Done::CookieTaken => {
                self.backoff.retry_now();
                None
            }
            Done::Established(split) => {
                self.established(now_us, &split);
                None
            }
            Done::Refused(why) => {
                self.refuse_handshake(why);
                None
            }
        }
    }

    fn refuse(&mut self, which: impl FnOnce(&mut Counters) -> &mut u64) -> Rx {
        *which(&mut self.counters) += 1;
        Rx::Refused
    }

    fn note(&mut self, msg: String) {
        self.notices.push(msg);
    }

    /// Count a refused handshake; tell the operator once per cause.
    fn refuse_handshake(&mut self, why: Refusal) -> Rx {
        match why {
            Refusal::WrongKey => {
                if !std::mem::replace(&mut self.wrong_key_noted, true) {
                    self.note(
                        "link: a handshake failed under our key pair: the peer was not given \
                         this site's public key (--peer-key), runs another mmt-host release, \
                         or a stranger is sending. Further ones are only counted (wrong-key)."
                            .to_string(),
                    );
                }
                self.refuse(|c| &mut c.wrong_key)
            }
            Refusal::Stranger => {
                if !std::mem::replace(&mut self.stranger_noted, true) {
                    self.note(
                        "link: a handshake came from a static key other than the configured \
                         peer's (--peer-key); refused. Further ones are only counted \
                         (wrong-key)."
                            .to_string(),
                    );
                }
                self.refuse(|c| &mut c.wrong_key)
            }
            Refusal::Replayed => self.refuse(|c| &mut c.replayed),
            Refusal::Stale => self.refuse(|c| &mut c.stale),
            Refusal::RateLimited => self.refuse(|c| &mut c.rate_limited),
            Refusal::Local => {
                if !std::mem::replace(&mut self.local_noted, true) {
                    self.note(
                        "link: a handshake could not be made here (OS random source?)".into(),
                    );
                }
                Rx::Refused
            }
        }
    }

    /// Server: a `Hello` answered; the session waits for its confirmation.
    fn answered(&mut self, now_us: u64, split: &Split) {
        let s = Session::new(split, false, self.cfg.first_counter, now_us);
        if self.pending.len() == PENDING {
            if let Some(old) = self.pending.pop_front() {
                self.retire(old.id());
            }
        }
        self.pending.push_back(s);
    }

    /// Client: the answer to a `Hello` in flight was taken.
    fn established(&mut self, now_us: u64, split: &Split) {
        let s = Session::new(split, true, self.cfg.first_counter, now_us);
        self.install(now_us, s);
        self.backoff.reset();
        self.confirm_due = true;
    }

    fn retire(&mut self, id: u32) {
        self.retired[self.retired_next] = id;
        self.retired_next = (self.retired_next + 1) % RETIRED;
    }

    /// Make `session` the current one. At the master site the one before
    /// stays receive-only for [`Config::silence_us`]: the slave site sends
    /// on it until our confirmation arrives. The slave site needs no such
    /// grace (the master site switched before confirming), so there the old
    /// session's datagrams become stale at once, as do any older ones.
    fn install(&mut self, now_us: u64, session: Session) {
        if let Some(old) = self.current.replace(session) {
            if self.role == Role::MasterSite {
                let until = now_us + self.cfg.silence_us;
                if let Some((older, _)) = self.previous.replace((old, until)) {
                    self.retire(older.id());
                }
            } else {
                self.retire(old.id());
            }
        }
        self.last_probe_us = None;
        self.counters.sessions += 1;
    }

    fn find(&mut self, now_us: u64, id: u32) -> Option<Slot> {
        if let Some((p, until)) = &self.previous {
            if now_us >= *until {
                let id = p.id();
                self.previous = None;
                self.retire(id);
            }
        }
        if self.current.as_ref().is_some_and(|s| s.id() == id) {
            Some(Slot::Current)
        } else if let Some(i) = self.pending.iter().position(|s| s.id() == id) {
            Some(Slot::Pending(i))
        } else if self.previous.as_ref().is_some_and(|(s, _)| s.id() == id) {
            Some(Slot::Previous)
        } else {
            None
        }
    }

    fn slot_mut(&mut self, slot: Slot) -> Option<&mut Session> {
        match slot {
            Slot::Current => self.current.as_mut(),
            Slot::Pending(i) => self.pending.get_mut(i),
            Slot::Previous => self.previous.as_mut().map(|(s, _)| s),
        }
    }

    /// A datagram sealed under a session key: the replay window first (no
    /// cryptography), then authenticate, then mark and act.
    fn on_sealed(&mut self, now_us: u64, parts: &Parts<'_>, reply: &mut [u8]) -> Rx {
        let h = parts.header;
        let Some(slot) = self.find(now_us, h.session) else {
            return if self.retired.contains(&h.session) {
                self.refuse(|c| &mut c.stale)
            } else {
                self.refuse(|c| &mut c.unauthenticated)
            };
        };
        if h.direction != self.role.direction().reverse() {
            return self.refuse(|c| &mut c.replayed);
        }
        let Some(session) = self.slot_mut(slot) else {
            return Rx::Refused;
        };
        match session.window.check(h.counter) {
            Err(Refused::Duplicate) => return self.refuse(|c| &mut c.replayed),
            Err(Refused::TooOld) => return self.refuse(|c| &mut c.stale),
            Ok(()) => {}
        }
        let mut plain = [0u8; MAX_DATAGRAM];
        let opened = seal::open(
            &session.secret.recv,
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
        session.window.mark(h.counter);
        session.last_rx_us = now_us;
        if let Slot::Pending(i) = slot {
            // Confirmed: the others were attempts the initiator gave up.
            let confirmed = self.pending.remove(i);
            for other in std::mem::take(&mut self.pending) {
                self.retire(other.id());
            }
            if let Some(s) = confirmed {
                self.install(now_us, s);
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
            Kind::Keepalive | Kind::Hello | Kind::HelloReply | Kind::Cookie => {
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
        let n = seal::seal(&s.secret.send, &header, body, out).map_err(|_| SendError::TooLong)?;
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

    /// Client: is a handshake needed (no session, silence, age, counters)?
    fn handshake_needed(&self, now_us: u64) -> bool {
        let Some(s) = &self.current else {
            return true;
        };
        let sent = s.send_next.is_none_or(|c| c > self.cfg.rekey_counter);
        let received = s.window.top() > self.cfg.rekey_counter;
        sent || received
            || now_us.saturating_sub(s.last_rx_us) >= self.cfg.silence_us
            || now_us.saturating_sub(s.started_us) >= self.cfg.rekey_us
    }

    /// Client: a `Hello` if a handshake is needed and one is due (on the
    /// worker thread, it comes later from [`Endpoint::poll_handshake`]).
    fn hello_due(&mut self, now_us: u64, out: &mut [u8]) -> Option<usize> {
        if !self.handshake_needed(now_us)
            || !self.backoff.due(now_us, self.cfg.hello_max_interval_us)
        {
            return None;
        }
        let wall_us = self.wall_origin_us.saturating_add(now_us);
        if !self.handshaker.submit(Job::Start { now_us, wall_us }) {
            self.refuse_handshake(Refusal::Local);
            return None;
        }
        if self.handshaker.is_inline() {
            return self.poll_handshake(now_us, out).map(|(n, _)| n);
        }
        None
    }
}
