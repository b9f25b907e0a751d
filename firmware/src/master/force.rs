//! From the architecture's force to the Cartesian force command: the fade
//! of a closed session's force, the force limit, and the centering spring
//! of the two axes that do not render the model.

use super::measure::Measurement;
use super::session::STATUS_PERIOD_US;
use super::watchdog::Fade;
use crate::config::Axis;
use crate::fixed::{limit, mul_shr, scale_q30, Ramp, ONE_Q30};

/// The force of a closed session, fading out linearly over the new
/// session's carry fade (`SessionParams::carry_fade`). If the old session rendered a model the push is also
/// capped by the old wall, `Kp_m,old (x_proxy,old - x_m)`: a hand that backs
/// off the old contact point feels nothing, as in a removal (paper 4.2).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Carry {
    f0_un: i32,
    t0_us: u32,
    /// Old proxy, nm, and old `Kp_m`, Q16 uN/nm.
    wall: Option<(i32, i32)>,
}

impl Carry {
    pub const fn new(f0_un: i32, t0_us: u32, wall: Option<(i32, i32)>) -> Self {
        Self { f0_un, t0_us, wall }
    }

    /// The carried force at `now_us`, uN, and whether the fade has ended.
    #[inline]
    pub fn force_un(&self, now_us: u32, x_m_nm: i32, fade: &Ramp) -> (i32, bool) {
        let s = fade.progress(now_us.wrapping_sub(self.t0_us));
        let mut f = scale_q30(self.f0_un, ONE_Q30 - s);
        if let Some((proxy_nm, kp_q16)) = self.wall {
            // Never push harder than the old wall would at this x_m.
            f = f.max(mul_shr::<16>(
                proxy_nm.min(x_m_nm).saturating_sub(x_m_nm),
                kp_q16,
            ));
        }
        (f, s == ONE_Q30)
    }
}

/// The Cartesian force limit, and its `Status{ForceLimit}` reported on the
/// rising edge, at most once a second, so a force hovering at the limit
/// does not crowd out the periodic packets.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ForceLimit {
    limited: bool,
    status_t_us: Option<u32>,
}

impl ForceLimit {
    pub const fn new() -> Self {
        Self {
            limited: false,
            status_t_us: None,
        }
    }

    /// `f_un` within `f_max_un`, and the status detail (the limited force,
    /// uN) when a `Status{ForceLimit}` is due.
    #[inline]
    pub fn apply(&mut self, now_us: u32, f_un: i32, f_max_un: i32) -> (i32, Option<u32>) {
        let limited = f_un > f_max_un || f_un < -f_max_un;
        let f = limit(f_un, f_max_un);
        let quiet = self
            .status_t_us
            .is_none_or(|t| now_us.wrapping_sub(t) >= STATUS_PERIOD_US);
        let report = limited && !self.limited && quiet;
        if report {
            self.status_t_us = Some(now_us);
        }
        self.limited = limited;
        (f, report.then_some(f.unsigned_abs()))
    }
}

/// A soft spring-damper holding the two axes that do not render the model
/// at home; it fades in over the centering fade
/// (`SessionParams::centering_fade`) at the first session and after a
/// safe state.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Centering {
    /// The axis that renders the model.
    axis: Axis,
    /// Tip position at encoder counts 0, nm.
    home_nm: [i32; 3],
    /// Q16 uN/nm and Q16 uN per um/s.
    k_q16: i32,
    b_q16: i32,
    fade: Option<Fade>,
}

impl Centering {
    pub const fn new(axis: Axis, home_nm: [i32; 3], k_q16: i32, b_q16: i32) -> Self {
        Self {
            axis,
            home_nm,
            k_q16,
            b_q16,
            fade: None,
        }
    }

    /// A session opens at `now_us`: fade in unless already on.
    pub fn start(&mut self, now_us: u32) {
        if self.fade.is_none() {
            self.fade = Some(Fade::at(0, now_us, true));
        }
    }

    pub fn stop(&mut self) {
        self.fade = None;
    }

    /// The Cartesian force command, uN: `f_axis_un` on the rendered axis,
    /// the centering force (limited to `f_max_un`) on the two others.
    #[inline]
    pub fn forces_un(
        &self,
        now_us: u32,
        fade: &Ramp,
        f_axis_un: i32,
        f_max_un: i32,
        m: &Measurement,
    ) -> [i32; 3] {
        let g_q30 = match self.fade {
            Some(f) => f.gain_q30(now_us, fade),
            None => 0,
        };
        let mut f = [0i32; 3];
        for (i, fi) in f.iter_mut().enumerate() {
            if i == self.axis.index() {
                *fi = f_axis_un;
            } else {
                let dx = self.home_nm[i].saturating_sub(m.p_nm[i]);
                let spring = mul_shr::<16>(dx, self.k_q16);
                let damper = mul_shr::<16>(m.v_um_s[i], self.b_q16);
                let c = scale_q30(spring.saturating_sub(damper), g_q30);
                *fi = limit(c, f_max_un);
            }
        }
        f
    }
}
