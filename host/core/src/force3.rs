//! The contact force of one tool in 3-D, from the wrist sensor: the 1-D
//! detector's tool-inertia compensation ([`crate::contact`]) taken as a
//! vector. The sensor sits between the arm and the tool, so it reads the
//! contact force plus `m_tool * a`; the arm's acceleration (the difference
//! of its velocity, the tool following the arm well below its mount
//! resonance) is subtracted, force and acceleration through the same
//! per-axis Butterworth low-pass so the two stay aligned in time.
//!
//! Below its mount resonance the tool follows the arm; above it (the
//! ringing after a removal, when the preloaded mount throws the freed tool)
//! it does not, and the arm's acceleration leaves that ringing in the
//! contact force, where it reads as a push the other way. With the mount
//! known (stiffness `k`, damping `c`), the tool's velocity is the arm's
//! minus the mount's deflection rate, the deflection `r` following
//! `c dr/dt + k r = F_wrist`, and the tool's own acceleration is taken off.
//!
//! Sign: as in 1-D, `f_contact` is the push of the tool on the
//! environment; a surface whose outward normal is `n` is pushed along
//! `-n`.

use crate::filter::Biquad;
use crate::vec3::Vec3;

/// What the force stage gives this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Force3Sample {
    /// Low-passed wrist force, N (what the arm feels through its mount).
    pub f_sensor_filtered: Vec3,
    /// Estimated push of the tool on the environment, N:
    /// `F_wrist - m_tool a`, both low-passed.
    pub f_contact: Vec3,
}

/// The tool's compliant mount, the same on every axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolMount {
    pub stiffness_n_per_m: f64,
    pub damping_ns_per_m: f64,
}

/// Per-axis low-pass of the wrist force and of the tool's acceleration.
#[derive(Debug, Clone)]
pub struct ContactForce3 {
    tool_mass_kg: f64,
    mount: Option<ToolMount>,
    lpf_force: Option<[Biquad; 3]>,
    lpf_accel: Option<[Biquad; 3]>,
    /// Mount deflection, m (arm minus tool), when the mount is known.
    deflection_m: Option<Vec3>,
    last_v: Option<Vec3>,
}

impl ContactForce3 {
    /// `lpf_hz` = `None`: the raw signals; `dt_s` the nominal period;
    /// `mount` = `None`: the tool taken to move with the arm.
    pub fn new(
        tool_mass_kg: f64,
        lpf_hz: Option<f64>,
        dt_s: f64,
        mount: Option<ToolMount>,
    ) -> Self {
        let lpf = lpf_hz.map(|hz| [Biquad::butterworth_lowpass(hz, dt_s); 3]);
        ContactForce3 {
            tool_mass_kg,
            mount,
            lpf_force: lpf,
            lpf_accel: lpf,
            deflection_m: None,
            last_v: None,
        }
    }

    /// One tick `dt_s` after the previous: the arm's velocity (m/s) and the
    /// raw wrist force (N).
    pub fn step(&mut self, dt_s: f64, v_arm: Vec3, f_wrist: Vec3) -> Force3Sample {
        let v_tool = v_arm - self.deflection_rate(dt_s, f_wrist);
        let accel = match self.last_v.replace(v_tool) {
            Some(prev) => (v_tool - prev) / dt_s,
            None => Vec3::ZERO,
        };
        let f = low_pass(&mut self.lpf_force, f_wrist, dt_s);
        let a = low_pass(&mut self.lpf_accel, accel, dt_s);
        Force3Sample {
            f_sensor_filtered: f,
            f_contact: f - a * self.tool_mass_kg,
        }
    }
}

impl ContactForce3 {
    /// Rate of the mount's deflection, m/s: `c dr/dt + k r = F_wrist`
    /// solved exactly over the tick for a constant force (zero without a
    /// known mount; `F_wrist / k` for an undamped one).
    fn deflection_rate(&mut self, dt_s: f64, f_wrist: Vec3) -> Vec3 {
        let Some(m) = self.mount else {
            return Vec3::ZERO;
        };
        let r_static = f_wrist * (1.0 / m.stiffness_n_per_m);
        let prev = *self.deflection_m.get_or_insert(r_static);
        let tau_s = m.damping_ns_per_m / m.stiffness_n_per_m;
        let g = if tau_s > 0.0 {
            1.0 - (-dt_s / tau_s).exp()
        } else {
            1.0
        };
        let r = prev + (r_static - prev) * g;
        self.deflection_m = Some(r);
        (r - prev) / dt_s
    }
}

fn low_pass(lpf: &mut Option<[Biquad; 3]>, x: Vec3, dt_s: f64) -> Vec3 {
    match lpf {
        Some(axes) => Vec3([0, 1, 2].map(|i| axes[i].filter(x.0[i], dt_s))),
        None => x,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tools_inertia_is_taken_off_on_every_axis() {
        // Free arm on a 3 Hz ellipse, 10 m/s^2 peak: the sensor reads
        // m_tool a, the contact force is zero.
        let mut f3 = ContactForce3::new(0.3, Some(50.0), 1e-3, None);
        let w = std::f64::consts::TAU * 3.0;
        let mut worst: f64 = 0.0;
        for n in 0..3000 {
            let t = n as f64 * 1e-3;
            let (s, c) = (w * t).sin_cos();
            let v = Vec3::new(c, 0.5 * s, -0.7 * c) * (10.0 / w);
            let a = Vec3::new(-s, 0.5 * c, 0.7 * s) * 10.0;
            let out = f3.step(1e-3, v, a * 0.3);
            if n > 100 {
                worst = worst.max(out.f_contact.norm());
            }
        }
        assert!(worst < 0.1, "{worst} N");
    }

    #[test]
    fn a_tool_ringing_on_its_known_mount_pushes_on_nothing() {
        // Arm held still, tool pressed 1 mm into its 10 kN/m, 60 Ns/m mount
        // by an object that vanishes at 50 ms: after that the wrist reads
        // the ringing, and nothing is touched.
        let mount = ToolMount {
            stiffness_n_per_m: 10_000.0,
            damping_ns_per_m: 60.0,
        };
        let (mut x_t, mut v_t) = (-1e-3, 0.0);
        let mut known = ContactForce3::new(0.3, Some(50.0), 1e-3, Some(mount));
        let mut arm_only = ContactForce3::new(0.3, Some(50.0), 1e-3, None);
        let (mut worst_known, mut worst_arm): (f64, f64) = (0.0, 0.0);
        for n in 0..300 {
            let mut f = 0.0;
            for _ in 0..100 {
                f = -10_000.0 * x_t - 60.0 * v_t;
                if n >= 50 {
                    v_t += 1e-5 * f / 0.3;
                    x_t += 1e-5 * v_t;
                }
            }
            let f = Vec3::new(0.0, 0.0, f);
            let (a, b) = (
                known.step(1e-3, Vec3::ZERO, f),
                arm_only.step(1e-3, Vec3::ZERO, f),
            );
            // A push the other way: the ringing read as a phantom object.
            worst_known = worst_known.max(-a.f_contact.0[2]);
            worst_arm = worst_arm.max(-b.f_contact.0[2]);
        }
        assert!(worst_arm > 2.5, "{worst_arm} N");
        assert!(
            worst_known < 1.0 && worst_known < 0.35 * worst_arm,
            "{worst_known} N vs {worst_arm} N"
        );
    }
}
