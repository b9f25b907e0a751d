//! Board configuration in SI units, converted to the tick's integer units
//! once, by the methods below, when
//! `MasterCore::new`, `Phantom::new` and `PwmDirMotors::from_config`
//! build the board.

/// A Cartesian axis of the device (`"x"`, `"y"` or `"z"` in a file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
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

    /// A device-frame vector in the task frame of the model and the wire,
    /// whose `x` is this axis (the paper's axis, toward its object): the
    /// cyclic permutation `(a, a+1, a+2)` of the device axes, so the frame
    /// stays right-handed. With `X` it is the device frame itself.
    #[inline]
    pub const fn to_task(self, v: [i32; 3]) -> [i32; 3] {
        let a = self.index();
        [v[a], v[(a + 1) % 3], v[(a + 2) % 3]]
    }

    /// A task-frame vector in the device frame (inverse of [`Axis::to_task`]).
    #[inline]
    pub const fn from_task(self, v: [i32; 3]) -> [i32; 3] {
        let a = self.index();
        let mut d = [0; 3];
        d[a] = v[0];
        d[(a + 1) % 3] = v[1];
        d[(a + 2) % 3] = v[2];
        d
    }
}

/// Encoder resolution of the default device, counts per joint revolution
/// after gearing. The tip moves at most `(l1 + l2) * 2 pi / 2^21` = 0.84 um
/// per count at full reach (0.28 m): better than the 1 um position
/// resolution the tick works to, in every pose.
pub const DEFAULT_COUNTS_PER_REV: u32 = 1 << 21;

/// Everything the master board needs that does not come from the host.
///
/// `Default` is the PHANToM-style device of `kinematics::Phantom`:
/// `l1 = l2 = 0.14 m`, `2^21` counts/rev on every joint, home pose
/// `q = [0, 0, 0]` (upper arm horizontal, forearm hanging down, tip at
/// `(l1, 0, -l2)`), where the Jacobian is diagonal: joint 1 moves the tip
/// along y, joint 2 along z, joint 3 along x, each with a 0.14 m lever.
///
/// In a file (feature `serde`) every key is optional, absent keys keep
/// the default and unknown keys are refused; [`BoardConfig::validate`]
/// then checks the ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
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
    /// The device axis toward the paper's object: the task frame's `x`
    /// (the model, the task and the wire are in that frame, see
    /// [`Axis::to_task`]); the 1-DOF model is rendered along it.
    pub axis: Axis,
    /// The paper's 1-DOF special case: a centering spring-damper holds the
    /// two axes other than `axis` at home (with a 3-D model, where surfaces
    /// of any orientation hold the hand, turn it off).
    pub centering: bool,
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
            centering: true,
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
    /// (N/m -> Q16 uN/nm is `* 65536 / 1000`; Ns/m -> Q16 is `* 65536`);
    /// both zero with `centering` off.
    #[inline]
    pub fn centering_q16(&self) -> (i32, i32) {
        if !self.centering {
            return (0, 0);
        }
        (
            si_to_int(self.k_center.abs(), 65.536),
            si_to_int(self.b_center.abs(), 65_536.0),
        )
    }
}

/// A configuration value outside the range the code can run with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfRange {
    /// Key of the value, and its index for an array.
    pub key: &'static str,
    pub index: Option<usize>,
    pub value: f64,
    /// Accepted range, inclusive; a `lo` of 0 with `positive` excludes 0.
    pub lo: f64,
    pub hi: f64,
    pub positive: bool,
}

impl core::fmt::Display for OutOfRange {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if !self.value.is_finite() {
            return write!(f, "must be a finite number (got {})", self.value);
        }
        if self.positive && self.value <= 0.0 {
            return f.write_str("must be greater than zero");
        }
        write!(
            f,
            "must be between {} and {} (got {})",
            self.lo, self.hi, self.value
        )
    }
}

/// `value` must be finite and within `lo..=hi`.
pub fn check_range(key: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), OutOfRange> {
    check_at(key, None, value, lo, hi, false)
}

/// `value` must be finite, above 0 and at most `hi`.
pub fn check_positive(key: &'static str, value: f64, hi: f64) -> Result<(), OutOfRange> {
    check_at(key, None, value, 0.0, hi, true)
}

fn check_at(
    key: &'static str,
    index: Option<usize>,
    value: f64,
    lo: f64,
    hi: f64,
    positive: bool,
) -> Result<(), OutOfRange> {
    let ok = value.is_finite() && value >= lo && value <= hi && !(positive && value <= 0.0);
    if ok {
        Ok(())
    } else {
        Err(OutOfRange {
            key,
            index,
            value,
            lo,
            hi,
            positive,
        })
    }
}

impl BoardConfig {
    /// Refuse values the firmware and the simulated device cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_positive("l1", self.l1 as f64, 2.0)?;
        check_positive("l2", self.l2 as f64, 2.0)?;
        for (i, &n) in self.encoder_counts_per_rev.iter().enumerate() {
            // 0 stands for the default resolution.
            if n != 0 {
                check_at(
                    "encoder_counts_per_rev",
                    Some(i),
                    n as f64,
                    16.0,
                    u32::MAX as f64,
                    false,
                )?;
            }
        }
        for (i, &q) in self.home_q.iter().enumerate() {
            check_at("home_q", Some(i), q as f64, -7.0, 7.0, false)?;
        }
        check_range("k_center", self.k_center as f64, 0.0, 1e5)?;
        check_range("b_center", self.b_center as f64, 0.0, 1e3)?;
        for (i, &t) in self.torque_limit.iter().enumerate() {
            check_at("torque_limit", Some(i), t as f64, 0.0, 100.0, true)?;
        }
        check_positive("force_limit", self.force_limit as f64, 1000.0)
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
