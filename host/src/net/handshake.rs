//! Both ends of the Noise `IK` handshake of [`super::noise`] on the
//! datagram layout of `protocol::datagram`, without I/O: the master site
//! (initiator) sends `Hello`, the slave site (responder) answers
//! `HelloReply`; each finished handshake yields a [`Split`] for a new
//! session.
//!
//! The responder checks the cheap things first: `mac1` (one keyed hash),
//! then `mac2` or its handshake budget (a token bucket over all sources;
//! spent, a `Hello` without a valid `mac2` gets a `Cookie`, see
//! [`super::cookie`]), and only then the Diffie-Hellman work; then the initiator's static key against
//! the configured peer's, and the stamp against the newest accepted.
//! The initiator starts each attempt afresh (new ephemeral key, new stamp)
//! and waits twice as long after each unanswered one ([`Backoff`]).
//! Everything here but `mac1` and [`Backoff`] is Diffie-Hellman work, run
//! by the `worker` module off the real-time path.

use super::cookie::{self, CookieJar, COOKIE_LEN};
use super::key::{PublicKey, SiteKeys};
use super::noise::{self, Split, INIT_LEN, RESPONSE_LEN, STAMP_LEN};
use protocol::datagram::{
    Direction, Header, Kind, Parts, HEADER_LEN, HELLO_MESSAGE_LEN, HELLO_REPLY_BODY_LEN, TAG_LEN,
};
use snow::HandshakeState;
use std::collections::VecDeque;
use std::net::SocketAddr;

const _: () = assert!(INIT_LEN == HELLO_MESSAGE_LEN && RESPONSE_LEN == HELLO_REPLY_BODY_LEN);

/// Why a handshake datagram was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Not meant for our key, or failing the Noise handshake.
    WrongKey,
    /// A valid handshake from a static key other than the configured peer's.
    Stranger,
    /// A first message not newer than the newest accepted.
    Replayed,
    /// An answer to no attempt in flight.
    Stale,
    /// Over the handshake budget: dropped unread.
    RateLimited,
    /// The local side failed (randomness, buffer).
    Local,
}

/// `header ++ message ++ mac1(receiver)` into `out`, and for a `Hello`
/// `++ mac2` (under `cookie`, zeros without one); its length.
fn datagram(
    receiver: &PublicKey,
    header: &Header,
    message: &[u8],
    cookie: Option<&[u8; COOKIE_LEN]>,
    out: &mut [u8],
) -> Option<usize> {
    let h = header.to_bytes();
    let hello = header.kind == Kind::Hello;
    let body_len = message.len() + if hello { TAG_LEN } else { 0 };
    let n = HEADER_LEN + body_len + TAG_LEN;
    let out = out.get_mut(..n)?;
    out[..HEADER_LEN].copy_from_slice(&h);
    out[HEADER_LEN..HEADER_LEN + message.len()].copy_from_slice(message);
    let mac1 = noise::mac1(receiver, &h, message);
    out[HEADER_LEN + message.len()..HEADER_LEN + message.len() + TAG_LEN].copy_from_slice(&mac1);
    if hello {
        let mac2 = cookie.map_or([0; TAG_LEN], |c| {
            cookie::mac2(c, &h, &out[HEADER_LEN..HEADER_LEN + body_len])
        });
        out[n - TAG_LEN..].copy_from_slice(&mac2);
    }
    Some(n)
}

/// A handshake datagram's Noise message and `mac1`: a `Hello` carries
/// `mac1` at the end of its body (its tag is `mac2`), a `HelloReply` as its
/// tag.
pub fn message_and_mac1<'a>(parts: &Parts<'a>) -> (&'a [u8], &'a [u8]) {
    if parts.header.kind == Kind::Hello {
        parts.body.split_at(parts.body.len() - TAG_LEN)
    } else {
        (parts.body, parts.tag)
    }
}

/// Token bucket: `per_s` tokens a second, at most `per_s` stored.
#[derive(Debug, Clone, Copy)]
pub struct Bucket {
    per_s: u32,
    tokens_e6: u64,
    last_us: u64,
}

impl Bucket {
    pub fn new(per_s: u32, now_us: u64) -> Self {
        Bucket {
            per_s,
            tokens_e6: per_s as u64 * 1_000_000,
            last_us: now_us,
        }
    }

    /// Take one token if there is one.
    pub fn take(&mut self, now_us: u64) -> bool {
        let cap = self.per_s as u64 * 1_000_000;
        let dt = now_us.saturating_sub(self.last_us);
        self.last_us = now_us.max(self.last_us);
        self.tokens_e6 = cap.min(
            self.tokens_e6
                .saturating_add(dt.saturating_mul(self.per_s as u64)),
        );
        if self.tokens_e6 >= 1_000_000 {
            self.tokens_e6 -= 1_000_000;
            true
        } else {
            false
        }
    }
}

/// What the responder made of a `Hello`.
pub enum Answer {
    /// A new, unconfirmed session and the `HelloReply` (its length).
    Session(Split, usize),
    /// Over budget without a valid `mac2`: the `Cookie` (its length).
    Cookie(usize),
}

/// The slave site's side.
pub struct Responder {
    newest_stamp_us: u64,
    budget: Bucket,
    cookies: CookieJar,
}

impl Responder {
    pub fn new(handshakes_per_s: u32) -> Self {
        Responder {
            newest_stamp_us: 0,
            budget: Bucket::new(handshakes_per_s, 0),
            cookies: CookieJar::default(),
        }
    }

    /// Answer a `Hello` from `from`: a `HelloReply` for a new session or,
    /// over the handshake budget, a `Cookie`, in `out`. A `Hello` whose
    /// `mac2` carries `from`'s cookie is answered whatever the budget (the
    /// per-source limit still holds it).
    pub fn answer(
        &mut self,
        keys: &SiteKeys,
        now_us: u64,
        parts: &Parts<'_>,
        from: Option<SocketAddr>,
        out: &mut [u8],
    ) -> Result<Answer, Refusal> {
        mac1_check(keys, parts)?;
        let proven = from.is_some_and(|f| self.cookies.mac2_ok(now_us, f, parts));
        if !proven && !self.budget.take(now_us) {
            let (_, mac1) = message_and_mac1(parts);
            return match from {
                Some(f) => self
                    .cookies
                    .reply(now_us, f, &keys.local_public, mac1, out)
                    .map(Answer::Cookie)
                    .ok_or(Refusal::Local),
                None => Err(Refusal::RateLimited),
            };
        }
        let (message, _) = message_and_mac1(parts);
        let mut hs = noise::responder(&keys.local).map_err(|_| Refusal::Local)?;
        let mut stamp = [0u8; STAMP_LEN + 16];
        let n = hs
            .read_message(message, &mut stamp)
            .map_err(|_| Refusal::WrongKey)?;
        if hs.get_remote_static() != Some(&keys.peer.0[..]) {
            return Err(Refusal::Stranger);
        }
        if n != STAMP_LEN {
            return Err(Refusal::WrongKey);
        }
        let stamp_us = u64::from_le_bytes(stamp[..STAMP_LEN].try_into().expect("8 bytes"));
        if stamp_us <= self.newest_stamp_us {
            return Err(Refusal::Replayed);
        }
        self.newest_stamp_us = stamp_us;
        let mut body = [0u8; RESPONSE_LEN];
        hs.write_message(&[], &mut body)
            .map_err(|_| Refusal::Local)?;
        let split = noise::split(hs);
        let header = Header {
            kind: Kind::HelloReply,
            direction: Direction::SlaveToMaster,
            session: split.session,
            counter: 0,
        };
        let n = datagram(&keys.peer, &header, &body, None, out).ok_or(Refusal::Local)?;
        Ok(Answer::Session(split, n))
    }
}

/// Attempts whose answer is still awaited (an answer may be overtaken by
/// the next attempt on a long round trip).
const IN_FLIGHT: usize = 3;

/// An attempt in flight: its state and its `Hello`'s `mac1` (a `Cookie`
/// answering it must carry it); `None` once a cookie was taken for it.
struct Attempt {
    state: HandshakeState,
    mac1: Option<[u8; TAG_LEN]>,
}

/// The master site's side: the attempts in flight, the newest stamp, and
/// the slave site's latest cookie with the time it came.
pub struct Initiator {
    in_flight: VecDeque<Attempt>,
    last_stamp_us: u64,
    cookie: Option<([u8; COOKIE_LEN], u64)>,
}

impl Default for Initiator {
    fn default() -> Self {
        Self::new()
    }
}

impl Initiator {
    pub fn new() -> Self {
        Initiator {
            in_flight: VecDeque::new(),
            last_stamp_us: 0,
            cookie: None,
        }
    }

    /// A new attempt at `now_us`: its `Hello`, stamped `wall_us` (or just
    /// after the last stamp), with `mac2` under a cookie younger than
    /// [`cookie::LIFETIME_US`], in `out`.
    pub fn start(
        &mut self,
        keys: &SiteKeys,
        now_us: u64,
        wall_us: u64,
        out: &mut [u8],
    ) -> Result<usize, Refusal> {
        let mut hs = noise::initiator(&keys.local, &keys.peer).map_err(|_| Refusal::Local)?;
        let stamp_us = wall_us.max(self.last_stamp_us + 1);
        self.last_stamp_us = stamp_us;
        let mut body = [0u8; INIT_LEN];
        hs.write_message(&stamp_us.to_le_bytes(), &mut body)
            .map_err(|_| Refusal::Local)?;
        let header = Header {
            kind: Kind::Hello,
            direction: Direction::MasterToSlave,
            session: 0,
            counter: 0,
        };
        let cookie = self
            .cookie
            .as_ref()
            .filter(|(_, t)| now_us.saturating_sub(*t) < cookie::LIFETIME_US)
            .map(|(c, _)| c);
        let n = datagram(&keys.peer, &header, &body, cookie, out).ok_or(Refusal::Local)?;
        let mut mac1 = [0u8; TAG_LEN];
        mac1.copy_from_slice(&out[HEADER_LEN + INIT_LEN..HEADER_LEN + INIT_LEN + TAG_LEN]);
        if self.in_flight.len() == IN_FLIGHT {
            self.in_flight.pop_front();
        }
        self.in_flight.push_back(Attempt {
            state: hs,
            mac1: Some(mac1),
        });
        Ok(n)
    }

    /// Take a `Cookie` received at `now_us` if it answers an attempt in
    /// flight (once per attempt); the next `Hello` carries its `mac2`.
    pub fn take_cookie(
        &mut self,
        keys: &SiteKeys,
        now_us: u64,
        parts: &Parts<'_>,
    ) -> Result<(), Refusal> {
        for a in self.in_flight.iter_mut().rev() {
            let Some(mac1) = a.mac1 else { continue };
            if let Some(c) = cookie::open(&keys.peer, parts, &mac1) {
                a.mac1 = None;
                self.cookie = Some((c, now_us));
                return Ok(());
            }
        }
        Err(Refusal::Stale)
    }

    /// Take a `HelloReply`: the new session if it answers an attempt in
    /// flight (the other attempts are then forgotten).
    pub fn take_reply(&mut self, keys: &SiteKeys, parts: &Parts<'_>) -> Result<Split, Refusal> {
        mac1_check(keys, parts)?;
        if self.in_flight.is_empty() {
            return Err(Refusal::Stale);
        }
        // A failed read leaves the state as it was (snow restores it), so
        // each attempt can be tried in turn, newest first.
        let mut payload = [0u8; 16];
        let found = (0..self.in_flight.len()).rev().find(|&i| {
            self.in_flight[i]
                .state
                .read_message(parts.body, &mut payload)
                .is_ok()
        });
        let Some(i) = found else {
            return Err(Refusal::Stale);
        };
        let a = self.in_flight.remove(i).expect("index found above");
        let split = noise::split(a.state);
        if split.session != parts.header.session {
            return Err(Refusal::WrongKey);
        }
        self.in_flight.clear();
        Ok(split)
    }
}

/// The master site's pace of attempts: the wait after an unanswered
/// `Hello` doubles, up to a longest wait; a session resets it.
pub struct Backoff {
    last_sent_us: Option<u64>,
    wait_us: u64,
    first_wait_us: u64,
}

impl Backoff {
    pub fn new(first_wait_us: u64) -> Self {
        Backoff {
            last_sent_us: None,
            wait_us: first_wait_us,
            first_wait_us,
        }
    }

    /// Is an attempt due at `now_us`? If so, it counts as made now.
    pub fn due(&mut self, now_us: u64, max_wait_us: u64) -> bool {
        if let Some(t) = self.last_sent_us {
            if now_us.saturating_sub(t) < self.wait_us {
                return false;
            }
            self.wait_us = (self.wait_us * 2).min(max_wait_us);
        }
        self.last_sent_us = Some(now_us);
        true
    }

    /// A session came of it: the next wait starts short again.
    pub fn reset(&mut self) {
        self.last_sent_us = None;
        self.wait_us = self.first_wait_us;
    }

    /// A cookie came: the next attempt, which can prove its address, is
    /// due at once; the wait after it stays as long as it was.
    pub fn retry_now(&mut self) {
        self.last_sent_us = None;
    }
}

/// The cheap check before any Diffie-Hellman work: the datagram's `mac1`
/// under this site's public key, which only a sender that knows it can make.
pub fn mac1_check(keys: &SiteKeys, parts: &Parts<'_>) -> Result<(), Refusal> {
    mac1_check_for(&keys.local_public, parts)
}

/// [`mac1_check`] with only the public key at hand.
pub fn mac1_check_for(ours: &PublicKey, parts: &Parts<'_>) -> Result<(), Refusal> {
    let (message, mac1) = message_and_mac1(parts);
    if noise::mac1_ok(ours, parts.header_bytes, message, mac1) {
        Ok(())
    } else {
        Err(Refusal::WrongKey)
    }
}
