//! Passive stiffness updates of a spring model within one contact (a model
//! beyond the paper's walls, which its section 5 and conclusion point
//! to). The energy stored in a rendered spring is
//! `V = k d^2 / 2` (`d` the penetration), and a model update does work
//! `P = k' d^2 / 2 - k d x_obj'` on the hand (`-F_m v_m = dV/dt - P`):
//! - an increase is applied at once with the surface moved toward the hand
//!   so that the force stays continuous: `V = F^2 / 2k` drops;
//! - a decrease is ramped over `SessionParams::spring_decrease_ramp` on a
//!   fixed surface: the force falls
//!   continuously and `P = k' d^2 / 2 < 0`;
//! - with the hand out of contact of the received model any update is
//!   applied at once, surface offset dropped: nothing is stored, nothing
//!   steps.
//!
//! Stiffness is a ratio `r = k / Kp_m` in Q30 (`ONE_Q30` = a wall), so the
//! proxy renders it (see [`super::render::haptic_proxy_nm`]).

use crate::fixed::{lerp, ratio_q30, scale_q30, Ramp, ONE_Q30};

/// The stiffness the update rule renders, and the surface offset left by
/// stiffness increases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct StiffnessUpdate {
    /// Stiffness applied (or ramped toward), `k / Kp_m`, Q30.
    pub r_q30: i32,
    /// Start of a decrease ramp: `(r_from_q30, t0_us)`.
    ramp: Option<(i32, u32)>,
    /// Surface offset toward the hand, nm (`>= 0`).
    pub off_nm: i32,
}

impl StiffnessUpdate {
    /// Stiffness `r_q30` applied, no offset, no ramp.
    pub const fn at(r_q30: i32) -> Self {
        Self {
            r_q30,
            ramp: None,
            off_nm: 0,
        }
    }

    /// Stiffness rendered at `now_us`, Q30.
    #[inline]
    pub fn r_at(&self, now_us: u32, fade: &Ramp) -> i32 {
        match self.ramp {
            None => self.r_q30,
            Some((r0, t0)) => lerp(r0, self.r_q30, fade.progress(now_us.wrapping_sub(t0))),
        }
    }

    /// Apply the received spring (surface `x_t_nm`, stiffness `r_t_q30`)
    /// with the hand at `x_m_nm`, by the rules of the module docs.
    #[inline]
    pub fn update(&mut self, now_us: u32, x_m_nm: i32, x_t_nm: i32, r_t_q30: i32, fade: &Ramp) {
        if r_t_q30 == self.r_q30 && self.ramp.is_none() && self.off_nm == 0 {
            // Already `at(r_t_q30)`: nothing to apply, in contact or not.
            return;
        }
        self.apply(now_us, x_m_nm, x_t_nm, r_t_q30, fade);
    }

    #[inline(never)]
    fn apply(&mut self, now_us: u32, x_m_nm: i32, x_t_nm: i32, r_t_q30: i32, fade: &Ramp) {
        if x_m_nm <= x_t_nm {
            *self = Self::at(r_t_q30);
            return;
        }
        if let Some((_, t0)) = self.ramp {
            if fade.progress(now_us.wrapping_sub(t0)) == ONE_Q30 {
                self.ramp = None;
            }
        }
        if r_t_q30 == self.r_q30 {
            return;
        }
        let r_now = self.r_at(now_us, fade);
        let pen_nm = x_m_nm.saturating_sub(x_t_nm.saturating_add(self.off_nm));
        if r_t_q30 > r_now {
            if pen_nm > 0 {
                // r_t d' = r_now d: the force does not step.
                let d_nm = scale_q30(pen_nm, ratio_q30(r_now, r_t_q30));
                self.off_nm = x_m_nm.saturating_sub(d_nm).saturating_sub(x_t_nm);
            }
            self.ramp = None;
        } else {
            self.ramp = (pen_nm > 0).then_some((r_now, now_us));
        }
        self.r_q30 = r_t_q30;
    }
}
