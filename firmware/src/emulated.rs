//! In-memory peripherals behind the traits [`crate::Board`] is generic
//! over: the encoders, PWM channels and direction pins a simulator or a
//! bench test sets and reads instead of a HAL. Used by hil-sim's emulated
//! master board and by the QEMU self-test in `board-qemu`.

use ::core::convert::Infallible;
use embedded_hal::digital::{ErrorType as PinErrorType, OutputPin};
use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};

use crate::board::Encoders;

/// Joint encoders whose counts the simulator sets before every tick.
#[derive(Debug, Clone, Copy, Default)]
pub struct EmulatedEncoders {
    pub counts: [i32; 3],
}

impl Encoders for EmulatedEncoders {
    type Error = Infallible;

    fn read(&mut self) -> Result<[i32; 3], Infallible> {
        Ok(self.counts)
    }
}

/// One PWM channel: remembers the duty the firmware set (clamped to
/// `max`, the channel's resolution).
#[derive(Debug, Clone, Copy)]
pub struct EmulatedPwm {
    pub duty: u16,
    pub max: u16,
}

impl EmulatedPwm {
    pub const fn new(max: u16) -> Self {
        Self { duty: 0, max }
    }
}

impl PwmErrorType for EmulatedPwm {
    type Error = Infallible;
}

impl SetDutyCycle for EmulatedPwm {
    fn max_duty_cycle(&self) -> u16 {
        self.max
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        self.duty = duty.min(self.max);
        Ok(())
    }
}

/// A direction output pin.
#[derive(Debug, Clone, Copy, Default)]
pub struct EmulatedPin {
    pub high: bool,
}

impl PinErrorType for EmulatedPin {
    type Error = Infallible;
}

impl OutputPin for EmulatedPin {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.high = false;
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        self.high = true;
        Ok(())
    }
}
