//! The serial lines of a real-time run: one pseudo-terminal pair per
//! board, its far end opened by `mmt-host` as it would open a USB adapter.

use std::io::{self, Read, Write};
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

use super::error::RealtimeError;

/// Bytes a pty may hold back before the oldest are dropped (a UART with
/// nobody listening loses its bytes; a pty would block instead).
const MAX_BACKLOG: usize = 4096;

/// One serial line: the board's end of a pty pair, and the far end the
/// host opens, kept open here so the line never hangs up while the host
/// is restarted.
pub(super) struct Line {
    port: TTYPort,
    far: TTYPort,
    pub path: String,
    backlog: Vec<u8>,
    pub tx_dropped: u64,
    pub errors: u64,
}

impl Line {
    pub fn open() -> Result<Self, RealtimeError> {
        let (mut port, mut far) = TTYPort::pair()
            .map_err(|e| RealtimeError::Pty(format!("cannot create a pair: {e}")))?;
        let path = far
            .name()
            .ok_or_else(|| RealtimeError::Pty("the pty has no device name".into()))?;
        for p in [&mut port, &mut far] {
            p.set_timeout(Duration::ZERO)
                .map_err(|e| RealtimeError::Pty(format!("{path}: {e}")))?;
        }
        Ok(Self {
            port,
            far,
            path,
            backlog: Vec::new(),
            tx_dropped: 0,
            errors: 0,
        })
    }

    /// Everything the host has written so far.
    pub fn read(&mut self, out: &mut Vec<u8>) {
        read_ready(&mut self.port, out, &mut self.errors);
    }

    /// Bytes are waiting (without taking them).
    pub fn pending(&self) -> bool {
        self.port.bytes_to_read().is_ok_and(|n| n > 0)
    }

    /// Queue `bytes` and put as much on the line as it takes.
    pub fn write(&mut self, bytes: &[u8]) {
        self.backlog.extend_from_slice(bytes);
        if !self.backlog.is_empty() {
            match self.port.write(&self.backlog) {
                Ok(n) => {
                    self.backlog.drain(..n);
                }
                Err(e) if is_would_block(&e) => {}
                Err(_) => self.errors += 1,
            }
        }
        if self.backlog.len() > MAX_BACKLOG {
            let excess = self.backlog.len() - MAX_BACKLOG;
            self.backlog.drain(..excess);
            self.tx_dropped += excess as u64;
        }
    }

    /// With no host on the far end the bytes go nowhere, as on a UART.
    pub fn discard_far(&mut self) {
        let mut sink = Vec::new();
        let mut errors = 0;
        read_ready(&mut self.far, &mut sink, &mut errors);
    }
}

fn is_would_block(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

fn read_ready(port: &mut TTYPort, out: &mut Vec<u8>, errors: &mut u64) {
    let mut buf = [0u8; 1024];
    loop {
        match port.bytes_to_read() {
            Ok(0) => return,
            Ok(_) => {}
            Err(_) => {
                *errors += 1;
                return;
            }
        }
        match port.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(e) if is_would_block(&e) => return,
            Err(_) => {
                *errors += 1;
                return;
            }
        }
    }
}
