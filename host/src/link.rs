//! Serial ports to the boards (`serialport`, no libudev).
//!
//! A [`SerialLink`] never blocks: reads take what the kernel already holds
//! and writes that would block keep the rest for the next tick. A port
//! error closes the port and it is reopened every [`REOPEN_INTERVAL`]; the
//! caller then restarts the session ([`crate::engine::Engine::reset_link`])
//! and keeps the controller's state.

use std::fmt;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

#[cfg(unix)]
type NativePort = serialport::TTYPort;
#[cfg(windows)]
type NativePort = serialport::COMPort;

use protocol::DeviceKind;
use slave_core::engine::link_name;

/// Time between attempts to reopen a lost port.
pub const REOPEN_INTERVAL: Duration = Duration::from_millis(500);
/// Bytes kept for a port that cannot take them; beyond that they are
/// dropped (and counted), the receiver's decoder resynchronises.
pub const MAX_PENDING_TX: usize = 4096;
/// Most bytes taken from a port in one [`SerialLink::read`].
pub const MAX_READ: usize = 16 * 1024;

/// A port that could not be opened.
#[derive(Debug)]
pub struct OpenError {
    pub peer: DeviceKind,
    pub path: String,
    pub baud: u32,
    pub source: serialport::Error,
}

impl fmt::Display for OpenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot open the {} port {} at {} baud: {}",
            link_name(self.peer),
            self.path,
            self.baud,
            self.source
        )
    }
}

impl std::error::Error for OpenError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Something that happened to a port.
#[derive(Debug)]
pub enum LinkEvent {
    /// The port failed and was closed.
    Lost {
        peer: DeviceKind,
        path: String,
        error: io::Error,
    },
    /// The first reopen attempt after a loss failed (later failures are
    /// counted, not reported).
    ReopenFailed {
        peer: DeviceKind,
        path: String,
        error: serialport::Error,
    },
    /// The port is open again.
    Reopened { peer: DeviceKind, path: String },
}

impl fmt::Display for LinkEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LinkEvent::Lost { peer, path, error } => write!(
                f,
                "{} port {path} failed ({error}): closed, reopening every {} ms",
                link_name(*peer),
                REOPEN_INTERVAL.as_millis()
            ),
            LinkEvent::ReopenFailed { peer, path, error } => write!(
                f,
                "{} port {path} cannot be reopened yet ({error}), still trying",
                link_name(*peer)
            ),
            LinkEvent::Reopened { peer, path } => {
                write!(f, "{} port {path} reopened: new session", link_name(*peer))
            }
        }
    }
}

/// Counters of one port.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PortStats {
    /// Port errors that closed it.
    pub errors: u32,
    pub reopen_attempts: u32,
    pub reopens: u32,
    /// Bytes dropped because the port could not take them.
    pub tx_dropped: u64,
}

/// One board's serial port, reopened after errors.
pub struct SerialLink {
    peer: DeviceKind,
    path: String,
    baud: u32,
    port: Option<NativePort>,
    next_reopen: Instant,
    reported_reopen_failure: bool,
    pending_tx: Vec<u8>,
    stats: PortStats,
    events: Vec<LinkEvent>,
}

fn open_port(path: &str, baud: u32) -> serialport::Result<NativePort> {
    // Zero timeout: reads and writes return at once instead of waiting.
    // Exclusive (the default): a second host on the same board is refused.
    serialport::new(path, baud)
        .timeout(Duration::ZERO)
        .open_native()
}

/// Close a port. On Unix its TIOCEXCL flag outlives this descriptor while
/// anyone else holds the line open (a pty peer, a serial console), which
/// would refuse the next host's open: clear it first.
fn close_port(port: NativePort) {
    #[cfg(unix)]
    {
        let mut port = port;
        let _ = port.set_exclusive(false);
    }
    #[cfg(not(unix))]
    drop(port);
}

impl Drop for SerialLink {
    fn drop(&mut self) {
        if let Some(p) = self.port.take() {
            close_port(p);
        }
    }
}

impl SerialLink {
    /// Open the port of `peer`; the error names the port.
    pub fn open(peer: DeviceKind, path: &str, baud: u32) -> Result<Self, OpenError> {
        let port = open_port(path, baud).map_err(|source| OpenError {
            peer,
            path: path.to_owned(),
            baud,
            source,
        })?;
        Ok(Self {
            peer,
            path: path.to_owned(),
            baud,
            port: Some(port),
            next_reopen: Instant::now(),
            reported_reopen_failure: false,
            pending_tx: Vec::new(),
            stats: PortStats::default(),
            events: Vec::new(),
        })
    }

    pub fn peer(&self) -> DeviceKind {
        self.peer
    }

    pub fn path(&self) -> &str {
        &self.path
    }

    pub fn is_open(&self) -> bool {
        self.port.is_some()
    }

    pub fn stats(&self) -> &PortStats {
        &self.stats
    }

    /// Port events since the last call.
    pub fn take_events(&mut self) -> Vec<LinkEvent> {
        std::mem::take(&mut self.events)
    }

    fn lose(&mut self, error: io::Error, now: Instant) {
        if let Some(p) = self.port.take() {
            close_port(p);
        }
        self.pending_tx.clear();
        self.stats.errors += 1;
        self.next_reopen = now + REOPEN_INTERVAL;
        self.reported_reopen_failure = false;
        self.events.push(LinkEvent::Lost {
            peer: self.peer,
            path: self.path.clone(),
            error,
        });
    }

    /// Try to reopen a lost port when the retry is due; true when it was
    /// reopened now (the caller restarts the session).
    pub fn poll_reopen(&mut self, now: Instant) -> bool {
        if self.port.is_some() || now < self.next_reopen {
            return false;
        }
        self.stats.reopen_attempts += 1;
        self.next_reopen = now + REOPEN_INTERVAL;
        match open_port(&self.path, self.baud) {
            Ok(p) => {
                self.port = Some(p);
                self.stats.reopens += 1;
                self.events.push(LinkEvent::Reopened {
                    peer: self.peer,
                    path: self.path.clone(),
                });
                true
            }
            Err(error) => {
                if !self.reported_reopen_failure {
                    self.reported_reopen_failure = true;
                    self.events.push(LinkEvent::ReopenFailed {
                        peer: self.peer,
                        path: self.path.clone(),
                        error,
                    });
                }
                false
            }
        }
    }

    /// Append every byte the port already holds (up to [`MAX_READ`]) to
    /// `buf`; returns how many. A closed port reads nothing.
    pub fn read(&mut self, buf: &mut Vec<u8>, now: Instant) -> usize {
        let Some(port) = self.port.as_mut() else {
            return 0;
        };
        let mut chunk = [0u8; 1024];
        let mut total = 0;
        let err = loop {
            if total >= MAX_READ {
                break None;
            }
            match port.read(&mut chunk) {
                Ok(0) => break None,
                Ok(n) => {
                    buf.extend_from_slice(&chunk[..n]);
                    total += n;
                    if n < chunk.len() {
                        break None;
                    }
                }
                Err(e) if is_no_data(&e) => break None,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => break Some(e),
            }
        };
        if let Some(e) = err {
            self.lose(e, now);
        }
        total
    }

    /// Send `bytes` (whole frames) after whatever is still pending. Bytes
    /// the port cannot take now wait for the next call; a closed port drops
    /// them.
    pub fn write(&mut self, bytes: &[u8], now: Instant) {
        if self.port.is_none() {
            self.stats.tx_dropped += bytes.len() as u64;
            return;
        }
        self.pending_tx.extend_from_slice(bytes);
        if self.pending_tx.len() > MAX_PENDING_TX {
            // Oldest bytes go first: the newest frames matter most.
            let excess = self.pending_tx.len() - MAX_PENDING_TX;
            self.pending_tx.drain(..excess);
            self.stats.tx_dropped += excess as u64;
        }
        let Some(port) = self.port.as_mut() else {
            return;
        };
        let mut sent = 0;
        let err = loop {
            if sent == self.pending_tx.len() {
                break None;
            }
            match port.write(&self.pending_tx[sent..]) {
                Ok(0) => break None,
                Ok(n) => sent += n,
                Err(e) if is_no_data(&e) => break None,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => break Some(e),
            }
        };
        self.pending_tx.drain(..sent);
        if let Some(e) = err {
            self.lose(e, now);
        }
    }

    /// Bytes waiting for the port.
    pub fn pending(&self) -> usize {
        self.pending_tx.len()
    }
}

/// "Nothing now" outcomes of a zero-timeout read or write.
fn is_no_data(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
    )
}
