//! Measurement: encoder counts -> tip position (forward kinematics) and
//! velocity by difference.

use crate::kinematics::Kinematics;

/// Velocity differences above this over one period are clamped, nm, so
/// `dx * 1000` stays within `i32`.
const DX_MAX_NM: i32 = 2_000_000;

/// Longest period over which a velocity is still differenced, us.
const DT_MAX_US: u32 = 100_000;

/// Tip position and velocity of the last tick.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Measurement {
    last_now_us: Option<u32>,
    pub p_nm: [i32; 3],
    pub v_um_s: [i32; 3],
}

impl Measurement {
    pub const fn new() -> Self {
        Self {
            last_now_us: None,
            p_nm: [0; 3],
            v_um_s: [0; 3],
        }
    }

    #[inline]
    pub fn update<K: Kinematics>(&mut self, kin: &mut K, now_us: u32, counts: [i32; 3]) {
        let p = kin.forward(counts);
        match self.last_now_us.map(|t| now_us.wrapping_sub(t)) {
            // At the nominal 1 ms, nm per tick is um/s: no division.
            Some(1000) => {
                for (i, &pi) in p.iter().enumerate() {
                    self.v_um_s[i] = pi.saturating_sub(self.p_nm[i]);
                }
            }
            Some(dt) if dt > 0 && dt <= DT_MAX_US => {
                for (i, &pi) in p.iter().enumerate() {
                    let dx = pi.saturating_sub(self.p_nm[i]).clamp(-DX_MAX_NM, DX_MAX_NM);
                    self.v_um_s[i] = dx * 1000 / dt as i32;
                }
            }
            Some(0) => {}
            _ => self.v_um_s = [0; 3],
        }
        self.p_nm = p;
        self.last_now_us = Some(now_us);
    }
}
