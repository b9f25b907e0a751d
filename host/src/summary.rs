//! The exit summary ([`slave_core::log::Summary`], plain data) filled from
//! what the loops counted: the engine's links, the serial ports and the
//! pacer.

use std::time::Duration;

use slave_core::engine::{LinkStats, PeerStats};
use slave_core::log::{PeerSummary, Summary};

use crate::link::PortStats;
use crate::pacing::Pacer;

/// The engine's figures of one link, and those of its serial port when it
/// has one of this process's own.
pub fn peer_summary(p: &PeerStats, port: Option<&PortStats>) -> PeerSummary {
    PeerSummary {
        frames_in: p.frames_in,
        frames_out: p.frames_out,
        bad: p.bad(),
        lost: p.seq.lost,
        duplicates: p.seq.duplicates,
        sessions: p.sessions,
        refusals: p.refusals,
        port_errors: port.map_or(0, |s| s.errors),
        reopens: port.map_or(0, |s| s.reopens),
        tx_dropped: port.map_or(0, |s| s.tx_dropped),
    }
}

/// The exit figures of a paced engine run of `elapsed`.
pub fn run_summary(
    elapsed: Duration,
    pacer: &Pacer,
    st: &LinkStats,
    (master, slave): (PeerSummary, PeerSummary),
) -> Summary {
    let h = &pacer.lateness;
    Summary {
        elapsed_s: elapsed.as_secs_f64(),
        ticks: st.ticks,
        rate_hz: st.ticks as f64 / elapsed.as_secs_f64().max(1e-9),
        late: pacer.late,
        skipped: pacer.skipped,
        lateness_p50_us: h.percentile(0.5),
        lateness_p99_us: h.percentile(0.99),
        lateness_max_us: h.max(),
        master,
        slave,
        master_down_ticks: st.master_down_ticks,
        slave_silent_ticks: st.slave_silent_ticks,
        slave_held_ticks: st.slave_held_ticks,
        slave_samples_skipped: st.slave_samples_skipped,
        rtt_min_us: st.rtt_min_us,
        rtt_max_us: st.rtt_max_us,
        site: None,
    }
}
