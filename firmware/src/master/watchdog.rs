//! Link watchdog: `watchdog` without a valid `HostToMaster` fades the
//! architecture's force out over the watchdog fade
//! (`SessionParams::watchdog_fade`); when
//! packets resume it fades back in from wherever the fade had got to, so
//! neither edge steps the force.

use crate::fixed::{Ramp, ONE_Q30};

/// A linear fade of a Q30 gain toward 0 or 1, started at `t0_us` from
/// `g0_q30`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fade {
    g0_q30: i32,
    t0_us: u32,
    up: bool,
}

impl Fade {
    pub const fn at(g0_q30: i32, t0_us: u32, up: bool) -> Self {
        Self { g0_q30, t0_us, up }
    }

    /// The gain at `now_us`, Q30.
    #[inline]
    pub fn gain_q30(&self, now_us: u32, ramp: &Ramp) -> i32 {
        let s = ramp.progress(now_us.wrapping_sub(self.t0_us));
        if self.up {
            self.g0_q30.saturating_add(s).min(ONE_Q30)
        } else {
            self.g0_q30.saturating_sub(s).max(0)
        }
    }
}

/// What [`LinkWatchdog::on_tick`] saw happen this tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LinkEvent {
    None,
    /// Packets resumed after a trip.
    Recovered,
    /// No packet for `watchdog_us`: the force starts fading out.
    TimedOut,
}

/// The watchdog's state and its fade of the architecture's force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkWatchdog {
    /// Arrival of the newest applied `HostToMaster`, us.
    last_rx_us: u32,
    link_up: bool,
    tripped: bool,
    gain: Fade,
}

impl LinkWatchdog {
    /// Down and at zero gain: a new session's force fades in from its first
    /// `HostToMaster`.
    pub const fn new(now_us: u32) -> Self {
        Self {
            last_rx_us: 0,
            link_up: false,
            tripped: false,
            gain: Fade::at(0, now_us, false),
        }
    }

    /// A new session: down, at zero gain.
    pub fn restart(&mut self, now_us: u32) {
        self.link_up = false;
        self.tripped = false;
        self.gain = Fade::at(0, now_us, false);
    }

    /// A valid `HostToMaster` arrived at `now_us`.
    pub fn heard(&mut self, now_us: u32) {
        self.last_rx_us = now_us;
    }

    /// Once per tick: `applied` says whether a host packet was applied.
    pub fn on_tick(&mut self, now_us: u32, applied: bool, wd_us: u32, fade: &Ramp) -> LinkEvent {
        if applied {
            if self.link_up {
                return LinkEvent::None;
            }
            self.link_up = true;
            self.gain = Fade::at(self.gain_q30(now_us, fade), now_us, true);
            if self.tripped {
                self.tripped = false;
                return LinkEvent::Recovered;
            }
        } else if self.link_up && now_us.wrapping_sub(self.last_rx_us) > wd_us {
            self.link_up = false;
            self.tripped = true;
            self.gain = Fade::at(self.gain_q30(now_us, fade), now_us, false);
            return LinkEvent::TimedOut;
        }
        LinkEvent::None
    }

    /// The force gain now, Q30.
    #[inline]
    pub fn gain_q30(&self, now_us: u32, fade: &Ramp) -> i32 {
        self.gain.gain_q30(now_us, fade)
    }

    /// Full gain from `now_us` (the model was re-introduced at the hand).
    pub fn restore_full(&mut self, now_us: u32) {
        self.gain = Fade::at(ONE_Q30, now_us, true);
    }

    pub fn tripped(&self) -> bool {
        self.tripped
    }
}
