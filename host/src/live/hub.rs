//! The live view's hub, on its own thread: it takes the loop's rows from
//! the bounded queue, splits them into the recording's channels
//! ([`crate::mcap::split`]), adds the 3-D scene every
//! [`SCENE_EVERY_ROWS`] host rows, and queues each message for every
//! viewer without waiting (a full viewer queue drops the message for that
//! viewer).

use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;
use std::time::Duration;

use slave_core::log::{LogRow, MasterLogRow};

use super::client::Out;
use super::protocol::{advertise, server_info, LiveChannel};
use super::scene;
use crate::mcap::rows::{Row, HOST, MASTER};
use crate::mcap::split::{row_object, ChannelSpec, Splitter};

/// How long the hub sleeps when the loop's queue is empty.
const POLL: Duration = Duration::from_millis(5);

/// The scene's rate: one per this many 1 kHz host rows (50 Hz).
pub const SCENE_EVERY_ROWS: u64 = 20;

/// What the hub did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct HubStats {
    pub viewers: u64,
    /// Messages dropped for viewers whose queue was full.
    pub dropped_for_viewers: u64,
}

/// A stream's splitter and the live ids of its channels.
struct Stream {
    split: Splitter,
    ids: Vec<u32>,
}

pub struct Hub {
    streams: [Stream; 2],
    channels: Vec<LiveChannel>,
    viewers: Vec<SyncSender<Out>>,
    host_rows: u64,
    stats: HubStats,
}

/// The scene's channel (id 1).
fn scene_channel() -> LiveChannel {
    LiveChannel {
        id: 1,
        spec: ChannelSpec {
            topic: scene::TOPIC.to_string(),
            schema_name: scene::SCHEMA_NAME.to_string(),
            schema: scene::schema(),
            kind: "scene",
            row: HOST.row,
            columns: Vec::new(),
        },
    }
}

impl Hub {
    pub fn new() -> Result<Self, String> {
        let stream = |split| Stream {
            split,
            ids: Vec::new(),
        };
        Ok(Self {
            streams: [
                stream(Splitter::new::<LogRow>(&HOST)?),
                stream(Splitter::new::<MasterLogRow>(&MASTER)?),
            ],
            channels: vec![scene_channel()],
            viewers: Vec::new(),
            host_rows: 0,
            stats: HubStats::default(),
        })
    }

    /// Queue `m` for every viewer; a viewer gone is forgotten.
    fn broadcast(&mut self, m: &Out) {
        let mut dropped = 0;
        self.viewers.retain(|v| match v.try_send(m.clone()) {
            Ok(()) => true,
            Err(TrySendError::Full(_)) => {
                dropped += 1;
                true
            }
            Err(TrySendError::Disconnected(_)) => false,
        });
        self.stats.dropped_for_viewers += dropped;
    }

    fn welcome(&mut self, v: SyncSender<Out>) {
        let hello = [server_info("mmt-host"), advertise(&self.channels)];
        if hello
            .into_iter()
            .all(|t| v.try_send(Out::Text(Arc::new(t))).is_ok())
        {
            self.viewers.push(v);
            self.stats.viewers += 1;
        }
    }

    fn row(&mut self, row: Row) {
        let (s, map) = match row {
            Row::Host(r) => (0, row_object(&r)),
            Row::Master(r) => (1, row_object(&r)),
        };
        let Ok(map) = map else { return };
        let split = self.streams[s].split.split(&map);
        let specs = self.streams[s].split.channels();
        if self.streams[s].ids.len() < specs.len() {
            let new: Vec<LiveChannel> = specs[self.streams[s].ids.len()..]
                .iter()
                .enumerate()
                .map(|(i, spec)| LiveChannel {
                    id: (self.channels.len() + i + 1) as u32,
                    spec: spec.clone(),
                })
                .collect();
            self.streams[s].ids.extend(new.iter().map(|c| c.id));
            self.broadcast(&Out::Text(Arc::new(advertise(&new))));
            self.channels.extend(new);
        }
        for (ch, data) in split.messages {
            let m = Out::Data {
                channel: self.streams[s].ids[ch],
                log_time_ns: split.log_time_ns,
                payload: Arc::new(data),
            };
            self.broadcast(&m);
        }
        if s == 0 {
            if self.host_rows.is_multiple_of(SCENE_EVERY_ROWS) {
                let m = Out::Data {
                    channel: 1,
                    log_time_ns: split.log_time_ns,
                    payload: Arc::new(scene::scene(&map, split.log_time_ns)),
                };
                self.broadcast(&m);
            }
            self.host_rows += 1;
        }
    }

    /// Run until the loop's queue closes.
    pub fn run(mut self, rows: Receiver<Row>, viewers: Receiver<SyncSender<Out>>) -> HubStats {
        loop {
            while let Ok(v) = viewers.try_recv() {
                self.welcome(v);
            }
            // Polled, not waited on: handing over a row never wakes this
            // thread from the control loop (a system call there).
            match rows.try_recv() {
                Ok(r) => self.row(r),
                Err(TryRecvError::Empty) => std::thread::sleep(POLL),
                Err(TryRecvError::Disconnected) => return self.stats,
            }
        }
    }
}
