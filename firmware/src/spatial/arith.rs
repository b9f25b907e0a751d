//! Scalar integer helpers of the 3-D code: rounding shifts, and the
//! inverse square root and reciprocal that renormalising a normal and the
//! lines and vertex of the proxy need (run when a normal changes).

/// `x / 2^s`, rounded to nearest (ties up); `s` is capped at 62. The
/// caller keeps `|x| < 2^62`.
#[inline]
pub(crate) fn shr_round(x: i64, s: u32) -> i64 {
    match s.min(62) {
        0 => x,
        s => (x + (1i64 << (s - 1))) >> s,
    }
}

/// `1 / sqrt(x)` for `x` in Q30, `x >= 1`, as `(m, e)`: `m 2^-e` with
/// `m` in `(2^29, 2^30]`, within `2^-28`. A 12-entry seed and Newton
/// steps `y (3 - x y^2) / 2`: multiplies and shifts only.
pub(crate) fn rsqrt_q30(x: u32) -> (u32, u32) {
    // 1 / sqrt((i + 1/2) / 4), Q30, for s in [i, i + 1) 2^28.
    const SEED: [u32; 12] = [
        1_012_333_500,
        915_690_104,
        842_312_387,
        784_150_157,
        736_580_814,
        696_735_698,
        662_727_842,
        633_258_380,
        607_400_100,
        584_471_019,
        563_956_835,
        545_461_392,
    ];
    // x = s 2^-2j with s in [2^30, 2^32): 1 / sqrt(x) = (1 / sqrt(s)) 2^j.
    let j = x.max(1).leading_zeros() / 2;
    let s = (x.max(1) << (2 * j)) as i64;
    let mut y = SEED[((s >> 28) as usize).saturating_sub(4).min(11)] as i64;
    // Seed within 4.5%: three steps leave 3e-10, rounding a few 2^-30.
    for _ in 0..3 {
        let y2 = shr_round(y * y, 30);
        let t = 3 * (1i64 << 30) - shr_round(s * y2, 30);
        y = shr_round(y * t, 31);
    }
    (y.clamp(1, 1 << 30) as u32, 30 - j)
}

/// `1 / x` for `x >= 1` as `(m, e)`, `1 / x = m 2^-e` with `m` in
/// `(2^29, 2^30]`, within `2^-29` (above `2^30`, `x` loses up to two low
/// bits first). One 32-bit division and one Newton step.
pub(crate) fn recip_u32(x: u32) -> (u32, u32) {
    let z = x.max(1).leading_zeros();
    let xn = if z >= 2 { x << (z - 2) } else { x >> (2 - z) };
    (recip_q59(xn), 61 - z)
}

/// `floor(2^59 / d)` for `d` in `[2^29, 2^30)`, in `(2^29, 2^30]`.
fn recip_q59(d: u32) -> u32 {
    const ONE: u64 = 1 << 59;
    // 2^45 / (d >> 14), 15 bits right (d >> 14 >= 2^15: no division by 0).
    let y0 = ((u32::MAX / (d >> 14)) as u64) << 13;
    // One Newton step y (2 - d y / 2^59): |e| < 2^46, |e / 2^14| y0 < 2^62.
    let e = ONE as i64 - (d as u64 * y0) as i64;
    let mut y = (y0 as i64 + (((e >> 14) * y0 as i64) >> 45)) as u64;
    // The step leaves y within a few units of the floor.
    while d as u64 * y > ONE {
        y -= 1;
    }
    while d as u64 * (y + 1) <= ONE {
        y += 1;
    }
    y as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_root_keeps_28_bits() {
        let mut x = 1u32;
        while x < u32::MAX / 3 {
            let (m, e) = rsqrt_q30(x);
            let got = m as f64 / 2f64.powi(e as i32);
            let want = 1.0 / (x as f64 / (1u64 << 30) as f64).sqrt();
            assert!(
                (got / want - 1.0).abs() < 4e-9,
                "1 / sqrt({x}): {got} vs {want}"
            );
            x = x + 1 + x / 1000;
        }
        let (one, e) = rsqrt_q30(1 << 30);
        assert_eq!(e, 30);
        assert!(one.abs_diff(1 << 30) <= 4, "1 / sqrt(1) = {one}");
        assert!(rsqrt_q30(0).0 > 0 && rsqrt_q30(u32::MAX).0 > 0);
    }

    #[test]
    fn the_reciprocal_is_the_floor_of_the_division() {
        let mut d = 1u32 << 29;
        while d < 1 << 30 {
            assert_eq!(recip_q59(d) as u64, (1u64 << 59) / d as u64, "d = {d}");
            d += 1 + (d >> 12);
        }
        for d in [(1 << 29) + 1, (1 << 30) - 1, 0x3FFF_C000, 0x2000_3FFF] {
            assert_eq!(recip_q59(d) as u64, (1u64 << 59) / d as u64, "d = {d}");
        }
        for x in [1u32, 2, 3, 1000, 1 << 22, (1 << 30) - 1, 1 << 30, u32::MAX] {
            let (m, e) = recip_u32(x);
            let got = m as f64 / 2f64.powi(e as i32);
            assert!((got * x as f64 - 1.0).abs() < 4e-9, "1 / {x}: {got}");
        }
    }
}
