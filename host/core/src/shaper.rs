//! The slave's position command shaped online to the arm's speed and
//! acceleration limits, by Ruckig's target tracking (Berscheid & Kröger,
//! *Jerk-limited Real-time Trajectory Generation with Arbitrary Target
//! States*, 2021).
//!
//! Model-mediated teleoperation leaves the operator's hand free in free
//! space, so the task position may run faster than the arm can follow:
//! a 7 kg arm with a 50 N actuator needs 0.18 s to move 5 cm rest to rest.
//! Unshaped, the position law then sits at the force limit and the arm
//! reaches the object at the hand's speed. Shaped, the command moves at
//! most `max_speed` with at most `max_accel`, and a command within the
//! limits passes unchanged (Ruckig tracks a reachable moving target
//! exactly).
//!
//! Jerk is not limited (the limit is set far above what a 1 kHz tick can
//! show): the arm's limits are its force and speed, and a jerk limit would
//! make the shaper lag a command that is within them.

use rsruckig::prelude::*;
use rsruckig::trackig::{TargetState, Trackig};

/// Jerk bound given to the generator, m/s^3: accelerations change within
/// one tick (1 kHz) of any `max_accel` up to 100 m/s^2.
const UNLIMITED_JERK_M_PER_S3: f64 = 1.0e6;

/// The shaped command: position m, velocity m/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaped {
    pub x: f64,
    pub v: f64,
}

/// Online shaping of one position command.
pub struct Shaper {
    otg: Trackig<1, IgnoreErrorHandler>,
    input: InputParameter<1>,
    output: OutputParameter<1>,
    target: TargetState<1>,
    /// The previous raw command, m, and its velocity, m/s (finite
    /// differences give the target's velocity and acceleration); `None`
    /// after a reset.
    last_x: Option<f64>,
    last_v: Option<f64>,
}

impl std::fmt::Debug for Shaper {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shaper")
            .field("x", &self.input.current_position[0])
            .field("v", &self.input.current_velocity[0])
            .finish()
    }
}

impl Clone for Shaper {
    fn clone(&self) -> Self {
        let mut s = Shaper::new(
            self.input.max_velocity[0],
            self.input.max_acceleration[0],
            self.otg.delta_time,
        );
        s.input.current_position[0] = self.input.current_position[0];
        s.input.current_velocity[0] = self.input.current_velocity[0];
        s.input.current_acceleration[0] = self.input.current_acceleration[0];
        s.last_x = self.last_x;
        s.last_v = self.last_v;
        s
    }
}

impl Shaper {
    /// A shaper with speed `max_speed` m/s and acceleration `max_accel`
    /// m/s^2 limits for ticks of `dt` s.
    pub fn new(max_speed: f64, max_accel: f64, dt: f64) -> Self {
        let mut input = InputParameter::new(None);
        input.max_velocity[0] = max_speed;
        input.max_acceleration[0] = max_accel;
        input.max_jerk[0] = UNLIMITED_JERK_M_PER_S3;
        Shaper {
            otg: Trackig::new(None, dt),
            input,
            output: OutputParameter::new(None),
            target: TargetState::new(None),
            last_x: None,
            last_v: None,
        }
    }

    /// Forget the past: the next two commands pass as they are and the
    /// shaping starts from their motion (after a change of law, so the law
    /// that takes over is not handed a motion it did not command).
    pub fn reset(&mut self) {
        self.last_x = None;
        self.last_v = None;
    }

    /// One tick of `dt` s: the raw command `x_raw` m, shaped.
    pub fn step(&mut self, dt: f64, x_raw: f64) -> Shaped {
        let dt = dt.max(1e-6);
        let v_raw = self.last_x.map(|x0| (x_raw - x0) / dt);
        let a_raw = match (v_raw, self.last_v) {
            (Some(v), Some(v0)) => Some((v - v0) / dt),
            _ => None,
        };
        self.last_x = Some(x_raw).filter(|x| x.is_finite());
        self.last_v = v_raw.filter(|v| v.is_finite());
        let (Some(v_raw), Some(a_raw)) = (v_raw, a_raw) else {
            // Nothing to shape against yet.
            return self.pass(x_raw, v_raw.unwrap_or(0.0));
        };
        let vmax = self.input.max_velocity[0];
        let amax = self.input.max_acceleration[0];
        self.target.position[0] = x_raw;
        self.target.velocity[0] = v_raw.clamp(-vmax, vmax);
        self.target.acceleration[0] = a_raw.clamp(-amax, amax);
        self.otg.delta_time = dt;
        let ok = self
            .otg
            .update(&self.target, &self.input, &mut self.output)
            .is_ok();
        if !ok || !self.output.new_position[0].is_finite() {
            return self.pass(x_raw, v_raw);
        }
        self.output.pass_to_input(&mut self.input);
        Shaped {
            x: self.input.current_position[0],
            v: self.input.current_velocity[0],
        }
    }

    /// Hand the command through and take its motion as the shaper's.
    fn pass(&mut self, x: f64, v: f64) -> Shaped {
        self.input.current_position[0] = x;
        self.input.current_velocity[0] = v;
        self.input.current_acceleration[0] = 0.0;
        self.otg.reset();
        Shaped { x, v }
    }
}
