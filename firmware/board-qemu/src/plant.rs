//! The simulated device and hand (f32, outside the firmware tick).
//!
//! The PHANToM-style arm of `firmware::kinematics::Phantom` (DESIGN.md
//! section 6) with its tip on a frictionless rail along the rendered axis
//! through the home position: one degree of freedom `y` (m from home). The
//! rail maps `y` to joint angles by inverse kinematics, and those to encoder
//! counts; the motor torques act on the rail through virtual work,
//! `F_axis = tau . dq/dy` with `dq/dy = J(q)^-1 e_axis`. The operator's hand
//! is a spring-damper pulling the tip toward a scripted hand position.

use core::f32::consts::{FRAC_PI_2, TAU};
use firmware::config::BoardConfig;
use libm::{atan2f, cosf, hypotf, roundf, sinf, sqrtf};

/// Physical constants of the plant.
#[derive(Debug, Clone, Copy)]
pub struct PlantParams {
    /// Moving mass of the device along the rail, kg (DESIGN.md: about 0.4 kg).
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
    l1: f32,
    l2: f32,
    home_q: [f32; 3],
    counts_per_rad: [f32; 3],
    /// Tip at the home pose, m.
    home_p: [f32; 3],
    axis: usize,
    /// Tip position along the rail (m from home) and velocity (m/s).
    pub y: f32,
    pub v: f32,
    /// Joint angles of the current `y`.
    pub q: [f32; 3],
}

/// Tip position of the PHANToM arm (DESIGN.md section 6).
fn forward(l1: f32, l2: f32, q: [f32; 3]) -> [f32; 3] {
    let r = l1 * cosf(q[1]) + l2 * sinf(q[2]);
    [cosf(q[0]) * r, sinf(q[0]) * r, l1 * sinf(q[1]) - l2 * cosf(q[2])]
}

/// Why the plant cannot place the tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfReach;

impl Plant {
    pub fn new(cfg: &BoardConfig, p: PlantParams) -> Self {
        let mut counts_per_rad = [0.0; 3];
        for (c, &n) in counts_per_rad.iter_mut().zip(&cfg.encoder_counts_per_rev) {
            let n = if n == 0 {
                firmware::config::DEFAULT_COUNTS_PER_REV
            } else {
                n
            };
            *c = n as f32 / TAU;
        }
        let home_p = forward(cfg.l1, cfg.l2, cfg.home_q);
        Self {
            p,
            l1: cfg.l1,
            l2: cfg.l2,
            home_q: cfg.home_q,
            counts_per_rad,
            home_p,
            axis: cfg.axis.index(),
            y: 0.0,
            v: 0.0,
            q: cfg.home_q,
        }
    }

    /// Inverse kinematics on the rail: joint angles with the tip `y` from
    /// home along the axis, on the elbow branch of the home pose.
    pub fn joints_at(&self, y: f32) -> Result<[f32; 3], OutOfReach> {
        let mut p = self.home_p;
        p[self.axis] += y;
        let q1 = atan2f(p[1], p[0]);
        let r = hypotf(p[0], p[1]);
        // With phi = q3 - pi/2 the arm is a planar two-link chain:
        // l1 (cos q2, sin q2) + l2 (cos phi, sin phi) = (r, z).
        let (l1, l2, z) = (self.l1, self.l2, p[2]);
        let c = (r * r + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if !(-1.0..=1.0).contains(&c) {
            return Err(OutOfReach);
        }
        // Elbow angle phi - q2 is negative at home (-pi/2).
        let elbow = -atan2f(sqrtf(1.0 - c * c), c);
        let q2 = atan2f(z, r) - atan2f(l2 * sinf(elbow), l1 + l2 * cosf(elbow));
        let q3 = q2 + elbow + FRAC_PI_2;
        Ok([q1, q2, q3])
    }

    /// Encoder counts of the current joint angles (rounded, as a real
    /// encoder quantises).
    pub fn counts(&self) -> [i32; 3] {
        let mut c = [0; 3];
        for j in 0..3 {
            c[j] = roundf((self.q[j] - self.home_q[j]) * self.counts_per_rad[j]) as i32;
        }
        c
    }

    /// `dq/dy`: joint velocities per unit tip velocity along the rail
    /// (solves `J(q) w = e_axis` by Cramer's rule).
    fn dq_dy(&self) -> [f32; 3] {
        let [q1, q2, q3] = self.q;
        let (s1, c1, s2, c2, s3, c3) = (sinf(q1), cosf(q1), sinf(q2), cosf(q2), sinf(q3), cosf(q3));
        let r = self.l1 * c2 + self.l2 * s3;
        // Columns dp/dq1, dp/dq2, dp/dq3.
        let j = [
            [-s1 * r, c1 * r, 0.0],
            [-self.l1 * s2 * c1, -self.l1 * s2 * s1, self.l1 * c2],
            [self.l2 * c3 * c1, self.l2 * c3 * s1, self.l2 * s3],
        ];
        let det3 = |a: [f32; 3], b: [f32; 3], c: [f32; 3]| {
            a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
                + c[0] * (a[1] * b[2] - a[2] * b[1])
        };
        let d = det3(j[0], j[1], j[2]);
        let mut e = [0.0; 3];
        e[self.axis] = 1.0;
        [
            det3(e, j[1], j[2]) / d,
            det3(j[0], e, j[2]) / d,
            det3(j[0], j[1], e) / d,
        ]
    }

    /// Force the motors exert along the rail, N (virtual work).
    pub fn axis_force(&self, torques: [f32; 3]) -> f32 {
        let w = self.dq_dy();
        torques[0] * w[0] + torques[1] * w[1] + torques[2] * w[2]
    }

    /// Hand force on the device, N, with the hand at `y_hand`.
    pub fn hand_force(&self, y_hand: f32) -> f32 {
        self.p.k_hand * (y_hand - self.y) - self.p.b_hand * self.v
    }

    /// Advances `dt` with constant motor torques (zero-order hold over the
    /// control period) in `substeps` semi-implicit Euler steps.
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
            self.q = self.joints_at(self.y)?;
        }
        Ok(())
    }
}
