//! The operator's scripted motion: waypoints and the hand that follows them.

use alloc::vec::Vec;

/// Piecewise interpolation through `(t, value)` waypoints, held constant
/// before the first and after the last.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Waypoints {
    pts: Vec<(f64, f64)>,
    smooth: bool,
}

impl Waypoints {
    /// `smooth` uses a quintic smoothstep between waypoints (zero velocity
    /// and acceleration at each waypoint); otherwise linear. The times of
    /// `pts` must not decrease (scenarios are checked for it); two equal
    /// times make a step.
    pub fn new(pts: Vec<(f64, f64)>, smooth: bool) -> Self {
        Self { pts, smooth }
    }

    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    pub fn points(&self) -> &[(f64, f64)] {
        &self.pts
    }

    /// Value and time derivative at `t` (0 for an empty list).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let Some(&(t0, v0)) = self.pts.first() else {
            return (0.0, 0.0);
        };
        if t <= t0 {
            return (v0, 0.0);
        }
        for w in self.pts.windows(2) {
            let ((ta, a), (tb, b)) = (w[0], w[1]);
            if t < tb {
                let span = tb - ta;
                if span <= 0.0 {
                    return (b, 0.0);
                }
                let u = (t - ta) / span;
                return if self.smooth {
                    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u);
                    (a + (b - a) * s, (b - a) * ds / span)
                } else {
                    (a + (b - a) * u, (b - a) / span)
                };
            }
        }
        (self.pts[self.pts.len() - 1].1, 0.0)
    }
}

/// The operator's hand: a spring-damper pulling the device toward a
/// scripted position, plus a scripted push force.
#[derive(Debug, Clone, PartialEq)]
pub struct Hand {
    pub stiffness: f64,
    pub damping: f64,
    pub mass: f64,
    pub trajectory: Waypoints,
    pub push: Waypoints,
}

impl Hand {
    /// Target position (NaN when there is no trajectory).
    pub fn target(&self, t: f64) -> f64 {
        if self.trajectory.is_empty() {
            f64::NAN
        } else {
            self.trajectory.eval(t).0
        }
    }

    /// Force of the hand on the device at time `t`, device at `x`, `v`.
    pub fn force(&self, t: f64, x: f64, v: f64) -> f64 {
        let mut f = self.push.eval(t).0;
        if !self.trajectory.is_empty() {
            let (xr, vr) = self.trajectory.eval(t);
            f += self.stiffness * (xr - x) + self.damping * (vr - v);
        } else {
            f -= self.damping * v;
        }
        f
    }
}
