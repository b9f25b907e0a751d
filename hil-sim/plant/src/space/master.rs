//! The master device free in 3-D (paper section 5.1's low-impedance
//! haptic interface, about 0.4 kg and 1 N friction, as a point mass at the
//! tip of the PHANToM-style arm of [`Rail`], with no rail): joint angles by
//! the arm's inverse kinematics of the tip position, the motor torques
//! acting at the tip as `F = J^-T tau`.
//!
//! The device frame is the task frame: its `x` is the board's rendered
//! Cartesian axis, `y` and `z` the next two in cyclic order (right-handed),
//! origin at the home position.

use super::friction::friction_step_3d;
use super::vec3::Vec3;
use crate::master::{MasterDevice, MasterDeviceParams, OutOfWorkspace};
use crate::rail::{OutOfReach, Pose, Rail};

/// The device, its tip at `x_m` from home.
#[derive(Debug, Clone)]
pub struct MasterDevice3 {
    pub params: MasterDeviceParams,
    pub rail: Rail<f64>,
    /// Total moving mass (device + hand), kg.
    mass_kg: f64,
    /// Tip position from home in the device frame, m, and velocity, m/s.
    pub x_m: Vec3,
    pub v_m_s: Vec3,
    pose: Pose<f64>,
    /// Tip force of the motors, held over a control tick, N.
    pub f_motor_n: Vec3,
}

impl MasterDevice3 {
    /// At rest at `params.x0` along the device's x.
    /// (An [`OutOfWorkspace`] of this device gives the tip's distance
    /// from home.)
    pub fn new(
        params: MasterDeviceParams,
        rail: Rail<f64>,
        hand_mass_kg: f64,
    ) -> Result<Self, OutOfWorkspace> {
        let x0 = Vec3::along_x(params.x0);
        let pose = pose(&rail, x0)?;
        Ok(Self {
            params,
            rail,
            mass_kg: params.mass + hand_mass_kg,
            x_m: x0,
            v_m_s: Vec3::ZERO,
            pose,
            f_motor_n: Vec3::ZERO,
        })
    }

    /// Joint angles at the current position (updated by [`Self::update_joints`]).
    pub fn joints(&self) -> [f64; 3] {
        self.pose.q
    }

    /// Recompute the joint angles for the current position.
    pub fn update_joints(&mut self) -> Result<(), OutOfWorkspace> {
        self.pose = pose(&self.rail, self.x_m)?;
        Ok(())
    }

    /// Encoder counts at the current joint angles.
    pub fn encoder_counts(&self) -> [i32; 3] {
        self.rail.counts(&self.pose)
    }

    /// Set the motor torques (Nm) for the coming tick (no force at a
    /// singular pose, where `J^T` has no inverse).
    pub fn set_torques(&mut self, tau_nm: [f64; 3]) {
        let f = from_cartesian(self.rail.axis, self.rail.tip_force(&self.pose, tau_nm));
        self.f_motor_n = if f.is_finite() { f } else { Vec3::ZERO };
    }

    /// One physics substep with the hand force `f_hand_n`; the end stops
    /// at `+-travel` on each axis are inelastic.
    pub fn step(&mut self, dt: f64, f_hand_n: Vec3) {
        let p = &self.params;
        let f = self.f_motor_n + f_hand_n - self.v_m_s * p.damping;
        let fs = p.friction_static.max(p.friction);
        self.v_m_s = friction_step_3d(self.v_m_s, f, self.mass_kg, dt, p.friction, fs);
        self.x_m += self.v_m_s * dt;
        let lim = p.travel;
        for (x, v) in [
            (&mut self.x_m.x, &mut self.v_m_s.x),
            (&mut self.x_m.y, &mut self.v_m_s.y),
            (&mut self.x_m.z, &mut self.v_m_s.z),
        ] {
            if x.abs() > lim {
                *x = x.clamp(-lim, lim);
                *v = 0.0;
            }
        }
    }
}

/// The pose with the tip at `x_m` from home (device frame).
fn pose(rail: &Rail<f64>, x_m: Vec3) -> Result<Pose<f64>, OutOfWorkspace> {
    let d = to_cartesian(rail.axis, x_m);
    let h = rail.home_p;
    rail.pose_of([h[0] + d[0], h[1] + d[1], h[2] + d[2]])
        .map_err(|OutOfReach| OutOfWorkspace { x: x_m.norm() })
}

/// Device-frame components as Cartesian ones: device x on Cartesian axis
/// `axis`, y and z on the next two in cyclic order.
pub fn to_cartesian(axis: usize, v: Vec3) -> [f64; 3] {
    let mut c = [0.0; 3];
    for (k, comp) in [v.x, v.y, v.z].into_iter().enumerate() {
        c[(axis + k) % 3] = comp;
    }
    c
}

/// Cartesian components in the device frame (the inverse of
/// [`to_cartesian`]).
pub fn from_cartesian(axis: usize, c: [f64; 3]) -> Vec3 {
    Vec3::new(c[axis % 3], c[(axis + 1) % 3], c[(axis + 2) % 3])
}

/// The master device of a run: on its rail for the paper's one-axis case
/// (the device of its 1-D study, the rail taking every off-axis force), or
/// free in 3-D.
#[derive(Debug, Clone)]
pub enum MasterPlant {
    Rail(MasterDevice),
    Free(MasterDevice3),
}

impl MasterPlant {
    /// Recompute the joint angles for the current position.
    pub fn update_joints(&mut self) -> Result<(), OutOfWorkspace> {
        match self {
            MasterPlant::Rail(d) => d.update_joints(),
            MasterPlant::Free(d) => d.update_joints(),
        }
    }

    /// Encoder counts at the current joint angles.
    pub fn encoder_counts(&self) -> [i32; 3] {
        match self {
            MasterPlant::Rail(d) => d.encoder_counts(),
            MasterPlant::Free(d) => d.encoder_counts(),
        }
    }

    /// Set the motor torques (Nm) for the coming tick.
    pub fn set_torques(&mut self, tau_nm: [f64; 3]) {
        match self {
            MasterPlant::Rail(d) => d.set_torques(tau_nm),
            MasterPlant::Free(d) => d.set_torques(tau_nm),
        }
    }

    /// One physics substep with the hand force `f_hand_n` (on the rail,
    /// its `x` alone).
    pub fn step(&mut self, dt: f64, f_hand_n: Vec3) {
        match self {
            MasterPlant::Rail(d) => d.step(dt, f_hand_n.x),
            MasterPlant::Free(d) => d.step(dt, f_hand_n),
        }
    }

    /// Tip position from home, m, velocity, m/s, and motor force, N.
    pub fn state(&self) -> (Vec3, Vec3, Vec3) {
        match self {
            MasterPlant::Rail(d) => (
                Vec3::along_x(d.x),
                Vec3::along_x(d.v),
                Vec3::along_x(d.f_motor),
            ),
            MasterPlant::Free(d) => (d.x_m, d.v_m_s, d.f_motor_n),
        }
    }
}
