//! `--features bringup`: no control loop and no host. Reads the encoders
//! and pulses one motor at a time at a low torque, so the encoder signs
//! and motor directions can be checked before the first run (README,
//! "Bring-up").
//!
//! Each joint in turn: 300 ms at `+PULSE_FRACTION` of its torque limit,
//! 700 ms off, 300 ms at `-PULSE_FRACTION`, 700 ms off. After each pulse
//! the log shows how far the joint's count moved: positive after the
//! positive pulse means motor and encoder agree.

/// Fraction of the torque limit in a pulse.
pub const PULSE_FRACTION_PERMILLE: i64 = 50;
const PULSE_MS: u32 = 300;
const REST_MS: u32 = 700;
const PHASE_MS: u32 = 2 * (PULSE_MS + REST_MS);

/// What to do this millisecond.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Step {
    /// Joint torque commands, uNm.
    pub torques: [i32; 3],
    /// A pulse ended: (joint, its sign, counts moved during the pulse).
    pub report: Option<(usize, i8, i32)>,
}

pub struct Bringup {
    limits_unm: [u32; 3],
    start_count: i32,
}

impl Bringup {
    pub fn new(limits_unm: [u32; 3]) -> Self {
        Self {
            limits_unm,
            start_count: 0,
        }
    }

    /// The command at millisecond `ms` since start, with the counts now.
    pub fn step(&mut self, ms: u32, counts: [i32; 3]) -> Step {
        let joint = ((ms / PHASE_MS) % 3) as usize;
        let t = ms % PHASE_MS;
        let sign: i8 = if t < PULSE_MS + REST_MS { 1 } else { -1 };
        let t_half = t % (PULSE_MS + REST_MS);
        let mut torques = [0; 3];
        let mut report = None;
        if t_half == 0 {
            self.start_count = counts[joint];
        }
        if t_half < PULSE_MS {
            let mag = self.limits_unm[joint] as i64 * PULSE_FRACTION_PERMILLE / 1000;
            torques[joint] = (mag * sign as i64) as i32;
        } else if t_half == PULSE_MS {
            report = Some((joint, sign, counts[joint].wrapping_sub(self.start_count)));
        }
        Step { torques, report }
    }
}
