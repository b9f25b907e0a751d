//! USART6 with DMA both ways (STM32F446): circular reception into a ring,
//! drained into the receive queue on idle line, half and full ring; and
//! one DMA transmission of the tick's frame per tick.
//!
//! The HAL's `Transfer` owns the DMA buffers; the ring is read, and the
//! transmit buffer written, through pointers taken before it did, only at
//! positions the DMA is not using (see the SAFETY notes).

use crate::{RxSinkQ, RX_RING, TX_BUF};
use hal::dma::traits::DmaFlagExt;
use hal::dma::traits::Stream;
use hal::dma::{
    config::DmaConfig, DmaFlag, MemoryToPeripheral, PeripheralToMemory, Stream1, Stream6, Transfer,
};
use hal::pac::{DMA2, USART6};
use hal::serial;
use hal::serial::{RxISR, RxListen};
use hal::{ClearFlags, ReadFlags};
use stm32f4xx_hal as hal;

type RxTransfer =
    Transfer<Stream1<DMA2>, 5, serial::Rx<USART6>, PeripheralToMemory, &'static mut [u8; RX_RING]>;
type TxTransfer =
    Transfer<Stream6<DMA2>, 5, serial::Tx<USART6>, MemoryToPeripheral, &'static mut [u8; TX_BUF]>;

/// The receive ring and how far it has been drained.
pub struct DmaRx {
    transfer: RxTransfer,
    ring: *const u8,
    /// Next ring index to drain.
    read: usize,
}

// SAFETY: the pointer is only used by the task that owns this value.
unsafe impl Send for DmaRx {}

impl DmaRx {
    pub fn start(
        stream: Stream1<DMA2>,
        mut rx: serial::Rx<USART6>,
        ring: &'static mut [u8; RX_RING],
    ) -> Self {
        rx.listen_idle();
        let ptr = ring.as_ptr();
        let mut transfer = Transfer::init_peripheral_to_memory(
            stream,
            rx,
            ring,
            None,
            DmaConfig::default()
                .memory_increment(true)
                .half_transfer_interrupt(true)
                .transfer_complete_interrupt(true),
        );
        // SAFETY: the stream is disabled (init leaves it so); circular mode
        // only makes it restart at the ring's start instead of stopping.
        unsafe { transfer.stream().set_circular_mode(true) };
        transfer.start(|_| {});
        Self {
            transfer,
            ring: ptr,
            read: 0,
        }
    }

    /// Moves what the DMA wrote since the last call into the queue; call
    /// from the USART (idle line) and DMA (half, full ring) interrupts.
    pub fn drain(&mut self, sink: &mut RxSinkQ) {
        self.transfer
            .clear_flags(DmaFlag::HalfTransfer | DmaFlag::TransferComplete);
        if self.transfer.is_idle() {
            self.transfer.clear_idle_interrupt();
        }
        let write = RX_RING - self.transfer.number_of_transfers() as usize;
        let write = if write >= RX_RING { 0 } else { write };
        let mut chunk = [0u8; 64];
        while self.read != write {
            let end = if write > self.read { write } else { RX_RING };
            let n = (end - self.read).min(chunk.len());
            for (i, b) in chunk[..n].iter_mut().enumerate() {
                // SAFETY: indices in [read, write) were written by the DMA
                // and are not written again until it has gone round the
                // ring (it is drained at every half ring).
                *b = unsafe { self.ring.add(self.read + i).read_volatile() };
            }
            sink.push(&chunk[..n]);
            self.read = (self.read + n) % RX_RING;
        }
    }
}

/// The transmit DMA and its buffer.
pub struct DmaTx {
    transfer: TxTransfer,
    buf: *mut u8,
    busy: bool,
}

// SAFETY: the pointer is only used by the task that owns this value.
unsafe impl Send for DmaTx {}

impl DmaTx {
    pub fn new(
        stream: Stream6<DMA2>,
        tx: serial::Tx<USART6>,
        buf: &'static mut [u8; TX_BUF],
    ) -> Self {
        let ptr = buf.as_mut_ptr();
        let transfer = Transfer::init_memory_to_peripheral(
            stream,
            tx,
            buf,
            None,
            DmaConfig::default().memory_increment(true),
        );
        Self {
            transfer,
            buf: ptr,
            busy: false,
        }
    }

    /// Starts sending `bytes` (at most `TX_BUF`) if the previous frame is
    /// out; returns false, sending nothing, if it is not.
    pub fn send(&mut self, bytes: &[u8]) -> bool {
        if self.busy {
            if !self.transfer.flags().is_transfer_complete() {
                return false;
            }
            // The reference manual wants every event flag of the stream
            // clear before it is enabled again.
            self.transfer.clear_flags(
                DmaFlag::TransferComplete
                    | DmaFlag::HalfTransfer
                    | DmaFlag::TransferError
                    | DmaFlag::DirectModeError
                    | DmaFlag::FifoError,
            );
            self.busy = false;
        }
        let n = bytes.len().min(TX_BUF);
        if n == 0 {
            return true;
        }
        // SAFETY: the stream has stopped (transfer complete, or never
        // started), so the DMA does not read the buffer now; NDTR may only
        // be written while the stream is disabled, which it is.
        unsafe {
            core::ptr::copy_nonoverlapping(bytes.as_ptr(), self.buf, n);
            self.transfer.stream().set_number_of_transfers(n as u16);
        }
        self.transfer.start(|_| {});
        self.busy = true;
        true
    }
}
