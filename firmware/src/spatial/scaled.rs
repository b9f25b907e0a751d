//! Reciprocals and vectors with a shared binary exponent, for the
//! coefficients of a line or a vertex (they grow as `1 / sin` of the angle
//! between the planes, up to 2^8 here, and must keep 30 significant bits).
//! Built when the normals change, with 32-bit divisions only; applied
//! in the tick with one multiply and one shift per component.

use super::arith::{recip_u32, shr_round};
use crate::fixed::sat;

/// `1 / x` as `m 2^-exp`, `m` in `(2^29, 2^30]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Recip {
    m: i32,
    exp: u32,
}

impl Recip {
    /// `1 / x` for `x` in Q30, `x >= 1`; `None` for `x <= 0`.
    #[inline(never)]
    pub fn of_q30(x: i32) -> Option<Self> {
        if x <= 0 {
            return None;
        }
        // 1 / x_real = 2^30 / x = m 2^(30 - e), e = 61 - lz(x) >= 30.
        let (m, e) = recip_u32(x as u32);
        Some(Self {
            m: m as i32,
            exp: e - 30,
        })
    }

    /// `ceil(1 / x)`, for error bounds.
    pub fn ceil(&self) -> u32 {
        (((self.m as u64) >> self.exp.min(63)) + 1) as u32
    }
}

/// A real 3-vector `m 2^-exp` with `|m_i| <= 2^30`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Scaled3 {
    m: [i32; 3],
    exp: u32,
}

impl Scaled3 {
    /// `v / x` for a Q30 vector `v` (`|v_i| <= 2^31`) and `r = 1 / x`.
    #[inline(never)]
    pub fn div(v_q30: [i32; 3], r: Recip) -> Self {
        let p = v_q30.map(|c| c as i64 * r.m as i64);
        let big = p.iter().map(|c| c.unsigned_abs()).max().unwrap_or(0);
        // Bits above the 30 the mantissa keeps (|p| < 2^61: at most 31).
        let drop = (64 - big.leading_zeros()).saturating_sub(30);
        Self {
            m: p.map(|c| sat(shr_round(c, drop))),
            exp: (30 + r.exp).saturating_sub(drop),
        }
    }

    /// `x self`, nm, for `x` in nm; not saturated: `|x m_i| < 2^61`.
    #[inline]
    pub fn times(&self, x: i32) -> [i64; 3] {
        self.m.map(|c| shr_round(x as i64 * c as i64, self.exp))
    }

    /// `n . self` for a Q30 vector `n` (`|n| <= 1`).
    pub fn dot_q30(&self, n_q30: [i32; 3]) -> Scaled1 {
        let p: i64 = (0..3).map(|k| n_q30[k] as i64 * self.m[k] as i64).sum();
        let drop = (64 - p.unsigned_abs().leading_zeros()).saturating_sub(30);
        Scaled1 {
            m: sat(shr_round(p, drop)),
            exp: (30 + self.exp).saturating_sub(drop),
        }
    }
}

/// A real number `m 2^-exp` with `|m| <= 2^30`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Scaled1 {
    m: i32,
    exp: u32,
}

impl Scaled1 {
    /// `x self`, nm, for `x` in nm; not saturated: `|x m| < 2^61`.
    #[inline]
    pub fn times(&self, x: i32) -> i64 {
        shr_round(x as i64 * self.m as i64, self.exp)
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::fixed::ONE_Q30;

    fn real(s: &Scaled3) -> [f64; 3] {
        s.m.map(|c| c as f64 / 2f64.powi(s.exp as i32))
    }

    #[test]
    fn reciprocals_keep_29_bits_over_the_whole_range() {
        let mut x = 1i32;
        while x < ONE_Q30 {
            let r = Recip::of_q30(x).unwrap();
            let got = r.m as f64 / 2f64.powi(r.exp as i32);
            let want = ONE_Q30 as f64 / x as f64;
            assert!((got / want - 1.0).abs() < 4e-9, "1 / {x}: {got} vs {want}");
            assert!(r.ceil() as f64 >= want, "ceil(1 / {x})");
            x = x * 3 + 1;
        }
        assert_eq!(Recip::of_q30(0), None);
        assert_eq!(Recip::of_q30(i32::MIN), None);
        assert!(Recip::of_q30(i32::MAX).is_some());
    }

    #[test]
    fn scaled_vectors_and_their_products_are_relative_to_30_bits() {
        let r = Recip::of_q30(1 << 22).unwrap(); // 1 / x = 256
        let v = [ONE_Q30, -(ONE_Q30 / 3), 12345];
        let s = Scaled3::div(v, r);
        let want = v.map(|c| c as f64 / ONE_Q30 as f64 * 256.0);
        for (g, w) in real(&s).iter().zip(want) {
            assert!((g - w).abs() < 256.0 * 4e-9, "{g} vs {w}");
        }
        let p = s.times(-1_000_000);
        assert!((p[0] + 256_000_000).abs() <= 2, "{p:?}");
        assert_eq!(Scaled3::div([0; 3], r).times(i32::MAX), [0; 3]);
        let along = s.dot_q30([0, ONE_Q30, 0]).times(3_000_000);
        assert!((along + 256_000_000).abs() <= 2, "{along}");
        let huge = Scaled3::div([i32::MIN; 3], Recip::of_q30(1).unwrap());
        let t = huge.times(i32::MIN);
        assert!(t.iter().all(|&c| c > 0), "{t:?}");
    }
}
