//! The data path's cryptography, on the layout of `protocol::datagram`:
//! every datagram but the two handshake kinds is sealed with
//! ChaCha20-Poly1305 (RFC 8439) under its direction's transport key from
//! the Noise handshake ([`super::noise`]), the header being the associated
//! data.
//!
//! Nonce (12 bytes) = direction (1) | session identity, low 3 bytes |
//! counter u64 LE. Under one key, the counter alone is unique because each
//! direction's counter only grows and the session ends before it would
//! wrap; the direction and identity bytes are extra separation.
//!
//! The AEAD is `ring`'s: its fused ChaCha20-Poly1305 costs half of what
//! the portable `chacha20poly1305` crate does on a datagram of a few dozen
//! bytes, which keeps seal plus open well under a microsecond. `ring`
//! does not wipe its keys, so [`Cipher`] wipes the key's memory itself.

use super::noise::Split;
use protocol::datagram::{Direction, Header, HEADER_LEN, MAX_DATAGRAM, TAG_LEN};
use ring::aead::{Aad, LessSafeKey, Nonce, Tag, UnboundKey, CHACHA20_POLY1305};

// The wipe in `Drop for Cipher` skips the key's own drop, which is sound
// only while it has none.
const _: () = assert!(!std::mem::needs_drop::<LessSafeKey>());

/// One direction's ChaCha20-Poly1305 key, wiped when dropped.
pub struct Cipher(std::mem::ManuallyDrop<Box<LessSafeKey>>);

impl Cipher {
    /// The cipher of a 32-byte key.
    pub fn new(key: &[u8; 32]) -> Self {
        let k = UnboundKey::new(&CHACHA20_POLY1305, key).expect("a 32-byte key");
        Cipher(std::mem::ManuallyDrop::new(Box::new(LessSafeKey::new(k))))
    }
}

impl Drop for Cipher {
    fn drop(&mut self) {
        // SAFETY: the box is taken once, here; its memory is written with
        // zeros as plain bytes and freed without reading it as a key again
        // (the key has no drop of its own, asserted above).
        unsafe {
            let b = std::mem::ManuallyDrop::take(&mut self.0);
            let p = Box::into_raw(b);
            let bytes =
                std::slice::from_raw_parts_mut(p.cast::<u8>(), std::mem::size_of::<LessSafeKey>());
            zeroize::Zeroize::zeroize(bytes);
            std::alloc::dealloc(p.cast(), std::alloc::Layout::new::<LessSafeKey>());
        }
    }
}

/// A session's two transport ciphers and its identity.
pub struct SessionSecret {
    /// Seals what this end sends.
    pub send: Cipher,
    /// Opens what the peer sends.
    pub recv: Cipher,
    pub session: u32,
}

impl SessionSecret {
    /// The ciphers of a finished handshake, for its initiator or responder.
    pub fn new(split: &Split, initiator: bool) -> Self {
        let to_r = Cipher::new(&split.to_responder);
        let to_i = Cipher::new(&split.to_initiator);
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
    cipher: &Cipher,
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
        .0
        .seal_in_place_separate_tag(Nonce::assume_unique_for_key(n), Aad::from(&*head), text)
        .map_err(|_| SealError::TooLong)?;
    tail[..TAG_LEN].copy_from_slice(tag.as_ref());
    Ok(len)
}

/// Decrypt `body` into `out` if its tag authenticates header and body;
/// returns the plaintext, or `None` on any failure.
pub fn open<'a>(
    cipher: &Cipher,
    header: &Header,
    header_bytes: &[u8],
    body: &[u8],
    tag: &[u8],
    out: &'a mut [u8],
) -> Option<&'a [u8]> {
    let plain = out.get_mut(..body.len())?;
    let tag = Tag::try_from(tag).ok()?;
    plain.copy_from_slice(body);
    let n = nonce(header.direction, header.session, header.counter);
    let opened = cipher
        .0
        .open_in_place_separate_tag(
            Nonce::assume_unique_for_key(n),
            Aad::from(header_bytes),
            tag,
            plain,
            0..,
        )
        .ok()?;
    Some(opened)
}
