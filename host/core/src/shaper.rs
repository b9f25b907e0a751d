//! The slave's position command shaped online to the arm's speed and
//! acceleration limits: a time-optimal, acceleration- and speed-limited
//! tracker of a moving target (the second-order case of online trajectory
//! generation; Berscheid & Kröger, *Jerk-limited Real-time Trajectory
//! Generation with Arbitrary Target States*, 2021), engaged only while the
//! command leaves the limits.
//!
//! Model-mediated teleoperation leaves the operator's hand free in free
//! space, so the task position may run faster than the arm can follow:
//! a 7 kg arm with a 50 N actuator needs 0.18 s to move 5 cm rest to rest.
//! Unshaped, the position law then sits at the force limit and the arm
//! reaches the object at the hand's speed. Shaped, the command moves at
//! most `max_speed` with at most `max_accel`.
//!
//! Within the limits the command passes bit for bit. Within them means: a
//! command that keeps the limits, a shadow of this one run all the time,
//! stays within [`DEVIATION`] of it. A short burst of acceleration (a
//! small change of speed) therefore passes; so does the wire's 1 µm
//! quantization ([`protocol::Pos`]), whose tick-to-tick accelerations of a
//! few m/s^2 are not the hand's. The shadow follows the target's speed
//! from differences over [`WINDOW`] ticks. Once the shadow has been behind
//! by more for [`ENGAGE_TICKS`] ticks, with the arm behind the command as
//! well, the shaper takes over from where the arm is (a command that ran
//! away from the arm is not the motion to continue: the arm would have to
//! make up the lag beyond the limits) and moves as the target moves plus a
//! closing speed on the remaining gap that it can still brake from (in
//! whole ticks), with the change of speed limited to `max_accel dt` and
//! the speed to `max_speed`. It lets go once it has met the target and the
//! shadow has stayed with the target for [`RELEASE_TICKS`] ticks
//! (hysteresis).

/// Ticks of the differences that give the target's speed (quantization
/// noise `2 µm / (WINDOW dt)` = 0.4 mm/s).
pub const WINDOW: usize = 5;
/// The command is within the limits while the shadow keeping them stays
/// this close to it, m (1 N of the paper's position law, Kp_s 2000 N/m).
pub const DEVIATION: f64 = 0.5e-3;
/// Consecutive ticks the shadow must stay farther than [`DEVIATION`] from
/// the command before the shaper engages: a command that arrives late and
/// then catches up (packets bunched by the link) is not a fast hand.
pub const ENGAGE_TICKS: u32 = 3;
/// Ticks the target must stay met, and the shadow with it, before the
/// shaper lets go.
pub const RELEASE_TICKS: u32 = 20;
/// The shaped command counts as having met the target this close, m.
pub const MET: f64 = 1e-6;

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
    /// The last `2 WINDOW + 1` raw commands, newest first, m.
    raw: [f64; 2 * WINDOW + 1],
    /// How many of `raw` are filled.
    filled: usize,
    /// The shadow: a command within the limits following the raw one
    /// (position m, velocity m/s); `None` until the window is full.
    shadow: Option<(f64, f64)>,
    /// The shaped command and its velocity while engaged.
    engaged: Option<(f64, f64)>,
    /// Consecutive ticks the engaged shaper met a target within the limits.
    met_ticks: u32,
    /// Consecutive ticks the shadow has been farther than [`DEVIATION`].
    outside_ticks: u32,
}

impl Shaper {
    /// A shaper with speed `max_speed` m/s and acceleration `max_accel`
    /// m/s^2 limits.
    pub fn new(max_speed: f64, max_accel: f64) -> Self {
        Shaper {
            max_speed: max_speed.abs(),
            max_accel: max_accel.abs(),
            raw: [0.0; 2 * WINDOW + 1],
            filled: 0,
            shadow: None,
            engaged: None,
            met_ticks: 0,
            outside_ticks: 0,
        }
    }

    /// Forget the past (after a change of law, so the law that takes over
    /// is not handed a motion it did not command).
    pub fn reset(&mut self) {
        self.filled = 0;
        self.shadow = None;
        self.engaged = None;
        self.met_ticks = 0;
        self.outside_ticks = 0;
    }

    /// One tick of `dt` s: the raw command `x_raw` m, shaped; `None` while
    /// the command passes unchanged. `arm` (position m, velocity m/s) is
    /// where the shaping takes over: a command that ran away from the arm
    /// is not the motion to continue, since the arm would have to make up
    /// the lag beyond the limits.
    pub fn step(&mut self, dt: f64, x_raw: f64, arm: (f64, f64)) -> Option<Shaped> {
        let dt = dt.max(1e-6);
        if !x_raw.is_finite() {
            self.reset();
            return None;
        }
        self.raw.copy_within(0..2 * WINDOW, 1);
        self.raw[0] = x_raw;
        self.filled = (self.filled + 1).min(self.raw.len());
        let v_w = self.windowed(dt)?;
        let shadow = match self.shadow {
            Some(sh) => self.track(dt, sh, x_raw, v_w),
            // The target's own motion: the shadow starts on it.
            None => Shaped {
                x: x_raw,
                v: v_w.clamp(-self.max_speed, self.max_speed),
                a: 0.0,
            },
        };
        self.shadow = Some((shadow.x, shadow.v));
        let within = (shadow.x - x_raw).abs() <= DEVIATION;
        self.outside_ticks = if within { 0 } else { self.outside_ticks + 1 };
        // The arm behind the command, on the shadow's side: an arm already
        // past a command that stops faster than the limits allow is braked
        // by the position law alone.
        let arm_behind = (x_raw - arm.0) * (x_raw - shadow.x) > 0.0;
        let (x, v) = match self.engaged {
            Some(s) => s,
            None if self.outside_ticks < ENGAGE_TICKS || !arm_behind => return None,
            None => (arm.0, arm.1.clamp(-self.max_speed, self.max_speed)),
        };
        let out = self.track(dt, (x, v), x_raw, v_w);
        let met = (out.x - x_raw).abs() <= MET;
        self.met_ticks = if met && within { self.met_ticks + 1 } else { 0 };
        self.engaged = Some((out.x, out.v));
        if self.met_ticks >= RELEASE_TICKS {
            self.engaged = None;
            self.met_ticks = 0;
            return None;
        }
        Some(out)
    }

    /// The raw command's speed (m/s, at this tick) from differences over
    /// [`WINDOW`] ticks; `None` until the window is full.
    fn windowed(&self, dt: f64) -> Option<f64> {
        if self.filled < self.raw.len() {
            return None;
        }
        let h = WINDOW as f64 * dt;
        let (x0, x1, x2) = (self.raw[0], self.raw[WINDOW], self.raw[2 * WINDOW]);
        let a = (x0 - 2.0 * x1 + x2) / (h * h);
        // The difference is the speed half a window back.
        Some((x0 - x1) / h + a * h / 2.0)
    }

    /// One limited step from the shaped `(x, v)` towards the target at
    /// `x_raw` m moving at `v_target` m/s.
    fn track(&self, dt: f64, (x, v): (f64, f64), x_raw: f64, v_target: f64) -> Shaped {
        // The gap left if the shaper moved with the target this tick.
        let gap = x_raw - (x + v_target * dt);
        // The speed braked to zero at max_accel over the gap, in whole
        // ticks: k dv + (k - 1) dv + ... covers it (the continuous
        // `sqrt(2 a gap)` would overshoot by up to a tick's travel).
        let dv = self.max_accel * dt;
        let braking = dv * ((0.25 + 2.0 * gap.abs() / (dv * dt)).sqrt() - 0.5);
        let closing = (gap.abs() / dt).min(braking);
        let v_want = v_target + closing.copysign(gap);
        let v_new = v_want
            .clamp(v - dv, v + dv)
            .clamp(-self.max_speed, self.max_speed);
        Shaped {
            x: x + v_new * dt,
            v: v_new,
            a: (v_new - v) / dt,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1e-3;

    /// A target within the limits passes unchanged, quantized to 1 µm.
    #[test]
    fn a_slow_quantized_target_passes() {
        let mut s = Shaper::new(0.3, 5.0);
        for k in 0..2000 {
            let t = k as f64 * DT;
            // Peak speed 0.126 m/s, peak acceleration 0.79 m/s^2.
            let x = 0.02 * (1.0 - (2.0 * std::f64::consts::PI * t).cos());
            let x = (x * 1e6).round() * 1e-6;
            assert_eq!(s.step(DT, x, (x, 0.0)), None, "shaped at {t} s");
        }
    }

    /// A step of 5 cm is reached at no more than the limits, without
    /// overshoot, in about the time-optimal time, and then let go.
    #[test]
    fn a_step_is_reached_within_the_limits() {
        let (vmax, amax) = (0.3, 5.0);
        let mut s = Shaper::new(vmax, amax);
        for _ in 0..=2 * WINDOW {
            assert_eq!(s.step(DT, 0.0, (0.0, 0.0)), None);
        }
        let mut reached = None;
        let mut released = None;
        for k in 0..1000 {
            // Held with a 1 µm dither (the wire's quantization), which must
            // neither delay the release nor engage the shaper again.
            let target = 0.05 + (k % 2) as f64 * 1e-6;
            let Some(out) = s.step(DT, target, (0.0, 0.0)) else {
                // Until the shadow has been behind for ENGAGE_TICKS.
                if k + 1 >= ENGAGE_TICKS as usize {
                    released.get_or_insert(k);
                }
                continue;
            };
            assert!(released.is_none(), "engaged again at {k}");
            assert!(out.v.abs() <= vmax + 1e-12, "speed {}", out.v);
            assert!(out.a.abs() <= amax + 1e-9, "acceleration {}", out.a);
            // The dither makes the target's windowed speed alternate by
            // 0.8 mm/s, which the acceleration limit rectifies into a lag
            // of a few ticks while braking: a few tens of µm past, at most
            // 0.1 N of the position law.
            assert!(out.x <= 0.05 + 5e-5, "overshoot {}", out.x);
            if reached.is_none() && (out.x - target).abs() <= MET {
                reached = Some(k as f64 * DT);
            }
        }
        // Accelerate 60 ms, cruise, brake 60 ms: 0.05/0.3 + 0.06 = 0.227 s.
        let t = reached.expect("the step is reached");
        assert!((0.2..0.26).contains(&t), "reached at {t} s");
        assert!(released.is_some(), "let go after meeting the target");
    }

    /// A target at the speed limit, quantized to 1 µm, is not shaped.
    #[test]
    fn a_quantized_target_at_the_limit_passes() {
        let mut s = Shaper::new(0.3, 5.0);
        for k in 0..1000 {
            let x = (0.299 * k as f64 * DT * 1e6).round() * 1e-6;
            assert_eq!(s.step(DT, x, (x, 0.299)), None, "shaped at tick {k}");
        }
    }

    /// The shaping takes over from the arm, not from the command that ran
    /// away from it.
    #[test]
    fn the_shaping_takes_over_from_the_arm() {
        let mut s = Shaper::new(0.3, 5.0);
        for _ in 0..=2 * WINDOW {
            assert_eq!(s.step(DT, 0.0, (0.0, 0.0)), None);
        }
        for _ in 1..ENGAGE_TICKS {
            assert_eq!(s.step(DT, 0.05, (0.01, 0.1)), None, "engaged early");
        }
        let out = s.step(DT, 0.05, (0.01, 0.1)).expect("a step is shaped");
        // From 0.1 m/s the speed may grow by 5 mm/s in the tick.
        assert!((out.v - 0.105).abs() < 1e-12, "speed {}", out.v);
        assert!((out.x - (0.01 + 0.105 * DT)).abs() < 1e-12, "at {}", out.x);
    }

    /// A command that stops faster than the limits allow, with the arm
    /// already past it, is left to the position law: taking over from
    /// the arm there would brake it at `max_accel` in one step.
    #[test]
    fn an_arm_past_a_stopping_command_is_not_taken_over() {
        let mut s = Shaper::new(0.3, 5.0);
        for k in 0..=2 * WINDOW {
            let x = -0.1 * k as f64 * DT;
            assert_eq!(s.step(DT, x, (x, -0.1)), None);
        }
        // The command stops dead; the arm runs on 3 mm past it.
        let stop = -0.1 * (2 * WINDOW) as f64 * DT - 2e-3;
        for k in 0..50 {
            let arm = (stop - 3e-3, -0.1);
            assert_eq!(s.step(DT, stop, arm), None, "taken over at tick {k}");
        }
    }

    /// A target that starts at 44 mm/s from rest (an infinite acceleration
    /// for a tick, a lag of 0.2 mm for the limits) is not shaped.
    #[test]
    fn a_small_change_of_speed_passes() {
        let mut s = Shaper::new(0.3, 5.0);
        for k in 0..500 {
            let x = 0.0313 + (k.max(100) - 100) as f64 * 44e-6;
            assert_eq!(s.step(DT, x, (0.03, 0.0)), None, "shaped at tick {k}");
        }
    }
}
