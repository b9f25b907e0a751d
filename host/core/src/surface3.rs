//! One surface of the 3-D model as the slave estimates it: a half-space
//! object with an outward unit normal `n` and a point `p` on its boundary;
//! free space is where `n . (x - p) > 0`.
//!
//! - **Offset (paper eq. 2 along the normal).** While in firm contact the
//!   boundary follows the arm along the normal,
//!   `d(n . p)/dt = lambda n . (x_s - p)`, discretised exactly over a tick;
//!   the point moves only along `n`, so sliding does not drag it.
//! - **Normal.** From [`crate::normal3`]; the plane turns about `p`.
//! - **Matching (paper 4.1, per surface).** A new contact is on a known
//!   surface if the tool pushes into it with a force inside the matching
//!   cone ([`Surface3::faces`]). That cone is the wider of a fixed angle and
//!   the friction cone: a tangential force up to `friction_ratio` of the
//!   normal force is friction on this surface, not a new surface (a
//!   stroke's reversal on a rough table tilts the force by up to
//!   `atan(mu)`). A contact on it that began more than `dx0` in front of it
//!   ([`Surface3::in_front`], the paper's detection rule `x_s < x_obj -
//!   dx0` along the normal) moves it there once confirmed: a detection.

use crate::normal3::{NormalEstimator, NormalSample, NormalSettings};
use crate::vec3::Vec3;

/// Settings of a surface's estimate and of the matching rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceSettings {
    /// Bandwidth of the continuous adjustment `lambda`, rad/s (paper eq. 2).
    pub lambda_rad_s: f64,
    /// Detection margin `dx0` along the normal, m (paper 4.1).
    pub dx0_m: f64,
    /// Half-angle of the matching cone around the normal, rad.
    pub match_angle_rad: f64,
    /// Tangential over normal force still counted as friction.
    pub friction_ratio: f64,
    /// The normal's estimate.
    pub normal: NormalSettings,
}

impl Default for SurfaceSettings {
    fn default() -> Self {
        SurfaceSettings {
            lambda_rad_s: std::f64::consts::TAU * 10.0,
            dx0_m: 0.004,
            match_angle_rad: 20f64.to_radians(),
            friction_ratio: 0.6,
            normal: NormalSettings::default(),
        }
    }
}

/// Gain of paper eq. (2) over one tick: the exact solution of
/// `dx/dt = lambda (x_s - x)` for a constant `x_s`, `1 - exp(-lambda dt)`
/// (the 1-D estimator's too).
pub fn eq2_gain(lambda_rad_s: f64, dt_s: f64) -> f64 {
    1.0 - (-lambda_rad_s * dt_s).exp()
}

/// Whether the push `f_contact` on a surface of outward normal `n` lies
/// inside the cone of half-angle `angle_rad` or of tangential-to-normal
/// ratio `friction_ratio`, whichever is wider. A push away from the
/// surface (or none) is never inside.
pub fn inside_cone(f_contact: Vec3, n: Vec3, angle_rad: f64, friction_ratio: f64) -> bool {
    let f_normal = -f_contact.dot(n);
    if f_normal <= 0.0 {
        return false;
    }
    let f_tangent = f_contact.reject(n).norm();
    f_tangent <= f_normal * angle_rad.tan().max(friction_ratio)
}

/// One estimated surface.
#[derive(Debug, Clone)]
pub struct Surface3 {
    s: SurfaceSettings,
    point: Vec3,
    normal: Vec3,
    /// `None`: the normal is given (the 1-D rig's `-x`) and stays.
    estimator: Option<NormalEstimator>,
}

impl Surface3 {
    /// A detection: the surface where the contact began (`x_onset`, m),
    /// facing against the push `f_contact` (N); `None` for no push.
    pub fn detect(s: SurfaceSettings, x_onset: Vec3, f_contact: Vec3) -> Option<Self> {
        let normal = (-f_contact).unit()?;
        Some(Surface3 {
            s,
            point: x_onset,
            normal,
            estimator: Some(NormalEstimator::new(s.normal, normal)),
        })
    }

    /// A detection of a surface whose outward normal is known (unit) and
    /// kept: only its offset is estimated.
    pub fn detect_along(s: SurfaceSettings, x_onset: Vec3, normal: Vec3) -> Self {
        Surface3 {
            s,
            point: x_onset,
            normal,
            estimator: None,
        }
    }

    /// How deep `x` lies along the push direction `-n`, m (1-D: `x`).
    pub fn depth_m(&self, x: Vec3) -> f64 {
        -self.normal.dot(x)
    }

    /// Depth of the boundary along `-n`, m (1-D: `x_obj`).
    pub fn boundary_depth_m(&self) -> f64 {
        -self.offset_m()
    }

    /// Move the boundary along the normal to depth `depth_m` (a spring
    /// model's estimate; 1-D: `x_obj := depth_m` exactly).
    pub fn set_boundary_depth(&mut self, depth_m: f64) {
        self.point = self.point.reject(self.normal) - self.normal * depth_m;
    }

    /// Outward unit normal.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// A point on the boundary, m.
    pub fn point(&self) -> Vec3 {
        self.point
    }

    /// Offset of the boundary along the normal, `n . p`, m (in 1-D with
    /// `n = -x`, `-x_obj`).
    pub fn offset_m(&self) -> f64 {
        self.normal.dot(self.point)
    }

    /// Signed distance of `x` in front of the boundary, m (negative inside).
    pub fn distance_m(&self, x: Vec3) -> f64 {
        self.normal.dot(x - self.point)
    }

    /// Whether a push `f_contact` lies in this surface's matching cone.
    pub fn faces(&self, f_contact: Vec3) -> bool {
        inside_cone(
            f_contact,
            self.normal,
            self.s.match_angle_rad,
            self.s.friction_ratio,
        )
    }

    /// Whether `x_arm` is more than `dx0` in front of the boundary (the
    /// paper's `x_s < x_obj - dx0`, along the normal).
    pub fn in_front(&self, x_arm: Vec3) -> bool {
        self.depth_m(x_arm) < self.boundary_depth_m() - self.s.dx0_m
    }

    /// A new contact on this surface begins at `x_onset` (m): see
    /// [`NormalEstimator::rejoin`].
    pub fn rejoin(&mut self, x_onset: Vec3) {
        if let Some(e) = self.estimator.as_mut() {
            e.rejoin(x_onset);
        }
    }

    /// One tick in contact with this surface; `firm` = the force is at
    /// or above the entry threshold (only a firm contact moves the model).
    /// The normal's estimate of the tick, unless the normal is given.
    pub fn follow(
        &mut self,
        dt_s: f64,
        (x_arm, v_arm): (Vec3, Vec3),
        f_contact: Vec3,
        firm: bool,
    ) -> Option<NormalSample> {
        let sample = self
            .estimator
            .as_mut()
            .map(|e| e.step(dt_s, x_arm, v_arm, f_contact));
        if let Some(sample) = sample {
            self.normal = sample.normal;
        }
        if firm {
            let g = eq2_gain(self.s.lambda_rad_s, dt_s);
            self.point += self.normal * (g * self.distance_m(x_arm));
        }
        sample
    }
}

/// The known surface a new contact pushing `f_contact` is on: of those
/// (given with their slot) that face it, the one whose normal is closest
/// to the push's direction.
pub fn match_surface<'a>(
    surfaces: impl IntoIterator<Item = (usize, &'a Surface3)>,
    f_contact: Vec3,
) -> Option<usize> {
    surfaces
        .into_iter()
        .filter(|(_, s)| s.faces(f_contact))
        .min_by(|(_, a), (_, b)| {
            let angle = |s: &Surface3| s.normal.angle_to(-f_contact);
            angle(a).total_cmp(&angle(b))
        })
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq2_along_the_normal_moves_the_boundary_to_the_arm_not_along_it() {
        let f = Vec3::new(8.0, 0.0, 0.0);
        let mut s = Surface3::detect(SurfaceSettings::default(), Vec3::ZERO, f).unwrap();
        let x = Vec3::new(0.002, 0.05, 0.0);
        for _ in 0..1000 {
            s.follow(1e-3, (x, Vec3::ZERO), f, true);
        }
        assert!((s.point().0[0] - 0.002).abs() < 1e-9, "{:?}", s.point());
        assert_eq!(s.point().0[1], 0.0);
        assert!((s.offset_m() + 0.002).abs() < 1e-9);
    }

    #[test]
    fn a_contact_more_than_dx0_in_front_of_a_surface_is_in_front_of_it() {
        let f = Vec3::new(0.0, 0.0, -5.0);
        let s = Surface3::detect(SurfaceSettings::default(), Vec3::ZERO, f).unwrap();
        assert!(
            !s.in_front(Vec3::new(0.1, 0.0, 0.0039)),
            "along it, within dx0"
        );
        assert!(!s.in_front(Vec3::new(0.0, 0.0, -0.01)), "pressed into it");
        assert!(
            s.in_front(Vec3::new(0.0, 0.0, 0.0041)),
            "beyond dx0 in front"
        );
        let side = Surface3::detect(
            SurfaceSettings::default(),
            Vec3::ZERO,
            Vec3::new(5.0, 0.0, 0.0),
        )
        .unwrap();
        assert_eq!(match_surface([(0, &side), (2, &s)], f), Some(2));
    }

    #[test]
    fn a_push_inside_the_friction_cone_matches_one_beyond_it_does_not() {
        let n = Vec3::new(0.0, 0.0, 1.0);
        let tilted = |deg: f64| Vec3::new(deg.to_radians().sin(), 0.0, -deg.to_radians().cos());
        let cone = 20f64.to_radians();
        assert!(inside_cone(tilted(26.0), n, cone, 0.6));
        assert!(!inside_cone(tilted(26.0), n, cone, 0.0));
        assert!(!inside_cone(tilted(35.0), n, cone, 0.6));
        assert!(!inside_cone(-tilted(0.0), n, cone, 0.6), "a pull");
    }
}
