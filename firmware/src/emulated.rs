//! In-memory peripherals behind the traits [`crate::Board`] is generic
//! over: the encoders, PWM channels, direction pins and serial port a
//! simulator or a bench test sets and reads instead of a HAL. Test doubles,
//! compiled only with the `emulated` feature (which hil-sim, the QEMU
//! self-test in `board-qemu` and the firmware's own tests enable), so a
//! board build never carries them.

use ::core::convert::Infallible;
use embedded_hal::digital::{ErrorType as PinErrorType, OutputPin};
use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
use embedded_io::{ErrorKind, ErrorType as IoErrorType, Read, ReadReady, Write};

use crate::board::{duty_to_torque, Encoders, PwmDirMotors};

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

impl PwmDirMotors<EmulatedPwm, EmulatedPin> {
    /// Torques the emulated motors produce now, uNm ([`duty_to_torque`] of
    /// each channel): what a simulator applies to its plant.
    pub fn torques_unm(&self) -> [i32; 3] {
        let (pwm, dir) = self.channels();
        let limit = self.torque_limits_unm();
        let mut t = [0; 3];
        for (j, tj) in t.iter_mut().enumerate() {
            *tj = duty_to_torque(pwm[j].duty, pwm[j].max, dir[j].high, limit[j]);
        }
        t
    }
}

/// A byte FIFO of fixed capacity (a UART's receive or transmit buffer).
#[derive(Debug, Clone)]
pub struct Fifo<const N: usize> {
    buf: [u8; N],
    start: usize,
    end: usize,
}

impl<const N: usize> Default for Fifo<N> {
    fn default() -> Self {
        Self::new()
    }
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

    pub fn is_empty(&self) -> bool {
        self.start == self.end
    }

    /// Appends as much of `bytes` as fits; returns how many (a full UART
    /// buffer drops the rest).
    pub fn push(&mut self, bytes: &[u8]) -> usize {
        if self.end + bytes.len() > N && self.start > 0 {
            self.compact();
        }
        let n = bytes.len().min(N - self.end);
        self.buf[self.end..self.end + n].copy_from_slice(&bytes[..n]);
        self.end += n;
        n
    }

    /// Moves the waiting bytes to the front, in chunks of `start` bytes:
    /// each chunk's source lies past its destination and past every chunk
    /// copied before it, so non-overlapping copies suffice (`copy_within`
    /// would link a 1.5 KB `memmove` into a board image).
    #[cold]
    #[inline(never)]
    fn compact(&mut self) {
        let (shift, len) = (self.start, self.len());
        let mut done = 0;
        while done < len {
            let n = shift.min(len - done);
            let (dst, src) = self.buf.split_at_mut(done + shift);
            dst[done..done + n].copy_from_slice(&src[..n]);
            done += n;
        }
        self.start = 0;
        self.end = len;
    }

    /// Moves up to `out.len()` bytes out; returns how many.
    pub fn pop(&mut self, out: &mut [u8]) -> usize {
        let n = out.len().min(self.len());
        out[..n].copy_from_slice(&self.buf[self.start..self.start + n]);
        self.start += n;
        if self.start == self.end {
            self.clear();
        }
        n
    }

    /// The bytes waiting, oldest first.
    pub fn as_slice(&self) -> &[u8] {
        &self.buf[self.start..self.end]
    }

    pub fn clear(&mut self) {
        self.start = 0;
        self.end = 0;
    }
}

/// A serial port in memory: bytes the host sent wait in `rx` for the
/// firmware, bytes the firmware wrote wait in `tx` for the host; each holds
/// `N` bytes.
#[derive(Debug, Clone, Default)]
pub struct MemSerial<const N: usize> {
    /// Host -> board bytes not yet read by the firmware.
    pub rx: Fifo<N>,
    /// Board -> host bytes not yet taken by the host.
    pub tx: Fifo<N>,
}

impl<const N: usize> MemSerial<N> {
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

impl<const N: usize> IoErrorType for MemSerial<N> {
    type Error = TxOverflow;
}

impl<const N: usize> ReadReady for MemSerial<N> {
    fn read_ready(&mut self) -> Result<bool, TxOverflow> {
        Ok(!self.rx.is_empty())
    }
}

impl<const N: usize> Read for MemSerial<N> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, TxOverflow> {
        Ok(self.rx.pop(buf))
    }
}

impl<const N: usize> Write for MemSerial<N> {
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

#[cfg(test)]
mod tests {
    use super::Fifo;

    /// A push that does not fit behind the waiting bytes moves them to the
    /// front first, whether they overlap their new place or not.
    #[test]
    fn compaction_keeps_the_waiting_bytes_in_order() {
        let bytes: [u8; 8] = core::array::from_fn(|i| i as u8 + 1);
        for popped in 1..8 {
            let mut f = Fifo::<8>::new();
            assert_eq!(f.push(&bytes), 8);
            let mut out = [0u8; 8];
            assert_eq!(f.pop(&mut out[..popped]), popped);
            assert_eq!(f.push(&[0xAA; 8]), popped, "popped {popped}");
            let mut want = [0u8; 8];
            want[..8 - popped].copy_from_slice(&bytes[popped..]);
            want[8 - popped..].fill(0xAA);
            assert_eq!(f.as_slice(), &want, "popped {popped}");
        }
    }
}
