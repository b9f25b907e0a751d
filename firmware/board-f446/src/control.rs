//! The control tick: the shared firmware behind the emergency stop, the
//! frame handed to the transmitter, the LED, and a log line a second.

use crate::cycles::CycleStats;
use crate::device::{device, home_tip_mm};
use crate::hw::{Hw, OutPin, Pwm, TxOut};
use crate::{Port, RX_OVERFLOW, RX_QUEUE};
use cortex_m::peripheral::DWT;
use firmware::board::{Board, PwmDirMotors};
use firmware::counts::ExtendedEncoders;
use firmware::estop::EmergencyStop;
use firmware::kinematics::Phantom;
use firmware::master::MasterCore;
use firmware::motor_signs::SignedMotors;
use firmware::serial_queue::QueuedSerial;
use heapless::spsc::Consumer;
use stm32f4xx_hal::gpio::{AnyPin, Input};

/// Control rate, Hz: the core's one tick per millisecond.
pub const TICK_HZ: u32 = 1000;
const PERIOD_US: u32 = 1_000_000 / TICK_HZ;

type Motors = SignedMotors<PwmDirMotors<Pwm, OutPin>>;
type Encoders = ExtendedEncoders<crate::hw::Counters>;
type MasterBoard = Board<Phantom, Encoders, Motors, Port>;

/// Counters of what went wrong, logged once a second.
#[derive(Default)]
struct Faults {
    /// Ticks whose frame did not fit the transmit buffer.
    tx_full: u32,
    /// Ticks that found the previous frame still being sent.
    tx_busy: u32,
}

pub struct Control {
    board: MasterBoard,
    estop: EmergencyStop<Phantom>,
    #[cfg_attr(feature = "qemu", allow(dead_code))]
    stop: AnyPin<Input>,
    enable: OutPin,
    led: OutPin,
    tx: TxOut,
    now_us: u32,
    ticks: u32,
    cycles: CycleStats,
    faults: Faults,
    #[cfg(feature = "bringup")]
    bringup: crate::bringup::Bringup,
}

impl Control {
    pub fn new(hw: Hw, rx: Consumer<'static, u8, RX_QUEUE>) -> Self {
        let dev = device();
        let cfg = dev.board;
        let (float, fixed) = home_tip_mm(&cfg);
        defmt::info!(
            "device {=u32:#x}: l1={} m l2={} m; home tip {} mm (f32), {} mm (fixed point)",
            cfg.device_id,
            cfg.l1,
            cfg.l2,
            float,
            fixed
        );
        let core = MasterCore::new(&cfg, Phantom::new(&cfg));
        let estop = EmergencyStop::new(&core);
        let motors = SignedMotors::new(
            PwmDirMotors::from_config(hw.pwm, hw.dir, &cfg),
            dev.motor_invert,
        );
        let encoders = ExtendedEncoders::new(hw.counters, dev.encoder_invert);
        Self {
            board: Board::new(core, encoders, motors, QueuedSerial::new(rx)),
            estop,
            stop: hw.stop,
            enable: hw.enable,
            led: hw.led,
            tx: hw.tx,
            now_us: 0,
            ticks: 0,
            cycles: CycleStats::default(),
            faults: Faults::default(),
            #[cfg(feature = "bringup")]
            bringup: crate::bringup::Bringup::new(cfg.torque_limits_unm()),
        }
    }

    /// One period. The input is sampled first, so the stop acts in the
    /// tick that sees it.
    pub fn tick(&mut self) {
        let t0 = DWT::cycle_count();
        self.now_us = self.now_us.wrapping_add(PERIOD_US);
        self.ticks = self.ticks.wrapping_add(1);
        let stop = self.stop_input();
        if stop {
            self.enable.set_low();
        }
        #[cfg(not(feature = "bringup"))]
        self.control(stop);
        #[cfg(feature = "bringup")]
        self.bringup(stop);
        if !stop {
            self.enable.set_high();
        }
        let port = self.board.serial_mut();
        if !port.tx().is_empty() {
            if self.tx.send(port.tx()) {
                port.clear_tx();
            } else {
                self.faults.tx_busy += 1;
            }
        }
        self.led();
        self.cycles.record(DWT::cycle_count().wrapping_sub(t0));
        if self.ticks.is_multiple_of(TICK_HZ) {
            self.log(stop);
        }
    }

    #[cfg(not(feature = "bringup"))]
    fn control(&mut self, stop: bool) {
        use firmware::board::BoardError;
        match self.estop.tick(&mut self.board, self.now_us, stop) {
            Ok(()) => {}
            Err(BoardError::Serial(_)) => self.faults.tx_full += 1,
            // Encoders and PWM cannot fail on this board (Infallible).
            Err(BoardError::Encoder(e)) => match e {},
            Err(BoardError::Motor(_)) => {}
        }
    }

    #[cfg(feature = "bringup")]
    fn bringup(&mut self, stop: bool) {
        use firmware::board::{Encoders as _, MotorDrive as _};
        let Ok(counts) = self.board.encoders_mut().read();
        let ms = self.now_us / 1000;
        let step = self.bringup.step(ms, counts);
        let torques = if stop { [0; 3] } else { step.torques };
        self.board.motors_mut().set_torques(torques).ok();
        if let Some((j, sign, moved)) = step.report {
            defmt::info!(
                "bringup: joint {} pulse {=i8}: moved {} counts ({})",
                j + 1,
                sign,
                moved,
                if (moved > 0) == (sign > 0) && moved != 0 {
                    "signs agree"
                } else {
                    "CHECK signs"
                }
            );
        }
        if ms.is_multiple_of(100) {
            defmt::info!("bringup: counts {}", counts);
        }
    }

    /// The emergency stop input is active (low).
    fn stop_input(&mut self) -> bool {
        // QEMU models no GPIO (inputs read 0): there the input is released.
        #[cfg(feature = "qemu")]
        return false;
        #[cfg(not(feature = "qemu"))]
        self.stop.is_low()
    }

    /// LD2: on with a session, 1 Hz without, 5 Hz while stopped.
    fn led(&mut self) {
        let t = self.ticks % 1000;
        let on = if self.estop.engaged() || self.stop_input() {
            t % 200 < 100
        } else if self.board.core().telemetry().session {
            true
        } else {
            t < 500
        };
        if on {
            self.led.set_high();
        } else {
            self.led.set_low();
        }
    }

    fn log(&mut self, stop: bool) {
        let (mean, max) = self.cycles.take();
        let t = self.board.core().telemetry();
        let d = self.board.decoder().stats();
        defmt::info!(
            "tick cycles mean={} max={} | session={} x_m={}um f_m={}mN rtt={}us | rx applied={} lost={} bad_frames={} overflow_bytes={} | tx full={} busy={} | estop={} engaged={}",
            mean,
            max,
            t.session,
            t.x_m().raw(),
            t.f_m().raw(),
            t.rtt_us.unwrap_or(0),
            t.rx_applied,
            t.rx_lost,
            d.bad(),
            RX_OVERFLOW.bytes(),
            self.faults.tx_full,
            self.faults.tx_busy,
            stop,
            self.estop.engagements()
        );
    }
}
