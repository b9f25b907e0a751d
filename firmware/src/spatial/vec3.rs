//! 3-D positions in nm and unit normals in Q30, decoded from Q14.

use super::arith::{rsqrt_q30, shr_round};
use crate::fixed::sat;

/// Largest coordinate a position may have, nm (2^29 nm = 537 mm, beyond
/// the reach `l1 + l2` = 280 mm of the default device): positions are
/// clamped to this cube, so the difference of two positions and a
/// position's distance to a plane through another both fit an `i32`.
pub const REACH_NM: i32 = 1 << 29;

/// A position or displacement, nm per axis `[x, y, z]` (the tick's
/// position format).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Nm3(pub [i32; 3]);

impl Nm3 {
    pub const ZERO: Self = Self([0; 3]);

    /// Clamped to the cube `±REACH_NM`.
    #[inline]
    pub fn within_reach(self) -> Self {
        Self(self.0.map(|c| c.clamp(-REACH_NM, REACH_NM)))
    }

    #[inline]
    pub fn saturating_add(self, o: Self) -> Self {
        Self([0, 1, 2].map(|i| self.0[i].saturating_add(o.0[i])))
    }

    #[inline]
    pub fn saturating_sub(self, o: Self) -> Self {
        Self([0, 1, 2].map(|i| self.0[i].saturating_sub(o.0[i])))
    }
}

/// A unit vector in Q30 (`|n| = 1` within `2^-28`), made from any nonzero
/// Q14 triple by renormalising it; its direction is that of the triple.
#[derive(Debug, Clone, Copy, Eq)]
pub struct UnitNormal([i32; 3]);

/// Compared every tick (is the free space built with these normals?), so
/// without the `memcmp` call a derived `==` makes.
impl PartialEq for UnitNormal {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        crate::fixed::same3(self.0, other.0)
    }
}

impl UnitNormal {
    /// 1.0 in the wire's Q14.
    pub const ONE_Q14: i16 = 1 << 14;

    /// `-x`: the normal of the paper's 1-DOF wall.
    pub const MINUS_X: Self = Self([-(1 << 30), 0, 0]);

    /// The unit vector along `axis` (0, 1, 2: `x`, `y`, `z`; others are
    /// `z`), negated when `negative`.
    pub const fn axis(axis: usize, negative: bool) -> Self {
        let c = if negative { -(1 << 30) } else { 1 << 30 };
        match axis {
            0 => Self([c, 0, 0]),
            1 => Self([0, c, 0]),
            _ => Self([0, 0, c]),
        }
    }

    /// The direction of `raw` (Q14, any length: only the direction is
    /// kept), or `None` for the zero vector. Multiplies and shifts only.
    pub fn from_q14(raw: [i16; 3]) -> Option<Self> {
        let big = raw.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0) as u32;
        if big == 0 {
            return None;
        }
        // Along an axis (the paper's 1-DOF wall): exact, not within 2^-28.
        if let [c, 0, 0] | [0, c, 0] | [0, 0, c] = raw {
            let k = raw.iter().position(|&r| r != 0).unwrap_or(0);
            return Some(Self::axis(k, c < 0));
        }
        // Scale the largest component into [2^14, 2^15] so the root below
        // keeps 29 significant bits whatever the triple's length.
        let up = big.leading_zeros().saturating_sub(17);
        let a = raw.map(|c| (c as i32) << up);
        // |a|^2 in [2^28, 3 2^30]; n = a / |a| = a m 2^(15 - e), e in 29..=30.
        let len2: u32 = a.iter().map(|&c| (c * c) as u32).sum();
        let (m, e) = rsqrt_q30(len2);
        Some(Self(a.map(|c| sat(shr_round(c as i64 * m as i64, e - 15)))))
    }

    /// The normal in the wire's Q14, rounded (each component in
    /// `-ONE_Q14..=ONE_Q14`).
    pub fn to_q14(&self) -> [i16; 3] {
        self.0.map(|c| ((c + (1 << 15)) >> 16) as i16)
    }

    /// Components, Q30.
    #[inline]
    pub fn q30(&self) -> [i32; 3] {
        self.0
    }

    /// `n . v` in the units of `v` (nm, uN), rounded and saturated (it
    /// can reach `sqrt 3` times the largest component).
    #[inline]
    pub fn dot(&self, v: [i32; 3]) -> i32 {
        sat(shr_round(dot_q30(self.0, v), 30))
    }
}

/// `a . b` for a Q30 vector `a` and `|b_i| <= 2^31`: exact, `< 3 2^61`.
#[inline]
pub(crate) fn dot_q30(a: [i32; 3], b: [i32; 3]) -> i64 {
    (0..3).map(|i| a[i] as i64 * b[i] as i64).sum()
}

/// Cross product of two Q30 vectors, Q30, rounded.
pub(crate) fn cross_q30(a: [i32; 3], b: [i32; 3]) -> [i32; 3] {
    let m = |i: usize, j: usize| a[i] as i64 * b[j] as i64 - a[j] as i64 * b[i] as i64;
    [m(1, 2), m(2, 0), m(0, 1)].map(|p| sat(shr_round(p, 30)))
}

/// `x` scaled by `g` (Q30, `|g| <= 1`), rounded: `|result| <= |x|`.
#[inline]
pub(crate) fn mul_q30(x: i32, g: i32) -> i32 {
    sat(shr_round(x as i64 * g as i64, 30))
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::fixed::ONE_Q30;

    #[test]
    fn any_nonzero_triple_decodes_to_a_unit_vector_in_its_direction() {
        let mut seed = 12345u64;
        for k in 0..20_000 {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let scale = 1 + (k % 16) as u32;
            let raw = [0, 21, 42].map(|s| ((seed >> s) as i16) >> (scale - 1));
            let Some(n) = UnitNormal::from_q14(raw) else {
                assert_eq!(raw, [0; 3]);
                continue;
            };
            let f = raw.map(|c| c as f64);
            let len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            for (i, (&got, want)) in n.q30().iter().zip(f).enumerate() {
                let err = got as f64 / ONE_Q30 as f64 - want / len;
                assert!(err.abs() < 4e-9, "{raw:?}: component {i} off by {err}");
            }
        }
        assert_eq!(UnitNormal::from_q14([0; 3]), None);
        let extreme = UnitNormal::from_q14([i16::MIN; 3]).unwrap();
        assert!(extreme.q30().iter().all(|&c| c < 0));
    }

    #[test]
    fn axis_normals_decode_exactly() {
        for a in 0..3 {
            for neg in [false, true] {
                let n = UnitNormal::axis(a, neg);
                assert_eq!(UnitNormal::from_q14(n.to_q14()), Some(n));
            }
        }
        assert_eq!(UnitNormal::axis(0, true), UnitNormal::MINUS_X);
    }

    #[test]
    fn q14_round_trip_keeps_unit_triples() {
        for raw in [
            [16384, 0, 0],
            [0, -16384, 0],
            [11585, 0, -11585],
            [9459, 9459, 9459],
        ] {
            assert_eq!(UnitNormal::from_q14(raw).unwrap().to_q14(), raw);
        }
    }
}
