//! Simulated board peripherals behind the traits the firmware's `Board`
//! adapter is generic over: what a real board's HAL would provide.

use embedded_io::{ErrorKind, ErrorType, Read, ReadReady, Write};

/// PWM resolution of the simulated motor drive (a 20 kHz PWM from a
/// 200 MHz timer has 10 000 steps).
pub const MAX_DUTY: u16 = 10_000;

/// A byte FIFO (a UART's receive or transmit buffer, filled and drained
/// in whole frames, like a DMA buffer).
pub struct Fifo<const N: usize> {
    buf: [u8; N],
    start: usize,
    end: usize,
}

impl<const N: usize> Fifo<N> {
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            start: 0,
            end: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Appends as much of `bytes` as fits; returns how many.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        if self.end + bytes.len() > N && self.start > 0 {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
        }
        let n = bytes.len().min(N - self.end);
        self.buf[self.end..self.end + n].copy_from_slice(&bytes[..n]);
        self.end += n;
        n
    }

    /// Moves up to `out.len()` bytes out; returns how many.
    pub fn pop(&mut self, out: &mut [u8]) -> usize {
        let n = out.len().min(self.len());
        out[..n].copy_from_slice(&self.buf[self.start..self.start + n]);
        self.start += n;
        if self.start == self.end {
            self.start = 0;
            self.end = 0;
        }
        n
    }
}

/// The UART between the master board and the host, in memory.
pub struct MemSerial {
    /// Host -> board bytes not yet read by the firmware.
    pub rx: Fifo<128>,
    /// Board -> host bytes not yet taken by the host.
    pub tx: Fifo<128>,
}

impl MemSerial {
    pub const fn new() -> Self {
        Self {
            rx: Fifo::new(),
            tx: Fifo::new(),
        }
    }
}

/// The transmit buffer was full (the host stopped draining it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TxOverflow;

impl embedded_io::Error for TxOverflow {
    fn kind(&self) -> ErrorKind {
        ErrorKind::OutOfMemory
    }
}

impl ErrorType for MemSerial {
    type Error = TxOverflow;
}

impl ReadReady for MemSerial {
    fn read_ready(&mut self) -> Result<bool, TxOverflow> {
        Ok(self.rx.len() > 0)
    }
}

impl Read for MemSerial {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, TxOverflow> {
        Ok(self.rx.pop(buf))
    }
}

impl Write for MemSerial {
    fn write(&mut self, buf: &[u8]) -> Result<usize, TxOverflow> {
        match self.tx.push(buf) {
            0 if !buf.is_empty() => Err(TxOverflow),
            n => Ok(n),
        }
    }

    fn flush(&mut self) -> Result<(), TxOverflow> {
        Ok(())
    }
}
