//! What a real-time run measures on its links: a decoder tapping each
//! direction, and the figures (counts, timing spreads).

use protocol::frame::Decoder;
use protocol::seq::SeqTracker;
use protocol::Packet;
use serde::Serialize;

use crate::link::{FrameMeter, PerDir};

/// A decoder watching one direction (after its fault stage), for counts,
/// frame sizes and timestamps.
#[derive(Debug, Default)]
pub(super) struct Tap {
    decoder: Decoder,
    pub meter: FrameMeter,
    pub seq: SeqTracker,
}

impl Tap {
    pub fn feed(&mut self, bytes: &[u8], mut f: impl FnMut(&Packet)) {
        for &b in bytes {
            self.meter.feed_byte(b);
            if let Some(Ok(p)) = self.decoder.push(b) {
                if let Some(s) = p.periodic_seq() {
                    self.seq.observe(s);
                }
                f(&p);
            }
        }
    }
}

/// Percentiles of a set of microsecond values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Spread {
    pub count: usize,
    pub p50_us: Option<f64>,
    pub p99_us: Option<f64>,
    pub max_us: Option<f64>,
}

impl Spread {
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let pct = |p: f64| -> Option<f64> {
            if v.is_empty() {
                return None;
            }
            let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
            Some(v[rank - 1])
        };
        Self {
            count: v.len(),
            p50_us: pct(0.5),
            p99_us: pct(0.99),
            max_us: v.last().copied(),
        }
    }
}

/// Frame counts of one direction of one link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct DirFigures {
    /// Frames the sender wrote (before the fault stage).
    pub sent: u64,
    /// Frames the receiver decoded as valid.
    pub received: u64,
    /// Refused frames counted by the receiver's decoder.
    pub bad: u64,
    /// Sequence gaps of periodic packets seen by the receiver.
    pub lost: u64,
}

/// Link figures of a real-time run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LinkFigures {
    /// Frame counts per direction (`up`, `down`, `slave_up`, `slave_down`).
    #[serde(flatten)]
    pub dirs: PerDir<DirFigures>,
    /// Lateness of the boards' 1 kHz ticks against their absolute deadlines.
    pub tick_lateness: Spread,
    pub ticks: u64,
    /// Ticks more than `host::pacing::LATE_US` late.
    pub late_ticks: u64,
    /// Deadlines given up after falling far behind.
    pub skipped_ticks: u64,
    /// mmt-host's own tick lateness (first process), us.
    pub host_lateness_p50_us: Option<f64>,
    pub host_lateness_p99_us: Option<f64>,
    pub host_lateness_max_us: Option<f64>,
    /// Master board -> host -> master board on the wall clock, from
    /// `HostToMaster.t_echo_us` (the board tick that wrote the echoed
    /// packet), minus the configured delays: board write to board decode.
    pub round_trip: Spread,
    /// One-way legs of that round trip, split where the host's reply
    /// reaches the board's line. Every 10th tick the loop spins
    /// on the lines for the rest of the tick and stamps the arrival of the
    /// host's next frame, so each probe yields one sample of each leg.
    ///
    /// Up: master board write to the arrival of the host reply echoing it,
    /// minus the configured delays (the host's wait for its own tick and
    /// its processing included).
    pub up_one_way: Spread,
    /// Down: arrival of a `HostToMaster` on the board's line to its decode
    /// in a board tick (the wait for the board tick, plus any injected
    /// delay or jitter).
    pub down_one_way: Spread,
    /// The same for `SlaveCommand` on the slave board's line.
    pub slave_down_one_way: Spread,
    /// Bytes dropped because a pty would not take them.
    pub pty_tx_dropped: u64,
    pub pty_errors: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Spread::of(&v);
        assert_eq!(
            (s.p50_us, s.p99_us, s.max_us),
            (Some(50.0), Some(99.0), Some(100.0))
        );
        assert_eq!(Spread::of(&[]).p50_us, None);
    }
}
