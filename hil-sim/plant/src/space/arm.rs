//! The slave arm in 3-D (paper section 5.1's PR2 arm, wrist force sensor
//! and flexible tool mount, with every force and motion a vector). Along
//! `x` alone it is the paper's 1-D arm: the same parameters, and the same
//! equations to the last bit (each law below reduces to its 1-D form when
//! every vector lies on one axis).

use super::friction::friction_step_3d;
use super::surface::Environment3;
use super::vec3::Vec3;
use crate::contact::spring_damper_one_sided;
use crate::slave::{Gaussian, SlaveArmParams};

/// Seeds of the wrist sensor's y and z noise, mixed from the run's seed;
/// x keeps the run's own stream, so the 1-D special case reads as 1-D.
const NOISE_SEED_Y: u64 = 0x9E37_79B9_7F4A_7C15;
const NOISE_SEED_Z: u64 = 0xC2B2_AE3D_27D4_EB4F;

/// An actuator force within `limit_n`: a larger one keeps its direction,
/// a non-finite one is zero, N.
pub fn limited_force(f_n: Vec3, limit_n: f64) -> Vec3 {
    let mag = f_n.norm();
    if !f_n.is_finite() {
        Vec3::ZERO
    } else if mag > limit_n {
        (f_n / mag) * limit_n
    } else {
        f_n
    }
}

/// The arm (position `x_m`), the tool behind its spring-damper mount with
/// play, and the wrist sensor measuring the mount force.
#[derive(Debug, Clone)]
pub struct SlaveArm3 {
    pub params: SlaveArmParams,
    pub x_m: Vec3,
    pub v_m_s: Vec3,
    pub x_tool_m: Vec3,
    pub v_tool_m_s: Vec3,
    /// Actuator force command (its magnitude clipped to the limit), N.
    pub f_cmd_n: Vec3,
    /// Force of the arm on the tool through the wrist, N.
    pub f_mount_n: Vec3,
    /// Force of the surfaces on the tool in the last substep, N.
    pub f_contact_n: Vec3,
    noise: [Gaussian; 3],
}

impl SlaveArm3 {
    /// At rest at `params.x0` on the x axis.
    pub fn new(params: SlaveArmParams, seed: u64) -> Self {
        Self::at(params, Vec3::along_x(params.x0), seed)
    }

    /// At rest at `x0_m`.
    pub fn at(params: SlaveArmParams, x0_m: Vec3, seed: u64) -> Self {
        Self {
            params,
            x_m: x0_m,
            v_m_s: Vec3::ZERO,
            x_tool_m: x0_m,
            v_tool_m_s: Vec3::ZERO,
            f_cmd_n: Vec3::ZERO,
            f_mount_n: Vec3::ZERO,
            f_contact_n: Vec3::ZERO,
            noise: [
                Gaussian::new(seed),
                Gaussian::new(seed ^ NOISE_SEED_Y),
                Gaussian::new(seed ^ NOISE_SEED_Z),
            ],
        }
    }

    /// Set the actuator force for the coming tick; a force above the limit
    /// keeps its direction, a non-finite one is zero.
    pub fn command(&mut self, f_n: Vec3) {
        self.f_cmd_n = limited_force(f_n, self.params.force_limit);
    }

    /// Mount force on the tool once the stretch exceeds half the play:
    /// along the stretch the 1-D one-sided spring-damper (toward the arm),
    /// across it the damper alone (the stretch direction turns with it).
    fn mount(&self) -> Vec3 {
        let p = &self.params;
        let d = self.x_m - self.x_tool_m;
        let len = d.norm();
        let engaged_m = len - 0.5 * p.backlash;
        if len == 0.0 || engaged_m <= 0.0 {
            return Vec3::ZERO;
        }
        let u = d / len;
        let dv = self.v_m_s - self.v_tool_m_s;
        let along = spring_damper_one_sided(p.tool_stiffness, p.tool_damping, engaged_m, dv.dot(u));
        u * along + dv.tangent_to(u) * p.tool_damping
    }

    /// One physics substep against `env`.
    pub fn step(&mut self, dt: f64, env: &mut Environment3) {
        let p = self.params;
        let fc = self.mount();
        let fe = env.step(dt, self.x_tool_m, self.v_tool_m_s);
        let f_arm = self.f_cmd_n - fc - self.v_m_s * p.damping;
        self.v_m_s = friction_step_3d(
            self.v_m_s,
            f_arm,
            p.mass,
            dt,
            p.friction,
            p.friction_static.max(p.friction),
        );
        self.x_m += self.v_m_s * dt;
        self.v_tool_m_s += (fc + fe) * dt / p.tool_mass;
        self.x_tool_m += self.v_tool_m_s * dt;
        self.f_mount_n = fc;
        self.f_contact_n = fe;
    }

    /// Wrist sensor reading: the mount force plus seeded white noise on
    /// each axis.
    pub fn sensor(&mut self) -> Vec3 {
        let s = self.params.sensor_noise;
        let [nx, ny, nz] = &mut self.noise;
        self.f_mount_n + Vec3::new(nx.sample(), ny.sample(), nz.sample()) * s
    }

    /// Kinetic energy of arm and tool plus the mount spring's, J (the
    /// surfaces' elastic energy is theirs).
    pub fn energy_j(&self) -> f64 {
        let p = &self.params;
        let stretch = ((self.x_m - self.x_tool_m).norm() - 0.5 * p.backlash).max(0.0);
        0.5 * p.mass * self.v_m_s.dot(self.v_m_s)
            + 0.5 * p.tool_mass * self.v_tool_m_s.dot(self.v_tool_m_s)
            + 0.5 * p.tool_stiffness * stretch * stretch
    }
}
