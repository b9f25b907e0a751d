//! The `[[environment]]` entries of a scenario: each a surface of any
//! orientation (a half-space object), built into the plant's [`Surface`].
//!
//! ```toml
//! [[environment]]
//! kind = "wall"              # wall | spring | sliding
//! normal = [-1.0, 0.0, 1.0]  # from the object into free space, any length; default [-1, 0, 0]
//! point = [0.03, 0.0, 0.0]   # a point on the surface, m
//! mu = 0.3                   # tangential Coulomb friction; default 0
//! ```
//! `x = a` is shorthand for `point = [a, 0, 0]` (the paper's 1-D objects,
//! whose surface faces `-x`); giving both is refused.

use firmware::config::{check_range, OutOfRange};
use serde::Deserialize;

use crate::plant::{SlidingObject, Surface, SurfaceKind, Vec3};

/// One element of the environment; several may be combined (their forces
/// add, and free space is where all of them leave the tool free).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EnvElement {
    /// Stiff, damped, immovable object.
    Wall {
        /// Shorthand for `point = [x, 0, 0]`, m.
        #[serde(default)]
        x: Option<f64>,
        /// A point on the surface, m.
        #[serde(default)]
        point: Option<[f64; 3]>,
        /// From the object into free space, any non-zero length.
        #[serde(default)]
        normal: Option<[f64; 3]>,
        /// Tangential Coulomb friction coefficient.
        #[serde(default)]
        mu: f64,
        #[serde(default = "default_wall_k")]
        stiffness: f64,
        #[serde(default = "default_wall_c")]
        damping: f64,
        /// Time at which the object is (secretly) taken away, s.
        #[serde(default)]
        removed_at: Option<f64>,
    },
    /// Soft spring (one-sided) along the normal from its rest surface.
    Spring {
        #[serde(default)]
        x: Option<f64>,
        #[serde(default)]
        point: Option<[f64; 3]>,
        #[serde(default)]
        normal: Option<[f64; 3]>,
        #[serde(default)]
        mu: f64,
        #[serde(default = "default_soft_k")]
        stiffness: f64,
        #[serde(default = "default_soft_c")]
        damping: f64,
        #[serde(default)]
        removed_at: Option<f64>,
    },
    /// Hard object of mass `mass` resting on a support with Coulomb
    /// friction; the tool can push it along `-normal`.
    Sliding {
        #[serde(default)]
        x: Option<f64>,
        #[serde(default)]
        point: Option<[f64; 3]>,
        #[serde(default)]
        normal: Option<[f64; 3]>,
        #[serde(default)]
        mu: f64,
        #[serde(default = "default_obj_m")]
        mass: f64,
        #[serde(default = "default_obj_fr")]
        friction: f64,
        #[serde(default = "default_obj_fs")]
        friction_static: f64,
        #[serde(default = "default_wall_k")]
        stiffness: f64,
        #[serde(default = "default_wall_c")]
        damping: f64,
    },
}

/// Where a surface is and how it faces, and its friction: the keys every
/// kind shares.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Placement {
    /// `x`: shorthand for `point = [x, 0, 0]`, m.
    pub x: Option<f64>,
    /// `point`: a point on the surface, m.
    pub point: Option<[f64; 3]>,
    /// `normal`: from the object into free space, any non-zero length
    /// (absent: [`DEFAULT_NORMAL`]).
    pub normal: Option<[f64; 3]>,
    /// `mu`: tangential Coulomb friction coefficient.
    pub mu: f64,
}

/// The normal of an entry without one: the paper's object, facing `-x`.
pub const DEFAULT_NORMAL: [f64; 3] = [-1.0, 0.0, 0.0];

fn default_wall_k() -> f64 {
    30_000.0
}
fn default_wall_c() -> f64 {
    30.0
}
fn default_soft_k() -> f64 {
    600.0
}
fn default_soft_c() -> f64 {
    2.0
}
fn default_obj_m() -> f64 {
    0.5
}
fn default_obj_fr() -> f64 {
    6.0
}
fn default_obj_fs() -> f64 {
    6.5
}

/// Why an entry is refused: its key (within the entry) and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct BadElement {
    pub key: String,
    pub reason: String,
}

impl From<OutOfRange> for BadElement {
    fn from(e: OutOfRange) -> Self {
        BadElement {
            key: e.key.to_string(),
            reason: e.to_string(),
        }
    }
}

fn bad(key: &str, reason: impl Into<String>) -> BadElement {
    BadElement {
        key: key.into(),
        reason: reason.into(),
    }
}

impl Placement {
    /// The point on the surface, m: `point`, or `x` on the x axis.
    fn point_m(&self) -> Result<Vec3, BadElement> {
        match (self.x, self.point) {
            (Some(_), Some(_)) => Err(bad("point", "give `x` or `point`, not both")),
            (None, None) => Err(bad(
                "x",
                "missing: give `x` (on the x axis) or `point = [x, y, z]`",
            )),
            (Some(x), None) => {
                check_range("x", x, -1.0, 1.0)?;
                Ok(Vec3::along_x(x))
            }
            (None, Some(p)) => Ok(p.into()),
        }
    }

    /// The normal as given (any length), refused when zero or not finite.
    fn normal(&self) -> Result<Vec3, BadElement> {
        let n: Vec3 = self.normal.unwrap_or(DEFAULT_NORMAL).into();
        if !n.is_finite() {
            return Err(bad("normal", format!("must be finite (got {n:?})")));
        }
        if n.normalized().is_none() {
            return Err(bad(
                "normal",
                "must not be the zero vector: it says which way the surface faces",
            ));
        }
        Ok(n)
    }
}

impl EnvElement {
    /// The keys every kind shares.
    pub fn placement(&self) -> Placement {
        match *self {
            EnvElement::Wall {
                x,
                point,
                normal,
                mu,
                ..
            }
            | EnvElement::Spring {
                x,
                point,
                normal,
                mu,
                ..
            }
            | EnvElement::Sliding {
                x,
                point,
                normal,
                mu,
                ..
            } => Placement {
                x,
                point,
                normal,
                mu,
            },
        }
    }

    /// Contact stiffness of the element, N/m.
    pub fn stiffness(&self) -> f64 {
        match *self {
            EnvElement::Wall { stiffness, .. }
            | EnvElement::Spring { stiffness, .. }
            | EnvElement::Sliding { stiffness, .. } => stiffness,
        }
    }

    /// The plant's surface of this entry, or the key that is wrong.
    pub fn surface(&self) -> Result<Surface, BadElement> {
        let at = self.placement();
        let (point, normal) = (at.point_m()?, at.normal()?);
        let (kind, damping, removed_at) = match *self {
            EnvElement::Wall {
                damping,
                removed_at,
                ..
            } => (SurfaceKind::Wall, damping, removed_at),
            EnvElement::Spring {
                damping,
                removed_at,
                ..
            } => (SurfaceKind::Spring, damping, removed_at),
            EnvElement::Sliding { damping, .. } => (SurfaceKind::Wall, damping, None),
        };
        let mut s = Surface::new(kind, normal, point, self.stiffness(), damping)?.with_mu(at.mu)?;
        if let Some(t) = removed_at {
            s = s.removed_at(t)?;
        }
        if let EnvElement::Sliding {
            mass,
            friction,
            friction_static,
            ..
        } = *self
        {
            s = s.sliding(SlidingObject {
                mass_kg: mass,
                friction_n: friction,
                friction_static_n: friction_static,
            })?;
        }
        Ok(s)
    }
}
