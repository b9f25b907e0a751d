//! Scalar integer helpers of the 3-D code: rounding shifts, the integer
//! square root and the reciprocal that renormalising a normal and the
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

/// `floor(sqrt(x))`, bit by bit (32 steps, no division).
pub(crate) fn isqrt_u64(x: u64) -> u64 {
    let mut rem = x;
    let mut root = 0u64;
    // The highest power of 4 not above x (1 for x = 0).
    let mut bit = 1u64 << ((63 - (x | 1).leading_zeros()) & !1);
    while bit != 0 {
        if rem >= root + bit {
            rem -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    root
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
    fn isqrt_is_the_floor_of_the_root() {
        let mut x = 0u64;
        while x < u64::MAX / 3 {
            let r = isqrt_u64(x);
            assert!(r * r <= x && (r + 1) * (r + 1) > x, "isqrt({x}) = {r}");
            x = x * 3 + 7;
        }
        assert_eq!(isqrt_u64(u64::MAX), u32::MAX as u64);
        assert_eq!(isqrt_u64(1 << 62), 1 << 31);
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
