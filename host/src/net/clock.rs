//! Clock offset and round trip by the four-timestamp method (RFC 5905
//! section 8), with the clock filter of its section 10: of the recent
//! samples, trust the one with the smallest round trip (least queueing).
//!
//! A sample: the client sends at `t1` (client clock), the server receives
//! at `t2` and replies at `t3` (server clock), the client receives at `t4`.
//! offset `theta = ((t2 - t1) + (t3 - t4)) / 2` (server clock minus
//! client clock), round trip `delta = (t4 - t1) - (t3 - t2)`.
//!
//! What is observable: the round trip and the offset *plus half the delay
//! asymmetry* `(d_out - d_back) / 2`. No two-clock method can split a
//! constant asymmetry from an offset; the one-way delays reported here are
//! therefore each half the best round trip plus the variation since then,
//! which is observed per direction.

use std::collections::VecDeque;

/// One exchange's four timestamps, microseconds on each side's own clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    pub t1_us: u64,
    pub t2_us: u64,
    pub t3_us: u64,
    pub t4_us: u64,
}

fn diff(a: u64, b: u64) -> i64 {
    a.wrapping_sub(b) as i64
}

impl Sample {
    /// Offset `theta` (server minus client clock), us.
    pub fn offset_us(&self) -> f64 {
        // In f64: two i64 differences of crafted stamps could overflow i64.
        (diff(self.t2_us, self.t1_us) as f64 + diff(self.t3_us, self.t4_us) as f64) / 2.0
    }

    /// Round trip `delta`, us (server dwell time excluded).
    pub fn round_trip_us(&self) -> i64 {
        diff(self.t4_us, self.t1_us).saturating_sub(diff(self.t3_us, self.t2_us))
    }
}

/// The filter's view of the link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Offset of the least-delayed recent sample, us.
    pub offset_us: f64,
    /// Its round trip, us.
    pub round_trip_us: f64,
    /// Round trip of the newest sample, us.
    pub last_round_trip_us: f64,
    /// Client-to-server delay of the newest sample on the filtered offset, us.
    pub delay_out_us: f64,
    /// Server-to-client delay of the newest sample on the filtered offset, us.
    pub delay_back_us: f64,
    /// RMS offset difference of the window from the chosen sample (RFC 5905
    /// peer jitter), us.
    pub jitter_us: f64,
    /// Samples in the window.
    pub samples: usize,
}

/// The last `capacity` samples and the estimate drawn from them.
#[derive(Debug, Clone)]
pub struct ClockFilter {
    window: VecDeque<Sample>,
    capacity: usize,
    rejected: u64,
}

impl ClockFilter {
    /// A filter over the last `capacity` samples (at least 1; RFC 5905
    /// uses 8, more rides out longer congestion).
    pub fn new(capacity: usize) -> Self {
        ClockFilter {
            window: VecDeque::with_capacity(capacity.max(1)),
            capacity: capacity.max(1),
            rejected: 0,
        }
    }

    /// Add a sample; one with a negative round trip (a clock stepped
    /// between stamps) is dropped and counted.
    pub fn push(&mut self, s: Sample) {
        if s.round_trip_us() < 0 {
            self.rejected += 1;
            return;
        }
        if self.window.len() == self.capacity {
            self.window.pop_front();
        }
        self.window.push_back(s);
    }

    /// Samples dropped for a negative round trip.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The estimate, once one sample is in.
    pub fn estimate(&self) -> Option<Estimate> {
        let best = self.window.iter().min_by_key(|s| s.round_trip_us())?;
        let last = self.window.back()?;
        let theta = best.offset_us();
        let n = self.window.len();
        let sq: f64 = self
            .window
            .iter()
            .map(|s| (s.offset_us() - theta).powi(2))
            .sum();
        let jitter = if n > 1 {
            (sq / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        Some(Estimate {
            offset_us: theta,
            round_trip_us: best.round_trip_us() as f64,
            last_round_trip_us: last.round_trip_us() as f64,
            delay_out_us: diff(last.t2_us, last.t1_us) as f64 - theta,
            delay_back_us: diff(last.t4_us, last.t3_us) as f64 + theta,
            jitter_us: jitter,
            samples: n,
        })
    }
}
