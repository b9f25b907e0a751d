//! The PHANToM-style arm of `firmware::kinematics::Phantom` (link lengths
//! and encoder resolution from `firmware::BoardConfig`) with its tip on a
//! rail along the rendered axis through the home position: one degree of
//! freedom `y` (m from home). The rail maps
//! `y` to joint angles by closed-form inverse kinematics, and those to
//! encoder counts; the motor torques act on the rail through virtual work,
//! `F_axis = tau . dq/dy` with `dq/dy = J(q)^-1 e_axis` (the constraint
//! takes the off-axis part of `J^-T tau`).

use crate::real::{round_i32, Real};
use firmware::config::{BoardConfig, DEFAULT_COUNTS_PER_REV};

/// The arm's geometry and encoders, from the board configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rail<R> {
    pub l1: R,
    pub l2: R,
    /// Joint angles at encoder count 0, rad.
    pub home_q: [R; 3],
    /// Encoder counts per radian of each joint.
    pub counts_per_rad: [R; 3],
    /// Tip at the home pose, m.
    pub home_p: [R; 3],
    /// Index of the rendered Cartesian axis.
    pub axis: usize,
}

/// One pose of the arm on the rail: joint angles plus the sines and cosines
/// the Jacobian needs, all from the tip position by square roots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose<R> {
    /// Joint angles, rad.
    pub q: [R; 3],
    /// `(sin, cos)` of each joint angle.
    sc: [(R, R); 3],
    /// `l1 cos q2 + l2 sin q3`, m.
    r: R,
}

/// The rail leaves the arm's reach at this position.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfReach;

/// Tip position of the PHANToM arm (joint angles `q`, link lengths `l1`,
/// `l2`):
/// `x = cos q1 (l1 cos q2 + l2 sin q3)`, `y = sin q1 (l1 cos q2 + l2 sin q3)`,
/// `z = l1 sin q2 - l2 cos q3`.
pub fn forward<R: Real>(l1: R, l2: R, q: [R; 3]) -> [R; 3] {
    let [(s1, c1), (s2, c2), (s3, c3)] = q.map(R::sin_cos_r);
    let r = l1 * c2 + l2 * s3;
    [c1 * r, s1 * r, l1 * s2 - l2 * c3]
}

impl<R: Real> Rail<R> {
    /// The geometry of the firmware's board configuration (same link
    /// lengths, home pose, encoder resolution and rendered axis).
    pub fn from_board(cfg: &BoardConfig) -> Self {
        let mut counts_per_rad = [R::ZERO; 3];
        for (c, &n) in counts_per_rad.iter_mut().zip(&cfg.encoder_counts_per_rev) {
            let n = if n == 0 { DEFAULT_COUNTS_PER_REV } else { n };
            *c = R::of(n as f64) / R::TAU;
        }
        let (l1, l2) = (R::of_f32(cfg.l1), R::of_f32(cfg.l2));
        let home_q = cfg.home_q.map(R::of_f32);
        Self {
            l1,
            l2,
            home_q,
            counts_per_rad,
            home_p: forward(l1, l2, home_q),
            axis: cfg.axis.index(),
        }
    }

    /// Cartesian tip position at `y` along the rail, m.
    pub fn point_at(&self, y: R) -> [R; 3] {
        let mut p = self.home_p;
        p[self.axis] += y;
        p
    }

    /// Inverse kinematics on the rail: the pose with the tip `y` from home
    /// along the axis, on the elbow branch of the home pose.
    #[inline]
    pub fn pose_at(&self, y: R) -> Result<Pose<R>, OutOfReach> {
        self.pose_of(self.point_at(y))
    }

    /// Inverse kinematics: the pose with the tip at the Cartesian point
    /// `p` (m), on the elbow branch of the home pose.
    #[inline(never)]
    pub fn pose_of(&self, p: [R; 3]) -> Result<Pose<R>, OutOfReach> {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt_r();
        if r <= R::ZERO {
            return Err(OutOfReach);
        }
        let (s1, c1) = (p[1] / r, p[0] / r);
        // In the arm's vertical plane, with phi = q3 - pi/2, the arm is a
        // two-link chain: elbow e = l1 (cos q2, sin q2), tip (r, z) =
        // e + l2 (cos phi, sin phi). The elbow is where the circles of
        // radius l1 about the shoulder and l2 about the tip intersect.
        let (l1, l2, z) = (self.l1, self.l2, p[2]);
        let d2 = r * r + z * z;
        let d = d2.sqrt_r();
        let a = (l1 * l1 - l2 * l2 + d2) / (R::of(2.0) * d);
        let h2 = l1 * l1 - a * a;
        if d <= R::ZERO || h2 < R::ZERO {
            return Err(OutOfReach);
        }
        let h = h2.sqrt_r();
        // The branch of the home pose: elbow on the (-z, r) side.
        let er = (a * r - h * z) / d;
        let ez = (a * z + h * r) / d;
        let (c2, s2) = (er / l1, ez / l1);
        // Forearm direction (cos phi, sin phi) = (sin q3, -cos q3).
        let (s3, c3) = ((r - er) / l2, -(z - ez) / l2);
        let q = [s1.atan2_r(c1), s2.atan2_r(c2), s3.atan2_r(c3)];
        Ok(Pose {
            q,
            sc: [(s1, c1), (s2, c2), (s3, c3)],
            r: l1 * c2 + l2 * s3,
        })
    }

    /// Encoder counts of the pose's joint angles (rounded to whole counts,
    /// as a real encoder quantises).
    #[inline(never)]
    pub fn counts(&self, pose: &Pose<R>) -> [i32; 3] {
        let mut c = [0; 3];
        for (j, cj) in c.iter_mut().enumerate() {
            *cj = round_i32((pose.q[j] - self.home_q[j]) * self.counts_per_rad[j]);
        }
        c
    }

    /// The Jacobian's columns `dp/dq1`, `dp/dq2`, `dp/dq3` at `pose`.
    fn jacobian_columns(&self, pose: &Pose<R>) -> [[R; 3]; 3] {
        let [(s1, c1), (s2, c2), (s3, c3)] = pose.sc;
        let r = pose.r;
        [
            [-s1 * r, c1 * r, R::ZERO],
            [-self.l1 * s2 * c1, -self.l1 * s2 * s1, self.l1 * c2],
            [self.l2 * c3 * c1, self.l2 * c3 * s1, self.l2 * s3],
        ]
    }

    /// `dq/dy`: joint velocities per unit tip velocity along the rail
    /// (solves `J(q) w = e_axis` by Cramer's rule).
    fn dq_dy(&self, pose: &Pose<R>) -> [R; 3] {
        let j = self.jacobian_columns(pose);
        let d = det3(j[0], j[1], j[2]);
        let mut e = [R::ZERO; 3];
        e[self.axis] = R::ONE;
        [
            det3(e, j[1], j[2]) / d,
            det3(j[0], e, j[2]) / d,
            det3(j[0], j[1], e) / d,
        ]
    }

    /// Cartesian force of the joint torques `tau` (Nm) at the tip, N: the
    /// `F` with `J(q)^T F = tau` (virtual work), by Cramer's rule (the rows
    /// of `J^T` are the Jacobian's columns). Not finite at a singular pose.
    pub fn tip_force(&self, pose: &Pose<R>, tau: [R; 3]) -> [R; 3] {
        let [a, b, c] = self.jacobian_columns(pose);
        // det(J^T) = det(J); column k of J^T replaced by tau.
        let col = |k: usize| [a[k], b[k], c[k]];
        let (c0, c1, c2) = (col(0), col(1), col(2));
        let d = det3(c0, c1, c2);
        [
            det3(tau, c1, c2) / d,
            det3(c0, tau, c2) / d,
            det3(c0, c1, tau) / d,
        ]
    }

    /// Force the joint torques `tau` (Nm) exert along the rail, N (virtual
    /// work).
    #[inline(never)]
    pub fn axis_force(&self, pose: &Pose<R>, tau: [R; 3]) -> R {
        let w = self.dq_dy(pose);
        tau[0] * w[0] + tau[1] * w[1] + tau[2] * w[2]
    }
}

/// Determinant of the 3x3 matrix of columns `a`, `b`, `c`.
fn det3<R: Real>(a: [R; 3], b: [R; 3], c: [R; 3]) -> R {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
        + c[0] * (a[1] * b[2] - a[2] * b[1])
}
