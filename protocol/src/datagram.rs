//! Datagram layout of the two-site link: the plain wire contract, no
//! cryptography (that lives in the host: a Noise `IK` handshake, then
//! ChaCha20-Poly1305 per datagram).
//!
//! A UDP datagram is already a frame, so no COBS and no CRC:
//!
//! ```text
//! header (14 B) ++ body ++ tag (16 B)
//! header = kind u8 | direction u8 | session u32 LE | counter u64 LE
//! ```
//!
//! | kind         | body                                             | tag                         |
//! |--------------|--------------------------------------------------|-----------------------------|
//! | `Hello`      | Noise `IK` message 1 (104 B: ephemeral, static, stamp), `mac1` for the receiver (16 B) | `mac2` under a cookie, or zeros |
//! | `HelloReply` | Noise `IK` message 2 (48 B: ephemeral, empty payload)  | `mac1` for the receiver |
//! | `Cookie`     | 24-byte nonce, the encrypted 16-byte cookie      | its AEAD tag                |
//! | `Data`       | postcard [`Packet`](crate::Packet), encrypted    | AEAD under the session key  |
//! | `Keepalive`  | empty                                            | AEAD under the session key  |
//! | `Probe`      | `t1` u64 LE (us), encrypted                      | AEAD under the session key  |
//! | `ProbeReply` | `t1`, `t2`, `t3` u64 LE (us), encrypted          | AEAD under the session key  |
//!
//! `mac1` is a keyed BLAKE2s of header and Noise message under a hash of
//! the receiver's public key, checked before any Diffie-Hellman work.
//! `mac2` is a keyed BLAKE2s of everything before it under a cookie the
//! responder gave this source address; a responder over its handshake
//! budget answers a `Hello` without a valid `mac2` with a `Cookie` instead
//! (WireGuard's cookie reply). The header is the AEAD's associated data
//! (authenticated, not hidden). `Hello` and `Cookie` carry session and
//! counter 0; a `HelloReply` carries the new session's identity. Sealed
//! datagrams count from 1 in each direction, so counter 0 never appears
//! under a session key. A `HelloReply` and a `Cookie` are smaller than the
//! `Hello` they answer, so the link never amplifies.

use crate::frame::MAX_PAYLOAD;

/// Header bytes: kind, direction, session, counter.
pub const HEADER_LEN: usize = 1 + 1 + 4 + 8;
/// Authentication tag bytes (Poly1305 tag, or the handshake `mac1`).
pub const TAG_LEN: usize = 16;
/// `Hello` Noise message: `IK` message 1, a 32-byte ephemeral key, the
/// encrypted 32-byte static key and its tag, the encrypted 8-byte stamp
/// and its tag.
pub const HELLO_MESSAGE_LEN: usize = 32 + (32 + 16) + (8 + 16);
/// `Hello` body: the Noise message and `mac1` (the tag is `mac2`).
pub const HELLO_BODY_LEN: usize = HELLO_MESSAGE_LEN + TAG_LEN;
/// `Cookie` body: a 24-byte nonce and the encrypted 16-byte cookie.
pub const COOKIE_BODY_LEN: usize = 24 + 16;
/// `HelloReply` body: Noise `IK` message 2, a 32-byte ephemeral key and the
/// tag of the empty payload.
pub const HELLO_REPLY_BODY_LEN: usize = 32 + 16;
/// `Probe` body: `t1`.
pub const PROBE_BODY_LEN: usize = 8;
/// `ProbeReply` body: `t1`, `t2`, `t3`.
pub const PROBE_REPLY_BODY_LEN: usize = 3 * 8;
/// Largest datagram of any kind (a `Data` with the largest packet, or a
/// `Hello`, whichever is longer).
pub const MAX_DATAGRAM: usize = HEADER_LEN
    + if MAX_PAYLOAD > HELLO_BODY_LEN {
        MAX_PAYLOAD
    } else {
        HELLO_BODY_LEN
    }
    + TAG_LEN;

/// What a datagram carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    Hello = 1,
    HelloReply = 2,
    Data = 3,
    Keepalive = 4,
    Probe = 5,
    ProbeReply = 6,
    Cookie = 7,
}

impl Kind {
    fn from_u8(b: u8) -> Option<Kind> {
        Some(match b {
            1 => Kind::Hello,
            2 => Kind::HelloReply,
            3 => Kind::Data,
            4 => Kind::Keepalive,
            5 => Kind::Probe,
            6 => Kind::ProbeReply,
            7 => Kind::Cookie,
            _ => return None,
        })
    }

    /// The body length this kind requires, or `None` if it varies (`Data`).
    pub fn body_len(self) -> Option<usize> {
        match self {
            Kind::Hello => Some(HELLO_BODY_LEN),
            Kind::HelloReply => Some(HELLO_REPLY_BODY_LEN),
            Kind::Data => None,
            Kind::Keepalive => Some(0),
            Kind::Probe => Some(PROBE_BODY_LEN),
            Kind::ProbeReply => Some(PROBE_REPLY_BODY_LEN),
            Kind::Cookie => Some(COOKIE_BODY_LEN),
        }
    }
}

/// Which way a datagram travels; part of the nonce, so the two directions
/// of one session never share a nonce.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Direction {
    /// From the master site (haptic device) to the slave site (robot).
    MasterToSlave = 0,
    /// From the slave site to the master site.
    SlaveToMaster = 1,
}

impl Direction {
    /// The other direction.
    pub fn reverse(self) -> Direction {
        match self {
            Direction::MasterToSlave => Direction::SlaveToMaster,
            Direction::SlaveToMaster => Direction::MasterToSlave,
        }
    }
}

/// The 14 header bytes, decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    pub kind: Kind,
    pub direction: Direction,
    /// Session identity (0 on `Hello`).
    pub session: u32,
    /// Per-direction datagram counter (0 on handshakes).
    pub counter: u64,
}

/// Why bytes are no datagram (before any authentication).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DatagramError {
    /// Shorter than a header and a tag.
    TooShort,
    /// Longer than [`MAX_DATAGRAM`].
    Oversized,
    /// Unknown kind byte.
    Kind(u8),
    /// Unknown direction byte.
    Direction(u8),
    /// Body length wrong for its kind.
    BodyLength { kind: Kind, len: usize },
}

impl core::fmt::Display for DatagramError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            DatagramError::TooShort => write!(f, "datagram shorter than header and tag"),
            DatagramError::Oversized => write!(f, "datagram longer than {MAX_DATAGRAM} bytes"),
            DatagramError::Kind(k) => write!(f, "unknown datagram kind {k}"),
            DatagramError::Direction(d) => write!(f, "unknown datagram direction {d}"),
            DatagramError::BodyLength { kind, len } => {
                write!(f, "{kind:?} datagram with a {len}-byte body")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for DatagramError {}

impl Header {
    /// The header bytes (also the AEAD associated data).
    pub fn to_bytes(&self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[0] = self.kind as u8;
        b[1] = self.direction as u8;
        b[2..6].copy_from_slice(&self.session.to_le_bytes());
        b[6..14].copy_from_slice(&self.counter.to_le_bytes());
        b
    }
}

/// A datagram split into its parts; nothing is authenticated yet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parts<'a> {
    pub header: Header,
    /// The raw header bytes (associated data).
    pub header_bytes: &'a [u8],
    pub body: &'a [u8],
    pub tag: &'a [u8],
}

/// Split `bytes` into header, body and tag, checking sizes and the
/// kind's body length. Never panics.
pub fn parse(bytes: &[u8]) -> Result<Parts<'_>, DatagramError> {
    if bytes.len() < HEADER_LEN + TAG_LEN {
        return Err(DatagramError::TooShort);
    }
    if bytes.len() > MAX_DATAGRAM {
        return Err(DatagramError::Oversized);
    }
    let kind = Kind::from_u8(bytes[0]).ok_or(DatagramError::Kind(bytes[0]))?;
    let direction = match bytes[1] {
        0 => Direction::MasterToSlave,
        1 => Direction::SlaveToMaster,
        d => return Err(DatagramError::Direction(d)),
    };
    let mut session = [0u8; 4];
    session.copy_from_slice(&bytes[2..6]);
    let mut counter = [0u8; 8];
    counter.copy_from_slice(&bytes[6..14]);
    let (header_bytes, rest) = bytes.split_at(HEADER_LEN);
    let (body, tag) = rest.split_at(rest.len() - TAG_LEN);
    let len_ok = match kind.body_len() {
        Some(n) => body.len() == n,
        None => !body.is_empty(),
    };
    if !len_ok {
        return Err(DatagramError::BodyLength {
            kind,
            len: body.len(),
        });
    }
    Ok(Parts {
        header: Header {
            kind,
            direction,
            session: u32::from_le_bytes(session),
            counter: u64::from_le_bytes(counter),
        },
        header_bytes,
        body,
        tag,
    })
}

/// Read the `i`-th u64 LE of a probe body (caller checked the length).
pub fn probe_time(body: &[u8], i: usize) -> u64 {
    let mut b = [0u8; 8];
    if let Some(s) = body.get(8 * i..8 * i + 8) {
        b.copy_from_slice(s);
    }
    u64::from_le_bytes(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trips_and_parse_checks_lengths() {
        let h = Header {
            kind: Kind::Probe,
            direction: Direction::SlaveToMaster,
            session: 0xDEAD_BEEF,
            counter: u64::MAX - 1,
        };
        let mut d = [0u8; HEADER_LEN + PROBE_BODY_LEN + TAG_LEN];
        d[..HEADER_LEN].copy_from_slice(&h.to_bytes());
        let p = parse(&d).unwrap();
        assert_eq!(p.header, h);
        assert_eq!(p.body.len(), PROBE_BODY_LEN);
        assert_eq!(p.tag.len(), TAG_LEN);
        assert_eq!(
            parse(&d[..d.len() - 1]),
            Err(DatagramError::BodyLength {
                kind: Kind::Probe,
                len: PROBE_BODY_LEN - 1
            })
        );
        assert_eq!(
            parse(&d[..HEADER_LEN + TAG_LEN - 1]),
            Err(DatagramError::TooShort)
        );
        d[0] = 9;
        assert_eq!(parse(&d), Err(DatagramError::Kind(9)));
    }

    #[test]
    fn handshake_answers_are_smaller_than_the_hello() {
        let hello = HEADER_LEN + HELLO_BODY_LEN + TAG_LEN;
        assert_eq!(hello, 150);
        assert_eq!(HEADER_LEN + HELLO_REPLY_BODY_LEN + TAG_LEN, 78);
        assert_eq!(HEADER_LEN + COOKIE_BODY_LEN + TAG_LEN, 70);
        assert!(MAX_DATAGRAM >= hello);
    }
}
