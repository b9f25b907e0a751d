//! What the link endpoint shows its users: the roles, its timings, the
//! counters of received datagrams by what became of them, and the results
//! of receiving and sending.

use protocol::datagram::Direction;
use protocol::Packet;

/// Which end of the link this is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Next to the haptic device; starts handshakes.
    MasterSite,
    /// Next to the robot; answers handshakes, measures the clock.
    SlaveSite,
}

impl Role {
    pub(crate) fn direction(self) -> Direction {
        match self {
            Role::MasterSite => Direction::MasterToSlave,
            Role::SlaveSite => Direction::SlaveToMaster,
        }
    }
}

/// Timings of the link, us.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Config {
    /// Client: re-handshake after this long without an authentic datagram.
    /// Must exceed the longest round trip (2 x 500 ms in the SIL).
    pub silence_us: u64,
    /// Client: first wait for an answer before a new `Hello`; it doubles
    /// on each unanswered one, up to [`Config::hello_max_interval_us`].
    pub hello_interval_us: u64,
    /// Client: the longest wait between unanswered `Hello`s.
    pub hello_max_interval_us: u64,
    /// Client: start a new handshake once the session is this old.
    pub rekey_us: u64,
    /// Client: start a new handshake once either direction's counter
    /// passes this, long before it could wrap.
    pub rekey_counter: u64,
    /// Slave site: handshakes answered per second at most, all sources
    /// together (each costs four Diffie-Hellman operations).
    pub handshakes_per_s: u32,
    /// Send a keepalive after this long without sending anything.
    pub keepalive_us: u64,
    /// Send a clock probe this often (0: never).
    pub probe_interval_us: u64,
    /// Samples the clock filter keeps.
    pub clock_window: usize,
    /// Counter of each session's first sealed datagram. Always 1 in use;
    /// tests start near `u64::MAX` to reach the end of the range.
    pub first_counter: u64,
}

impl Config {
    /// Defaults of `role`: only the slave site probes the clock, 50 Hz
    /// over a 2 s window.
    pub fn for_role(role: Role) -> Self {
        Config {
            silence_us: 1_500_000,
            hello_interval_us: 250_000,
            hello_max_interval_us: 2_000_000,
            rekey_us: 120_000_000,
            rekey_counter: 1 << 60,
            handshakes_per_s: 5,
            keepalive_us: 100_000,
            probe_interval_us: if role == Role::SlaveSite { 20_000 } else { 0 },
            clock_window: 100,
            first_counter: 1,
        }
    }
}

/// Datagrams received, by what became of them. None but `accepted` is
/// ever acted on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Authentic and new: used.
    pub accepted: u64,
    /// Of a known session, but the tag fails: altered in flight or forged.
    pub tampered: u64,
    /// Authentic but seen before (or reflected back at us).
    pub replayed: u64,
    /// Of an ended session, below the replay window, or a handshake
    /// answer to a `Hello` no longer in flight.
    pub stale: u64,
    /// Of no session known here: cannot be authenticated.
    pub unauthenticated: u64,
    /// Not a datagram of this protocol (size, kind, body).
    pub malformed: u64,
    /// Handshakes not meant for us (`mac1` fails), not from the configured
    /// peer's static key, or failing the Noise handshake.
    pub wrong_key: u64,
    /// Handshakes dropped unread by the rate limit.
    pub rate_limited: u64,
    /// Sessions established (client) or confirmed (server); every one
    /// after the first is a re-key.
    pub sessions: u64,
    /// Sessions ended because their counter was spent.
    pub exhausted: u64,
}

impl Counters {
    /// The datagrams received, by kind, in the order every report uses.
    pub fn by_kind(&self) -> [(&'static str, u64); 7] {
        [
            ("accepted", self.accepted),
            ("tampered", self.tampered),
            ("replayed", self.replayed),
            ("stale", self.stale),
            ("unauthenticated", self.unauthenticated),
            ("malformed", self.malformed),
            ("wrong_key", self.wrong_key),
        ]
    }

    /// `kind=count` for each kind, space-separated (summary lines).
    pub fn key_values(&self) -> String {
        let kv: Vec<String> = self
            .by_kind()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        kv.join(" ")
    }
}

/// What became of one received datagram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rx {
    /// An authentic packet for the application.
    Packet(Packet),
    /// Authentic; send `reply[..n]` back to the datagram's sender.
    Reply(usize),
    /// Authentic, nothing to hand on (keepalive, probe answer, handshake).
    Authentic,
    /// Refused and counted.
    Refused,
    /// A handshake handed to the worker thread; what comes of it comes
    /// from `Endpoint::poll_handshake`.
    Queued,
}

/// Why a packet was not sealed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SendError {
    /// No session yet (handshake under way).
    NoSession,
    /// The session's counter is spent; a new handshake is under way.
    Exhausted,
    /// The packet does not fit a datagram.
    TooLong,
}
