//! Surfaces of any orientation: half-space objects with a normal contact
//! (the 1-D plants' one-sided spring-damper, along the normal) and
//! tangential Coulomb friction inside the cone `|F_t| <= mu F_n`.
//!
//! Friction is an elasto-plastic stick spring: while the tool sticks, the
//! surface holds it by a tangential spring of the surface's own stiffness
//! from where it started to stick; the spring's stretch is capped at
//! `mu F_n / k`, so the tangential force never leaves the cone, and when
//! the tool slides the cap drags the anchor along (exactly `mu F_n`,
//! opposing the slip). Capping only ever shortens the spring, so friction
//! takes energy out and never puts it in; its stiffness is the normal
//! stiffness, so a substep that integrates the normal contact integrates
//! it too.

use super::vec3::Vec3;
use crate::contact::spring_damper_one_sided;
use crate::master::friction_step;
use alloc::vec::Vec;
use firmware::config::{check_positive, check_range, OutOfRange};

/// What the object behind a surface is; both have the same contact law,
/// the kind says which model the slave is expected to build of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SurfaceKind {
    /// A hard, damped, immovable object.
    Wall,
    /// A soft (one-sided) spring along the normal.
    Spring,
}

/// A half-space object: free space is where `(p - point) . normal > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    pub kind: SurfaceKind,
    normal: Vec3,
    /// A point on the surface, m.
    pub point_m: Vec3,
    /// Contact stiffness along the normal (and of the stick spring), N/m.
    pub stiffness_n_per_m: f64,
    /// Contact damping along the normal, Ns/m.
    pub damping_ns_per_m: f64,
    /// Tangential Coulomb friction coefficient.
    pub mu: f64,
    /// Time at which the object is (secretly) taken away, s.
    pub removed_at_s: Option<f64>,
    /// A movable object: the tool pushes it along `-normal`.
    pub sliding: Option<SlidingObject>,
}

/// A hard object resting on a support with Coulomb friction (the paper's
/// fig. 3(a) sliding object); it moves only along its surface's normal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingObject {
    pub mass_kg: f64,
    /// Coulomb friction of its support, N.
    pub friction_n: f64,
    /// Static friction of its support, N (>= friction).
    pub friction_static_n: f64,
}

impl Surface {
    /// A frictionless, permanent surface; `normal` (from the object into
    /// free space) may have any non-zero length and is normalised.
    pub fn new(
        kind: SurfaceKind,
        normal: Vec3,
        point_m: Vec3,
        stiffness_n_per_m: f64,
        damping_ns_per_m: f64,
    ) -> Result<Self, OutOfRange> {
        check_positive("normal", normal.norm(), f64::MAX)?;
        let s = Self {
            kind,
            normal: normal.normalized().unwrap_or(Vec3::ZERO),
            point_m,
            stiffness_n_per_m,
            damping_ns_per_m,
            mu: 0.0,
            removed_at_s: None,
            sliding: None,
        };
        s.validate()?;
        Ok(s)
    }

    /// The same surface with friction coefficient `mu`.
    pub fn with_mu(self, mu: f64) -> Result<Self, OutOfRange> {
        let s = Self { mu, ..self };
        s.validate()?;
        Ok(s)
    }

    /// The same surface, taken away at `t_s`.
    pub fn removed_at(self, t_s: f64) -> Result<Self, OutOfRange> {
        let s = Self {
            removed_at_s: Some(t_s),
            ..self
        };
        s.validate()?;
        Ok(s)
    }

    /// The same surface on a movable object.
    pub fn sliding(self, object: SlidingObject) -> Result<Self, OutOfRange> {
        let s = Self {
            sliding: Some(object),
            ..self
        };
        s.validate()?;
        Ok(s)
    }

    /// Unit normal, from the object into free space.
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// How far `p_m` is inside the object, m (negative in free space).
    pub fn depth_m(&self, p_m: Vec3) -> f64 {
        (self.point_m - p_m).dot(self.normal)
    }

    /// Refuse values the contact model cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_range("normal", self.normal.norm(), 1.0 - 1e-9, 1.0 + 1e-9)?;
        for c in [self.point_m.x, self.point_m.y, self.point_m.z] {
            check_range("point", c, -1.0, 1.0)?;
        }
        check_range("stiffness", self.stiffness_n_per_m, 0.0, 1e7)?;
        check_range("damping", self.damping_ns_per_m, 0.0, 1e5)?;
        check_range("mu", self.mu, 0.0, 10.0)?;
        if let Some(t) = self.removed_at_s {
            check_range("removed_at", t, 0.0, 1e4)?;
        }
        if let Some(o) = self.sliding {
            check_range("mass", o.mass_kg, 1e-3, 1e3)?;
            check_range("friction", o.friction_n, 0.0, 1e4)?;
            check_range("friction_static", o.friction_static_n, 0.0, 1e4)?;
        }
        Ok(())
    }
}

/// The force one surface puts on the tool in the last substep.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceForce {
    /// Along the normal (>= 0, pushing into free space), N.
    pub normal_n: f64,
    /// Friction, tangent to the surface, N.
    pub tangent_n: Vec3,
}

impl SurfaceForce {
    fn on_tool(&self, normal: Vec3) -> Vec3 {
        normal * self.normal_n + self.tangent_n
    }
}

/// One surface during a run.
#[derive(Debug, Clone, Copy)]
struct SurfaceState {
    /// The surface, its point where a sliding object has pushed it.
    s: Surface,
    /// Speed of a sliding object along `-normal`, m/s.
    speed_m_s: f64,
    present: bool,
    /// Stretch of the stick spring, tangent to the surface, m.
    stick_m: Vec3,
    last: SurfaceForce,
}

impl SurfaceState {
    /// Normal force and the stick spring stretched by a substep `dt` (0:
    /// as it is) for the tool at `p`, `v`.
    fn contact(&self, dt: f64, p_m: Vec3, v_m_s: Vec3) -> (SurfaceForce, Vec3) {
        let s = &self.s;
        let n = s.normal;
        let v_rel = v_m_s - n * -self.speed_m_s;
        let normal_n = spring_damper_one_sided(
            s.stiffness_n_per_m,
            s.damping_ns_per_m,
            s.depth_m(p_m),
            -v_rel.dot(n),
        );
        let k = s.stiffness_n_per_m;
        let cap_m = if k > 0.0 { s.mu * normal_n / k } else { 0.0 };
        let trial = self.stick_m + v_rel.tangent_to(n) * dt;
        let len = trial.norm();
        let stick_m = if len > cap_m {
            trial * (cap_m / len)
        } else {
            trial
        };
        let f = SurfaceForce {
            normal_n,
            tangent_n: stick_m * -k,
        };
        (f, stick_m)
    }

    /// A sliding object moves one substep under the normal force `f_n`.
    fn slide(&mut self, dt: f64, f_n: f64) {
        let Some(o) = self.s.sliding else {
            return;
        };
        let fs = o.friction_static_n.max(o.friction_n);
        self.speed_m_s = friction_step(self.speed_m_s, f_n, o.mass_kg, dt, o.friction_n, fs);
        self.s.point_m += self.s.normal * -(dt * self.speed_m_s);
    }
}

/// The surfaces around the tool; their forces add.
#[derive(Debug, Clone)]
pub struct Environment3 {
    surfaces: Vec<SurfaceState>,
}

impl Environment3 {
    pub fn new(surfaces: &[Surface]) -> Self {
        let surfaces = surfaces
            .iter()
            .map(|&s| SurfaceState {
                s,
                speed_m_s: 0.0,
                present: true,
                stick_m: Vec3::ZERO,
                last: SurfaceForce::default(),
            })
            .collect();
        Self { surfaces }
    }

    /// Take away surfaces whose removal time has come.
    pub fn update_presence(&mut self, t_s: f64) {
        for st in &mut self.surfaces {
            if st.s.removed_at_s.is_some_and(|tr| t_s >= tr) && st.present {
                st.present = false;
                st.stick_m = Vec3::ZERO;
                st.last = SurfaceForce::default();
            }
        }
    }

    /// The surfaces still present, where they are now (the truth the
    /// slave's estimate is measured against).
    pub fn present(&self) -> impl Iterator<Item = &Surface> {
        self.surfaces.iter().filter(|st| st.present).map(|st| &st.s)
    }

    /// Each surface's force on the tool in the last substep, in the order
    /// given (zero for a surface taken away).
    pub fn forces(&self) -> impl Iterator<Item = SurfaceForce> + '_ {
        self.surfaces.iter().map(|st| st.last)
    }

    /// Force on the tool at `p`, `v`, N, without moving anything: the
    /// normal contacts there and the stick springs as they are, each
    /// within its cone.
    pub fn force_at(&self, p_m: Vec3, v_m_s: Vec3) -> Vec3 {
        self.surfaces
            .iter()
            .filter(|st| st.present)
            .fold(Vec3::ZERO, |acc, st| {
                acc + st.contact(0.0, p_m, v_m_s).0.on_tool(st.s.normal)
            })
    }

    /// Stored elastic energy of the stick springs, J (the normal springs'
    /// energy is the caller's to compute from the depths).
    pub fn stick_energy_j(&self) -> f64 {
        self.surfaces
            .iter()
            .map(|st| 0.5 * st.s.stiffness_n_per_m * st.stick_m.dot(st.stick_m))
            .sum()
    }

    /// One substep under the tool at `p`, `v`: friction states advance;
    /// returns the total force on the tool, N.
    pub fn step(&mut self, dt: f64, p_m: Vec3, v_m_s: Vec3) -> Vec3 {
        let mut total = Vec3::ZERO;
        for st in self.surfaces.iter_mut().filter(|st| st.present) {
            let (f, stick_m) = st.contact(dt, p_m, v_m_s);
            st.stick_m = stick_m;
            st.last = f;
            st.slide(dt, f.normal_n);
            total += f.on_tool(st.s.normal);
        }
        total
    }
}
