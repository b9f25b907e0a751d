//! The two-site link of `mmt-host slave-site` and `master-site`: UDP
//! datagrams carrying the postcard packets, sealed with ChaCha20-Poly1305
//! under per-session keys from a Noise `IK` handshake between the two
//! sites' static key pairs; re-keyed every two minutes; an RFC 4303 replay
//! window; the RFC 5905 clock filter.
//!
//! - [`key`]: the key pair files (`keygen`, `load`);
//! - [`noise`]: the Noise pattern, prologue, `mac1` and the key split;
//! - [`handshake`]: both ends of the handshake on datagrams;
//! - [`cookie`]: the cookie reply under load;
//! - [`seal`]: nonce, AEAD seal and open;
//! - [`replay`]: the anti-replay window;
//! - [`clock`]: four-timestamp offset and round trip, filtered;
//! - [`types`]: roles, timings, counters;
//! - [`worker`]: the handshakes' Diffie-Hellman work, off the tick;
//! - [`session`]: the endpoint without I/O (sessions, counters, probes);
//! - [`udp`]: the endpoint on a UDP socket, with its receive budget;
//! - [`batch`]: many datagrams per receive call.
//!
//! The byte layout is `protocol::datagram`.

pub mod batch;
pub mod clock;
pub mod cookie;
pub mod handshake;
pub mod key;
pub mod noise;
pub mod replay;
pub mod seal;
pub mod session;
pub mod types;
pub mod udp;
pub mod worker;

pub use key::{keygen, load, KeyError, PrivateKey, PublicKey, SiteKeys, KEY_LEN};
pub use session::{Config, Counters, Endpoint, Role, Rx, SendError};
pub use udp::UdpLink;
