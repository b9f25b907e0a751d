//! The outward normal of one surface in contact, from three sources:
//!
//! - **The contact force's direction.** Exact only without friction: on a
//!   rough surface the force is tilted inside its friction cone by up to
//!   `atan(mu)`, toward where the tool drags the surface.
//! - **The motion.** Coulomb friction is opposite the sliding velocity and
//!   the sliding velocity is tangent to the surface, so while the tool
//!   slides, the force without its component along the velocity is along
//!   the normal. At rest (a stroke's reversal, static friction) the force
//!   may lie anywhere in the cone; once the tool has slid far enough to
//!   have told the normal, a resting force no longer moves it.
//! - **The contact points.** A plane fitted to where the tool touched
//!   ([`crate::plane_fit`]) takes over once the points span the surface in
//!   two directions and lie flat, blended in by a weight that grows with
//!   that spread, so the normal never jumps.
//!
//! The first two are low-passed continuously (a unit vector filtered
//! first-order and renormalised): a direction frozen near the entry
//! threshold keeps the noise of that instant.

use crate::plane_fit::PlaneFit;
use crate::vec3::Vec3;

/// Settings of the normal estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalSettings {
    /// Contact force below which its direction is not used, N.
    pub f_min_n: f64,
    /// Time constant of the direction's low-pass, s.
    pub tau_s: f64,
    /// Arm speed above which the tool counts as sliding, m/s.
    pub slide_speed_m_s: f64,
    /// A velocity counts as sliding only within this cosine of the tangent
    /// plane: `|v . n| / |v|` at most this (pressing in is not sliding).
    pub slide_max_cos: f64,
    /// Sliding distance after which a resting force no longer moves the
    /// normal, m.
    pub slide_evidence_m: f64,
    /// Contact points closer than this to the last one taken are skipped, m.
    pub fit_min_step_m: f64,
    /// Second-widest RMS spread of the points where the fit starts to
    /// count, and where it carries the normal alone, m.
    pub fit_spread_m: (f64, f64),
    /// The fit counts only while the points' RMS distance from their plane
    /// is below this fraction of their spread.
    pub fit_max_flatness: f64,
}

impl Default for NormalSettings {
    fn default() -> Self {
        NormalSettings {
            f_min_n: 1.0,
            tau_s: 0.05,
            slide_speed_m_s: 0.01,
            slide_max_cos: 0.5,
            slide_evidence_m: 0.005,
            fit_min_step_m: 5e-4,
            fit_spread_m: (0.003, 0.008),
            fit_max_flatness: 0.2,
        }
    }
}

/// What the normal estimate concluded this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalSample {
    /// The estimate: unit, pointing into free space.
    pub normal: Vec3,
    /// The raw force's direction (`-f_contact`, unit) this tick.
    pub force_direction: Option<Vec3>,
    /// The tool slid this tick (the motion corrected the force).
    pub sliding: bool,
    /// Weight of the plane fit in `normal`, 0..1.
    pub fit_weight: f64,
}

/// Normal estimate of one surface (state per surface).
#[derive(Debug, Clone)]
pub struct NormalEstimator {
    s: NormalSettings,
    /// Force direction corrected by the motion, low-passed.
    n_motion: Vec3,
    slid_m: f64,
    fit: PlaneFit,
    out: NormalSample,
}

impl NormalEstimator {
    /// Starting from `n0` (unit: the push's direction at the detection),
    /// so the first ticks can already tell sliding from pressing in.
    pub fn new(s: NormalSettings, n0: Vec3) -> Self {
        NormalEstimator {
            s,
            n_motion: n0,
            slid_m: 0.0,
            fit: PlaneFit::new(),
            out: NormalSample {
                normal: n0,
                force_direction: None,
                sliding: false,
                fit_weight: 0.0,
            },
        }
    }

    /// The estimate so far.
    pub fn normal(&self) -> Vec3 {
        self.out.normal
    }

    /// One tick in contact with this surface: the arm's position and
    /// velocity (m, m/s) and the tool's push on the environment (N).
    pub fn step(&mut self, dt_s: f64, x_arm: Vec3, v_arm: Vec3, f_contact: Vec3) -> NormalSample {
        let d = match (f_contact.norm() >= self.s.f_min_n).then(|| (-f_contact).unit()) {
            Some(Some(d)) => d,
            _ => {
                self.out.force_direction = None;
                self.out.sliding = false;
                return self.out;
            }
        };
        let slide = self.sliding_direction(v_arm);
        let (target, gain) = match slide.and_then(|u| d.reject(u).unit().map(|c| (c, u))) {
            Some((c, _)) => {
                self.slid_m += v_arm.norm() * dt_s;
                (c, 1.0)
            }
            None => (d, 1.0 - (self.slid_m / self.s.slide_evidence_m).min(1.0)),
        };
        let alpha = gain * (1.0 - (-dt_s / self.s.tau_s).exp());
        let n = self.n_motion;
        let n_motion = (n + (target - n) * alpha).unit().unwrap_or(n);
        self.n_motion = n_motion;
        self.fit.add(x_arm, self.s.fit_min_step_m);
        let (normal, w) = self.blend(n_motion);
        self.out = NormalSample {
            normal,
            force_direction: Some(d),
            sliding: slide.is_some(),
            fit_weight: w,
        };
        self.out
    }

    /// The unit sliding velocity, if the arm moves fast enough and along
    /// the surface (within `slide_max_cos` of its tangent plane).
    fn sliding_direction(&self, v_arm: Vec3) -> Option<Vec3> {
        if v_arm.norm() < self.s.slide_speed_m_s {
            return None;
        }
        let u = v_arm.unit()?;
        (u.dot(self.n_motion).abs() <= self.s.slide_max_cos).then_some(u)
    }

    /// The motion's normal and the plane fit's, weighted by how far the
    /// points span the surface (and only while they lie flat).
    fn blend(&self, n_motion: Vec3) -> (Vec3, f64) {
        let Some(p) = self.fit.estimate() else {
            return (n_motion, 0.0);
        };
        let (lo, hi) = self.s.fit_spread_m;
        let spread_w = smoothstep((p.spread_m - lo) / (hi - lo));
        let flat = p.thickness_m / p.spread_m.max(1e-12);
        let flat_w = smoothstep(2.0 - 2.0 * flat / self.s.fit_max_flatness);
        let w = spread_w * flat_w;
        let n_fit = if p.normal.dot(n_motion) < 0.0 {
            -p.normal
        } else {
            p.normal
        };
        let n = (n_motion * (1.0 - w) + n_fit * w)
            .unit()
            .unwrap_or(n_motion);
        (n, w)
    }
}

/// 0 below 0, 1 above 1, a smooth cubic between (no step in the weight
/// nor in its slope).
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}
