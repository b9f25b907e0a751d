//! The float type a plant computes in: f64 in the simulator, f32 on the
//! Cortex-M4 (its FPU is single precision; f64 would be soft-float).

use core::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// The arithmetic the plants need; `core` gives the rest (`abs`, `max`).
pub trait Real:
    Copy
    + PartialOrd
    + core::fmt::Debug
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
{
    const ZERO: Self;
    const ONE: Self;
    const TAU: Self;
    const INFINITY: Self;
    /// A constant or configuration value (exact for f64).
    fn of(x: f64) -> Self;
    /// A board configuration value (given in f32).
    fn of_f32(x: f32) -> Self;
    fn to_f64(self) -> f64;
    fn abs(self) -> Self;
    fn signum(self) -> Self;
    fn is_finite(self) -> bool;
    fn sqrt_r(self) -> Self;
    fn atan2_r(self, x: Self) -> Self;
    fn sin_cos_r(self) -> (Self, Self);
    fn ln_r(self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// Truncation toward zero, saturating (as `as i32` does; NaN is 0).
    fn trunc_i32(self) -> i32;
}

/// Nearest integer, half away from zero (saturating, as `as` does).
pub fn round_i32<R: Real>(x: R) -> i32 {
    let half = R::of(0.5);
    (if x >= R::ZERO { x + half } else { x - half }).trunc_i32()
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TAU: Self = core::f64::consts::TAU;
    const INFINITY: Self = f64::INFINITY;
    fn of(x: f64) -> Self {
        x
    }
    fn of_f32(x: f32) -> Self {
        x as f64
    }
    fn to_f64(self) -> f64 {
        self
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn signum(self) -> Self {
        f64::signum(self)
    }
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[cfg(feature = "std")]
    fn sqrt_r(self) -> Self {
        std::primitive::f64::sqrt(self)
    }
    #[cfg(not(feature = "std"))]
    fn sqrt_r(self) -> Self {
        libm::sqrt(self)
    }
    #[cfg(feature = "std")]
    fn atan2_r(self, x: Self) -> Self {
        std::primitive::f64::atan2(self, x)
    }
    #[cfg(not(feature = "std"))]
    fn atan2_r(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    #[cfg(feature = "std")]
    fn sin_cos_r(self) -> (Self, Self) {
        std::primitive::f64::sin_cos(self)
    }
    #[cfg(not(feature = "std"))]
    fn sin_cos_r(self) -> (Self, Self) {
        (libm::sin(self), libm::cos(self))
    }
    #[cfg(feature = "std")]
    fn ln_r(self) -> Self {
        std::primitive::f64::ln(self)
    }
    #[cfg(not(feature = "std"))]
    fn ln_r(self) -> Self {
        libm::log(self)
    }
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f64::clamp(self, lo, hi)
    }
    fn trunc_i32(self) -> i32 {
        self as i32
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const TAU: Self = core::f32::consts::TAU;
    const INFINITY: Self = f32::INFINITY;
    fn of(x: f64) -> Self {
        x as f32
    }
    fn of_f32(x: f32) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn abs(self) -> Self {
        f32::abs(self)
    }
    fn signum(self) -> Self {
        f32::signum(self)
    }
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    fn sqrt_r(self) -> Self {
        sqrtf(self)
    }
    fn atan2_r(self, x: Self) -> Self {
        libm::atan2f(self, x)
    }
    fn sin_cos_r(self) -> (Self, Self) {
        taylor_sin_cos(self)
    }
    fn ln_r(self) -> Self {
        libm::logf(self)
    }
    fn max(self, o: Self) -> Self {
        f32::max(self, o)
    }
    fn min(self, o: Self) -> Self {
        f32::min(self, o)
    }
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f32::clamp(self, lo, hi)
    }
    fn trunc_i32(self) -> i32 {
        self as i32
    }
}

/// Sine and cosine by their Taylor series. The plants need them once, for
/// the home pose (the rail's steps need only square roots and `atan2`);
/// this keeps libm's `sinf`/`cosf` and their tables out of a board image.
/// The error, a few 1e-7, moves the home tip by a few tens of nanometres.
fn taylor_sin_cos(x: f32) -> (f32, f32) {
    use core::f32::consts::TAU;
    // Reduce to |a| <= pi (by multiplication: `%` would link fmodf).
    let turns = x * (1.0 / TAU);
    let whole = (turns + if turns >= 0.0 { 0.5 } else { -0.5 }) as i32;
    let a = (turns - whole as f32) * TAU;
    // |a| <= pi: the terms after the 24th are below pi^24 / 24! (1e-12).
    let (mut s, mut c) = (0.0f32, 0.0f32);
    // a^n / n!
    let mut term = 1.0f32;
    for n in 0..24u32 {
        match n % 4 {
            0 => c += term,
            1 => s += term,
            2 => c -= term,
            _ => s -= term,
        }
        term *= a / (n + 1) as f32;
    }
    (s, c)
}

/// Square root by the FPU's `vsqrt` on a hard-float Arm target (libm's
/// portable one is larger and slower).
#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
fn sqrtf(x: f32) -> f32 {
    let bits: u32;
    // SAFETY: FPU instructions on registers only; s0 is declared clobbered.
    unsafe {
        core::arch::asm!(
            "vmov s0, {x}",
            "vsqrt.f32 s0, s0",
            "vmov {r}, s0",
            x = in(reg) x.to_bits(),
            r = out(reg) bits,
            out("s0") _,
            options(pure, nomem, nostack),
        );
    }
    f32::from_bits(bits)
}

#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
fn sqrtf(x: f32) -> f32 {
    libm::sqrtf(x)
}
