//! Integer wire units and their one conversion to and from SI.
//!
//! | type      | unit  | resolution | range                 |
//! |-----------|-------|------------|-----------------------|
//! | [`Pos`]   | um    | 1 um       | +-134.2 m             |
//! | [`Vel`]   | um/s  | 1 um/s     | +-134.2 m/s           |
//! | [`Force`] | mN    | 1 mN       | +-134.2 kN            |
//!
//! Every value is limited to `+-(2^27 - 1)` so that its zig-zag varint takes
//! at most 4 bytes, which keeps every periodic frame, three axes and
//! three surfaces, within 64 bytes.
//!
//! Conversions from SI round to nearest and saturate; a wire value outside
//! the range is refused on decode.
//!
//! The handshake's [`crate::MasterParams`] carry unsigned gains and times
//! whose range is that of their integer, so every wire value is valid and
//! decoding them costs no check on the board:
//!
//! | type          | unit   | resolution | range               |
//! |---------------|--------|------------|---------------------|
//! | [`Stiffness`] | mN/m   | 1 mN/m     | 0 ..= 4.29e6 N/m    |
//! | [`Damping`]   | mNs/m  | 1 mNs/m    | 0 ..= 4.29e6 Ns/m   |
//! | [`Millis`]    | ms     | 1 ms       | 0 ..= 65.5 s        |
//! | [`Scale`]     | 1/1000 | 0.001      | 0 ..= 65.5          |
//!
//! Their conversions from SI round to nearest and saturate at 0 and `MAX`.

use core::fmt;
use serde::{Deserialize, Serialize};

/// Largest magnitude of a wire scalar (4-byte zig-zag varint).
pub const WIRE_MAX: i32 = (1 << 27) - 1;

/// A raw value outside `+-WIRE_MAX`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfRange(pub i32);

impl fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "wire value {} outside +-{}", self.0, WIRE_MAX)
    }
}

/// Round to nearest and saturate to the wire range (no `std` needed).
fn si_to_raw(si: f64, per_unit: f64) -> i32 {
    let x = si * per_unit;
    if x.is_nan() {
        return 0;
    }
    let limit = WIRE_MAX as f64;
    let r = if x >= 0.0 { x + 0.5 } else { x - 0.5 };
    if r >= limit {
        WIRE_MAX
    } else if r <= -limit {
        -WIRE_MAX
    } else {
        r as i32
    }
}

macro_rules! wire_scalar {
    ($(#[$m:meta])* $name:ident, $per_si:expr, $unit:literal) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
        #[serde(try_from = "i32", into = "i32")]
        pub struct $name(i32);

        impl $name {
            /// Wire units per SI unit.
            pub const PER_SI: f64 = $per_si;
            pub const ZERO: Self = Self(0);
            pub const MAX: Self = Self(WIRE_MAX);
            pub const MIN: Self = Self(-WIRE_MAX);

            /// From raw wire units, saturating to the wire range.
            pub const fn from_raw(raw: i32) -> Self {
                if raw > WIRE_MAX {
                    Self(WIRE_MAX)
                } else if raw < -WIRE_MAX {
                    Self(-WIRE_MAX)
                } else {
                    Self(raw)
                }
            }

            /// Raw wire units (
            #[doc = $unit]
            /// ).
            pub const fn raw(self) -> i32 {
                self.0
            }

            /// From SI, rounded to the nearest wire unit and saturated.
            pub fn from_si(si: f64) -> Self {
                Self(si_to_raw(si, Self::PER_SI))
            }

            /// To SI.
            pub fn to_si(self) -> f64 {
                self.0 as f64 / Self::PER_SI
            }
        }

        impl TryFrom<i32> for $name {
            type Error = OutOfRange;
            fn try_from(raw: i32) -> Result<Self, OutOfRange> {
                if (-WIRE_MAX..=WIRE_MAX).contains(&raw) {
                    Ok(Self(raw))
                } else {
                    Err(OutOfRange(raw))
                }
            }
        }

        impl From<$name> for i32 {
            fn from(v: $name) -> i32 {
                v.0
            }
        }

        impl WireScalar for $name {
            const ZERO: Self = Self(0);
            fn from_si(si: f64) -> Self {
                Self::from_si(si)
            }
            fn to_si(self) -> f64 {
                self.to_si()
            }
        }
    };
}

/// What every signed wire scalar can do, so a [`crate::Vec3`] of any of
/// them converts to and from SI in one implementation.
pub trait WireScalar: Copy {
    const ZERO: Self;
    fn from_si(si: f64) -> Self;
    fn to_si(self) -> f64;
}

wire_scalar!(
    /// Position (one Cartesian component), micrometres.
    Pos, 1e6, "um"
);
wire_scalar!(
    /// Velocity (one Cartesian component), micrometres per second.
    Vel, 1e6, "um/s"
);
wire_scalar!(
    /// Force (one Cartesian component), millinewtons.
    Force, 1e3, "mN"
);

/// Round to nearest and saturate to `0..=max` (no `std` needed).
fn si_to_unsigned(si: f64, per_unit: f64, max: u32) -> u32 {
    let x = si * per_unit;
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    let r = x + 0.5;
    if r >= max as f64 {
        max
    } else {
        r as u32
    }
}

macro_rules! wire_param {
    ($(#[$m:meta])* $name:ident, $repr:ty, $repr_name:literal, $per_si:expr, $unit:literal) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
        #[serde(from = $repr_name, into = $repr_name)]
        pub struct $name($repr);

        impl $name {
            /// Wire units per SI unit.
            pub const PER_SI: f64 = $per_si;
            pub const ZERO: Self = Self(0);
            pub const MAX: Self = Self(<$repr>::MAX);

            /// From raw wire units (every value of the integer is valid).
            pub const fn from_raw(raw: $repr) -> Self {
                Self(raw)
            }

            /// Raw wire units (
            #[doc = $unit]
            /// ).
            pub const fn raw(self) -> $repr {
                self.0
            }

            /// From SI, rounded to the nearest wire unit and saturated to
            /// `0..=MAX` (NaN gives zero).
            pub fn from_si(si: f64) -> Self {
                Self(si_to_unsigned(si, Self::PER_SI, <$repr>::MAX as u32) as $repr)
            }

            /// To SI.
            pub fn to_si(self) -> f64 {
                self.0 as f64 / Self::PER_SI
            }
        }

        impl From<$repr> for $name {
            fn from(raw: $repr) -> Self {
                Self(raw)
            }
        }

        impl From<$name> for $repr {
            fn from(v: $name) -> $repr {
                v.0
            }
        }
    };
}

wire_param!(
    /// Stiffness, millinewtons per metre.
    Stiffness, u32, "u32", 1e3, "mN/m"
);
wire_param!(
    /// Damping, millinewton-seconds per metre.
    Damping, u32, "u32", 1e3, "mNs/m"
);
wire_param!(
    /// A duration, milliseconds (SI: seconds).
    Millis, u16, "u16", 1e3, "ms"
);
wire_param!(
    /// A dimensionless scale, thousandths.
    Scale, u16, "u16", 1e3, "1/1000"
);

/// Stiffness of a spring model, newtons per metre, `0..=SPRING_K_MAX`.
///
/// Limited to 14 bits so its varint takes at most 2 bytes and a
/// `HostToMaster` with three springs still frames within 64 bytes; anything
/// stiffer than 16 kN/m is far above what a haptic master renders and is a
/// wall model.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(try_from = "u16", into = "u16")]
pub struct SpringStiffness(u16);

/// Largest [`SpringStiffness`], N/m.
pub const SPRING_K_MAX: u16 = (1 << 14) - 1;

impl SpringStiffness {
    /// Wire units per SI unit.
    pub const PER_SI: f64 = 1.0;
    pub const ZERO: Self = Self(0);
    pub const MAX: Self = Self(SPRING_K_MAX);

    /// From raw N/m, saturating to the range.
    pub const fn from_raw(raw: u16) -> Self {
        if raw > SPRING_K_MAX {
            Self(SPRING_K_MAX)
        } else {
            Self(raw)
        }
    }

    /// Raw wire units (N/m).
    pub const fn raw(self) -> u16 {
        self.0
    }

    /// From SI (N/m), rounded to nearest and saturated (NaN gives zero).
    pub fn from_si(si: f64) -> Self {
        Self(si_to_unsigned(si, Self::PER_SI, SPRING_K_MAX as u32) as u16)
    }

    /// To SI (N/m).
    pub fn to_si(self) -> f64 {
        self.0 as f64
    }
}

impl TryFrom<u16> for SpringStiffness {
    type Error = OutOfRange;
    fn try_from(raw: u16) -> Result<Self, OutOfRange> {
        if raw <= SPRING_K_MAX {
            Ok(Self(raw))
        } else {
            Err(OutOfRange(raw as i32))
        }
    }
}

impl From<SpringStiffness> for u16 {
    fn from(v: SpringStiffness) -> u16 {
        v.0
    }
}

impl Millis {
    /// The same duration in microseconds (exact).
    pub const fn to_us(self) -> u32 {
        self.0 as u32 * 1000
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn si_round_trip_is_within_half_a_unit() {
        for &x in &[0.0, 1e-6, -1e-6, 0.123_456_7, -0.5, 2.0] {
            let back = Pos::from_si(x).to_si();
            assert!((back - x).abs() <= 0.5e-6 + 1e-15, "{x} -> {back}");
        }
        assert_eq!(Force::from_si(1.2345).raw(), 1235);
        assert_eq!(Force::from_si(-1.2345).raw(), -1235);
    }

    #[test]
    fn spring_stiffness_saturates_to_two_varint_bytes_and_refuses_more_on_decode() {
        assert_eq!(SpringStiffness::from_si(600.4).raw(), 600);
        assert_eq!(SpringStiffness::from_si(1e9), SpringStiffness::MAX);
        assert_eq!(SpringStiffness::from_si(-5.0), SpringStiffness::ZERO);
        assert_eq!(SpringStiffness::from_raw(u16::MAX), SpringStiffness::MAX);
        assert!(SpringStiffness::try_from(SPRING_K_MAX + 1).is_err());
        let mut buf = [0u8; 4];
        let n = postcard::to_slice(&SpringStiffness::MAX, &mut buf)
            .unwrap()
            .len();
        assert_eq!(n, 2);
    }

    #[test]
    fn conversions_saturate_instead_of_wrapping() {
        assert_eq!(Pos::from_si(1e9), Pos::MAX);
        assert_eq!(Pos::from_si(-1e9), Pos::MIN);
        assert_eq!(Pos::from_si(f64::NAN), Pos::ZERO);
        assert_eq!(Force::from_raw(i32::MAX), Force::MAX);
        assert_eq!(Force::from_raw(i32::MIN), Force::MIN);
        assert!(Vel::try_from(WIRE_MAX + 1).is_err());
    }

    #[test]
    fn params_round_to_nearest_and_saturate() {
        assert_eq!(Stiffness::from_si(4000.0).raw(), 4_000_000);
        assert_eq!(Stiffness::from_si(1e12), Stiffness::MAX);
        assert_eq!(Stiffness::from_si(-5.0), Stiffness::ZERO);
        assert_eq!(Damping::from_si(f64::NAN), Damping::ZERO);
        assert_eq!(Damping::from_si(0.0204).raw(), 20);
        assert_eq!(Millis::from_si(0.3).raw(), 300);
        assert_eq!(Millis::from_si(0.3).to_us(), 300_000);
        assert_eq!(Millis::from_si(1e6), Millis::MAX);
        assert_eq!(Scale::from_si(0.1).raw(), 100);
        assert!((Scale::from_raw(100).to_si() - 0.1).abs() < 1e-15);
        assert_eq!(Scale::from_si(65.5349).raw(), 65_535);
    }
}
