//! What the plant saw, and the checks on it: no force in free space, no
//! pass through the wall, steady contact at `k * penetration` on the wall
//! and on the spring, and no force step at the change of model.

use crate::hio::failure;
#[cfg(feature = "sections")]
use crate::hio::Line;
use crate::script::{SPRING_K, SPRING_TICK, STEADY_TICKS, TICKS, T_MOVE_TICKS};
use micromath::F32Ext;

/// Nearest integer (micromath: no libm, no soft-float doubles).
fn round(x: f32) -> i32 {
    x.round() as i32
}

pub fn mn(f: f32) -> i32 {
    round(f * 1000.0)
}

pub fn um(x: f32) -> i32 {
    round(x * 1e6)
}

/// Steady contact over a window of ticks: sums and range.
#[derive(Clone, Copy)]
struct Window {
    f_sum: f32,
    pen_sum: f32,
    hand_sum: f32,
    f_lo: f32,
    f_hi: f32,
}

/// Steady-contact means and tolerance (all printed by `sections`).
#[cfg_attr(not(feature = "sections"), allow(dead_code))]
pub struct Steady {
    pub f: f32,
    pub pen: f32,
    pub hand: f32,
    pub expected: f32,
    pub range: f32,
    pub tol: f32,
}

impl Window {
    const fn new() -> Self {
        Self {
            f_sum: 0.0,
            pen_sum: 0.0,
            hand_sum: 0.0,
            f_lo: f32::MAX,
            f_hi: f32::MIN,
        }
    }

    fn record(&mut self, f_axis: f32, pen: f32, hand: f32) {
        self.f_sum += f_axis;
        self.pen_sum += pen;
        self.hand_sum += hand;
        self.f_lo = self.f_lo.min(f_axis);
        self.f_hi = self.f_hi.max(f_axis);
    }

    /// Steady contact at `F = -k * penetration` (paper eq. 4 for the wall,
    /// `k = Kp_m`; the spring model for `k < Kp_m`), balanced by the hand.
    fn check(&self, what: &str, k: f32) -> Steady {
        let n = STEADY_TICKS as f32;
        let (f, pen, hand) = (self.f_sum / n, self.pen_sum / n, self.hand_sum / n);
        let expected = -k * pen;
        // 5 mN is about two PWM duty steps at the 0.14 m lever; 0.1% covers
        // the fixed-point J^T and the encoder quantisation.
        let tol = 0.001 * expected.abs() + 0.005;
        let range = self.f_hi - self.f_lo;
        if pen < 1e-4 || (f - expected).abs() > tol || (f + hand).abs() > tol || range > 0.01 {
            failure("steady contact on the ")
                .str(what)
                .str(": force ")
                .i32(mn(f))
                .str(" mN, k * penetration ")
                .i32(mn(expected))
                .str(" mN (penetration ")
                .i32(um(pen))
                .str(" um), hand ")
                .i32(mn(hand))
                .str(" mN, force range ")
                .i32(mn(range))
                .str(" mN")
                .fail();
        }
        Steady {
            f,
            pen,
            hand,
            expected,
            range,
            tol,
        }
    }
}

/// What the plant saw: free-space force, penetration, steady contact on
/// the wall and on the spring, and the force's steps at the change.
pub struct Physics {
    free_force_max: f32,
    free_ticks: u32,
    pen_max: f32,
    wall: Window,
    spring: Window,
    prev_f: f32,
    /// Largest change of force between two ticks while the change of
    /// model is rendered (`t_move` and as long again).
    change_step_max: f32,
}

impl Physics {
    pub fn new() -> Self {
        Self {
            free_force_max: 0.0,
            free_ticks: 0,
            pen_max: 0.0,
            wall: Window::new(),
            spring: Window::new(),
            prev_f: 0.0,
            change_step_max: 0.0,
        }
    }

    pub fn record(&mut self, k: u32, f_axis: f32, pen: f32, hand: f32) {
        if pen < -1e-4 {
            self.free_force_max = self.free_force_max.max(f_axis.abs());
            self.free_ticks += 1;
        }
        if k < SPRING_TICK {
            self.pen_max = self.pen_max.max(pen);
        }
        if (SPRING_TICK - STEADY_TICKS..SPRING_TICK).contains(&k) {
            self.wall.record(f_axis, pen, hand);
        }
        if k >= TICKS - STEADY_TICKS {
            self.spring.record(f_axis, pen, hand);
        }
        if (SPRING_TICK..SPRING_TICK + 2 * T_MOVE_TICKS).contains(&k) {
            self.change_step_max = self.change_step_max.max((f_axis - self.prev_f).abs());
        }
        self.prev_f = f_axis;
    }

    /// No force in free space, no pass through the wall, steady contact on
    /// the wall and on the spring, and no force step at the change.
    pub fn check(&self, kp: f32) -> (Steady, Steady) {
        // No force in free space (paper eq. 4: x_proxy = x_m off the object).
        const FREE_TOL: f32 = 0.005;
        if self.free_ticks < 300 || self.free_force_max > FREE_TOL {
            failure("free-space force up to ")
                .i32(mn(self.free_force_max))
                .str(" mN over ")
                .u32(self.free_ticks)
                .str(" ticks (limit 5 mN, at least 300 ticks)")
                .fail();
        }
        // The deepest penetration of the wall stays within 2 mm.
        if self.pen_max > 0.002 {
            failure("penetration reached ")
                .i32(um(self.pen_max))
                .str(" um")
                .fail();
        }
        let wall = self.wall.check("wall", kp);
        let spring = self.spring.check("spring", SPRING_K as f32);
        // Switched at once, the force would step by (Kp_m - k) times the
        // wall's penetration (2.3 N here); rendered as a jump it moves by
        // at most 1% of that per tick.
        let step_limit = 0.01 * (kp - SPRING_K as f32) * wall.pen;
        if self.change_step_max > step_limit {
            failure("the change to the spring stepped the force by ")
                .i32(mn(self.change_step_max))
                .str(" mN in one tick (limit ")
                .i32(mn(step_limit))
                .str(" mN)")
                .fail();
        }
        (wall, spring)
    }

    #[cfg(feature = "sections")]
    pub fn print(&self, w: &Steady, s: &Steady, f_task_mn: (i32, i32)) {
        let un = |x: f32| round(x * 1e6);
        Line::new()
            .str("physics free_ticks=")
            .u32(self.free_ticks)
            .str(" free_force_max_uN=")
            .i32(un(self.free_force_max))
            .str(" pen_max_um=")
            .i32(um(self.pen_max))
            .str(" change_step_max_uN=")
            .i32(un(self.change_step_max))
            .print();
        for (what, st, f_task) in [("wall", w, f_task_mn.0), ("spring", s, f_task_mn.1)] {
            Line::new()
                .str("physics ")
                .str(what)
                .str(" steady_force_uN=")
                .i32(un(st.f))
                .str(" k_pen_uN=")
                .i32(un(st.expected))
                .str(" hand_uN=")
                .i32(un(st.hand))
                .str(" range_uN=")
                .i32(un(st.range))
                .str(" pen_um=")
                .i32(um(st.pen))
                .str(" f_task_mN=")
                .i32(f_task)
                .print();
        }
    }
}
