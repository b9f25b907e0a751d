//! The contact force of one tool in 3-D, from the wrist sensor: the 1-D
//! detector's tool-inertia compensation ([`crate::contact`]) taken as a
//! vector. The sensor sits between the arm and the tool, so it reads the
//! contact force plus `m_tool * a`; the arm's acceleration (the difference
//! of its velocity, the tool following the arm well below its mount
//! resonance) is subtracted, force and acceleration through the same
//! per-axis Butterworth low-pass so the two stay aligned in time.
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

/// Per-axis low-pass of the wrist force and of the arm's acceleration.
#[derive(Debug, Clone)]
pub struct ContactForce3 {
    tool_mass_kg: f64,
    lpf_force: Option<[Biquad; 3]>,
    lpf_accel: Option<[Biquad; 3]>,
    last_v: Option<Vec3>,
}

impl ContactForce3 {
    /// `lpf_hz` = `None`: the raw signals; `dt_s` the nominal period.
    pub fn new(tool_mass_kg: f64, lpf_hz: Option<f64>, dt_s: f64) -> Self {
        let lpf = lpf_hz.map(|hz| [Biquad::butterworth_lowpass(hz, dt_s); 3]);
        ContactForce3 {
            tool_mass_kg,
            lpf_force: lpf,
            lpf_accel: lpf,
            last_v: None,
        }
    }

    /// One tick `dt_s` after the previous: the arm's velocity (m/s) and the
    /// raw wrist force (N).
    pub fn step(&mut self, dt_s: f64, v_arm: Vec3, f_wrist: Vec3) -> Force3Sample {
        let accel = match self.last_v.replace(v_arm) {
            Some(prev) => (v_arm - prev) * (1.0 / dt_s),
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
        let mut f3 = ContactForce3::new(0.3, Some(50.0), 1e-3);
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
}
