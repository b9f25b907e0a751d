//! The session handshake: Noise `IK` (Perrin, *The Noise Protocol
//! Framework*, revision 34, section 7.5) over Curve25519, ChaCha20-Poly1305
//! and BLAKE2s, through the `snow` crate: the pattern and suite WireGuard
//! uses (Donenfeld, *WireGuard: Next Generation Kernel Network Tunnel*,
//! section 5).
//!
//! Why `IK` and not `XX`: each site is configured with its one peer's
//! public key, which is what `IK` assumes of the initiator (the master
//! site) and lets the handshake finish in one round trip; the initiator's
//! static key travels encrypted and is authenticated by the first message,
//! so the responder can refuse a stranger before it answers. `XX` learns
//! both static keys during the handshake, costs an extra message and suits
//! peers that do not know each other beforehand, which ours always do.
//! Both messages give forward secrecy through the ephemeral keys.
//!
//! The prologue binds the protocol version and the roles, so a handshake
//! between releases or with the roles swapped fails. The first message's
//! payload is the initiator's wall-clock time (unix us, u64 LE): the
//! responder refuses any not later than the newest it accepted, so a
//! captured first message cannot be replayed (WireGuard's TAI64N stamp).
//!
//! Before any Diffie-Hellman work, each handshake datagram must carry
//! `mac1`: a keyed BLAKE2s of header and body under a key derived from the
//! receiver's public key (WireGuard section 5.4.4), so a sender that does
//! not even know whom it talks to costs one hash.

use super::key::{PrivateKey, PublicKey, KEY_LEN};
use blake2::digest::consts::U16;
use blake2::digest::Mac;
use blake2::{Blake2s256, Blake2sMac, Digest};
use protocol::datagram::TAG_LEN;
use protocol::PROTOCOL_VERSION;
use snow::{Builder, HandshakeState};
use zeroize::Zeroizing;

/// The Noise protocol name.
pub const PATTERN: &str = "Noise_IK_25519_ChaChaPoly_BLAKE2s";
/// Bytes of the first message's payload: the initiator's unix time, us.
pub const STAMP_LEN: usize = 8;
/// Bytes of the first message: ephemeral, encrypted static, encrypted stamp.
pub const INIT_LEN: usize = KEY_LEN + (KEY_LEN + TAG_LEN) + (STAMP_LEN + TAG_LEN);
/// Bytes of the second message: ephemeral, encrypted empty payload.
pub const RESPONSE_LEN: usize = KEY_LEN + TAG_LEN;

fn params() -> snow::params::NoiseParams {
    PATTERN.parse().expect("a valid Noise protocol name")
}

/// Protocol, version and roles, hashed into the handshake by both ends.
pub fn prologue() -> Vec<u8> {
    let mut p = b"mmt two-site link, protocol version ".to_vec();
    p.extend_from_slice(&PROTOCOL_VERSION.to_le_bytes());
    p.extend_from_slice(b", initiator master site, responder slave site");
    p
}

/// The master site's side of one handshake.
pub fn initiator(local: &PrivateKey, peer: &PublicKey) -> Result<HandshakeState, snow::Error> {
    Builder::new(params())
        .local_private_key(&local.0[..])
        .remote_public_key(&peer.0)
        .prologue(&prologue())
        .build_initiator()
}

/// The slave site's side of one handshake.
pub fn responder(local: &PrivateKey) -> Result<HandshakeState, snow::Error> {
    Builder::new(params())
        .local_private_key(&local.0[..])
        .prologue(&prologue())
        .build_responder()
}

/// The raw transport keys of a finished handshake: initiator to
/// responder, responder to initiator; and the session identity (never 0),
/// from the handshake hash both ends share.
pub struct Split {
    pub to_responder: Zeroizing<[u8; KEY_LEN]>,
    pub to_initiator: Zeroizing<[u8; KEY_LEN]>,
    pub session: u32,
}

/// Split a finished handshake into the data path's keys. The keys feed
/// this crate's own ChaCha20-Poly1305 so the datagram header stays the
/// associated data and the counter stays the nonce.
pub fn split(mut hs: HandshakeState) -> Split {
    let h = hs.get_handshake_hash();
    let session = u32::from_le_bytes([h[0], h[1], h[2], h[3]]).max(1);
    let (a, b) = hs.dangerously_get_raw_split();
    Split {
        to_responder: Zeroizing::new(a),
        to_initiator: Zeroizing::new(b),
        session,
    }
}

fn mac1_key(receiver: &PublicKey) -> Zeroizing<[u8; 32]> {
    let mut h = Blake2s256::new();
    h.update(b"mac1----");
    h.update(receiver.0);
    Zeroizing::new(h.finalize().into())
}

/// `mac1` of a handshake datagram's header and body, for `receiver`.
pub fn mac1(receiver: &PublicKey, header: &[u8], body: &[u8]) -> [u8; TAG_LEN] {
    let key = mac1_key(receiver);
    let mut m = <Blake2sMac<U16> as Mac>::new_from_slice(&key[..]).expect("32-byte key");
    m.update(header);
    m.update(body);
    m.finalize().into_bytes().into()
}

/// Constant-time check of `mac1` under our own public key.
pub fn mac1_ok(ours: &PublicKey, header: &[u8], body: &[u8], tag: &[u8]) -> bool {
    let key = mac1_key(ours);
    let mut m = <Blake2sMac<U16> as Mac>::new_from_slice(&key[..]).expect("32-byte key");
    m.update(header);
    m.update(body);
    m.verify_slice(tag).is_ok()
}
