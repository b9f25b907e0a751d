//! Board adapter: the core wired to hardware through `embedded-hal` 1.0
//! (motors), `embedded-io` (serial) and this crate's [`Encoders`].
//!
//! # Duty -> torque (what a simulator must invert)
//! [`PwmDirMotors`] drives each joint with one PWM channel for the
//! magnitude and one output pin for the sign:
//! `duty = round(|tau| / torque_limit * max_duty)` with `|tau|` clipped to
//! `torque_limit`, direction pin high iff `tau > 0`. The motor torque is
//! therefore `tau = duty / max_duty * torque_limit`, positive when the pin
//! is high, negative when low ([`duty_to_torque`]), with `tau` in the
//! joint's positive direction (the direction of increasing encoder counts).

use crate::config::BoardConfig;
use crate::kinematics::Kinematics;
use crate::master::{MasterCore, TickInput};
use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;
use embedded_io::{Read, ReadReady, Write};
use protocol::frame::{encode, Decoder, MAX_FRAME};

/// Joint encoders (embedded-hal 1.0 has no encoder trait).
pub trait Encoders {
    type Error;
    /// Counts of the three joints; 0 = the home pose.
    fn read(&mut self) -> Result<[i32; 3], Self::Error>;
}

/// Whatever turns joint torque commands (uNm) into motor drive.
pub trait MotorDrive {
    type Error;
    fn set_torques(&mut self, torques_unm: [i32; 3]) -> Result<(), Self::Error>;
}

/// Error of [`PwmDirMotors`]: from a PWM channel or a direction pin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotorError<P, D> {
    Pwm(P),
    Dir(D),
}

/// Three motors, each a PWM magnitude plus a direction pin (see the
/// module docs for the exact duty -> torque mapping).
pub struct PwmDirMotors<P, D> {
    pwm: [P; 3],
    dir: [D; 3],
    /// Torque at full duty, uNm.
    limit: [u32; 3],
    /// `max_duty * 2^32 / limit`, so `duty = |tau| * scale >> 32`.
    scale_q32: [u64; 3],
}

/// `(max_duty << 32) / limit` (0 for a zero limit) by shift and subtract:
/// a 64-bit division is a ~1 KB library routine on the M4.
fn duty_scale_q32(max_duty: u16, limit: u32) -> u64 {
    if limit == 0 {
        return 0;
    }
    let l = limit as u64;
    let mut q = (max_duty as u32 / limit) as u64;
    let mut r = (max_duty as u32 % limit) as u64;
    for _ in 0..32 {
        r <<= 1;
        q <<= 1;
        if r >= l {
            r -= l;
            q |= 1;
        }
    }
    q
}

impl<P: SetDutyCycle, D: OutputPin> PwmDirMotors<P, D> {
    /// Motors whose full-duty torques are the board's torque limits (the
    /// limits [`MasterCore`] clips its commands to).
    pub fn from_config(pwm: [P; 3], dir: [D; 3], cfg: &BoardConfig) -> Self {
        Self::new(pwm, dir, cfg.torque_limits_unm())
    }

    /// `torque_limit_unm[j]` is the torque of joint `j` at full duty.
    pub fn new(pwm: [P; 3], dir: [D; 3], torque_limit_unm: [u32; 3]) -> Self {
        let mut scale_q32 = [0u64; 3];
        for j in 0..3 {
            scale_q32[j] = duty_scale_q32(pwm[j].max_duty_cycle(), torque_limit_unm[j]);
        }
        Self {
            pwm,
            dir,
            limit: torque_limit_unm,
            scale_q32,
        }
    }

    /// Duty for `|tau|` on joint `j` (`|tau| <= limit`, so the product stays
    /// below `max_duty * 2^32 < 2^48`).
    pub fn duty_for(&self, j: usize, tau_unm: i32) -> u16 {
        let mag = tau_unm.unsigned_abs().min(self.limit[j]) as u64;
        let d = (mag * self.scale_q32[j] + (1 << 31)) >> 32;
        d.min(u16::MAX as u64) as u16
    }

    /// Full-duty torque of each joint, uNm.
    pub fn torque_limits_unm(&self) -> [u32; 3] {
        self.limit
    }

    pub fn channels(&self) -> (&[P; 3], &[D; 3]) {
        (&self.pwm, &self.dir)
    }

    pub fn channels_mut(&mut self) -> (&mut [P; 3], &mut [D; 3]) {
        (&mut self.pwm, &mut self.dir)
    }
}

impl<P: SetDutyCycle, D: OutputPin> MotorDrive for PwmDirMotors<P, D> {
    type Error = MotorError<P::Error, D::Error>;

    fn set_torques(&mut self, torques_unm: [i32; 3]) -> Result<(), Self::Error> {
        for (j, &tau) in torques_unm.iter().enumerate() {
            let duty = self.duty_for(j, tau);
            if tau > 0 {
                self.dir[j].set_high().map_err(MotorError::Dir)?;
            } else {
                self.dir[j].set_low().map_err(MotorError::Dir)?;
            }
            self.pwm[j].set_duty_cycle(duty).map_err(MotorError::Pwm)?;
        }
        Ok(())
    }
}

/// Inverse of the PWM mapping: the torque (uNm) a motor with full-duty
/// torque `limit_unm` produces at `duty` of `max_duty`, direction pin
/// `dir_high`. Exact within half a duty step.
pub fn duty_to_torque(duty: u16, max_duty: u16, dir_high: bool, limit_unm: u32) -> i32 {
    if max_duty == 0 {
        return 0;
    }
    // duty * limit / max as duty * (limit / max) + duty * (limit % max) / max:
    // the same floor with 32-bit divisions only (duty * r < 2^32).
    let (duty, max) = (duty.min(max_duty) as u32, max_duty as u32);
    let (q, r) = (limit_unm / max, limit_unm % max);
    let mag = (duty as u64 * q as u64 + (duty * r / max) as u64) as i64;
    let t = if dir_high { mag } else { -mag };
    t.clamp(i32::MIN as i64, i32::MAX as i64) as i32
}

/// Which piece of hardware failed in [`Board::tick`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoardError<E, M, S> {
    /// Encoders unreadable: the motors were set to zero torque.
    Encoder(E),
    Motor(M),
    Serial(S),
}

/// Largest number of serial bytes taken per tick (bounds the tick time;
/// 921600 baud delivers 92 bytes per ms).
pub const MAX_RX_BYTES_PER_TICK: usize = 256;

/// The core plus its hardware.
pub struct Board<K: Kinematics, E, M, S> {
    core: MasterCore<K>,
    encoders: E,
    motors: M,
    serial: S,
    decoder: Decoder,
    /// The outgoing frame: kept here rather than zeroed on the stack every
    /// tick.
    io_buf: [u8; MAX_FRAME],
}

impl<K, E, P, D, S> Board<K, E, PwmDirMotors<P, D>, S>
where
    K: Kinematics,
    P: SetDutyCycle,
    D: OutputPin,
{
    /// The board of the device `cfg`: its core, and PWM/direction motors
    /// whose full-duty torques are the core's torque limits (converted once,
    /// by [`MasterCore::new`]).
    pub fn from_config(
        cfg: &BoardConfig,
        kin: K,
        encoders: E,
        pwm: [P; 3],
        dir: [D; 3],
        serial: S,
    ) -> Self {
        let core = MasterCore::new(cfg, kin);
        let motors = PwmDirMotors::new(pwm, dir, core.torque_limits_unm());
        Self::new(core, encoders, motors, serial)
    }
}

impl<K: Kinematics, E, M, S> Board<K, E, M, S> {
    pub fn new(core: MasterCore<K>, encoders: E, motors: M, serial: S) -> Self {
        Self {
            core,
            encoders,
            motors,
            serial,
            decoder: Decoder::new(),
            io_buf: [0; MAX_FRAME],
        }
    }
}

impl<K, E, M, S> Board<K, E, M, S>
where
    K: Kinematics,
    E: Encoders,
    M: MotorDrive,
    S: Read + ReadReady + Write,
{
    /// One control period: read encoders, drain the ready serial bytes
    /// through the decoder into the core, tick, drive the motors, write the
    /// outgoing frame.
    #[allow(clippy::type_complexity)]
    pub fn tick(&mut self, now_us: u32) -> Result<(), BoardError<E::Error, M::Error, S::Error>> {
        let counts = match self.encoders.read() {
            Ok(c) => c,
            Err(e) => {
                self.motors.set_torques([0; 3]).map_err(BoardError::Motor)?;
                return Err(BoardError::Encoder(e));
            }
        };
        let mut taken = 0;
        while taken < MAX_RX_BYTES_PER_TICK
            && self.serial.read_ready().map_err(BoardError::Serial)?
        {
            let (serial, core) = (&mut self.serial, &mut self.core);
            // Straight into the decoder's frame buffer: no copy on the way.
            let n = self
                .decoder
                .read_with(
                    |room| {
                        let want = room.len().min(MAX_RX_BYTES_PER_TICK - taken);
                        serial.read(&mut room[..want])
                    },
                    |r| core.receive(now_us, r),
                )
                .map_err(BoardError::Serial)?;
            if n == 0 {
                break;
            }
            taken += n;
        }
        let out = self.core.tick(&TickInput {
            now_us,
            encoders: counts,
            rx: None,
        });
        self.motors
            .set_torques(out.torques)
            .map_err(BoardError::Motor)?;
        if let Some(p) = &out.tx {
            // Encoded in place: no copy of a returned frame array.
            if let Ok(f) = encode(p, &mut self.io_buf) {
                self.serial.write_all(f).map_err(BoardError::Serial)?;
            }
        }
        Ok(())
    }

    pub fn core(&self) -> &MasterCore<K> {
        &self.core
    }

    pub fn core_mut(&mut self) -> &mut MasterCore<K> {
        &mut self.core
    }

    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    pub fn encoders_mut(&mut self) -> &mut E {
        &mut self.encoders
    }

    pub fn motors_mut(&mut self) -> &mut M {
        &mut self.motors
    }

    pub fn serial_mut(&mut self) -> &mut S {
        &mut self.serial
    }
}

#[cfg(test)]
mod tests {
    use super::duty_scale_q32;

    #[test]
    fn duty_scale_equals_the_64_bit_division() {
        for max in [0u16, 1, 4000, 10_000, u16::MAX] {
            for l in [1u32, 7, 714, 3_000_000, 20_000_001, u32::MAX] {
                assert_eq!(
                    duty_scale_q32(max, l),
                    ((max as u64) << 32) / l as u64,
                    "{max} {l}"
                );
            }
            assert_eq!(duty_scale_q32(max, 0), 0);
        }
    }

    #[test]
    fn duty_to_torque_equals_the_64_bit_formula() {
        for max in [1u16, 4000, 10_000, u16::MAX] {
            for duty in [0u16, 1, max / 3, max - 1, max, u16::MAX] {
                for l in [0u32, 1, 714, 3_000_000, u32::MAX] {
                    let d = duty.min(max) as u64;
                    let want = (d * l as u64 / max as u64) as i64;
                    let want = want.min(i32::MAX as i64) as i32;
                    assert_eq!(
                        super::duty_to_torque(duty, max, true, l),
                        want,
                        "{duty}/{max} {l}"
                    );
                }
            }
        }
    }
}
