//! The two-site link of `mmt-host slave-site` and `master-site`: UDP datagrams carrying the
//! postcard packets, sealed with ChaCha20-Poly1305 under a per-session key
//! derived from a pre-shared key file and a handshake with fresh randoms
//! from both ends; an RFC 4303 replay window; the RFC 5905 clock filter.
//!
//! - [`key`]: the key file (`keygen`, `load`);
//! - [`seal`]: MAC, key derivation, nonce, AEAD seal and open;
//! - [`replay`]: the anti-replay window;
//! - [`clock`]: four-timestamp offset and round trip, filtered;
//! - [`session`]: the endpoint without I/O (handshake, counters, probes);
//! - [`udp`]: the endpoint on a UDP socket.
//!
//! The byte layout is `protocol::datagram`.

pub mod clock;
pub mod key;
pub mod replay;
pub mod seal;
pub mod session;
pub mod udp;

pub use key::{keygen, load, KeyError, Psk, KEY_LEN};
pub use session::{Config, Counters, Endpoint, Entropy, OsEntropy, Role, Rx, SendError};
pub use udp::UdpLink;
