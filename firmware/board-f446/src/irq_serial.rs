//! USART6 driven by its interrupt, byte by byte, for QEMU's netduinoplus2,
//! which models the USART but not the DMA. The tick's frame goes through
//! a second SPSC queue; the interrupt sends it while the data register is
//! empty.

use crate::{RxSinkQ, TX_QUEUE};
use hal::pac::USART6;
use hal::serial::{self, RxISR, RxListen, TxISR, TxListen};
use heapless::spsc::Consumer;
use stm32f4xx_hal as hal;

pub struct IrqSerial {
    rx: serial::Rx<USART6>,
    tx: serial::Tx<USART6>,
    out: Consumer<'static, u8, TX_QUEUE>,
}

impl IrqSerial {
    pub fn new(
        mut rx: serial::Rx<USART6>,
        tx: serial::Tx<USART6>,
        out: Consumer<'static, u8, TX_QUEUE>,
    ) -> Self {
        rx.listen();
        Self { rx, tx, out }
    }

    /// The USART6 interrupt: queue received bytes, send queued ones.
    pub fn service(&mut self, sink: &mut RxSinkQ) {
        while self.rx.is_rx_not_empty() {
            if let Ok(b) = hal::hal_02::serial::Read::read(&mut self.rx) {
                sink.push(&[b]);
            }
        }
        while self.tx.is_tx_empty() {
            let Some(b) = self.out.dequeue() else { break };
            let _ = hal::hal_02::serial::Write::write(&mut self.tx, b);
        }
        if self.out.ready() {
            self.tx.listen();
        } else {
            self.tx.unlisten();
        }
    }
}
