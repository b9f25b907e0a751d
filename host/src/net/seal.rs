//! The data path's cryptography, on the layout of `protocol::datagram`:
//! every datagram but the two handshake kinds is sealed with
//! ChaCha20-Poly1305 under its direction's transport key from the Noise
//! handshake ([`super::noise`]), the header being the associated data.
//!
//! Nonce (12 bytes) = direction (1) | session identity, low 3 bytes |
//! counter u64 LE. Under one key, the counter alone is unique because each
//! direction's counter only grows and the session ends before it would
//! wrap; the direction and identity bytes are extra separation.

use super::noise::Split;
use chacha20poly1305::aead::{AeadInPlace, KeyInit};
use chacha20poly1305::{ChaCha20Poly1305, Key, Nonce, Tag};
use protocol::datagram::{Direction, Header, HEADER_LEN, MAX_DATAGRAM, TAG_LEN};

/// A session's two transport ciphers and its identity. The ciphers wipe
/// their keys when dropped.
pub struct SessionSecret {
    /// Seals what this end sends.
    pub send: ChaCha20Poly1305,
    /// Opens what the peer sends.
    pub recv: ChaCha20Poly1305,
    pub session: u32,
}

impl SessionSecret {
    /// The ciphers of a finished handshake, for its initiator or responder.
    pub fn new(split: &Split, initiator: bool) -> Self {
        let to_r = ChaCha20Poly1305::new(Key::from_slice(&split.to_responder[..]));
        let to_i = ChaCha20Poly1305::new(Key::from_slice(&split.to_initiator[..]));
        let (send, recv) = if initiator {
            (to_r, to_i)
        } else {
            (to_i, to_r)
        };
        SessionSecret {
            send,
            recv,
            session: split.session,
        }
    }
}

/// The 12-byte AEAD nonce of one datagram.
pub fn nonce(direction: Direction, session: u32, counter: u64) -> [u8; 12] {
    let mut n = [0u8; 12];
    n[0] = direction as u8;
    n[1..4].copy_from_slice(&session.to_le_bytes()[..3]);
    n[4..12].copy_from_slice(&counter.to_le_bytes());
    n
}

/// Why a datagram could not be sealed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SealError {
    /// Header, body and tag exceed [`MAX_DATAGRAM`] or the output buffer.
    TooLong,
}

/// Write `header ++ encrypt(body) ++ tag` into `out`; returns its length.
pub fn seal(
    cipher: &ChaCha20Poly1305,
    header: &Header,
    body: &[u8],
    out: &mut [u8],
) -> Result<usize, SealError> {
    let len = HEADER_LEN + body.len() + TAG_LEN;
    if len > MAX_DATAGRAM || len > out.len() {
        return Err(SealError::TooLong);
    }
    let (head, rest) = out.split_at_mut(HEADER_LEN);
    head.copy_from_slice(&header.to_bytes());
    let (text, tail) = rest.split_at_mut(body.len());
    text.copy_from_slice(body);
    let n = nonce(header.direction, header.session, header.counter);
    let tag = cipher
        .encrypt_in_place_detached(Nonce::from_slice(&n), head, text)
        .map_err(|_| SealError::TooLong)?;
    tail[..TAG_LEN].copy_from_slice(&tag);
    Ok(len)
}

/// Decrypt `body` into `out` if its tag authenticates header and body;
/// returns the plaintext, or `None` on any failure.
pub fn open<'a>(
    cipher: &ChaCha20Poly1305,
    header: &Header,
    header_bytes: &[u8],
    body: &[u8],
    tag: &[u8],
    out: &'a mut [u8],
) -> Option<&'a [u8]> {
    let plain = out.get_mut(..body.len())?;
    if tag.len() != TAG_LEN {
        return None;
    }
    plain.copy_from_slice(body);
    let n = nonce(header.direction, header.session, header.counter);
    cipher
        .decrypt_in_place_detached(
            Nonce::from_slice(&n),
            header_bytes,
            plain,
            Tag::from_slice(tag),
        )
        .ok()?;
    Some(plain)
}
