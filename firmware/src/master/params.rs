//! Session parameters: the `Hello`'s wire units converted to the tick's
//! internal units, once per `Hello` (the defaults live in
//! `protocol::defaults`).
//!
//! The handshake carries one fade duration, `t_fade`, for five different
//! fades; each has its own accessor here ([`SessionParams::removal_fade`],
//! [`SessionParams::watchdog_fade`], [`SessionParams::carry_fade`],
//! [`SessionParams::centering_fade`],
//! [`SessionParams::spring_decrease_ramp`]), so every use says which fade
//! it is. All five are the one converted wire value: the parameters are
//! copied every tick, and a ramp apiece would add 64 bytes to that copy.

use crate::fixed::{sat, Ramp};
use protocol::{Architecture, MasterParams};

/// Session parameters in internal units: stiffness and gains in Q16, times
/// as [`Ramp`]s or us, forces in uN.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SessionParams {
    pub arch: Architecture,
    /// Model stiffness `Kp_m`, Q16 uN/nm.
    pub kp_m_q16: i32,
    /// Position-position baseline gains: Q16 uN/nm and Q16 uN per um/s.
    pub kp_pp_q16: i32,
    pub kv_pp_q16: i32,
    /// Position-force force scale `alpha`, Q16.
    pub alpha_q16: i32,
    /// Duration of a detection move (`t_move`, paper 4.2).
    pub t_move: Ramp,
    /// The handshake's `t_fade`, read through the accessor of each fade.
    t_fade: Ramp,
    pub watchdog_us: u32,
    /// Cartesian force limit: the smaller of the host's and the board's, uN.
    pub f_max_un: i32,
}

/// Stiffness mN/m -> Q16 uN/nm (`* 65536 / 1e6` = `* 8192 / 125000`),
/// rounded and saturated. Split so that only 32-bit divisions are needed:
/// a 64-bit one is a ~1 KB library routine on the M4.
pub(crate) fn stiffness_q16(mn_per_m: u32) -> i32 {
    let (q, r) = (mn_per_m / 125_000, mn_per_m % 125_000);
    sat(q as i64 * 8192 + ((r * 8192 + 62_500) / 125_000) as i64)
}

/// `x * 65536 / 1000`, rounded and saturated, with 32-bit divisions only.
fn milli_to_q16(x: u32) -> i32 {
    let (q, r) = (x / 1000, x % 1000);
    sat(q as i64 * 65_536 + ((r * 65_536 + 500) / 1000) as i64)
}

impl SessionParams {
    pub fn from_hello(arch: Architecture, p: &MasterParams, board_f_max_un: i32) -> Self {
        let f_host_un = (p.f_max.raw() as i64 * 1000)
            .unsigned_abs()
            .min(i32::MAX as u64) as i32;
        Self {
            arch,
            kp_m_q16: stiffness_q16(p.kp_m.raw()),
            kp_pp_q16: stiffness_q16(p.kp_pp.raw()),
            // mNs/m -> Q16 (Ns/m = uN per um/s).
            kv_pp_q16: milli_to_q16(p.kv_pp.raw()),
            alpha_q16: milli_to_q16(p.alpha.raw() as u32),
            t_move: Ramp::new(p.t_move.to_us()),
            t_fade: Ramp::new(p.t_fade.to_us()),
            watchdog_us: p.watchdog.to_us(),
            f_max_un: f_host_un.min(board_f_max_un),
        }
    }

    pub fn model_mediated(&self) -> bool {
        self.arch == Architecture::ModelMediated
    }

    /// Removal while in contact (paper 4.2): the removed object's surface
    /// fades from the contact point to the hand over this.
    #[inline]
    pub fn removal_fade(&self) -> &Ramp {
        &self.t_fade
    }

    /// The link watchdog's fade of the architecture's force, out when it
    /// trips and back in when packets resume (also a new session's fade-in
    /// from its first `HostToMaster`).
    #[inline]
    pub fn watchdog_fade(&self) -> &Ramp {
        &self.t_fade
    }

    /// A closed session's force fading out in the new session.
    #[inline]
    pub fn carry_fade(&self) -> &Ramp {
        &self.t_fade
    }

    /// The centering spring's fade-in (first session, after a safe state).
    #[inline]
    pub fn centering_fade(&self) -> &Ramp {
        &self.t_fade
    }

    /// A spring's stiffness decrease, ramped on a fixed surface (a passive
    /// update, see `stiffness`).
    #[inline]
    pub fn spring_decrease_ramp(&self) -> &Ramp {
        &self.t_fade
    }
}

#[cfg(test)]
mod tests {
    use super::{milli_to_q16, stiffness_q16};
    use crate::fixed::sat;

    #[test]
    fn handshake_conversions_equal_the_64_bit_formulas() {
        let mut x = 0u32;
        loop {
            let k = sat(((x as u64 * 65_536 + 500_000) / 1_000_000) as i64);
            assert_eq!(stiffness_q16(x), k, "kp {x}");
            let m = sat(((x as u64 * 65_536 + 500) / 1000) as i64);
            assert_eq!(milli_to_q16(x), m, "milli {x}");
            if x == u32::MAX {
                break;
            }
            x = x.saturating_mul(7).saturating_add(13);
        }
    }
}
