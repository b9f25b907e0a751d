//! The slave's position command shaped online to the arm's speed and
//! acceleration limits: a time-optimal, acceleration- and speed-limited
//! tracker of a moving target (the second-order case of online trajectory
//! generation; Berscheid & Kröger, *Jerk-limited Real-time Trajectory
//! Generation with Arbitrary Target States*, 2021).
//!
//! Model-mediated teleoperation leaves the operator's hand free in free
//! space, so the task position may run faster than the arm can follow:
//! a 7 kg arm with a 50 N actuator needs 0.18 s to move 5 cm rest to rest.
//! Unshaped, the position law then sits at the force limit and the arm
//! reaches the object at the hand's speed. Shaped, the command moves at
//! most `max_speed` with at most `max_accel`.
//!
//! Each tick the shaper moves as the target moves, plus a closing speed
//! on the remaining gap that it can still brake from (`sqrt(2 a |gap|)`,
//! in whole ticks, at most the whole gap in one tick), then limits the change of speed to
//! `max_accel dt` and the speed to `max_speed`. A target that moves within
//! the limits is therefore reproduced exactly, tick for tick. Jerk is not
//! limited: the rig's limits are its force and speed.

/// The shaped command: position m, velocity m/s, mean acceleration over
/// the tick m/s^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shaped {
    pub x: f64,
    pub v: f64,
    pub a: f64,
}

/// Online shaping of one position command.
#[derive(Debug, Clone)]
pub struct Shaper {
    max_speed: f64,
    max_accel: f64,
    /// The shaped command and its velocity; `None` after a reset.
    state: Option<(f64, f64)>,
    /// The previous raw command, m (its motion is the target's velocity).
    last_raw: Option<f64>,
}

impl Shaper {
    /// A shaper with speed `max_speed` m/s and acceleration `max_accel`
    /// m/s^2 limits.
    pub fn new(max_speed: f64, max_accel: f64) -> Self {
        Shaper {
            max_speed: max_speed.abs(),
            max_accel: max_accel.abs(),
            state: None,
            last_raw: None,
        }
    }

    /// Forget the past: the next command passes as it is and the shaping
    /// starts from its motion (after a change of law, so the law that
    /// takes over is not handed a motion it did not command).
    pub fn reset(&mut self) {
        self.state = None;
        self.last_raw = None;
    }

    /// One tick of `dt` s: the raw command `x_raw` m, shaped.
    pub fn step(&mut self, dt: f64, x_raw: f64) -> Shaped {
        let dt = dt.max(1e-6);
        let v_raw = self.last_raw.map_or(0.0, |x0| (x_raw - x0) / dt);
        self.last_raw = Some(x_raw).filter(|x| x.is_finite());
        let Some((x, v)) = self.state.filter(|_| x_raw.is_finite()) else {
            // Nothing to shape against yet: take the command as it is,
            // moving as it moves once that is known.
            self.state = Some((x_raw, 0.0)).filter(|s| s.0.is_finite());
            return Shaped {
                x: x_raw,
                v: 0.0,
                a: 0.0,
            };
        };
        // The gap left if the shaper moved with the target this tick.
        let gap = x_raw - (x + v_raw * dt);
        // The speed braked to zero at max_accel over the gap, in whole
        // ticks: k dv + (k - 1) dv + ... covers it (the continuous
        // `sqrt(2 a gap)` would overshoot by up to a tick's travel).
        let dv = self.max_accel * dt;
        let braking = dv * ((0.25 + 2.0 * gap.abs() / (dv * dt)).sqrt() - 0.5);
        let closing = (gap.abs() / dt).min(braking);
        let v_want = v_raw + closing.copysign(gap);
        let v_new = v_want
            .clamp(v - dv, v + dv)
            .clamp(-self.max_speed, self.max_speed);
        let x_new = x + v_new * dt;
        self.state = Some((x_new, v_new));
        Shaped {
            x: x_new,
            v: v_new,
            a: (v_new - v) / dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// A target within the limits passes unchanged.
    #[test]
    fn a_slow_target_passes() {
        let mut s = Shaper::new(0.3, 6.0);
        for k in 0..2000 {
            let t = k as f64 * DT;
            // Peak speed 0.126 m/s, peak acceleration 0.79 m/s^2.
            let x = 0.02 * (1.0 - (2.0 * std::f64::consts::PI * t).cos());
            let out = s.step(DT, x);
            assert!((out.x - x).abs() < 1e-12, "{t}: {} vs {x}", out.x);
        }
    }

    /// A step of 5 cm is reached at no more than the limits, without
    /// overshoot, in about the time-optimal time.
    #[test]
    fn a_step_is_reached_within_the_limits() {
        let (vmax, amax) = (0.3, 6.0);
        let mut s = Shaper::new(vmax, amax);
        s.step(DT, 0.0);
        let mut reached = None;
        let mut last = s.step(DT, 0.0);
        for k in 0..1000 {
            let out = s.step(DT, 0.05);
            assert!(out.v.abs() <= vmax + 1e-12, "speed {}", out.v);
            assert!(out.a.abs() <= amax + 1e-9, "acceleration {}", out.a);
            assert!(out.x <= 0.05 + 1e-6, "overshoot {}", out.x);
            if reached.is_none() && (out.x - 0.05).abs() < 1e-9 {
                reached = Some(k as f64 * DT);
            }
            last = out;
        }
        // Accelerate 50 ms, cruise, brake 50 ms: 0.05/0.3 + 0.05 = 0.217 s.
        let t = reached.expect("the step is reached");
        assert!((0.2..0.25).contains(&t), "reached at {t} s");
        assert_eq!(last.v, 0.0);
    }
}
