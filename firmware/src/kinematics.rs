//! Device kinematics in fixed point: encoder counts -> tip position, and
//! `J^T`: Cartesian force -> joint torques.

use crate::config::{si_to_int, Axis, BoardConfig, DEFAULT_COUNTS_PER_REV};
use crate::fixed::{sat, sincos};

/// Forward kinematics and the Jacobian transpose of a 3-joint device.
///
/// Units: counts in, tip position in nm (Cartesian `[x, y, z]`, absolute,
/// in the device's base frame), forces in uN, torques in uNm (a linear
/// joint's "torque" is its force in uN).
pub trait Kinematics {
    /// Tip position from encoder counts. Also remembers the configuration
    /// for the next [`Kinematics::jt`].
    fn forward(&mut self, counts: [i32; 3]) -> [i32; 3];
    /// `tau = J(q)^T f` at the configuration of the last `forward`.
    fn jt(&self, f_un: [i32; 3]) -> [i32; 3];
}

/// Metres in Q30 to nm: `nm = q30 * 1e9 >> 30` (one multiply when `x`
/// fits `i32`, which it does for links up to 2 m).
#[inline]
fn q30_to_nm(x: i64) -> i32 {
    sat((sat(x) as i64 * 1_000_000_000 + (1 << 29)) >> 30)
}

/// The PHANToM-style serial arm (the default device; the paper's KU Leuven
/// master has no public geometry): base yaw `q1`,
/// shoulder `q2`, elbow `q3` through a parallelogram, with
/// `x = cos q1 (l1 cos q2 + l2 sin q3)`, `y = sin q1 (l1 cos q2 + l2 sin q3)`,
/// `z = l1 sin q2 - l2 cos q3`, and `q_i = home_q_i + 2 pi counts_i / cpr_i`.
///
/// Everything is stored as `i32` so each product is one 32x32->64 multiply
/// (`SMULL`/`SMLAL` on a Cortex-M4). Link lengths up to 2 m.
#[derive(Debug, Clone)]
pub struct Phantom {
    /// Link lengths, m in Q30.
    l1: i32,
    l2: i32,
    /// Binary-angle units per count: exact `2^32 / cpr` when `cpr` is a
    /// power of two (one wrapping multiply), else `2^48 / cpr` in Q16.
    bam_per_count: [u32; 3],
    bam_per_count_q16: [i64; 3],
    /// Binary angle of `home_q`.
    home_bam: [u32; 3],
    /// sin and cos of the last configuration, Q30.
    s: [i32; 3],
    c: [i32; 3],
    /// `l1 cos q2 + l2 sin q3`, m in Q30.
    r: i32,
}

#[inline]
fn m(a: i32, b: i32) -> i64 {
    a as i64 * b as i64
}

impl Phantom {
    /// Link lengths, resolution and home pose from `cfg` (converted once).
    pub fn new(cfg: &BoardConfig) -> Self {
        let mut bam_per_count = [0u32; 3];
        let mut bam_per_count_q16 = [0i64; 3];
        let mut home_bam = [0u32; 3];
        for j in 0..3 {
            let cpr = match cfg.encoder_counts_per_rev[j] {
                0 => DEFAULT_COUNTS_PER_REV,
                n => n,
            };
            if cpr.is_power_of_two() && cpr > 1 {
                bam_per_count[j] = ((1u64 << 32) / cpr as u64) as u32;
            }
            bam_per_count_q16[j] = ((1u64 << 48) / cpr as u64) as i64;
            // Revolutions of home_q as a wrapping binary angle.
            let rev = cfg.home_q[j] as f64 / core::f64::consts::TAU;
            let rev = if rev.is_finite() { rev } else { 0.0 };
            let frac = rev - (rev as i64) as f64;
            home_bam[j] = (frac * 4_294_967_296.0) as i64 as u32;
        }
        let len = |l: f32| si_to_int(l.abs(), (1u64 << 30) as f64);
        let mut k = Self {
            l1: len(cfg.l1),
            l2: len(cfg.l2),
            bam_per_count,
            bam_per_count_q16,
            home_bam,
            s: [0; 3],
            c: [1 << 30; 3],
            r: 0,
        };
        k.forward([0; 3]);
        k
    }

    /// Joint angles of `counts` as binary angles (2^32 = one turn).
    pub fn joint_angles(&self, counts: [i32; 3]) -> [u32; 3] {
        let mut a = [0u32; 3];
        for j in 0..3 {
            // Wrapping: only the angle modulo one turn matters.
            let t = match self.bam_per_count[j] {
                0 => ((counts[j] as i64).wrapping_mul(self.bam_per_count_q16[j]) >> 16) as u32,
                k => (counts[j] as u32).wrapping_mul(k),
            };
            a[j] = self.home_bam[j].wrapping_add(t);
        }
        a
    }
}

impl Kinematics for Phantom {
    fn forward(&mut self, counts: [i32; 3]) -> [i32; 3] {
        let a = self.joint_angles(counts);
        for (j, &aj) in a.iter().enumerate() {
            (self.s[j], self.c[j]) = sincos(aj);
        }
        let [s1, s2, s3] = self.s;
        let [c1, c2, c3] = self.c;
        self.r = sat((m(self.l1, c2) + m(self.l2, s3)) >> 30);
        let x = m(c1, self.r) >> 30;
        let y = m(s1, self.r) >> 30;
        let z = (m(self.l1, s2) - m(self.l2, c3)) >> 30;
        [q30_to_nm(x), q30_to_nm(y), q30_to_nm(z)]
    }

    fn jt(&self, f: [i32; 3]) -> [i32; 3] {
        let [s1, s2, s3] = self.s;
        let [c1, c2, c3] = self.c;
        let [fx, fy, fz] = f;
        // Force components along the horizontal radius and its tangent, uN.
        let f_rad = sat((m(c1, fx) + m(s1, fy)) >> 30);
        let f_tan = sat((m(c1, fy) - m(s1, fx)) >> 30);
        // Columns of J: dp/dq1 = r (-s1, c1, 0),
        // dp/dq2 = l1 (-s2 c1, -s2 s1, c2), dp/dq3 = l2 (c3 c1, c3 s1, s3).
        let t1 = m(self.r, f_tan) >> 30;
        let t2 = m(self.l1, sat((m(c2, fz) - m(s2, f_rad)) >> 30)) >> 30;
        let t3 = m(self.l2, sat((m(s3, fz) + m(c3, f_rad)) >> 30)) >> 30;
        [sat(t1), sat(t2), sat(t3)]
    }
}

/// One linear joint (encoder 0, motor 0) along `axis`, for bench tests and
/// 1-DOF rigs: position `counts[0] * nm_per_count`, joint force = the
/// Cartesian force along `axis` (uN); joints 1 and 2 are unused.
#[derive(Debug, Clone, Copy)]
pub struct Linear1Dof {
    axis: Axis,
    nm_per_count: i32,
}

impl Linear1Dof {
    pub fn new(axis: Axis, nm_per_count: i32) -> Self {
        Self { axis, nm_per_count }
    }
}

impl Kinematics for Linear1Dof {
    fn forward(&mut self, counts: [i32; 3]) -> [i32; 3] {
        let mut p = [0; 3];
        p[self.axis.index()] = sat(counts[0] as i64 * self.nm_per_count as i64);
        p
    }

    fn jt(&self, f: [i32; 3]) -> [i32; 3] {
        [f[self.axis.index()], 0, 0]
    }
}
