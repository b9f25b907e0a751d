//! The cookie reply of WireGuard (Donenfeld, *WireGuard: Next Generation
//! Kernel Network Tunnel*, section 5.4.7): a slave site over its handshake
//! budget does no Diffie-Hellman work for a `Hello` unless its `mac2`
//! proves that the sender can receive at its source address. Otherwise it
//! answers with a `Cookie` (70 B, smaller than the 150-B `Hello`): a keyed
//! hash of the source address under a secret that changes every two
//! minutes, encrypted (XChaCha20-Poly1305, random 24-byte nonce) under a
//! key derived from the slave site's public key, with the `Hello`'s `mac1`
//! as associated data, so only the sender of that `Hello` can use it. The
//! master site keys its next `Hello`'s `mac2` with the cookie; a forged
//! source address never sees one.

use super::key::PublicKey;
use blake2::digest::consts::U16;
use blake2::digest::Mac;
use blake2::{Blake2s256, Blake2sMac, Digest};
use chacha20poly1305::aead::{AeadInPlace, KeyInit};
use chacha20poly1305::{Key, Tag, XChaCha20Poly1305, XNonce};
use protocol::datagram::{Direction, Header, Kind, Parts, HEADER_LEN, TAG_LEN};
use std::net::{IpAddr, SocketAddr};
use zeroize::Zeroizing;

/// Bytes of a cookie.
pub const COOKIE_LEN: usize = 16;
/// The responder's secret is replaced this often, and the initiator uses a
/// cookie for this long after it came, us.
pub const LIFETIME_US: u64 = 120_000_000;
const NONCE_LEN: usize = 24;

fn keyed(key: &[u8], parts: &[&[u8]]) -> [u8; TAG_LEN] {
    let mut m = <Blake2sMac<U16> as Mac>::new_from_slice(key).expect("key of 16 or 32 bytes");
    for p in parts {
        m.update(p);
    }
    m.finalize().into_bytes().into()
}

/// `mac2` of a `Hello`'s header and body (Noise message and `mac1`).
pub fn mac2(cookie: &[u8; COOKIE_LEN], header: &[u8], body: &[u8]) -> [u8; TAG_LEN] {
    keyed(cookie, &[header, body])
}

fn cookie_cipher(responder: &PublicKey) -> XChaCha20Poly1305 {
    let mut h = Blake2s256::new();
    h.update(b"cookie--");
    h.update(responder.0);
    let key = Zeroizing::new(<[u8; 32]>::from(h.finalize()));
    XChaCha20Poly1305::new(Key::from_slice(&key[..]))
}

/// The address bytes a cookie is bound to: IP and port.
fn address(from: SocketAddr) -> Vec<u8> {
    let mut b = match from.ip() {
        IpAddr::V4(ip) => ip.octets().to_vec(),
        IpAddr::V6(ip) => ip.octets().to_vec(),
    };
    b.extend_from_slice(&from.port().to_le_bytes());
    b
}

/// The slave site's cookie secret and its age.
#[derive(Default)]
pub struct CookieJar {
    secret: Zeroizing<[u8; 32]>,
    born_us: Option<u64>,
}

impl CookieJar {
    /// The cookie of `from` at `now_us`; `None` if no secret could be made.
    fn cookie(&mut self, now_us: u64, from: SocketAddr) -> Option<[u8; COOKIE_LEN]> {
        let stale = self
            .born_us
            .is_none_or(|t| now_us.saturating_sub(t) >= LIFETIME_US);
        if stale {
            getrandom::getrandom(&mut self.secret[..]).ok()?;
            self.born_us = Some(now_us);
        }
        Some(keyed(&self.secret[..], &[&address(from)]))
    }

    /// Does a `Hello`'s `mac2` carry `from`'s current cookie?
    pub fn mac2_ok(&mut self, now_us: u64, from: SocketAddr, parts: &Parts<'_>) -> bool {
        let Some(cookie) = self.cookie(now_us, from) else {
            return false;
        };
        let mut m = <Blake2sMac<U16> as Mac>::new_from_slice(&cookie).expect("16-byte key");
        m.update(parts.header_bytes);
        m.update(parts.body);
        // Constant time, as the MAC check compares.
        m.verify_slice(parts.tag).is_ok()
    }

    /// The `Cookie` answering a `Hello` from `from` whose `mac1` is
    /// `mac1`, sealed for the initiator, in `out`; its length.
    pub fn reply(
        &mut self,
        now_us: u64,
        from: SocketAddr,
        ours: &PublicKey,
        mac1: &[u8],
        out: &mut [u8],
    ) -> Option<usize> {
        let mut cookie = self.cookie(now_us, from)?;
        let mut nonce = [0u8; NONCE_LEN];
        getrandom::getrandom(&mut nonce).ok()?;
        let tag = cookie_cipher(ours)
            .encrypt_in_place_detached(XNonce::from_slice(&nonce), mac1, &mut cookie)
            .ok()?;
        let header = Header {
            kind: Kind::Cookie,
            direction: Direction::SlaveToMaster,
            session: 0,
            counter: 0,
        };
        let n = HEADER_LEN + NONCE_LEN + COOKIE_LEN + TAG_LEN;
        let out = out.get_mut(..n)?;
        out[..HEADER_LEN].copy_from_slice(&header.to_bytes());
        out[HEADER_LEN..HEADER_LEN + NONCE_LEN].copy_from_slice(&nonce);
        out[HEADER_LEN + NONCE_LEN..n - TAG_LEN].copy_from_slice(&cookie);
        out[n - TAG_LEN..].copy_from_slice(&tag);
        Some(n)
    }
}

/// Master site: the cookie in a `Cookie` from `responder` answering the
/// `Hello` whose `mac1` is `mac1`, if it is one.
pub fn open(responder: &PublicKey, parts: &Parts<'_>, mac1: &[u8]) -> Option<[u8; COOKIE_LEN]> {
    let (nonce, sealed) = parts.body.split_at(NONCE_LEN);
    let mut cookie: [u8; COOKIE_LEN] = sealed.try_into().ok()?;
    cookie_cipher(responder)
        .decrypt_in_place_detached(
            XNonce::from_slice(nonce),
            mac1,
            &mut cookie,
            Tag::from_slice(parts.tag),
        )
        .ok()?;
    Some(cookie)
}
