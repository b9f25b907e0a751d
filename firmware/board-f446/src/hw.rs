//! Clocks, pins and peripherals: everything board-specific. The pin map
//! is the README's wiring table.

use crate::{RxSinkQ, RX_RING, TX_BUF, TX_QUEUE};
use firmware::counts::RawCounters;
use hal::gpio::{AnyPin, Input, Output};
use hal::pac;
use hal::prelude::*;
use hal::serial::{self, config::DmaConfig};
use hal::timer::{CounterHz, ErasedChannel};
use heapless::spsc::Queue;
use stm32f4xx_hal as hal;

/// Host link baud rate (an external USB-UART; README for the ST-LINK
/// virtual COM port instead).
pub const BAUD: u32 = 921_600;

/// PWM frequency of the motor drive, Hz (inaudible).
pub const PWM_HZ: u32 = 20_000;

pub type Pwm = ErasedChannel<pac::TIM1>;
pub type OutPin = AnyPin<Output>;

#[cfg(not(feature = "qemu"))]
pub type TickTim = pac::TIM7;
#[cfg(feature = "qemu")]
pub type TickTim = pac::TIM5;

/// What the control tick owns.
pub struct Hw {
    pub counters: Counters,
    pub pwm: [Pwm; 3],
    pub dir: [OutPin; 3],
    /// Motor driver enable (high = enabled).
    pub enable: OutPin,
    /// Emergency stop, active low, pulled up.
    pub stop: AnyPin<Input>,
    /// LD2 (green user LED).
    pub led: OutPin,
    pub tx: TxOut,
}

pub struct Parts {
    pub hw: Hw,
    pub rx: RxPath,
    pub timer: CounterHz<TickTim>,
}

/// The three encoder timers (QEMU models no encoder mode: zero there).
pub struct Counters {
    #[cfg(not(feature = "qemu"))]
    t: (
        hal::qei::Qei<pac::TIM2>,
        hal::qei::Qei<pac::TIM3>,
        hal::qei::Qei<pac::TIM4>,
    ),
}

impl RawCounters for Counters {
    fn raw(&mut self) -> [u16; 3] {
        #[cfg(not(feature = "qemu"))]
        {
            use hal::hal_02::Qei as _;
            // TIM2 is 32-bit; its low half extends like the others.
            [self.t.0.count() as u16, self.t.1.count(), self.t.2.count()]
        }
        #[cfg(feature = "qemu")]
        [0; 3]
    }
}

#[cfg(not(feature = "qemu"))]
fn clocks(rcc: pac::RCC) -> hal::rcc::Rcc {
    // 8 MHz from the ST-LINK's MCO (HSE bypass) -> PLL -> 180 MHz;
    // APB1 45 MHz (timers 90 MHz), APB2 90 MHz (timers 180 MHz).
    rcc.freeze(
        hal::rcc::Config::hse(8.MHz())
            .bypass_hse_oscillator()
            .sysclk(180.MHz())
            .pclk1(45.MHz())
            .pclk2(90.MHz()),
    )
}

#[cfg(feature = "qemu")]
fn clocks(rcc: pac::RCC) -> hal::rcc::Rcc {
    // QEMU models no RCC: any wait for a ready bit would spin forever.
    // The reset state (HSI, 16 MHz, no PLL) is what the HAL assumes here.
    rcc.constrain()
}

pub fn init(
    dp: pac::Peripherals,
    sink: RxSinkQ,
    tx_queue: &'static mut Queue<u8, TX_QUEUE>,
    ring: &'static mut [u8; RX_RING],
    tx_dma: &'static mut [u8; TX_BUF],
) -> Parts {
    let mut rcc = clocks(dp.RCC);
    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    let gpioc = dp.GPIOC.split(&mut rcc);

    // Motors: TIM1 CH1..CH3 on PA8, PA9, PA10; directions PC0..PC2;
    // enable PC3, low until the first tick.
    let (_, (c1, c2, c3, ..)) = dp.TIM1.pwm_hz(PWM_HZ.Hz(), &mut rcc);
    let mut pwm = [
        c1.with(gpioa.pa8).erase(),
        c2.with(gpioa.pa9).erase(),
        c3.with(gpioa.pa10).erase(),
    ];
    for ch in &mut pwm {
        ch.set_duty(0);
        ch.enable();
    }
    let dir = [
        gpioc.pc0.into_push_pull_output().erase(),
        gpioc.pc1.into_push_pull_output().erase(),
        gpioc.pc2.into_push_pull_output().erase(),
    ];
    let mut enable = gpioc.pc3.into_push_pull_output().erase();
    enable.set_low();
    let stop = gpiob.pb12.into_pull_up_input().erase();
    let led = gpioa.pa5.into_push_pull_output().erase();

    // Encoders: TIM2 on PA0/PA1, TIM3 on PA6/PA7, TIM4 on PB6/PB7.
    #[cfg(not(feature = "qemu"))]
    let counters = Counters {
        t: (
            dp.TIM2.qei((gpioa.pa0, gpioa.pa1), &mut rcc),
            dp.TIM3.qei((gpioa.pa6, gpioa.pa7), &mut rcc),
            dp.TIM4.qei((gpiob.pb6, gpiob.pb7), &mut rcc),
        ),
    };
    #[cfg(feature = "qemu")]
    let counters = Counters {};

    // Host link: USART6, TX PC6, RX PC7, 8N1.
    let cfg = serial::Config::default().baudrate(BAUD.bps());
    #[cfg(not(feature = "qemu"))]
    let cfg = cfg.dma(DmaConfig::TxRx);
    #[cfg(feature = "qemu")]
    let cfg = cfg.dma(DmaConfig::None);
    let Ok(usart) = dp.USART6.serial((gpioc.pc6, gpioc.pc7), cfg, &mut rcc) else {
        defmt::panic!("USART6 cannot run at {} baud", BAUD);
    };
    let (tx, rx) = usart.split();
    let (tx, rx) = serial_paths(dp.DMA2, &mut rcc, tx, rx, sink, tx_queue, ring, tx_dma);

    #[cfg(not(feature = "qemu"))]
    let timer = dp.TIM7.counter_hz(&mut rcc);
    #[cfg(feature = "qemu")]
    let timer = dp.TIM5.counter_hz(&mut rcc);
    Parts {
        hw: Hw {
            counters,
            pwm,
            dir,
            enable,
            stop,
            led,
            tx,
        },
        rx,
        timer,
    }
}

/// The receive side, serviced by the UART (and DMA) interrupts.
pub struct RxPath {
    sink: RxSinkQ,
    #[cfg(not(feature = "qemu"))]
    dma: crate::dma_serial::DmaRx,
    #[cfg(feature = "qemu")]
    serial: crate::irq_serial::IrqSerial,
}

impl RxPath {
    pub fn on_usart(&mut self) {
        #[cfg(not(feature = "qemu"))]
        self.dma.drain(&mut self.sink);
        #[cfg(feature = "qemu")]
        self.serial.service(&mut self.sink);
    }

    #[cfg(not(feature = "qemu"))]
    pub fn on_dma(&mut self) {
        self.dma.drain(&mut self.sink);
    }
}

/// The transmit side, fed by the tick.
#[cfg(not(feature = "qemu"))]
pub type TxOut = crate::dma_serial::DmaTx;

/// The transmit side, fed by the tick: a queue the USART6 interrupt drains.
#[cfg(feature = "qemu")]
pub struct TxOut {
    queue: heapless::spsc::Producer<'static, u8, TX_QUEUE>,
}

#[cfg(feature = "qemu")]
impl TxOut {
    /// Queues `bytes` whole, or not at all if they do not fit.
    pub fn send(&mut self, bytes: &[u8]) -> bool {
        if self.queue.capacity() - self.queue.len() < bytes.len() {
            return false;
        }
        for &b in bytes {
            let _ = self.queue.enqueue(b);
        }
        rtic::pend(pac::Interrupt::USART6);
        true
    }
}

#[cfg(not(feature = "qemu"))]
#[allow(clippy::too_many_arguments)]
fn serial_paths(
    dma2: pac::DMA2,
    rcc: &mut hal::rcc::Rcc,
    tx: serial::Tx<pac::USART6>,
    rx: serial::Rx<pac::USART6>,
    sink: RxSinkQ,
    _tx_queue: &'static mut Queue<u8, TX_QUEUE>,
    ring: &'static mut [u8; RX_RING],
    tx_dma: &'static mut [u8; TX_BUF],
) -> (TxOut, RxPath) {
    use crate::dma_serial::{DmaRx, DmaTx};
    // USART6: RX on DMA2 stream 1, TX on DMA2 stream 6, channel 5.
    let streams = hal::dma::StreamsTuple::new(dma2, rcc);
    let dma = DmaRx::start(streams.1, rx, ring);
    (DmaTx::new(streams.6, tx, tx_dma), RxPath { sink, dma })
}

#[cfg(feature = "qemu")]
#[allow(clippy::too_many_arguments)]
fn serial_paths(
    _dma2: pac::DMA2,
    _rcc: &mut hal::rcc::Rcc,
    tx: serial::Tx<pac::USART6>,
    rx: serial::Rx<pac::USART6>,
    sink: RxSinkQ,
    tx_queue: &'static mut Queue<u8, TX_QUEUE>,
    _ring: &'static mut [u8; RX_RING],
    _tx_dma: &'static mut [u8; TX_BUF],
) -> (TxOut, RxPath) {
    let (p, c) = tx_queue.split();
    let serial = crate::irq_serial::IrqSerial::new(rx, tx, c);
    (TxOut { queue: p }, RxPath { sink, serial })
}
