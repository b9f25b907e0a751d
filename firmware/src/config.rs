//! Board configuration in SI units, converted to the tick's integer units
//! once, by the methods below (DESIGN.md section 6), when
//! [`crate::master::MasterCore::new`], [`crate::kinematics::Phantom::new`]
//! and [`crate::board::PwmDirMotors::from_config`] build the board.

/// A Cartesian axis of the device.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axis {
    X,
    #[default]
    Y,
    Z,
}

impl Axis {
    /// Index into a Cartesian `[x, y, z]` array.
    pub const fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// Encoder resolution of the default device, counts per joint revolution
/// after gearing. The tip moves at most `(l1 + l2) * 2 pi / 2^21` = 0.84 um
/// per count at full reach (0.28 m), which meets the 1 um resolution of
/// DESIGN.md section 6 in every pose.
pub const DEFAULT_COUNTS_PER_REV: u32 = 1 << 21;

/// Everything the master board needs that does not come from the host.
///
/// `Default` is the documented PHANToM-style device of DESIGN.md section 6:
/// `l1 = l2 = 0.14 m`, `2^21` counts/rev on every joint, home pose
/// `q = [0, 0, 0]` (upper arm horizontal, forearm hanging down, tip at
/// `(l1, 0, -l2)`), where the Jacobian is diagonal: joint 1 moves the tip
/// along y, joint 2 along z, joint 3 along x, each with a 0.14 m lever.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoardConfig {
    /// Upper arm length, m.
    pub l1: f32,
    /// Forearm length, m.
    pub l2: f32,
    /// Encoder counts per joint revolution (after gearing); 0 is treated as
    /// [`DEFAULT_COUNTS_PER_REV`].
    pub encoder_counts_per_rev: [u32; 3],
    /// Joint angles (rad) at encoder count 0, the workspace centre.
    pub home_q: [f32; 3],
    /// Cartesian axis that renders the 1-DOF model.
    pub axis: Axis,
    /// Centering stiffness holding the two other axes at home, N/m.
    pub k_center: f32,
    /// Centering damping of the two other axes, Ns/m.
    pub b_center: f32,
    /// Largest joint torque each motor may command, Nm (the torque at full
    /// PWM duty; 3 Nm = 21 N at the 0.14 m lever; for a linear joint, N).
    pub torque_limit: [f32; 3],
    /// Largest Cartesian force per axis, N (the host's `f_max` may lower it).
    pub force_limit: f32,
    /// Board identity reported in the `HelloAck`.
    pub device_id: u32,
}

impl Default for BoardConfig {
    fn default() -> Self {
        Self {
            l1: 0.14,
            l2: 0.14,
            encoder_counts_per_rev: [DEFAULT_COUNTS_PER_REV; 3],
            home_q: [0.0; 3],
            axis: Axis::Y,
            // Soft: 2 cm off-axis costs 1 N; 0.5 Hz with the 0.4 kg device
            // would be 4 N/m, 50 N/m keeps the hand near the rendered axis.
            k_center: 50.0,
            b_center: 2.0,
            torque_limit: [3.0; 3],
            force_limit: 20.0,
            device_id: 1,
        }
    }
}

impl BoardConfig {
    /// Full-duty torque of each motor, uNm: the limit the core clips its
    /// torque commands to and the torque the motor driver maps to full duty.
    // Always inlined: a board's constant configuration then folds to
    // constants instead of linking soft-float f64 routines.
    #[inline(always)]
    pub fn torque_limits_unm(&self) -> [u32; 3] {
        let mut l = [0u32; 3];
        for (l, &t) in l.iter_mut().zip(self.torque_limit.iter()) {
            *l = si_to_int(t.abs(), 1e6).unsigned_abs();
        }
        l
    }

    /// Cartesian force limit per axis, uN.
    #[inline]
    pub fn force_limit_un(&self) -> i32 {
        si_to_int(self.force_limit.abs(), 1e6)
    }

    /// Centering stiffness, Q16 uN/nm, and damping, Q16 uN per um/s
    /// (N/m -> Q16 uN/nm is `* 65536 / 1000`; Ns/m -> Q16 is `* 65536`).
    #[inline]
    pub fn centering_q16(&self) -> (i32, i32) {
        (
            si_to_int(self.k_center.abs(), 65.536),
            si_to_int(self.b_center.abs(), 65_536.0),
        )
    }
}

/// SI to a saturated integer in `per_unit` units, rounded to nearest; NaN
/// becomes 0. Used only at initialisation.
#[inline]
pub(crate) fn si_to_int(x: f32, per_unit: f64) -> i32 {
    let v = x as f64 * per_unit;
    if v.is_nan() {
        0
    } else if v >= i32::MAX as f64 {
        i32::MAX
    } else if v <= i32::MIN as f64 {
        i32::MIN
    } else if v >= 0.0 {
        (v + 0.5) as i32
    } else {
        (v - 0.5) as i32
    }
}
