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
//! - **The contact points.** Those taken while the tool moves along the
//!   surface lie on it, so the line a stroke draws is a tangent: once the
//!   points reach along one direction (by default from 3 mm of RMS
//!   length, fully from 8 mm) the normal is held square to it. That takes
//!   the arm's own motion off the surface (its ringing on the tool mount,
//!   which tilts the velocity while the tool's tip stays on the surface)
//!   out of the estimate along the stroke. A plane fitted to the points
//!   ([`crate::plane_fit`]) takes over once they span the surface in two
//!   directions and lie flat (from 3 mm of second-widest RMS spread, alone
//!   from 8 mm). Both come in by low-passed weights that grow with the
//!   reach, so the normal never jumps.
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
    /// Arm speed along the surface above which, below `slide_speed_m_s`,
    /// the tool creeps: a slip starting, m/s.
    pub creep_speed_m_s: f64,
    /// A velocity counts as sliding only within this cosine of the tangent
    /// plane: `|v . n| / |v|` at most this (pressing in is not sliding).
    pub slide_max_cos: f64,
    /// The velocity corrects the force only within this cosine of the
    /// tangent plane, with a weight falling from 1 on it to 0 here.
    pub correct_max_cos: f64,
    /// A velocity moving along the force on the tool by more than this
    /// cosine is a rebound, not a slide: the normal holds.
    pub rebound_cos: f64,
    /// Sliding distance after which a resting force no longer moves the
    /// normal, m.
    pub slide_evidence_m: f64,
    /// Distance of each slide before its velocity corrects the force, m.
    pub slide_onset_m: f64,
    /// Contact points closer than this to the last one taken are skipped, m.
    pub fit_min_step_m: f64,
    /// RMS reach of the points where the fit starts to count, and where it
    /// carries the normal alone, m: along their widest direction for the
    /// line, along the second-widest for the plane.
    pub fit_spread_m: (f64, f64),
    /// The fit counts only while the points' RMS distance from their plane
    /// is below this fraction of their spread.
    pub fit_max_flatness: f64,
    /// The points count as a line only while their second-widest spread
    /// is below this fraction of their length (fully below half of it).
    pub line_max_width: f64,
    /// A new contact on the surface that begins farther than this from the
    /// plane of its points, along the normal, starts the points afresh, m.
    pub rejoin_max_m: f64,
}

impl Default for NormalSettings {
    fn default() -> Self {
        NormalSettings {
            f_min_n: 1.0,
            tau_s: 0.05,
            slide_speed_m_s: 0.01,
            creep_speed_m_s: 0.001,
            slide_max_cos: 0.5,
            correct_max_cos: 0.2,
            rebound_cos: 0.05,
            slide_evidence_m: 0.005,
            slide_onset_m: 0.002,
            fit_min_step_m: 5e-4,
            fit_spread_m: (0.003, 0.008),
            fit_max_flatness: 0.2,
            line_max_width: 0.5,
            // Above the tool mount's give between a contact's onset and a
            // firm press (about 1 mm at 10 N on 10 kN/m).
            rejoin_max_m: 0.0015,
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
    /// Weight of the stroke's line (the normal held square to it), 0..1.
    pub line_weight: f64,
}

/// Normal estimate of one surface (state per surface).
#[derive(Debug, Clone)]
pub struct NormalEstimator {
    s: NormalSettings,
    /// Force direction corrected by the motion, low-passed.
    n_motion: Vec3,
    slid_m: f64,
    /// Distance of the slide going on, m.
    slide_run_m: f64,
    fit: PlaneFit,
    /// Weight of the fit, low-passed like the direction: points arrive
    /// one every `fit_min_step_m`, and the weight must not step with them.
    fit_weight: f64,
    /// Weight of the stroke's line, low-passed the same way.
    line_weight: f64,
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
            slide_run_m: 0.0,
            fit: PlaneFit::new(),
            fit_weight: 0.0,
            line_weight: 0.0,
            out: NormalSample {
                normal: n0,
                force_direction: None,
                sliding: false,
                fit_weight: 0.0,
                line_weight: 0.0,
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
        // Friction opposes the slip, so a sliding tool never moves along
        // the force on it (`u . d = -sin` of the force's tilt): moving with
        // it is a rebound off the surface, whose velocity is not tangent
        // and would tilt the normal of even a frictionless contact.
        let moving_along = self.tangential_direction(v_arm);
        let along = moving_along.filter(|(u, _)| u.dot(d) <= self.s.rebound_cos);
        let corrected = along
            .filter(|_| v_arm.norm() >= self.s.slide_speed_m_s)
            .and_then(|(u, w)| Some((d.reject(u).unit()?, w)));
        if corrected.is_none() {
            self.slide_run_m = 0.0;
        }
        let (target, gain) = match (corrected, along) {
            // A slide's first millimetres: the arm accelerating along the
            // surface also moves off or into it (its mass couples the
            // axes, the contact gives), so its velocity is not yet tangent;
            // the normal holds.
            (Some(_), _) if self.slide_run_m < self.s.slide_onset_m => {
                self.slide_run_m += v_arm.norm() * dt_s;
                (d, 0.0)
            }
            (Some((c, w)), _) => {
                self.slide_run_m += v_arm.norm() * dt_s;
                self.slid_m += v_arm.norm() * dt_s;
                (c, w)
            }
            // A slip starting: friction tilts the force already, while the
            // velocity is still too slow to tell the tangent from the
            // tool's ringing along the normal; the normal holds.
            (None, Some(_)) => (d, 0.0),
            (None, None) => (d, 1.0 - (self.slid_m / self.s.slide_evidence_m).min(1.0)),
        };
        let alpha = 1.0 - (-dt_s / self.s.tau_s).exp();
        let n = self.n_motion;
        let n_motion = (n + (target - n) * (gain * alpha)).unit().unwrap_or(n);
        self.n_motion = n_motion;
        // Only a tool moving along the surface draws it: pressing into a
        // soft object moves the arm off it, and those points would tilt the
        // line and the plane toward the normal.
        if moving_along.is_some() {
            self.fit.add(x_arm, self.s.fit_min_step_m);
        }
        let (normal, w) = self.blend(n_motion, alpha);
        self.out = NormalSample {
            normal,
            force_direction: Some(d),
            sliding: corrected.is_some(),
            fit_weight: w,
            line_weight: self.line_weight,
        };
        self.out
    }

    /// A new contact on this surface begins at `x_onset` (m). If that lies
    /// off the plane of the points so far by more than `rejoin_max_m`, the
    /// surface has moved along its normal since, or another level was
    /// matched to it: the old points and the new would span a plane
    /// tilted across the step (two parallel strokes 2.5 mm apart in
    /// height and 12 mm apart sideways make one, 12 deg off). They are
    /// dropped, and the estimate goes on from where it is, without a step.
    pub fn rejoin(&mut self, x_onset: Vec3) {
        let Some(p) = self.fit.estimate() else {
            return;
        };
        if self.out.normal.dot(x_onset - p.centroid).abs() <= self.s.rejoin_max_m {
            return;
        }
        self.fit.clear();
        self.n_motion = self.out.normal;
        self.fit_weight = 0.0;
        self.line_weight = 0.0;
    }

    /// The unit velocity, if the arm moves faster than a creep and along
    /// the surface (within `slide_max_cos` of its tangent plane), and the
    /// weight of the correction it gives: the sliding velocity is tangent,
    /// so a tilt of the velocity off the tangent plane (a rebound, the
    /// tool ringing on its mount) turns the corrected force by as much;
    /// the weight falls from 1 along the plane to 0 at `correct_max_cos`.
    /// Until the tool has slid `slide_evidence_m` the weight is 1: the
    /// estimate is still the force's, tilted by friction if the contact
    /// began while sliding, and the velocity is the better evidence.
    fn tangential_direction(&self, v_arm: Vec3) -> Option<(Vec3, f64)> {
        if v_arm.norm() < self.s.creep_speed_m_s {
            return None;
        }
        let u = v_arm.unit()?;
        let cos = u.dot(self.n_motion).abs();
        let w = if self.slid_m < self.s.slide_evidence_m {
            1.0
        } else {
            (1.0 - cos / self.s.correct_max_cos).max(0.0)
        };
        (cos <= self.s.slide_max_cos).then_some((u, w))
    }

    /// The motion's normal held square to the stroke's line, then blended
    /// with the plane fit's, each weighted by how far the points reach
    /// (and only while they lie flat); the weights low-passed with gain
    /// `alpha`.
    fn blend(&mut self, n_motion: Vec3, alpha: f64) -> (Vec3, f64) {
        let Some(p) = self.fit.estimate() else {
            return (n_motion, 0.0);
        };
        let (lo, hi) = self.s.fit_spread_m;
        let reach_w = |reach_m: f64| smoothstep((reach_m - lo) / (hi - lo));
        let flat_w = |reach_m: f64| {
            let flat = p.thickness_m / reach_m.max(1e-12);
            smoothstep(2.0 - 2.0 * flat / self.s.fit_max_flatness)
        };
        // A line counts only while it lies along the surface as estimated
        // (points that run off it are not a stroke), and only while it is
        // narrow (its direction is defined only then).
        let across = p.along.dot(n_motion).abs() / self.s.correct_max_cos;
        let width = p.spread_m / p.length_m.max(1e-12) / self.s.line_max_width;
        let line_w = reach_w(p.length_m)
            * flat_w(p.length_m)
            * smoothstep(2.0 - 2.0 * across)
            * smoothstep(2.0 - 2.0 * width);
        self.line_weight += alpha * (line_w - self.line_weight);
        let square = n_motion.reject(p.along).unit().unwrap_or(n_motion);
        let n_line = n_motion.blend_unit(square, self.line_weight);
        self.fit_weight += alpha * (reach_w(p.spread_m) * flat_w(p.spread_m) - self.fit_weight);
        let w = self.fit_weight;
        let n_fit = if p.normal.dot(n_line) < 0.0 {
            -p.normal
        } else {
            p.normal
        };
        (n_line.blend_unit(n_fit, w), w)
    }
}

/// 0 below 0, 1 above 1, a smooth cubic between (no step in the weight
/// nor in its slope).
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn z() -> Vec3 {
        Vec3::new(0.0, 0.0, 1.0)
    }

    /// The push of a tool pressing `f_n` into a table (normal `+z`) while
    /// sliding along `u` with friction `mu`: the drag is along `u`.
    fn push(f_n: f64, mu: f64, u: Vec3) -> Vec3 {
        z() * -f_n + u * (mu * f_n)
    }

    #[test]
    fn sliding_takes_the_friction_out_of_the_force() {
        let tilted = push(8.0, 0.5, Vec3::new(1.0, 0.0, 0.0));
        let mut e = NormalEstimator::new(NormalSettings::default(), (-tilted).unit().unwrap());
        let v = Vec3::new(0.1, 0.0, 0.0);
        for k in 0..1000 {
            let x = v * (k as f64 * 1e-3);
            e.step(1e-3, Vec3::new(x.0[0], 0.0, 0.0), v, tilted);
        }
        assert!(
            e.normal().angle_to(z()).to_degrees() < 0.01,
            "{:?}",
            e.normal()
        );
    }

    #[test]
    fn a_rebound_while_sliding_does_not_tilt_a_frictionless_normal() {
        // The tool bounces off a frictionless table while it moves along
        // it: the velocity has a part along the normal, the force none.
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let v = Vec3::new(0.1, 0.0, 0.04);
        for k in 0..200 {
            e.step(1e-3, v * (k as f64 * 1e-3), v, push(8.0, 0.0, z()));
        }
        assert!(
            e.normal().angle_to(z()).to_degrees() < 0.01,
            "{:?}",
            e.normal()
        );
    }

    /// The largest tilt of the normal over the last 0.2 s of a 0.6 s
    /// stroke at 9 cm/s along a rough table (mu 0.3, 8 N), while the arm
    /// rings 0.2 mm along the normal at 12 Hz on its tool mount (the tip
    /// stays on the table, the arm's velocity tilts by up to 9.5 deg).
    /// Also the line's weight at the end.
    fn tilt_while_the_arm_rings(s: NormalSettings) -> (f64, f64) {
        let mut e = NormalEstimator::new(s, z());
        let (speed, w, amp) = (0.09, 2.0 * std::f64::consts::PI * 12.0, 2e-4);
        let mut worst: f64 = 0.0;
        let mut line_weight = 0.0;
        for k in 0..600 {
            let t = k as f64 * 1e-3;
            let x = Vec3::new(speed * t, 0.0, amp * (w * t).sin());
            let v = Vec3::new(speed, 0.0, amp * w * (w * t).cos());
            let n = e.step(1e-3, x, v, push(8.0, 0.3, Vec3::new(1.0, 0.0, 0.0)));
            if t >= 0.4 {
                worst = worst.max(n.normal.angle_to(z()).to_degrees());
            }
            line_weight = n.line_weight;
        }
        (worst, line_weight)
    }

    #[test]
    fn the_stroke_line_keeps_the_arm_ringing_out_of_the_normal() {
        let (with_line, weight) = tilt_while_the_arm_rings(NormalSettings::default());
        let no_fit = NormalSettings {
            fit_spread_m: (1e3, 2e3),
            ..NormalSettings::default()
        };
        let (velocity_only, _) = tilt_while_the_arm_rings(no_fit);
        assert!(weight > 0.99, "line weight {weight}");
        assert!(with_line < 0.2, "{with_line} deg with the line");
        assert!(
            velocity_only > 1.0,
            "{velocity_only} deg from the velocity alone"
        );
    }

    #[test]
    fn pressing_deep_into_a_soft_object_then_dragging_leaves_the_normal() {
        // A frictionless soft object (400 N/m): the tool presses 20 mm in
        // along its normal in 0.5 s, then drags 4 cm along it at that
        // depth. The push is along the normal throughout; the points of
        // the press run along the normal, and with the drag's they span a
        // plane that contains it.
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let mut worst: f64 = 0.0;
        for k in 0..1300 {
            let t = k as f64 * 1e-3;
            let (x, v) = if t < 0.5 {
                (Vec3::new(0.0, 0.0, -0.04 * t), Vec3::new(0.0, 0.0, -0.04))
            } else {
                let s = 0.05 * (t - 0.5);
                (Vec3::new(s, 0.0, -0.02), Vec3::new(0.05, 0.0, 0.0))
            };
            let n = e.step(1e-3, x, v, z() * (400.0 * x.0[2]).min(-1.0));
            worst = worst.max(n.normal.angle_to(z()).to_degrees());
        }
        assert!(worst < 0.01, "{worst} deg");
    }

    #[test]
    fn once_slid_a_resting_push_inside_the_cone_does_not_turn_the_normal() {
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let v = Vec3::new(0.1, 0.0, 0.0);
        for k in 0..100 {
            e.step(
                1e-3,
                v * (k as f64 * 1e-3),
                v,
                push(8.0, 0.5, v.unit().unwrap()),
            );
        }
        let at_rest = push(8.0, -0.5, Vec3::new(1.0, 0.0, 0.0));
        for _ in 0..1000 {
            e.step(1e-3, Vec3::new(0.01, 0.0, 0.0), Vec3::ZERO, at_rest);
        }
        assert!(
            e.normal().angle_to(z()).to_degrees() < 0.01,
            "{:?}",
            e.normal()
        );
    }

    #[test]
    fn before_any_sliding_the_normal_follows_the_force() {
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let f = Vec3::new(0.0, 1.0, -2.0);
        for _ in 0..1000 {
            e.step(1e-3, Vec3::ZERO, Vec3::ZERO, f);
        }
        assert!(e.normal().angle_to(-f).to_degrees() < 0.01);
    }

    #[test]
    fn the_fit_blends_in_with_the_spread_without_a_step() {
        // The force (and so the motion's normal) says 10 deg off; the
        // points lie on the true plane, a spiral widening at 1 cm/s. The
        // slide correction is left out (a slide speed never reached), so
        // the normal moves by the fit alone.
        let n_force = Vec3::new(10f64.to_radians().sin(), 0.0, 10f64.to_radians().cos());
        let fit_only = NormalSettings {
            slide_speed_m_s: 1.0,
            ..NormalSettings::default()
        };
        let mut e = NormalEstimator::new(fit_only, n_force);
        let (mut last, mut step_deg, mut w_seen): (Vec3, f64, f64) = (n_force, 0.0, 0.0);
        let at = |k: f64| {
            let (a, r) = (k * 2e-3, 1e-5 * k);
            Vec3::new(r * a.cos(), r * a.sin(), 0.0)
        };
        for k in 0..4000 {
            let (x, v) = (at(k as f64), (at(k as f64 + 1.0) - at(k as f64)) * 1e3);
            let s = e.step(1e-3, x, v, -n_force * 8.0);
            step_deg = step_deg.max(last.angle_to(s.normal).to_degrees());
            w_seen = w_seen.max(s.fit_weight);
            last = s.normal;
        }
        assert!(w_seen > 0.99);
        assert!(
            e.normal().angle_to(z()).to_degrees() < 0.01,
            "{:?}",
            e.normal()
        );
        assert!(step_deg < 0.05, "{step_deg} deg in one tick");
    }

    /// The largest tilt of the normal over a second stroke along a
    /// frictionless table (normal `+z`, 8 N), 12 mm beside a first one of
    /// 4 cm and 2.5 mm lower (the table sank while the tool was off it),
    /// with the new contact's onset passed to `rejoin` or not.
    fn tilt_over_a_lower_stroke(rejoin: bool) -> f64 {
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let stroke = |e: &mut NormalEstimator, y: f64, z_m: f64, dir: f64| {
            let mut worst: f64 = 0.0;
            let v = Vec3::new(0.1 * dir, 0.0, 0.0);
            for k in 0..400 {
                let s = 0.02 + dir * (0.1 * k as f64 * 1e-3 - 0.02);
                let n = e.step(1e-3, Vec3::new(s, y, z_m), v, push(8.0, 0.0, z()));
                worst = worst.max(n.normal.angle_to(z()).to_degrees());
            }
            worst
        };
        let first = stroke(&mut e, 0.0, 0.0, 1.0);
        assert!(first < 0.01, "{first} deg over the first stroke");
        if rejoin {
            e.rejoin(Vec3::new(0.04, 0.012, -0.0025));
        }
        stroke(&mut e, 0.012, -0.0025, -1.0)
    }

    #[test]
    fn a_contact_off_the_plane_of_the_points_starts_them_afresh() {
        let kept = tilt_over_a_lower_stroke(false);
        let afresh = tilt_over_a_lower_stroke(true);
        assert!(kept > 3.0, "{kept} deg with the old points kept");
        assert!(afresh < 0.01, "{afresh} deg with the points afresh");
    }

    #[test]
    fn a_contact_on_the_plane_of_the_points_keeps_them() {
        // The same stroke again, beginning 1 mm deeper (a firmer press on
        // the tool mount): the fit's weight stays.
        let mut e = NormalEstimator::new(NormalSettings::default(), z());
        let v = Vec3::new(0.1, 0.0, 0.0);
        let mut w = 0.0;
        for k in 0..400 {
            let x = Vec3::new(0.1 * k as f64 * 1e-3, 0.012 * (k % 2) as f64, 0.0);
            w = e.step(1e-3, x, v, push(8.0, 0.0, z())).fit_weight;
        }
        assert!(w > 0.5, "fit weight {w}");
        e.rejoin(Vec3::new(0.0, 0.0, -0.001));
        let after = e.step(1e-3, Vec3::new(0.0, 0.0, -0.001), v, push(8.0, 0.0, z()));
        assert!(
            after.fit_weight >= w * 0.99,
            "{} then {w}",
            after.fit_weight
        );
    }
}
