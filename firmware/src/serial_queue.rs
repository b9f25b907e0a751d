//! The serial bytes between a UART interrupt and the control tick
//! of a real board: a `heapless` single-producer single-consumer
//! queue, with every byte that did not fit counted, never silently lost.
//!
//! The interrupt side ([`RxSink`]) pushes what the UART or its DMA
//! delivered; the tick side ([`QueuedSerial`]) is the `embedded-io`
//! serial port [`crate::Board`] reads from and writes its frame into, for
//! the board to hand to the transmitter after the tick.

use ::core::sync::atomic::{AtomicU32, Ordering};
use embedded_io::{ErrorKind, ErrorType, Read, ReadReady, Write};
use heapless::spsc::{Consumer, Producer};
use heapless::Vec;

/// Bytes dropped because the queue was full, shared by both sides.
#[derive(Debug, Default)]
pub struct Overflow(AtomicU32);

impl Overflow {
    pub const fn new() -> Self {
        Self(AtomicU32::new(0))
    }

    /// Total bytes dropped since start-up (saturates).
    pub fn bytes(&self) -> u32 {
        self.0.load(Ordering::Relaxed)
    }

    fn add(&self, n: usize) {
        let n = u32::try_from(n).unwrap_or(u32::MAX);
        // Single writer (the interrupt): load + store cannot lose counts.
        let v = self.0.load(Ordering::Relaxed).saturating_add(n);
        self.0.store(v, Ordering::Relaxed);
    }
}

/// The interrupt's end of the receive queue.
pub struct RxSink<'a, const N: usize> {
    queue: Producer<'a, u8, N>,
    overflow: &'a Overflow,
}

impl<'a, const N: usize> RxSink<'a, N> {
    pub fn new(queue: Producer<'a, u8, N>, overflow: &'a Overflow) -> Self {
        Self { queue, overflow }
    }

    /// Queues `bytes`; what does not fit is counted in [`Overflow`].
    /// Returns how many were queued.
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        for (i, &b) in bytes.iter().enumerate() {
            if self.queue.enqueue(b).is_err() {
                self.overflow.add(bytes.len() - i);
                return i;
            }
        }
        bytes.len()
    }
}

/// The transmit buffer is full (the transmitter stopped taking bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TxFull;

impl embedded_io::Error for TxFull {
    fn kind(&self) -> ErrorKind {
        ErrorKind::OutOfMemory
    }
}

/// The tick's serial port: reads from the receive queue, writes into a
/// transmit buffer of `T` bytes that the board drains after the tick.
pub struct QueuedSerial<'a, const N: usize, const T: usize> {
    rx: Consumer<'a, u8, N>,
    tx: Vec<u8, T>,
}

impl<'a, const N: usize, const T: usize> QueuedSerial<'a, N, T> {
    pub fn new(rx: Consumer<'a, u8, N>) -> Self {
        Self { rx, tx: Vec::new() }
    }

    /// The bytes written since the last [`QueuedSerial::clear_tx`].
    pub fn tx(&self) -> &[u8] {
        &self.tx
    }

    pub fn clear_tx(&mut self) {
        self.tx.clear();
    }

    /// Bytes waiting in the receive queue.
    pub fn rx_len(&self) -> usize {
        self.rx.len()
    }
}

impl<const N: usize, const T: usize> ErrorType for QueuedSerial<'_, N, T> {
    type Error = TxFull;
}

impl<const N: usize, const T: usize> ReadReady for QueuedSerial<'_, N, T> {
    fn read_ready(&mut self) -> Result<bool, TxFull> {
        Ok(self.rx.ready())
    }
}

impl<const N: usize, const T: usize> Read for QueuedSerial<'_, N, T> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, TxFull> {
        let mut n = 0;
        while n < buf.len() {
            match self.rx.dequeue() {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        Ok(n)
    }
}

impl<const N: usize, const T: usize> Write for QueuedSerial<'_, N, T> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, TxFull> {
        let room = T - self.tx.len();
        if room == 0 && !buf.is_empty() {
            return Err(TxFull);
        }
        let n = room.min(buf.len());
        // Cannot fail: n <= room.
        let _ = self.tx.extend_from_slice(&buf[..n]);
        Ok(n)
    }

    fn flush(&mut self) -> Result<(), TxFull> {
        Ok(())
    }
}
