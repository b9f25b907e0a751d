//! Coulomb friction with stiction as a 3-D vector law: the 1-D
//! [`friction_step`] applied along the direction of motion (or, at rest,
//! of the applied force), so it never overshoots zero velocity either.

use super::vec3::Vec3;
use crate::master::friction_step;

/// Velocity after one step of `m dv/dt = f - friction` (all vectors),
/// kinetic friction `f_kin` opposing the motion and stiction `f_static`.
///
/// At rest the body stays at rest while `|f| <= f_static`. Moving, the
/// speed along the motion follows [`friction_step`] and the force across
/// it accelerates freely; when friction would reverse the motion the body
/// stops and the next step decides with the static limit, as in 1-D.
pub fn friction_step_3d(v: Vec3, f: Vec3, m: f64, dt: f64, f_kin: f64, f_static: f64) -> Vec3 {
    if v == Vec3::ZERO {
        let f_abs = f.norm();
        let speed = friction_step(0.0, f_abs, m, dt, f_kin, f_static);
        return if speed == 0.0 {
            Vec3::ZERO
        } else {
            (f / f_abs) * speed
        };
    }
    let speed = v.norm();
    let u = v / speed;
    let f_along = f.dot(u);
    let speed_new = friction_step(speed, f_along, m, dt, f_kin, f_static);
    if speed_new == 0.0 {
        return Vec3::ZERO;
    }
    u * speed_new + f.tangent_to(u) * (dt / m)
}
