//! Where a loop's rows go besides the CSV logs: the `--mcap` recording and
//! the `--foxglove` live view, each fed without waiting.

use std::path::Path;

use super::LiveServer;
use crate::mcap::rows::{HostRecorder, Row};
use crate::pacing::ThreadPolicy;

/// The recording and the live view of one loop (either or both may be
/// off), their threads run as background work
/// ([`ThreadPolicy::Background`]): a tap that falls behind drops rows,
/// the loop never waits and is not delayed by them.
pub struct Taps {
    mcap: Option<HostRecorder>,
    live: Option<LiveServer>,
}

impl Taps {
    /// Start what the flags ask for: `--mcap FILE`, `--foxglove ADDR:PORT`.
    pub fn start(mcap: Option<&Path>, foxglove: Option<&str>) -> Result<Self, String> {
        let live = LiveServer::start(foxglove, ThreadPolicy::Background)?;
        if let Some(l) = &live {
            eprintln!(
                "mmt-host: live view (Foxglove WebSocket) on ws://{}",
                l.local_addr()
            );
        }
        Ok(Self {
            mcap: HostRecorder::start(mcap, ThreadPolicy::Background)?,
            live,
        })
    }

    /// Whether any tap is on (the loop builds rows only for these then).
    pub fn is_on(&self) -> bool {
        self.mcap.is_some() || self.live.is_some()
    }

    /// Hand `row` to each tap; never waits.
    pub fn push(&mut self, row: Row) {
        if let Some(r) = &mut self.mcap {
            r.push(row);
        }
        if let Some(l) = &mut self.live {
            l.push(row);
        }
    }

    /// Close the recording and stop serving, saying so after `who:`.
    pub fn finish(self, who: &str) -> Result<(), String> {
        if let Some(l) = self.live {
            l.finish(who);
        }
        self.mcap.map_or(Ok(()), |r| r.finish(who))
    }
}
