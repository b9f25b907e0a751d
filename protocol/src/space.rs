//! Three axes on the wire: Cartesian vectors, unit normals and the
//! environment model of up to [`MAX_SURFACES`] half-space surfaces.
//!
//! Task space is the device frame: `x` toward the paper's object, `z` up.
//! The paper's one-degree-of-freedom study is the special case of one
//! surface with normal `-x` ([`Surface::along_x`]).
//!
//! # The normal's encoding
//! Three Q14 components (`16384` = 1.0), two fixed little-endian bytes
//! each: 6 bytes whatever the direction, so the largest frame does not
//! depend on where a surface faces (a zig-zag varint of a Q14 component
//! takes 3 bytes at +-1.0 and 9 for a diagonal normal). Rounding each
//! component moves the direction by at most `sqrt(3)/2 * 2^-14` rad =
//! 0.003 deg, 3 um of surface at 1 m of reach. The receiver renormalises;
//! a vector whose squared length is not within [`NORM_SQ_TOLERANCE_Q28`]
//! of 1 is refused on decode, so a zero or garbled normal never reaches a
//! controller.

use crate::units::{Force, Pos, SpringStiffness, Vel, WireScalar};
use core::fmt;
use serde::{Deserialize, Serialize};

/// Most surfaces a model holds: a plane, the line two make, the vertex of
/// three is all a point proxy can be held by.
pub const MAX_SURFACES: usize = 3;

/// A Cartesian vector in the device frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Vec3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Copy> Vec3<T> {
    pub const fn new(x: T, y: T, z: T) -> Self {
        Self { x, y, z }
    }

    /// The components as an array, `[x, y, z]`.
    pub const fn to_array(self) -> [T; 3] {
        [self.x, self.y, self.z]
    }

    pub const fn from_array(a: [T; 3]) -> Self {
        Self {
            x: a[0],
            y: a[1],
            z: a[2],
        }
    }

    /// Each component mapped.
    pub fn map<U: Copy>(self, f: impl Fn(T) -> U) -> Vec3<U> {
        Vec3::new(f(self.x), f(self.y), f(self.z))
    }
}

impl<T: WireScalar> Vec3<T> {
    pub const ZERO: Self = Self::new(T::ZERO, T::ZERO, T::ZERO);

    /// Along `x` only (the paper's one axis).
    pub const fn along_x(x: T) -> Self {
        Self::new(x, T::ZERO, T::ZERO)
    }

    /// From SI components, each rounded and saturated.
    pub fn from_si(v: [f64; 3]) -> Self {
        Self::new(T::from_si(v[0]), T::from_si(v[1]), T::from_si(v[2]))
    }

    /// To SI components.
    pub fn to_si(self) -> [f64; 3] {
        [self.x.to_si(), self.y.to_si(), self.z.to_si()]
    }
}

/// `1.0` in Q14.
pub const ONE_Q14: i16 = 1 << 14;

/// How far from 1 a received normal's squared length may be, Q28 (2%:
/// rounding moves it by at most `3 * 2^-14`, 0.02%).
pub const NORM_SQ_TOLERANCE_Q28: i64 = (1 << 28) / 50;

/// A unit vector, three Q14 components (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "[u8; 6]", into = "[u8; 6]")]
pub struct UnitNormal([i16; 3]);

/// Components whose squared length is not near 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotUnit(pub [i16; 3]);

impl fmt::Display for NotUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "normal {:?} (Q14) is not of unit length", self.0)
    }
}

impl UnitNormal {
    /// `-x`: the paper's wall, free space toward the operator.
    pub const MINUS_X: Self = Self([-ONE_Q14, 0, 0]);
    pub const PLUS_Z: Self = Self([0, 0, ONE_Q14]);

    /// From Q14 components, refused unless of unit length within
    /// [`NORM_SQ_TOLERANCE_Q28`].
    pub const fn from_q14(q: [i16; 3]) -> Result<Self, NotUnit> {
        let (x, y, z) = (q[0] as i64, q[1] as i64, q[2] as i64);
        let err = x * x + y * y + z * z - (1 << 28);
        if err.abs() <= NORM_SQ_TOLERANCE_Q28 {
            Ok(Self(q))
        } else {
            Err(NotUnit(q))
        }
    }

    /// The direction of `v` (any length), rounded to Q14; `None` for a
    /// vector too short to have a direction (or not finite).
    pub fn from_si(v: [f64; 3]) -> Option<Self> {
        let len_sq = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        if !(len_sq.is_finite() && len_sq > 1e-18) {
            return None;
        }
        let inv = 1.0 / libm_sqrt(len_sq);
        let q = |c: f64| {
            let s = c * inv * ONE_Q14 as f64;
            (if s >= 0.0 { s + 0.5 } else { s - 0.5 }) as i16
        };
        Self::from_q14([q(v[0]), q(v[1]), q(v[2])]).ok()
    }

    /// Q14 components.
    pub const fn q14(self) -> [i16; 3] {
        self.0
    }

    /// Components as reals, renormalised to unit length.
    pub fn to_si(self) -> [f64; 3] {
        let c = self.0.map(|q| q as f64);
        let inv = 1.0 / libm_sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        c.map(|q| q * inv)
    }
}

/// Square root without `std` (a few Newton steps from a bit-level guess;
/// exact to the last bit or two for the lengths a normal can have).
fn libm_sqrt(x: f64) -> f64 {
    let mut r = f64::from_bits((x.to_bits() >> 1) + (1023u64 << 51));
    for _ in 0..5 {
        r = 0.5 * (r + x / r);
    }
    r
}

impl TryFrom<[u8; 6]> for UnitNormal {
    type Error = NotUnit;
    fn try_from(b: [u8; 6]) -> Result<Self, NotUnit> {
        let c = |i: usize| i16::from_le_bytes([b[2 * i], b[2 * i + 1]]);
        Self::from_q14([c(0), c(1), c(2)])
    }
}

impl From<UnitNormal> for [u8; 6] {
    fn from(n: UnitNormal) -> [u8; 6] {
        let [x, y, z] = n.0.map(i16::to_le_bytes);
        [x[0], x[1], y[0], y[1], z[0], z[1]]
    }
}

/// What a surface is made of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Structure {
    /// Rigid: rendered at the proxy stiffness (paper eq. 4).
    #[default]
    Wall,
    /// A soft object whose force `k * depth` starts at the surface.
    Spring { k: SpringStiffness },
}

/// A half-space object: free space is `normal . x >= offset`, the normal
/// pointing from the object into free space. A wall at `x_obj` on the
/// paper's axis is `normal = -x`, `offset = -x_obj`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Surface {
    pub normal: UnitNormal,
    /// `normal . p` for any point `p` on the surface, um.
    pub offset: Pos,
    pub structure: Structure,
}

impl Surface {
    /// The paper's one-axis object, its surface at `x_obj`.
    pub const fn along_x(x_obj: Pos, structure: Structure) -> Self {
        Self {
            normal: UnitNormal::MINUS_X,
            offset: Pos::from_raw(-x_obj.raw()),
            structure,
        }
    }
}

/// One surface's place in the model. The slot index is the surface's
/// identity; `epoch` increments (wrapping) on every discrete jump of this
/// slot (the surface appears, goes, is replaced by another, or jumps), so
/// the master tells a jump from a continuous adjustment even across lost
/// packets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct SurfaceSlot {
    pub epoch: u8,
    pub surface: Option<Surface>,
}

/// The slave-side environment model (paper eq. 2 and section 4.1) in
/// three axes: up to [`MAX_SURFACES`] surfaces, free space being the
/// intersection of their free half-spaces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct Model {
    pub slots: [SurfaceSlot; MAX_SURFACES],
}

impl Model {
    /// No object, every epoch 0.
    pub const EMPTY: Self = Self {
        slots: [SurfaceSlot {
            epoch: 0,
            surface: None,
        }; MAX_SURFACES],
    };

    /// One surface (or none) in slot 0, at `epoch`: the paper's one-axis
    /// model.
    pub const fn single(surface: Option<Surface>, epoch: u8) -> Self {
        let mut m = Self::EMPTY;
        m.slots[0] = SurfaceSlot { epoch, surface };
        m
    }

    /// The number of jumps the model has made, modulo 256: one jump adds
    /// one to exactly one slot's epoch, so the wrapping sum counts them.
    pub fn jump_count(&self) -> u8 {
        self.slots.iter().fold(0u8, |n, s| n.wrapping_add(s.epoch))
    }

    /// The surfaces present, with their slot index.
    pub fn surfaces(&self) -> impl Iterator<Item = (usize, &Surface)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.surface.as_ref().map(|f| (i, f)))
    }
}

/// What the host feeds back to the master each tick: the model for model
/// mediation, the slave's own state for the two baselines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Feedback {
    Model(Model),
    /// Slave position, velocity and environment force.
    Slave {
        x_s: Vec3<Pos>,
        v_s: Vec3<Vel>,
        f_e: Vec3<Force>,
    },
}

impl Default for Feedback {
    fn default() -> Self {
        Feedback::Model(Model::EMPTY)
    }
}
