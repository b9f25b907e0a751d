//! Master firmware for a NUCLEO-F446RE haptic controller: the shared `firmware::Board` (decoder, `MasterCore`,
//! `J^T`, PWM + direction drive, framed replies) at 1 kHz from TIM7 at the
//! highest RTIC priority, behind the emergency stop; encoders on
//! TIM2/TIM3/TIM4 extended to 32 bits; USART6 at 921600 baud with DMA
//! both ways below it, bytes reaching the tick through a `heapless` SPSC
//! queue. Pins and wiring: README.md.
//!
//! `--no-default-features --features qemu` builds the same application for
//! QEMU's netduinoplus2 (STM32F405) smoke test, changing only what QEMU
//! lacks: HSI instead of the PLL, an interrupt-driven USART instead of
//! DMA, TIM5 instead of TIM7, encoders read as zero.
#![no_std]
#![no_main]

#[cfg(all(feature = "stm32f446", feature = "qemu"))]
compile_error!("`qemu` builds for the STM32F405: use --no-default-features --features qemu");

#[cfg(feature = "bringup")]
mod bringup;
mod control;
mod cycles;
mod device;
#[cfg(not(feature = "qemu"))]
mod dma_serial;
mod hw;
#[cfg(feature = "qemu")]
mod irq_serial;

use defmt_rtt as _;
use firmware::serial_queue::{Overflow, QueuedSerial, RxSink};
use panic_probe as _;
use protocol::frame::MAX_FRAME;

/// Receive queue between the UART interrupt and the tick (holds one byte
/// less): 11 ms of a saturated 921600 baud line.
pub const RX_QUEUE: usize = 1024;
/// Circular DMA receive ring, drained at every half.
pub const RX_RING: usize = 256;
/// The tick's transmit buffer: a frame, and a second while the first is
/// still on the line.
pub const TX_BUF: usize = 2 * MAX_FRAME;
/// QEMU build: bytes waiting for the interrupt-driven transmitter.
pub const TX_QUEUE: usize = 256;

pub type RxSinkQ = RxSink<'static, RX_QUEUE>;
pub type Port = QueuedSerial<'static, RX_QUEUE, TX_BUF>;

/// Received bytes that did not fit the queue (logged once a second).
pub static RX_OVERFLOW: Overflow = Overflow::new();

#[rtic::app(device = stm32f4xx_hal::pac, peripherals = true)]
mod app {
    use crate::control::Control;
    use crate::hw;
    use crate::RxSinkQ;
    use heapless::spsc::Queue;
    use stm32f4xx_hal::prelude::*;
    use stm32f4xx_hal::timer::{CounterHz, Flag};

    #[cfg(not(feature = "qemu"))]
    type TickTimer = CounterHz<stm32f4xx_hal::pac::TIM7>;
    #[cfg(feature = "qemu")]
    type TickTimer = CounterHz<stm32f4xx_hal::pac::TIM5>;

    #[shared]
    struct Shared {
        /// The UART's receive side: both its interrupts drain into the queue.
        #[lock_free]
        rx: hw::RxPath,
        // Shared only in name: one tick task exists in any build (RTIC's
        // checks do not see the `cfg` that picks it).
        #[lock_free]
        control: Control,
        #[lock_free]
        timer: TickTimer,
    }

    #[local]
    struct Local {}

    #[init(local = [
        rx_queue: Queue<u8, { crate::RX_QUEUE }> = Queue::new(),
        tx_queue: Queue<u8, { crate::TX_QUEUE }> = Queue::new(),
        ring: [u8; crate::RX_RING] = [0; crate::RX_RING],
        tx_dma: [u8; crate::TX_BUF] = [0; crate::TX_BUF],
    ])]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        let (rx_p, rx_c) = cx.local.rx_queue.split();
        let sink: RxSinkQ = firmware::serial_queue::RxSink::new(rx_p, &crate::RX_OVERFLOW);
        let parts = hw::init(
            cx.device,
            sink,
            cx.local.tx_queue,
            cx.local.ring,
            cx.local.tx_dma,
        );
        let control = Control::new(parts.hw, rx_c);
        let mut timer = parts.timer;
        if timer.start(crate::control::TICK_HZ.Hz()).is_err() {
            defmt::panic!("tick timer cannot run at {} Hz", crate::control::TICK_HZ);
        }
        timer.listen(stm32f4xx_hal::timer::Event::Update);
        defmt::info!("tick started");
        (
            Shared {
                rx: parts.rx,
                control,
                timer,
            },
            Local {},
        )
    }

    #[idle]
    fn idle(_: idle::Context) -> ! {
        loop {
            // Under QEMU, sleep (the host is a shared CI machine); on the
            // board, spin: some probes lose the RTT link in WFI sleep.
            #[cfg(feature = "qemu")]
            cortex_m::asm::wfi();
            #[cfg(not(feature = "qemu"))]
            cortex_m::asm::nop();
        }
    }

    /// The 1 kHz control tick, above everything else.
    #[cfg(not(feature = "qemu"))]
    #[task(binds = TIM7, priority = 3, shared = [control, timer])]
    fn tick7(cx: tick7::Context) {
        cx.shared.timer.clear_flags(Flag::Update);
        cx.shared.control.tick();
    }

    #[cfg(feature = "qemu")]
    #[task(binds = TIM5, priority = 3, shared = [control, timer])]
    fn tick5(cx: tick5::Context) {
        cx.shared.timer.clear_flags(Flag::Update);
        cx.shared.control.tick();
    }

    /// Idle line (and, under QEMU, every byte both ways).
    #[task(binds = USART6, priority = 2, shared = [rx])]
    fn usart6(cx: usart6::Context) {
        cx.shared.rx.on_usart();
    }

    /// Half and full receive ring.
    #[cfg(not(feature = "qemu"))]
    #[task(binds = DMA2_STREAM1, priority = 2, shared = [rx])]
    fn dma2_stream1(cx: dma2_stream1::Context) {
        cx.shared.rx.on_dma();
    }
}
