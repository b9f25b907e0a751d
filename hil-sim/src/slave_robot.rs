//! What the emulated slave board drives: the robot's side of the host
//! link (an actuator force in; the arm's state and wrist sensor out),
//! implemented by the built-in arm here and by the MuJoCo slave.

use crate::plant::{SlaveArm3, Vec3};

/// The robot's side of the slave board: an actuator force in, the arm's
/// state and wrist sensor out (the scenario frame: x toward the object,
/// z up).
pub trait SlaveRobot {
    /// Set the actuator force for the coming tick, N.
    fn command(&mut self, f_n: Vec3);
    /// The wrist sensor's reading now, N: the force of the arm on the tool
    /// (in static contact, the force on the environment).
    fn sensor(&mut self) -> Vec3;
    /// Position reported to the host, m.
    fn position_m(&self) -> Vec3;
    /// Velocity reported to the host, m/s.
    fn velocity_m_s(&self) -> Vec3;
}

impl SlaveRobot for SlaveArm3 {
    fn command(&mut self, f_n: Vec3) {
        SlaveArm3::command(self, f_n)
    }
    fn sensor(&mut self) -> Vec3 {
        SlaveArm3::sensor(self)
    }
    fn position_m(&self) -> Vec3 {
        self.x_m
    }
    fn velocity_m_s(&self) -> Vec3 {
        self.v_m_s
    }
}
