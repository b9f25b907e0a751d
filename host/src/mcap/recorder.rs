//! The recording on its own thread, fed by a bounded queue: the 1 kHz
//! loop hands over a copy of its row and never waits; rows that find the
//! queue full (the disk stalled) are dropped and counted, and the count
//! is reported at exit.

use std::sync::mpsc::{self, SyncSender, TryRecvError, TrySendError};
use std::thread::JoinHandle;
use std::time::Duration;

use super::writer::Recording;
use crate::pacing::ThreadPolicy;

/// Rows the queue holds: two seconds of both logs at 1 kHz.
pub const QUEUE_ROWS: usize = 4096;

/// How long the writer sleeps when the queue is empty. The writer polls
/// rather than waits on the queue, so handing over a row never has to wake
/// a thread (a system call on the control thread).
pub const POLL: Duration = Duration::from_millis(10);

/// What a recorder did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RecordStats {
    /// Items written to the file.
    pub written: u64,
    /// Items dropped: the queue was full, or the writer had stopped on an
    /// error.
    pub dropped: u64,
}

/// A [`Recording`] written on its own thread from items `M`.
pub struct Recorder<M> {
    tx: Option<SyncSender<M>>,
    dropped: u64,
    thread: Option<JoinHandle<(u64, Result<(), String>)>>,
}

impl<M: Send + 'static> Recorder<M> {
    /// Start the thread writing `rec`, scheduled by `policy`: `write`
    /// records one item.
    pub fn spawn(
        mut rec: Recording,
        capacity: usize,
        policy: ThreadPolicy,
        mut write: impl FnMut(&mut Recording, M) -> Result<(), String> + Send + 'static,
    ) -> Self {
        let (tx, rx) = mpsc::sync_channel::<M>(capacity);
        let thread = std::thread::spawn(move || {
            policy.apply();
            let mut written = 0u64;
            loop {
                match rx.try_recv() {
                    Ok(m) => {
                        if let Err(e) = write(&mut rec, m) {
                            // The receiver goes with this return: later
                            // items are counted as dropped by the loop.
                            return (written, Err(e));
                        }
                        written += 1;
                    }
                    Err(TryRecvError::Empty) => std::thread::sleep(POLL),
                    Err(TryRecvError::Disconnected) => return (written, rec.finish()),
                }
            }
        });
        Self {
            tx: Some(tx),
            dropped: 0,
            thread: Some(thread),
        }
    }

    /// Queue `m`, never waiting: dropped (and counted) if the queue is full
    /// or the writer stopped.
    pub fn push(&mut self, m: M) {
        let Some(tx) = &self.tx else {
            self.dropped += 1;
            return;
        };
        match tx.try_send(m) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            Err(TrySendError::Disconnected(_)) => {
                self.dropped += 1;
                self.tx = None;
            }
        }
    }

    /// Items dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Write what is queued, close the file and say what was written; an
    /// error of the writer is returned with the figures.
    pub fn finish(mut self) -> (RecordStats, Result<(), String>) {
        self.tx = None;
        let (written, result) = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(r)) => r,
            _ => (0, Err("the recording thread panicked".to_string())),
        };
        let stats = RecordStats {
            written,
            dropped: self.dropped,
        };
        (stats, result)
    }
}
