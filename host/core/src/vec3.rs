//! A 3-D vector of f64 in SI units (m, m/s, N), the arithmetic of the
//! 3-D contact estimation ([`crate::force3`], [`crate::plane_fit`],
//! [`crate::normal3`], [`crate::surface3`]).

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// Cartesian vector in the device frame (x toward the object, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    pub const ZERO: Vec3 = Vec3([0.0; 3]);

    pub fn new(x: f64, y: f64, z: f64) -> Vec3 {
        Vec3([x, y, z])
    }

    /// Unit vector `-x`: the outward normal of the paper's 1-D wall.
    pub const MINUS_X: Vec3 = Vec3([-1.0, 0.0, 0.0]);

    /// The 1-D special case: `v` along `x`.
    pub fn along_x(v: f64) -> Vec3 {
        Vec3([v, 0.0, 0.0])
    }

    /// The `x` component.
    pub fn x(self) -> f64 {
        self.0[0]
    }

    /// Each component through `f`.
    pub fn map(self, f: impl FnMut(f64) -> f64) -> Vec3 {
        Vec3(self.0.map(f))
    }

    /// Whether every component is finite.
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }

    pub fn dot(self, o: Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }

    pub fn cross(self, o: Vec3) -> Vec3 {
        let ([a, b, c], [d, e, f]) = (self.0, o.0);
        Vec3([b * f - c * e, c * d - a * f, a * e - b * d])
    }

    pub fn norm(self) -> f64 {
        self.dot(self).sqrt()
    }

    /// The unit vector along `self`; `None` for a (near) zero vector.
    pub fn unit(self) -> Option<Vec3> {
        let n = self.norm();
        (n > 1e-12 && n.is_finite()).then(|| self * (1.0 / n))
    }

    /// The unit vector between the unit vectors `self` (`w` = 0) and `o`
    /// (`w` = 1), weighted linearly and renormalised; `self` where the
    /// blend vanishes (opposite vectors at `w` = 0.5).
    pub fn blend_unit(self, o: Vec3, w: f64) -> Vec3 {
        (self * (1.0 - w) + o * w).unit().unwrap_or(self)
    }

    /// `self` without its component along the unit vector `u`.
    pub fn reject(self, u: Vec3) -> Vec3 {
        self - u * self.dot(u)
    }

    /// Angle between two non-zero vectors, rad (0 for a zero vector).
    pub fn angle_to(self, o: Vec3) -> f64 {
        self.cross(o).norm().atan2(self.dot(o))
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}

impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        self + (-o)
    }
}

impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        self * -1.0
    }
}

/// Component by component (not times `1 / k`: the 1-D special case
/// divides as the scalar code does, bit for bit).
impl Div<f64> for Vec3 {
    type Output = Vec3;
    fn div(self, k: f64) -> Vec3 {
        Vec3(self.0.map(|c| c / k))
    }
}

impl Mul<f64> for Vec3 {
    type Output = Vec3;
    fn mul(self, k: f64) -> Vec3 {
        Vec3(self.0.map(|c| c * k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_follows_the_right_hand_and_reject_leaves_the_perpendicular() {
        let (x, y, z) = (
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        );
        assert_eq!(x.cross(y), z);
        assert_eq!(Vec3::new(2.0, 3.0, 4.0).reject(y), Vec3::new(2.0, 0.0, 4.0));
        assert!((x.angle_to(Vec3::new(1.0, 1.0, 0.0)) - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!(Vec3::ZERO.unit().is_none());
    }
}
