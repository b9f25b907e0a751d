//! Both ends of the Noise `IK` handshake of [`super::noise`] on the
//! datagram layout of `protocol::datagram`, without I/O: the master site
//! (initiator) sends `Hello`, the slave site (responder) answers
//! `HelloReply`; each finished handshake yields a [`Split`] for a new
//! session.
//!
//! The responder checks the cheap things first: `mac1` (one keyed hash),
//! then its handshake budget (a token bucket over all sources), and only
//! then the Diffie-Hellman work; then the initiator's static key against
//! the configured peer's, and the stamp against the newest accepted.
//! The initiator starts each attempt afresh (new ephemeral key, new stamp)
//! and waits twice as long after each unanswered one ([`Backoff`]).
//! Everything here but `mac1` and [`Backoff`] is Diffie-Hellman work, run
//! by the `worker` module off the real-time path.

use super::key::{PublicKey, SiteKeys};
use super::noise::{self, Split, INIT_LEN, RESPONSE_LEN, STAMP_LEN};
use protocol::datagram::{
    Direction, Header, Kind, Parts, HEADER_LEN, HELLO_BODY_LEN, HELLO_REPLY_BODY_LEN, TAG_LEN,
};
use snow::HandshakeState;
use std::collections::VecDeque;

const _: () = assert!(INIT_LEN == HELLO_BODY_LEN && RESPONSE_LEN == HELLO_REPLY_BODY_LEN);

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

/// `header ++ body ++ mac1(receiver)` into `out`.
fn datagram(keys_peer: &PublicKey, header: &Header, body: &[u8], out: &mut [u8]) -> Option<usize> {
    let h = header.to_bytes();
    let n = HEADER_LEN + body.len() + TAG_LEN;
    let out = out.get_mut(..n)?;
    out[..HEADER_LEN].copy_from_slice(&h);
    out[HEADER_LEN..HEADER_LEN + body.len()].copy_from_slice(body);
    let tag = noise::mac1(keys_peer, &h, body);
    out[HEADER_LEN + body.len()..].copy_from_slice(&tag);
    Some(n)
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

/// The slave site's side.
pub struct Responder {
    newest_stamp_us: u64,
    budget: Bucket,
}

impl Responder {
    pub fn new(handshakes_per_s: u32) -> Self {
        Responder {
            newest_stamp_us: 0,
            budget: Bucket::new(handshakes_per_s, 0),
        }
    }

    /// Answer a `Hello`: the new session and the `HelloReply` in `out`.
    pub fn answer(
        &mut self,
        keys: &SiteKeys,
        now_us: u64,
        parts: &Parts<'_>,
        out: &mut [u8],
    ) -> Result<(Split, usize), Refusal> {
        mac1_check(keys, parts)?;
        if !self.budget.take(now_us) {
            return Err(Refusal::RateLimited);
        }
        let mut hs = noise::responder(&keys.local).map_err(|_| Refusal::Local)?;
        let mut stamp = [0u8; STAMP_LEN + 16];
        let n = hs
            .read_message(parts.body, &mut stamp)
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
        let n = datagram(&keys.peer, &header, &body, out).ok_or(Refusal::Local)?;
        Ok((split, n))
    }
}

/// Attempts whose answer is still awaited (an answer may be overtaken by
/// the next attempt on a long round trip).
const IN_FLIGHT: usize = 3;

/// The master site's side: the attempts in flight and the newest stamp.
pub struct Initiator {
    in_flight: VecDeque<HandshakeState>,
    last_stamp_us: u64,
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
        }
    }

    /// A new attempt: its `Hello`, stamped `wall_us` (or just after the
    /// last stamp), in `out`.
    pub fn start(
        &mut self,
        keys: &SiteKeys,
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
        let n = datagram(&keys.peer, &header, &body, out).ok_or(Refusal::Local)?;
        if self.in_flight.len() == IN_FLIGHT {
            self.in_flight.pop_front();
        }
        self.in_flight.push_back(hs);
        Ok(n)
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
                .read_message(parts.body, &mut payload)
                .is_ok()
        });
        let Some(i) = found else {
            return Err(Refusal::Stale);
        };
        let hs = self.in_flight.remove(i).expect("index found above");
        let split = noise::split(hs);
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
}

/// The cheap check before any Diffie-Hellman work: the datagram's `mac1`
/// under this site's public key, which only a sender that knows it can make.
pub fn mac1_check(keys: &SiteKeys, parts: &Parts<'_>) -> Result<(), Refusal> {
    mac1_check_for(&keys.local_public, parts)
}

/// [`mac1_check`] with only the public key at hand.
pub fn mac1_check_for(ours: &PublicKey, parts: &Parts<'_>) -> Result<(), Refusal> {
    if noise::mac1_ok(ours, parts.header_bytes, parts.body, parts.tag) {
        Ok(())
    } else {
        Err(Refusal::WrongKey)
    }
}
