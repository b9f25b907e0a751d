//! The device this board drives: its geometry, encoders, motors and
//! limits, in one place. Edit [`device`] to enter another 3-DOF device
//! (see the README, "Another device").

use firmware::config::{Axis, BoardConfig, DEFAULT_COUNTS_PER_REV};
use firmware::kinematics::{Kinematics, Phantom};
use micromath::F32Ext;

/// What the firmware needs to know about the device.
#[derive(Debug, Clone, Copy)]
pub struct Device {
    /// Geometry, encoder resolution, home pose, torque and force limits
    /// (`firmware::BoardConfig`), converted to fixed point once at start-up.
    pub board: BoardConfig,
    /// Encoders counting down when their joint turns in its positive
    /// direction (found with the `bringup` build).
    pub encoder_invert: [bool; 3],
    /// Motors that turn their joint negative at a positive command (the
    /// direction pin high).
    pub motor_invert: [bool; 3],
}

/// The PHANToM-style default (`firmware::kinematics::Phantom`): `l1 = l2 = 0.14 m`,
/// 2^21 counts per joint revolution, home `q = [0, 0, 0]` (upper arm
/// horizontal, forearm hanging down), 3 Nm per joint at full duty, 20 N
/// per axis, the model rendered along y.
pub fn device() -> Device {
    Device {
        board: BoardConfig {
            l1: 0.14,
            l2: 0.14,
            encoder_counts_per_rev: [DEFAULT_COUNTS_PER_REV; 3],
            home_q: [0.0; 3],
            axis: Axis::Y,
            centering: true,
            k_center: 50.0,
            b_center: 2.0,
            torque_limit: [3.0; 3],
            force_limit: 20.0,
            device_id: 0x0446_0001,
        },
        encoder_invert: [false; 3],
        motor_invert: [false; 3],
    }
}

/// The tip at the home pose, mm, from the forward kinematics formulas of
/// `firmware::kinematics::Phantom` in f32 (`micromath`) and from the firmware's fixed-point kinematics. The
/// start-up log prints both: a geometry typed in wrong shows up as a home
/// tip where the device is not.
pub fn home_tip_mm(cfg: &BoardConfig) -> ([f32; 3], [f32; 3]) {
    let [q1, q2, q3] = cfg.home_q;
    let r = cfg.l1 * q2.cos() + cfg.l2 * q3.sin();
    let float = [
        q1.cos() * r * 1e3,
        q1.sin() * r * 1e3,
        (cfg.l1 * q2.sin() - cfg.l2 * q3.cos()) * 1e3,
    ];
    let fixed = Phantom::new(cfg).forward([0; 3]).map(|nm| nm as f32 * 1e-6);
    (float, fixed)
}
