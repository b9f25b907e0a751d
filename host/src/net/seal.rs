//! The cryptography of the two-site link, on the
//! layout of `protocol::datagram`:
//! - handshake datagrams are plain and carry a 16-byte keyed BLAKE2s MAC
//!   under the pre-shared key (no nonce to manage);
//! - the session key and identity are keyed BLAKE2s of both sides' fresh
//!   randoms, so each handshake gives a new key;
//! - every other datagram is sealed with ChaCha20-Poly1305 under the
//!   session key, the header being the associated data.
//!
//! Nonce (12 bytes) = direction (1) | session identity, low 3 bytes |
//! counter u64 LE. Under one session key, (direction, counter) alone is
//! unique because each direction's counter only grows and the session
//! ends before it would wrap; the identity bytes are extra separation.

use super::key::Psk;
use blake2::digest::consts::{U16, U32};
use blake2::digest::Mac;
use blake2::Blake2sMac;
use chacha20poly1305::aead::{AeadInPlace, KeyInit};
use chacha20poly1305::{ChaCha20Poly1305, Nonce, Tag};
use protocol::datagram::{Direction, Header, HEADER_LEN, MAX_DATAGRAM, RANDOM_LEN, TAG_LEN};

/// BLAKE2s personalisation strings (8 bytes), one per use.
const PERSONA_HANDSHAKE: &[u8; 8] = b"mmt-hs02";
const PERSONA_KEY: &[u8; 8] = b"mmt-sk02";
const PERSONA_ID: &[u8; 8] = b"mmt-id02";

fn mac16(psk: &Psk, persona: &[u8; 8]) -> Blake2sMac<U16> {
    // The key is 32 bytes and the persona 8: within BLAKE2s limits.
    Blake2sMac::<U16>::new_with_salt_and_personal(&psk.0, &[], persona)
        .expect("32-byte key, 8-byte persona")
}

fn mac32(psk: &Psk, persona: &[u8; 8]) -> Blake2sMac<U32> {
    Blake2sMac::<U32>::new_with_salt_and_personal(&psk.0, &[], persona)
        .expect("32-byte key, 8-byte persona")
}

/// MAC of a handshake datagram's header and body under the key file.
pub fn handshake_tag(psk: &Psk, header: &[u8], body: &[u8]) -> [u8; TAG_LEN] {
    let mut m = mac16(psk, PERSONA_HANDSHAKE);
    m.update(header);
    m.update(body);
    m.finalize().into_bytes().into()
}

/// Constant-time check of a handshake datagram's MAC.
pub fn handshake_ok(psk: &Psk, header: &[u8], body: &[u8], tag: &[u8]) -> bool {
    let mut m = mac16(psk, PERSONA_HANDSHAKE);
    m.update(header);
    m.update(body);
    m.verify_slice(tag).is_ok()
}

/// A session's key and identity, from both sides' randoms.
pub struct SessionSecret {
    pub cipher: ChaCha20Poly1305,
    pub session: u32,
}

/// Derive the session from the client's and the server's randoms. The
/// identity is never 0 (0 marks handshakes).
pub fn derive_session(
    psk: &Psk,
    client: &[u8; RANDOM_LEN],
    server: &[u8; RANDOM_LEN],
) -> SessionSecret {
    let mut k = mac32(psk, PERSONA_KEY);
    k.update(client);
    k.update(server);
    let key = k.finalize().into_bytes();
    let mut i = mac32(psk, PERSONA_ID);
    i.update(client);
    i.update(server);
    let id = i.finalize().into_bytes();
    let session = u32::from_le_bytes([id[0], id[1], id[2], id[3]]).max(1);
    SessionSecret {
        cipher: ChaCha20Poly1305::new(&key),
        session,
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
