//! The layouts of `mmt-host`'s two logs: the tick log ([`LogRow`], topics
//! `/master`, `/slave`, `/task`, `/model`, `/link`, `/jumps`) and the
//! master log ([`MasterLogRow`], the same topics under `/master_log`), and
//! `mmt-host`'s recorder ([`HostRecorder`], `--mcap`).

use std::path::{Path, PathBuf};

use slave_core::log::{LogRow, MasterLogRow};

use super::layout::Layout;
use super::recorder::{Recorder, QUEUE_ROWS};
use super::writer::{Recording, StreamId};
use crate::pacing::ThreadPolicy;

/// The tick log: one message per tick on each topic.
pub static HOST: Layout = Layout {
    row: "host",
    prefix: "",
    time: "t",
    topics: &[
        (
            "/link",
            &[
                "master_in",
                "master_out",
                "master_bad",
                "master_lost",
                "master_session",
                "slave_in",
                "slave_out",
                "slave_bad",
                "slave_lost",
                "slave_session",
                "rtt",
                "link_",
            ],
        ),
        (
            "/master",
            &["x_m", "v_m", "master_age", "t_master", "architecture"],
        ),
        ("/task", &["x_task", "f_task"]),
        (
            "/model",
            &[
                "x_obj",
                "k_obj",
                "jump_epoch",
                "detections",
                "removals",
                "s0_",
                "s1_",
                "s2_",
            ],
        ),
    ],
    fallback: "/slave",
    jumps: &["jump_epoch", "detections", "removals"],
};

/// The master log: one message per task packet of the master board.
pub static MASTER: Layout = Layout {
    row: "master",
    prefix: "/master_log",
    time: "t",
    topics: &[
        ("/task", &["x_task", "f_task"]),
        ("/model", &["x_obj", "k_obj", "jump_epoch"]),
    ],
    fallback: "/master",
    jumps: &["jump_epoch"],
};

/// What `mmt-host`'s loops hand their recorder. By value: a box would be an
/// allocation per tick on the control thread.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub enum Row {
    Host(LogRow),
    Master(MasterLogRow),
}

/// The streams of an `mmt-host` recording.
pub struct HostStreams {
    host: StreamId,
    master: StreamId,
}

impl HostStreams {
    /// Both streams on `rec` (one that gets no row has no channels).
    pub fn add(rec: &mut Recording) -> Result<Self, String> {
        Ok(Self {
            host: rec.add_stream::<LogRow>(&HOST)?,
            master: rec.add_stream::<MasterLogRow>(&MASTER)?,
        })
    }

    /// Record `row` on its stream.
    pub fn write(&self, rec: &mut Recording, row: Row) -> Result<(), String> {
        match row {
            Row::Host(r) => rec.write(self.host, &r),
            Row::Master(r) => rec.write(self.master, &r),
        }
    }
}

/// `--mcap FILE` of `mmt-host`: its rows recorded on their own thread.
pub struct HostRecorder {
    rec: Recorder<Row>,
    path: PathBuf,
}

impl HostRecorder {
    /// Start recording to `path`, the writer scheduled by `policy`; `None`
    /// without one.
    pub fn start(path: Option<&Path>, policy: ThreadPolicy) -> Result<Option<Self>, String> {
        let Some(path) = path else {
            return Ok(None);
        };
        let mut file = Recording::create(path)?;
        let streams = HostStreams::add(&mut file)?;
        let rec = Recorder::spawn(file, QUEUE_ROWS, policy, move |f, row| {
            streams.write(f, row)
        });
        Ok(Some(Self {
            rec,
            path: path.to_owned(),
        }))
    }

    /// Queue `row`; never waits.
    pub fn push(&mut self, row: Row) {
        self.rec.push(row);
    }

    /// Close the file and say on stderr, after `who:`, how many rows it
    /// holds and how many were dropped.
    pub fn finish(self, who: &str) -> Result<(), String> {
        let (stats, result) = self.rec.finish();
        eprintln!(
            "{who}: recorded {}: {} rows, {} dropped (queue full or writer stopped)",
            self.path.display(),
            stats.written,
            stats.dropped
        );
        result
    }
}
