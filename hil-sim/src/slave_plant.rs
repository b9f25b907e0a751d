//! The slave arm the emulated slave board drives: the built-in plant
//! ([`SlaveArm3`] against the scenario's [`Environment3`]) or, with the
//! cargo feature `mujoco`, a MuJoCo model of an arm and its scene. Both
//! take the host's Cartesian force command and give the tool's position,
//! velocity and the wrist sensor's reading, so lockstep and real-time
//! runs drive either the same way.

use crate::plant::{Environment3, SlaveArm3, Vec3};
use crate::slave_robot::SlaveRobot;

/// The slave arm of a run.
pub enum SlavePlant {
    /// The built-in arm; the rig's environment is its physics (boxed like
    /// the MuJoCo arm, so the rig stays small either way).
    Builtin(Box<SlaveArm3>),
    /// A MuJoCo arm and scene; the rig's environment is only the truth the
    /// metrics compare with.
    #[cfg(feature = "mujoco")]
    Mujoco(Box<crate::mujoco::MujocoSlave>),
}

impl SlavePlant {
    pub fn robot(&mut self) -> &mut dyn SlaveRobot {
        match self {
            SlavePlant::Builtin(a) => a.as_mut(),
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) => m.as_mut(),
        }
    }

    /// Physics over the next `dt_s`.
    pub fn step(&mut self, dt_s: f64, env: &mut Environment3) {
        match self {
            SlavePlant::Builtin(a) => a.step(dt_s, env),
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) => m.step(dt_s),
        }
    }

    /// Arm position, velocity and actuator force command (m, m/s, N).
    pub fn state(&self) -> (Vec3, Vec3, Vec3) {
        match self {
            SlavePlant::Builtin(a) => (a.x_m, a.v_m_s, a.f_cmd_n),
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) => (m.position_m(), m.velocity_m_s(), m.f_cmd_n()),
        }
    }

    /// The environment's force on the tool now, N.
    pub fn contact_force_on_tool_n(&self, env: &Environment3) -> Vec3 {
        match self {
            SlavePlant::Builtin(a) => env.force_at(a.x_tool_m, a.v_tool_m_s),
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) => m.contact_force_on_tool_n(),
        }
    }

    /// What of the plant stopped being a valid state, if anything: a
    /// non-finite position, or (MuJoCo) a model MuJoCo found unstable and
    /// reset to its start on its own.
    pub fn diverged(&self) -> Option<&'static str> {
        let bad = |v: Vec3| !v.norm().is_finite();
        match self {
            SlavePlant::Builtin(a) if bad(a.x_m) => Some("slave arm position"),
            SlavePlant::Builtin(a) if bad(a.x_tool_m) => Some("slave tool position"),
            SlavePlant::Builtin(_) => None,
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) if m.mujoco_reset() => {
                Some("MuJoCo accelerations (MuJoCo reset the unstable model)")
            }
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(m) if bad(m.position_m()) => Some("slave tool site position"),
            #[cfg(feature = "mujoco")]
            SlavePlant::Mujoco(_) => None,
        }
    }
}
