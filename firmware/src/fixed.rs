//! Integer arithmetic helpers of the tick: Q formats, saturation, trig.
//!
//! Q formats used across the crate (all `i32` unless noted):
//! - positions: nm; velocities: um/s (= nm/ms); forces: uN; torques: uNm;
//! - stiffness: Q16 uN/nm (`F_uN = (pen_nm * k) >> 16`; 4000 N/m = 4 << 16);
//! - damping and dimensionless gains: Q16 (uN per um/s = Ns/m, and 1.0);
//! - unit-interval factors (interpolation, fades) and trig values: Q30;
//! - angles: binary angle `u32`, 2^32 = one revolution (wraps naturally).
//!
//! Products go through `i64` (one `SMULL` on a Cortex-M4); nothing in the
//! tick divides a 64-bit value or touches `i128` or floats.

/// 1.0 in Q30.
pub const ONE_Q30: i32 = 1 << 30;

/// `a == b` for three-component vectors, without a call: `==` on an
/// integer array compiles to a `memcmp` call on the Cortex-M4, about 100
/// instructions for 12 bytes, where this takes six.
#[inline]
pub fn same3(a: [i32; 3], b: [i32; 3]) -> bool {
    ((a[0] ^ b[0]) | (a[1] ^ b[1]) | (a[2] ^ b[2])) == 0
}

/// Saturate an `i64` into `i32`. It fits when its high word is the sign
/// of its low word: one 32-bit compare, where two 64-bit range compares
/// took about 12 instructions on the Cortex-M4 (and the tick saturates
/// every product).
#[inline]
pub fn sat(x: i64) -> i32 {
    let lo = x as i32;
    if (x >> 32) as i32 == lo >> 31 {
        lo
    } else if x < 0 {
        i32::MIN
    } else {
        i32::MAX
    }
}

/// Clip `x` to `[-l, l]` (`l >= 0`); unlike `i32::clamp` it cannot panic.
#[inline]
pub fn limit(x: i32, l: i32) -> i32 {
    x.min(l).max(l.saturating_neg())
}

/// `(a * b) >> SHIFT`, rounded to nearest, saturated to `i32`.
#[inline]
pub fn mul_shr<const SHIFT: u32>(a: i32, b: i32) -> i32 {
    sat(((a as i64) * (b as i64) + (1i64 << (SHIFT - 1))) >> SHIFT)
}

/// `(x * g) >> 30`, rounded, for a gain `g_q30` in `0..=ONE_Q30` (fades,
/// ramps, stiffness ratios; clamped to it): `|result| <= |x|`, so the
/// product needs no saturation.
#[inline]
pub fn scale_q30(x: i32, g_q30: i32) -> i32 {
    let g = g_q30.clamp(0, ONE_Q30);
    ((x as i64 * g as i64 + (1i64 << 29)) >> 30) as i32
}

/// `a + (b - a) * s` with `s` in Q30 (clamped to `0..=ONE_Q30`): between
/// `a` and `b`, so it needs no saturation.
#[inline]
pub fn lerp(a: i32, b: i32, s_q30: i32) -> i32 {
    let d = b as i64 - a as i64;
    let s = s_q30.clamp(0, ONE_Q30);
    (a as i64 + ((d * s as i64 + (1i64 << 29)) >> 30)) as i32
}

/// `num / den` clamped to `0..=1`, in Q30, truncated (the floor). An
/// estimate from the reciprocal of `den` (one 32-bit division and a
/// Newton step, within `2^-29`), then corrected to the exact floor by
/// multiplying back: about 60 instructions on a Cortex-M4, where a
/// bitwise long division took 210, and no 64-bit division routine. Not
/// inlined: one copy serves the jumps, the force limit and the stiffness.
#[inline(never)]
pub fn ratio_q30(num: i32, den: i32) -> i32 {
    if num <= 0 {
        return 0;
    }
    if num >= den {
        return ONE_Q30;
    }
    // 0 < num < den: 1 / den = m 2^-e with e = 61 - lz(den) >= 30.
    let (num, den) = (num as u64, den as u64);
    let (m, e) = crate::spatial::arith::recip_u32(den as u32);
    let target = num << 30;
    let mut q = (num * m as u64) >> (e - 30);
    while q * den > target {
        q -= 1;
    }
    while (q + 1) * den <= target {
        q += 1;
    }
    q as i32
}

/// Divide by 1000 rounding to nearest (nm -> um, uN -> mN); a constant
/// divisor compiles to a multiply on Cortex-M.
#[inline]
pub fn div1000_round(x: i32) -> i32 {
    let x = x as i64;
    let r = if x >= 0 {
        (x + 500) / 1000
    } else {
        (x - 500) / 1000
    };
    r as i32
}

/// A time interval with its reciprocal, so the tick computes the progress
/// `elapsed / duration` with one multiply (set up at handshake time).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ramp {
    dur_us: u32,
    /// `2^46 / dur_us` (0 when `dur_us == 0`).
    inv_q46: u64,
}

impl Ramp {
    /// Longest ramp, us (268 s); longer durations are capped.
    pub const MAX_US: u32 = (1 << 28) - 1;

    /// A ramp of `dur_us` microseconds (at most [`Ramp::MAX_US`]); 0 means
    /// "instantaneous".
    pub const fn new(dur_us: u32) -> Self {
        let dur_us = if dur_us > Self::MAX_US {
            Self::MAX_US
        } else {
            dur_us
        };
        if dur_us == 0 {
            return Self { dur_us, inv_q46: 0 };
        }
        // 2^46 / d as 2^30 / d followed by four base-16 long-division
        // digits: 32-bit divisions only (the M4 has them in hardware; a
        // 64-bit one is a ~1 KB library routine). r < d < 2^28 keeps
        // r * 16 within u32.
        let d = dur_us;
        let mut q = ((1u32 << 30) / d) as u64;
        let mut r = (1u32 << 30) % d;
        let mut k = 0;
        while k < 4 {
            r <<= 4;
            q = (q << 4) | (r / d) as u64;
            r %= d;
            k += 1;
        }
        Self { dur_us, inv_q46: q }
    }

    pub const fn duration_us(&self) -> u32 {
        self.dur_us
    }

    /// Progress `min(elapsed / duration, 1)` in Q30; exactly `ONE_Q30` at or
    /// after the end. Below the end `elapsed < dur_us`, so the product is
    /// below `dur_us * 2^46 / dur_us = 2^46`: no overflow.
    #[inline]
    pub fn progress(&self, elapsed_us: u32) -> i32 {
        if elapsed_us >= self.dur_us {
            return ONE_Q30;
        }
        let s = (elapsed_us as u64 * self.inv_q46) >> 16;
        if s >= ONE_Q30 as u64 {
            ONE_Q30
        } else {
            s as i32
        }
    }
}

/// `sin(2 pi i / 256)` in Q30.
static SIN_TABLE: [i32; 256] = [
    0,
    26350943,
    52686014,
    78989349,
    105245103,
    131437462,
    157550647,
    183568930,
    209476638,
    235258165,
    260897982,
    286380643,
    311690799,
    336813204,
    361732726,
    386434353,
    410903207,
    435124548,
    459083786,
    482766489,
    506158392,
    529245404,
    552013618,
    574449320,
    596538995,
    618269338,
    639627258,
    660599890,
    681174602,
    701339000,
    721080937,
    740388522,
    759250125,
    777654384,
    795590213,
    813046808,
    830013654,
    846480531,
    862437520,
    877875009,
    892783698,
    907154608,
    920979082,
    934248793,
    946955747,
    959092290,
    970651112,
    981625251,
    992008094,
    1001793390,
    1010975242,
    1019548121,
    1027506862,
    1034846671,
    1041563127,
    1047652185,
    1053110176,
    1057933813,
    1062120190,
    1065666786,
    1068571464,
    1070832474,
    1072448455,
    1073418433,
    1073741824,
    1073418433,
    1072448455,
    1070832474,
    1068571464,
    1065666786,
    1062120190,
    1057933813,
    1053110176,
    1047652185,
    1041563127,
    1034846671,
    1027506862,
    1019548121,
    1010975242,
    1001793390,
    992008094,
    981625251,
    970651112,
    959092290,
    946955747,
    934248793,
    920979082,
    907154608,
    892783698,
    877875009,
    862437520,
    846480531,
    830013654,
    813046808,
    795590213,
    777654384,
    759250125,
    740388522,
    721080937,
    701339000,
    681174602,
    660599890,
    639627258,
    618269338,
    596538995,
    574449320,
    552013618,
    529245404,
    506158392,
    482766489,
    459083786,
    435124548,
    410903207,
    386434353,
    361732726,
    336813204,
    311690799,
    286380643,
    260897982,
    235258165,
    209476638,
    183568930,
    157550647,
    131437462,
    105245103,
    78989349,
    52686014,
    26350943,
    0,
    -26350943,
    -52686014,
    -78989349,
    -105245103,
    -131437462,
    -157550647,
    -183568930,
    -209476638,
    -235258165,
    -260897982,
    -286380643,
    -311690799,
    -336813204,
    -361732726,
    -386434353,
    -410903207,
    -435124548,
    -459083786,
    -482766489,
    -506158392,
    -529245404,
    -552013618,
    -574449320,
    -596538995,
    -618269338,
    -639627258,
    -660599890,
    -681174602,
    -701339000,
    -721080937,
    -740388522,
    -759250125,
    -777654384,
    -795590213,
    -813046808,
    -830013654,
    -846480531,
    -862437520,
    -877875009,
    -892783698,
    -907154608,
    -920979082,
    -934248793,
    -946955747,
    -959092290,
    -970651112,
    -981625251,
    -992008094,
    -1001793390,
    -1010975242,
    -1019548121,
    -1027506862,
    -1034846671,
    -1041563127,
    -1047652185,
    -1053110176,
    -1057933813,
    -1062120190,
    -1065666786,
    -1068571464,
    -1070832474,
    -1072448455,
    -1073418433,
    -1073741824,
    -1073418433,
    -1072448455,
    -1070832474,
    -1068571464,
    -1065666786,
    -1062120190,
    -1057933813,
    -1053110176,
    -1047652185,
    -1041563127,
    -1034846671,
    -1027506862,
    -1019548121,
    -1010975242,
    -1001793390,
    -992008094,
    -981625251,
    -970651112,
    -959092290,
    -946955747,
    -934248793,
    -920979082,
    -907154608,
    -892783698,
    -877875009,
    -862437520,
    -846480531,
    -830013654,
    -813046808,
    -795590213,
    -777654384,
    -759250125,
    -740388522,
    -721080937,
    -701339000,
    -681174602,
    -660599890,
    -639627258,
    -618269338,
    -596538995,
    -574449320,
    -552013618,
    -529245404,
    -506158392,
    -482766489,
    -459083786,
    -435124548,
    -410903207,
    -386434353,
    -361732726,
    -336813204,
    -311690799,
    -286380643,
    -260897982,
    -235258165,
    -209476638,
    -183568930,
    -157550647,
    -131437462,
    -105245103,
    -78989349,
    -52686014,
    -26350943,
];

/// `pi / 2` in Q24: turns the 24-bit table remainder into radians in Q30.
const PI_HALF_Q24: i64 = 26_353_589;

/// Sine and cosine of a binary angle, both Q30.
///
/// Table lookup at the top 8 bits, then the angle-addition formula with a
/// Taylor series for the remainder `b < 2 pi / 256`: `cos b = 1 - b^2/2`
/// (error `b^4/24 < 1.6e-8`), `sin b = b - b^3/6` (error `< 1e-10`).
#[inline]
pub fn sincos(angle: u32) -> (i32, i32) {
    let i = (angle >> 24) as usize;
    let s0 = SIN_TABLE[i] as i64;
    let c0 = SIN_TABLE[(i + 64) & 255] as i64;
    let b = (((angle & 0x00FF_FFFF) as i64) * PI_HALF_Q24) >> 24;
    let b2 = (b * b) >> 30;
    let b3 = ((b2 * b) >> 30) as i32;
    let cb = (1i64 << 30) - (b2 >> 1);
    let sb = b - (b3 / 6) as i64;
    // |s0|, |c0|, cb <= 2^30 and 0 <= sb < 2^25, so both sums are below
    // 2^60 + 2^55 and the results below 2^31: the casts are exact (no
    // saturation needed, 8 instructions each saved).
    let s = (s0 * cb + c0 * sb + (1 << 29)) >> 30;
    let c = (c0 * cb - s0 * sb + (1 << 29)) >> 30;
    (s as i32, c as i32)
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    #[test]
    fn saturation_is_the_clamp_to_i32() {
        let edges = [0i64, 1, -1, i32::MAX as i64, i32::MIN as i64];
        let mut cases: std::vec::Vec<i64> = edges
            .iter()
            .flat_map(|&e| [e - 1, e, e + 1])
            .chain([
                i64::MAX,
                i64::MIN,
                1 << 32,
                -(1 << 32),
                (1 << 32) - 1,
                3 << 40,
            ])
            .collect();
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            cases.push((x as i64) >> (x % 64));
        }
        for v in cases {
            let want = v.clamp(i32::MIN as i64, i32::MAX as i64) as i32;
            assert_eq!(sat(v), want, "{v}");
        }
    }

    #[test]
    fn sincos_matches_f64_within_3e_minus_8() {
        let mut worst = 0.0f64;
        for k in 0..100_000u64 {
            let a = (k.wrapping_mul(2_654_435_761) & 0xFFFF_FFFF) as u32;
            let rad = a as f64 * (2.0 * core::f64::consts::PI / 4_294_967_296.0);
            let (s, c) = sincos(a);
            let es = (s as f64 / ONE_Q30 as f64 - rad.sin()).abs();
            let ec = (c as f64 / ONE_Q30 as f64 - rad.cos()).abs();
            worst = worst.max(es).max(ec);
        }
        assert!(worst < 3e-8, "worst trig error {worst}");
    }

    #[test]
    fn gains_never_leave_the_range_of_their_input() {
        let xs = [i32::MIN, i32::MIN + 1, -7, 0, 5, i32::MAX];
        let gs = [
            i32::MIN,
            -1,
            0,
            1,
            ONE_Q30 / 3,
            ONE_Q30 - 1,
            ONE_Q30,
            i32::MAX,
        ];
        for &x in &xs {
            for &g in &gs {
                let gc = g.clamp(0, ONE_Q30) as i64;
                let exact = (x as i64 * gc + (1 << 29)) >> 30;
                assert_eq!(scale_q30(x, g) as i64, exact, "{x} * {g}");
                for &b in &xs {
                    let l = lerp(x, b, g) as i64;
                    assert!(
                        l >= x.min(b) as i64 && l <= x.max(b) as i64,
                        "lerp {x} {b} {g}"
                    );
                }
            }
        }
    }

    #[test]
    fn ratio_equals_the_64_bit_division() {
        let mut n = 1i32;
        while n < i32::MAX / 5 {
            for d in [n + 1, n.saturating_mul(3), n.saturating_mul(1000), i32::MAX] {
                let exact = ((n as i64) << 30) / d as i64;
                assert_eq!(ratio_q30(n, d) as i64, exact, "{n} / {d}");
            }
            n = n * 5 + 3;
        }
        // Scattered pairs over the whole range (a fixed LCG).
        let mut x = 0x2545_F491u32;
        for _ in 0..200_000 {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let d = (x >> 1).max(2) as i32 >> (x % 31);
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let n = ((x as u64 * d.max(1) as u64) >> 32) as i32;
            let exact = ((n.max(0) as i64) << 30) / d.max(1) as i64;
            if n > 0 && n < d {
                assert_eq!(ratio_q30(n, d) as i64, exact, "{n} / {d}");
            }
        }
        assert_eq!(ratio_q30(0, 7), 0);
        assert_eq!(ratio_q30(7, 7), ONE_Q30);
        assert_eq!(ratio_q30(9, 0), ONE_Q30);
    }

    #[test]
    fn ramp_progress_is_exact_at_the_ends_and_linear_between() {
        let r = Ramp::new(500_000);
        assert_eq!(r.progress(0), 0);
        assert_eq!(r.progress(500_000), ONE_Q30);
        assert_eq!(r.progress(u32::MAX), ONE_Q30);
        let half = r.progress(250_000) as f64 / ONE_Q30 as f64;
        assert!((half - 0.5).abs() < 1e-7, "{half}");
        assert_eq!(Ramp::new(0).progress(0), ONE_Q30);
    }

    #[test]
    fn ramp_reciprocal_equals_the_64_bit_division() {
        let mut d = 1u32;
        while d <= Ramp::MAX_US {
            assert_eq!(Ramp::new(d).inv_q46, (1u64 << 46) / d as u64, "d = {d}");
            d = d * 3 + 1;
        }
        for d in [2, 7, 1000, 300_000, 500_000, 65_535_000, Ramp::MAX_US] {
            assert_eq!(Ramp::new(d).inv_q46, (1u64 << 46) / d as u64, "d = {d}");
        }
        assert_eq!(Ramp::new(u32::MAX), Ramp::new(Ramp::MAX_US));
    }

    #[test]
    fn helpers_saturate_instead_of_wrapping() {
        assert_eq!(mul_shr::<16>(i32::MAX, i32::MAX), i32::MAX);
        assert_eq!(mul_shr::<16>(i32::MIN, i32::MAX), i32::MIN);
        assert_eq!(lerp(i32::MIN, i32::MAX, ONE_Q30), i32::MAX);
        assert_eq!(lerp(-10, 10, ONE_Q30 / 2), 0);
        assert_eq!(div1000_round(1499), 1);
        assert_eq!(div1000_round(-1500), -2);
        assert_eq!(div1000_round(i32::MIN), -2_147_484);
    }
}
