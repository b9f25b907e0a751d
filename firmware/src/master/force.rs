//! From the architecture's force to the Cartesian force command: the fade
//! of a closed session's force, the force limit, and the centering spring
//! of the two axes that do not render the model.

use super::measure::Measurement;
use super::session::STATUS_PERIOD_US;
use super::watchdog::Fade;
use crate::config::Axis;
use crate::fixed::{limit, mul_shr, ratio_q30, sat, scale_q30, Ramp, ONE_Q30};

/// The force of a closed session, fading out linearly over the new
/// session's carry fade (`SessionParams::carry_fade`). If the old session
/// rendered a model the push is also capped by the old model along the
/// carried force: at most `Kp_m,old` times the hand's depth beyond the old
/// proxy in that direction, so a hand that backs off the old contact point
/// feels nothing, as in a removal (paper 4.2).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Carry {
    f0_un: [i32; 3],
    t0_us: u32,
    /// Old proxy, nm, and old `Kp_m`, Q16 uN/nm.
    wall: Option<([i32; 3], i32)>,
}

impl Carry {
    pub const fn new(f0_un: [i32; 3], t0_us: u32, wall: Option<([i32; 3], i32)>) -> Self {
        Self { f0_un, t0_us, wall }
    }

    /// The carried force at `now_us`, uN, and whether the fade has ended.
    #[inline(never)]
    pub fn force_un(&self, now_us: u32, x_m_nm: [i32; 3], fade: &Ramp) -> ([i32; 3], bool) {
        let s = fade.progress(now_us.wrapping_sub(self.t0_us));
        let mut g_q30 = ONE_Q30 - s;
        if let Some((proxy_nm, kp_q16)) = self.wall {
            g_q30 = g_q30.min(self.wall_share_q30(proxy_nm, kp_q16, x_m_nm));
        }
        (self.f0_un.map(|c| scale_q30(c, g_q30)), s == ONE_Q30)
    }

    /// The old model's push along the carried force over its size, Q30 in
    /// `0..=1`: `Kp (p - x_m) . f0 / |f0|^2`, both terms shifted into 31
    /// bits so the division is a 32-bit one.
    #[cold]
    fn wall_share_q30(&self, proxy_nm: [i32; 3], kp_q16: i32, x_m_nm: [i32; 3]) -> i32 {
        let w = [0, 1, 2].map(|i| mul_shr::<16>(proxy_nm[i].saturating_sub(x_m_nm[i]), kp_q16));
        let dot = |a: [i32; 3], b: [i32; 3]| -> i64 {
            (0..3).map(|i| ((a[i] as i64) * (b[i] as i64)) >> 2).sum()
        };
        let (num, den) = (dot(w, self.f0_un), dot(self.f0_un, self.f0_un));
        let shift = (64 - den.leading_zeros()).saturating_sub(31);
        ratio_q30(sat(num >> shift), sat(den >> shift))
    }
}

/// `f_un` within `±l` on every axis, its direction kept: the largest
/// component becomes `±l`, the others are scaled with it.
#[inline]
pub(crate) fn limit_vec(f_un: [i32; 3], l: i32) -> [i32; 3] {
    let big = f_un.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0);
    if big <= l.max(0) as u32 {
        return f_un;
    }
    scale_to(f_un, big, l)
}

/// [`limit_vec`] beyond the limit (rare: not inlined).
#[cold]
#[inline(never)]
fn scale_to(f_un: [i32; 3], big: u32, l: i32) -> [i32; 3] {
    let g_q30 = ratio_q30(l, big.min(i32::MAX as u32) as i32);
    f_un.map(|c| {
        if c.unsigned_abs() == big {
            limit(c, l)
        } else {
            scale_q30(c, g_q30)
        }
    })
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
    pub fn apply(&mut self, now_us: u32, f_un: [i32; 3], f_max_un: i32) -> ([i32; 3], Option<u32>) {
        let f = limit_vec(f_un, f_max_un);
        let limited = !crate::fixed::same3(f, f_un);
        let quiet = self
            .status_t_us
            .is_none_or(|t| now_us.wrapping_sub(t) >= STATUS_PERIOD_US);
        let report = limited && !self.limited && quiet;
        if report {
            self.status_t_us = Some(now_us);
        }
        self.limited = limited;
        let big = f.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0);
        (f, report.then_some(big))
    }
}

/// A soft spring-damper holding the two axes that do not render the
/// paper's 1-DOF model at home (the 1-D special case's option,
/// `BoardConfig::centering`); it fades in over the centering fade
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

    /// The Cartesian force command, uN (device frame): `f_un`, plus on the
    /// two axes other than the rendered one the centering force (each of
    /// them limited to `f_max_un`).
    #[inline]
    pub fn forces_un(
        &self,
        now_us: u32,
        fade: &Ramp,
        f_un: [i32; 3],
        f_max_un: i32,
        m: &Measurement,
    ) -> [i32; 3] {
        // Off (a 3-D model): nothing to add, and `f_un` is already within
        // `f_max_un` as a vector, so on each axis.
        if self.k_q16 == 0 && self.b_q16 == 0 {
            return f_un;
        }
        let g_q30 = match self.fade {
            Some(f) => f.gain_q30(now_us, fade),
            None => 0,
        };
        let mut f = f_un;
        for (i, fi) in f.iter_mut().enumerate() {
            if i != self.axis.index() {
                let dx = self.home_nm[i].saturating_sub(m.p_nm[i]);
                let spring = mul_shr::<16>(dx, self.k_q16);
                let damper = mul_shr::<16>(m.v_um_s[i], self.b_q16);
                let c = scale_q30(spring.saturating_sub(damper), g_q30);
                *fi = limit(fi.saturating_add(c), f_max_un);
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::{limit_vec, Carry};
    use crate::fixed::Ramp;

    #[test]
    fn the_limit_scales_the_vector_and_keeps_its_direction() {
        assert_eq!(limit_vec([3, -4, 0], 10), [3, -4, 0]);
        let f = limit_vec([30_000_000, -15_000_000, 6_000_000], 20_000_000);
        assert_eq!(f[0], 20_000_000);
        assert!(
            (f[1] + 10_000_000).abs() <= 1 && (f[2] - 4_000_000).abs() <= 1,
            "{f:?}"
        );
        assert_eq!(
            limit_vec([0, -25_000_000, 0], 20_000_000),
            [0, -20_000_000, 0]
        );
    }

    #[test]
    fn a_carried_push_is_capped_by_the_old_wall_along_its_direction() {
        // 8 N pushing back along -x from an old proxy 2 mm behind the hand
        // (Kp = 4000 N/m = 262144 in Q16 uN/nm).
        let c = Carry::new([-8_000_000, 0, 0], 0, Some(([0, 0, 0], 262_144)));
        let fade = Ramp::new(300_000);
        let (f, _) = c.force_un(0, [2_000_000, 0, 0], &fade);
        assert!((f[0] + 8_000_000).abs() <= 8, "{f:?}");
        // Backed off to 1 mm: the old wall gives 4 N, not the faded 8 N.
        let (f, _) = c.force_un(1_000, [1_000_000, 0, 0], &fade);
        assert!((f[0] + 4_000_000).abs() <= 8, "{f:?}");
        // Behind the old proxy: nothing.
        let (f, done) = c.force_un(2_000, [-1_000_000, 0, 0], &fade);
        assert_eq!((f, done), ([0; 3], false));
    }
}
