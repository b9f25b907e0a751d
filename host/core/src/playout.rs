//! De-jittered arrival of the master's packets (a playout clock).
//!
//! The master stamps every packet with its own clock (`t_master_us`, one
//! tick apart). The transport does not keep that spacing: a USB serial
//! port, a busy PC or a network hands packets over late and then several
//! at once. Timed by arrival, the delay line then gives the slave a task
//! that stalls for a tick and jumps two the next, a staircase of one
//! tick's travel that the slave's motion shaping reads as a change of the
//! hand's speed and answers with its full acceleration, back and forth.
//!
//! [`Playout`] maps each stamp onto the host clock through the smallest
//! transit seen (arrival minus stamp): the packet counts as sent at
//! `stamp + smallest transit`, never after it arrived. The delay line then
//! releases one packet per master tick, as the master made them. The
//! transit in use falls at once to a smaller one and otherwise changes
//! only once per [`WINDOW_PACKETS`], to the smallest of that window (a
//! master clock slower than the host's, a transit that grew): a mapping
//! that moved by microseconds every packet would move the release times
//! back and forth across the host's ticks (a host that reads its ports at
//! its tick sees every arrival on that grid) and bring the staircase back.
//! A stamp more than [`MAX_EARLY_US`] before its arrival (a master clock
//! that jumped) starts the mapping again from that packet. With no
//! artificial delay a packet is still acted on when it arrives: only
//! jitter shorter than the delay is taken out.

/// Packets between two updates of the transit in use (1 s at 1 kHz): a
/// master clock 100 ppm slow (a crystal's tolerance) moves it by 100 us.
pub const WINDOW_PACKETS: u32 = 1_000;
/// A packet counts as sent at most this long before it arrived, us;
/// beyond, the mapping starts again from it.
pub const MAX_EARLY_US: i64 = 50_000;

/// The master clock mapped onto the host clock.
#[derive(Debug, Clone, Default)]
pub struct Playout {
    /// Last stamp seen, us (wraps).
    last_stamp_us: Option<u32>,
    /// That stamp unwrapped, counted from the first one, us.
    stamp_us: i64,
    /// Transit in use (arrival minus unwrapped stamp), us.
    transit_us: i64,
    /// Smallest transit of the current window, us, and its packets so far.
    window_min_us: i64,
    window_packets: u32,
}

impl Playout {
    /// Forget the master's clock (a new session may restart it).
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Host time (us) at which the packet stamped `stamp_us` that arrived
    /// at `arrival_us` counts as sent: at most its arrival, and later than
    /// the previous packet's by its stamp's advance (less than that only
    /// when the mapping starts again).
    pub fn sent_us(&mut self, arrival_us: u64, stamp_us: u32) -> u64 {
        let arrival = i64::try_from(arrival_us).unwrap_or(i64::MAX);
        let Some(last) = self.last_stamp_us else {
            return self.restart(arrival, stamp_us);
        };
        // Stamps a few ticks apart: the wrapped difference is the advance.
        self.stamp_us += i64::from(stamp_us.wrapping_sub(last) as i32);
        self.last_stamp_us = Some(stamp_us);
        let transit = arrival - self.stamp_us;
        if transit - self.transit_us > MAX_EARLY_US {
            return self.restart(arrival, stamp_us);
        }
        self.transit_us = self.transit_us.min(transit);
        self.window_min_us = self.window_min_us.min(transit);
        self.window_packets += 1;
        let sent = (self.stamp_us + self.transit_us).max(0) as u64;
        if self.window_packets >= WINDOW_PACKETS {
            self.transit_us = self.window_min_us;
            self.window_min_us = i64::MAX;
            self.window_packets = 0;
        }
        sent
    }

    fn restart(&mut self, arrival: i64, stamp_us: u32) -> u64 {
        self.last_stamp_us = Some(stamp_us);
        self.stamp_us = 0;
        self.transit_us = arrival;
        self.window_min_us = arrival;
        self.window_packets = 1;
        arrival.max(0) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stamps one tick apart; arrivals held back and handed over in
    /// bunches of three (every third at its time, two late by 2 and 1 ms).
    fn bunched(n: u32, base_us: u64) -> Vec<(u64, u32)> {
        (0..n)
            .map(|k| {
                let bunch_end = (k / 3) * 3 + 2;
                (base_us + u64::from(bunch_end) * 1_000, 5_000 + k * 1_000)
            })
            .collect()
    }

    #[test]
    fn bunched_packets_count_as_sent_one_tick_apart() {
        let mut p = Playout::default();
        // The first bunch sets the transit too high; the first packet to
        // arrive on time brings it down to the true one for good.
        let sent: Vec<u64> = bunched(30, 100_000)
            .into_iter()
            .map(|(a, s)| p.sent_us(a, s))
            .collect();
        for w in sent[2..].windows(2) {
            assert_eq!(w[1] - w[0], 1_000, "{sent:?}");
        }
        for ((a, _), s) in bunched(30, 100_000).into_iter().zip(&sent) {
            assert!(*s <= a, "sent {s} after arriving {a}");
        }
    }

    #[test]
    fn a_slower_master_clock_is_followed() {
        // The master's tick is 1000.5 host us (500 ppm slow) and every
        // arrival is on time: the mapping lags by a window at most, so none
        // counts as sent more than two windows' drift before it arrived,
        // and it moves at most once a window.
        let mut p = Playout::default();
        let (mut worst, mut moves, mut last_lead) = (0, 0, 0);
        for k in 0..20_000u64 {
            let arrival = 1_000 + k * 1_000 + k / 2;
            let sent = p.sent_us(arrival, (k * 1_000) as u32);
            assert!(sent <= arrival);
            let lead = arrival - sent;
            worst = worst.max(lead);
            if lead < last_lead {
                moves += 1;
            }
            last_lead = lead;
        }
        let drift = u64::from(WINDOW_PACKETS) / 2;
        assert!(worst <= 2 * drift, "{worst} us early");
        assert!(
            (1..=20_000 / WINDOW_PACKETS).contains(&moves),
            "{moves} moves"
        );
    }

    #[test]
    fn the_stamp_wraps_without_a_jump() {
        let mut p = Playout::default();
        let start = u32::MAX - 2_500;
        let mut prev = None;
        for k in 0..6u32 {
            let sent = p.sent_us(10_000 + u64::from(k) * 1_000, start.wrapping_add(k * 1_000));
            if let Some(prev) = prev {
                assert_eq!(sent - prev, 1_000);
            }
            prev = Some(sent);
        }
    }

    #[test]
    fn a_master_clock_that_jumps_back_starts_the_mapping_again() {
        let mut p = Playout::default();
        for k in 0..10u32 {
            p.sent_us(1_000 + u64::from(k) * 1_000, 900_000 + k * 1_000);
        }
        // The board restarted its clock without a new session: its stamps
        // are 900 ms behind; the packet counts as sent when it arrived.
        assert_eq!(p.sent_us(11_000, 0), 11_000);
        assert_eq!(p.sent_us(12_000, 1_000), 12_000);
    }
}
