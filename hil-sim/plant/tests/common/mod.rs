//! Shared pieces of the 3-D plant tests.

#![allow(dead_code)]

use plant::{Environment3, SlaveArm3, Surface, SurfaceKind, Vec3};

/// The default substep: 10 per 1 ms control tick.
pub const DT: f64 = 1e-4;

/// Angle between two vectors, degrees.
pub fn angle_deg(a: Vec3, b: Vec3) -> f64 {
    let c = a.dot(b) / (a.norm() * b.norm());
    c.clamp(-1.0, 1.0).acos().to_degrees()
}

/// A wall (the 1-D default 30 kN/m, 30 Ns/m) through `point` with `normal`.
pub fn wall(normal: [f64; 3], point: [f64; 3]) -> Surface {
    Surface::new(
        SurfaceKind::Wall,
        normal.into(),
        point.into(),
        30_000.0,
        30.0,
    )
    .unwrap()
}

/// Elastic energy of the normal contacts present, J.
pub fn normal_energy_j(env: &Environment3, p_m: Vec3) -> f64 {
    env.present()
        .map(|s| {
            let d = s.depth_m(p_m).max(0.0);
            0.5 * s.stiffness_n_per_m * d * d
        })
        .sum()
}

/// Everything the arm, its tool and the surfaces hold, J.
pub fn total_energy_j(arm: &SlaveArm3, env: &Environment3) -> f64 {
    arm.energy_j() + normal_energy_j(env, arm.x_tool_m) + env.stick_energy_j()
}
