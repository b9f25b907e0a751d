//! The simulated device and hand (f32, outside the firmware tick): the
//! `plant` crate's rail (the PHANToM-style arm with its tip on the rendered
//! axis, the same kinematics the simulator runs in f64) carrying a
//! frictionless mass, and the operator's hand as a spring-damper pulling
//! the tip toward a scripted hand position. The frictionless Euler step is
//! kept here rather than in `plant::MasterDevice` (whose Coulomb friction
//! and end stops this test does not use) to keep the image small.

use ::plant::{Pose, Rail};
use firmware::config::BoardConfig;

pub use ::plant::OutOfReach;

/// Physical constants of the plant.
#[derive(Debug, Clone, Copy)]
pub struct PlantParams {
    /// Moving mass of the device along the rail, kg (about 0.4 kg for a
    /// desktop haptic arm).
    pub mass: f32,
    /// Viscous friction of the device, Ns/m.
    pub b_device: f32,
    /// Hand stiffness, N/m, and damping, Ns/m.
    pub k_hand: f32,
    pub b_hand: f32,
}

/// Device plus hand state.
pub struct Plant {
    p: PlantParams,
    rail: Rail<f32>,
    /// Tip position along the rail (m from home) and velocity (m/s).
    pub y: f32,
    pub v: f32,
    /// Pose at the current `y`.
    pub pose: Pose<f32>,
}

impl Plant {
    pub fn new(cfg: &BoardConfig, p: PlantParams) -> Result<Self, OutOfReach> {
        let rail = Rail::from_board(cfg);
        let pose = rail.pose_at(0.0)?;
        Ok(Self {
            p,
            rail,
            y: 0.0,
            v: 0.0,
            pose,
        })
    }

    /// Encoder counts of the current joint angles.
    #[inline(never)]
    pub fn counts(&self) -> [i32; 3] {
        self.rail.counts(&self.pose)
    }

    /// Force the motors exert along the rail, N (virtual work).
    #[inline(never)]
    pub fn axis_force(&self, torques: [f32; 3]) -> f32 {
        self.rail.axis_force(&self.pose, torques)
    }

    /// Hand force on the device, N, with the hand at `y_hand`.
    pub fn hand_force(&self, y_hand: f32) -> f32 {
        self.p.k_hand * (y_hand - self.y) - self.p.b_hand * self.v
    }

    /// Advances `dt` with constant motor torques (zero-order hold over the
    /// control period) in `substeps` semi-implicit Euler steps.
    #[inline(never)]
    pub fn step(
        &mut self,
        torques: [f32; 3],
        y_hand: f32,
        dt: f32,
        substeps: u32,
    ) -> Result<(), OutOfReach> {
        let h = dt / substeps as f32;
        for _ in 0..substeps {
            let f = self.axis_force(torques) + self.hand_force(y_hand) - self.p.b_device * self.v;
            self.v += h * f / self.p.mass;
            self.y += h * self.v;
            self.pose = self.rail.pose_at(self.y)?;
        }
        Ok(())
    }
}
