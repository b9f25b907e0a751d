//! Session and handshake: which `Hello` opened the
//! session, the safe state after a version mismatch, and the in-order
//! filter of received `HostToMaster` packets.

use super::params::SessionParams;
use protocol::seq::{SeqEvent, SeqTracker};
use protocol::{DeviceKind, HelloAck, HostToMaster, Packet, PROTOCOL_VERSION};

/// Firmware version reported in the `HelloAck`, major * 256 + minor.
pub const FIRMWARE_VERSION: u16 = 0x0100;

/// Period of `Status{SafeState}` while safe, and the shortest interval
/// between two `Status{ForceLimit}`, us.
pub(crate) const STATUS_PERIOD_US: u32 = 1_000_000;

/// An echo older than this is from before the session: no round trip.
const RTT_MAX_US: u32 = 10_000_000;

/// The handshake's answer.
pub(crate) fn hello_ack(device_id: u32, accepted: bool) -> Packet {
    Packet::HelloAck(HelloAck {
        version: PROTOCOL_VERSION,
        device: DeviceKind::Master,
        device_id,
        firmware: FIRMWARE_VERSION,
        accepted,
    })
}

/// The session and the host packets received in it.
#[derive(Debug, Clone)]
pub(crate) struct Session {
    params: Option<SessionParams>,
    safe: bool,
    safe_status_t_us: u32,
    rx_seq: SeqTracker,
    /// The newest in-order `HostToMaster`, applied at the next tick.
    pending: Option<HostToMaster>,
    rtt_us: Option<u32>,
    rx_applied: u32,
    rx_dropped: u32,
}

impl Session {
    pub fn new() -> Self {
        Self {
            params: None,
            safe: false,
            safe_status_t_us: 0,
            rx_seq: SeqTracker::new(),
            pending: None,
            rtt_us: None,
            rx_applied: 0,
            rx_dropped: 0,
        }
    }

    /// The open session's parameters.
    #[inline]
    pub fn params(&self) -> Option<SessionParams> {
        self.params
    }

    /// A `Hello` with our version: a new session, sequence numbers restart.
    pub fn open(&mut self, params: SessionParams) {
        self.params = Some(params);
        self.safe = false;
        self.rx_seq.reset();
        self.pending = None;
        self.rtt_us = None;
    }

    /// A version mismatch: no session until a `Hello` with our version.
    pub fn enter_safe(&mut self, now_us: u32) {
        self.safe = true;
        self.params = None;
        self.pending = None;
        self.safe_status_t_us = now_us;
    }

    /// True once a second while safe (time for `Status{SafeState}`).
    pub fn safe_status_due(&mut self, now_us: u32) -> bool {
        let due = self.safe && now_us.wrapping_sub(self.safe_status_t_us) >= STATUS_PERIOD_US;
        if due {
            self.safe_status_t_us = now_us;
        }
        due
    }

    /// A `HostToMaster` at `now_us`; true if it is in order (it is kept
    /// for the next tick), false if stale, a duplicate, or outside a
    /// session.
    pub fn receive(&mut self, now_us: u32, h: HostToMaster) -> bool {
        if self.params.is_none() {
            return false;
        }
        match self.rx_seq.observe(h.seq) {
            SeqEvent::InOrder | SeqEvent::Gap { .. } => {
                self.pending = Some(h);
                let rtt = now_us.wrapping_sub(h.t_echo_us) & protocol::ECHO_MASK;
                self.rtt_us = (rtt < RTT_MAX_US).then_some(rtt);
                true
            }
            SeqEvent::Duplicate | SeqEvent::Stale => {
                self.rx_dropped = self.rx_dropped.saturating_add(1);
                false
            }
        }
    }

    /// The packet to apply this tick, counted as applied.
    #[inline]
    pub fn take_pending(&mut self) -> Option<HostToMaster> {
        let h = self.pending.take()?;
        self.rx_applied = self.rx_applied.saturating_add(1);
        Some(h)
    }

    pub fn safe(&self) -> bool {
        self.safe
    }

    pub fn rtt_us(&self) -> Option<u32> {
        self.rtt_us
    }

    /// Host packets applied, stale or duplicate dropped, seq gaps.
    pub fn rx_counters(&self) -> (u32, u32, u32) {
        (self.rx_applied, self.rx_dropped, self.rx_seq.stats().lost)
    }
}
