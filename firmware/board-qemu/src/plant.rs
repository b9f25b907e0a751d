//! The simulated device and hand (f32, outside the firmware tick).
//!
//! The PHANToM-style arm of `firmware::kinematics::Phantom` (DESIGN.md
//! section 6) with its tip on a frictionless rail along the rendered axis
//! through the home position: one degree of freedom `y` (m from home). The
//! rail maps `y` to joint angles by inverse kinematics, and those to encoder
//! counts; the motor torques act on the rail through virtual work,
//! `F_axis = tau . dq/dy` with `dq/dy = J(q)^-1 e_axis`. The operator's hand
//! is a spring-damper pulling the tip toward a scripted hand position.

use core::f32::consts::TAU;
use firmware::config::BoardConfig;
use libm::atan2f;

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
    /// Pose at the current `y`.
    pub pose: Pose,
}

/// Tip position of the PHANToM arm (DESIGN.md section 6).
fn forward(l1: f32, l2: f32, q: [f32; 3]) -> [f32; 3] {
    let [(s1, c1), (s2, c2), (s3, c3)] = q.map(sincos);
    let r = l1 * c2 + l2 * s3;
    [c1 * r, s1 * r, l1 * s2 - l2 * c3]
}

/// Sine and cosine by their Taylor series (used once, for the home pose;
/// the plant's steps need only square roots and `atan2`). f32 keeps
/// soft-float doubles out of the harness; the error, a few 1e-7, moves the
/// home tip by a few tens of nanometres.
fn sincos(x: f32) -> (f32, f32) {
    // Reduce to |a| <= pi (by multiplication: `%` would link fmodf).
    let turns = x * (1.0 / TAU);
    let whole = (turns + if turns >= 0.0 { 0.5 } else { -0.5 }) as i32;
    let a = (turns - whole as f32) * TAU;
    // |a| <= pi: the terms after the 24th are below pi^24 / 24! (1e-12).
    let (mut s, mut c) = (0.0f32, 0.0f32);
    // a^n / n!
    let mut term = 1.0f32;
    for n in 0..24u32 {
        match n % 4 {
            0 => c += term,
            1 => s += term,
            2 => c -= term,
            _ => s -= term,
        }
        term *= a / (n + 1) as f32;
    }
    (s, c)
}

/// Square root by the FPU's `vsqrt` (libm's portable one is larger).
fn sqrtf(x: f32) -> f32 {
    let bits: u32;
    // SAFETY: FPU instructions on registers only; s0 is declared clobbered.
    unsafe {
        core::arch::asm!(
            "vmov s0, {x}",
            "vsqrt.f32 s0, s0",
            "vmov {r}, s0",
            x = in(reg) x.to_bits(),
            r = out(reg) bits,
            out("s0") _,
            options(pure, nomem, nostack),
        );
    }
    f32::from_bits(bits)
}

/// One pose of the arm on the rail: joint angles plus the sines and cosines
/// the Jacobian needs, all from the tip position by square roots.
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    pub q: [f32; 3],
    /// `(sin, cos)` of each joint angle.
    sc: [(f32, f32); 3],
    /// `l1 cos q2 + l2 sin q3`, m.
    r: f32,
}

/// Nearest integer, half away from zero (saturating, as `as` does).
pub fn round(x: f32) -> i32 {
    (if x >= 0.0 { x + 0.5 } else { x - 0.5 }) as i32
}

/// Why the plant cannot place the tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfReach;

impl Plant {
    pub fn new(cfg: &BoardConfig, p: PlantParams) -> Result<Self, OutOfReach> {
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
        let plant = Self {
            p,
            l1: cfg.l1,
            l2: cfg.l2,
            home_q: cfg.home_q,
            counts_per_rad,
            home_p,
            axis: cfg.axis.index(),
            y: 0.0,
            v: 0.0,
            pose: Pose {
                q: cfg.home_q,
                sc: [(0.0, 1.0); 3],
                r: 0.0,
            },
        };
        let pose = plant.pose_at(0.0)?;
        Ok(Self { pose, ..plant })
    }

    /// Inverse kinematics on the rail: the pose with the tip `y` from home
    /// along the axis, on the elbow branch of the home pose.
    #[inline(never)]
    pub fn pose_at(&self, y: f32) -> Result<Pose, OutOfReach> {
        let mut p = self.home_p;
        p[self.axis] += y;
        let r = sqrtf(p[0] * p[0] + p[1] * p[1]);
        if r <= 0.0 {
            return Err(OutOfReach);
        }
        let (s1, c1) = (p[1] / r, p[0] / r);
        // In the arm's vertical plane, with phi = q3 - pi/2, the arm is a
        // two-link chain: elbow e = l1 (cos q2, sin q2), tip (r, z) =
        // e + l2 (cos phi, sin phi). The elbow is where the circles of
        // radius l1 about the shoulder and l2 about the tip intersect.
        let (l1, l2, z) = (self.l1, self.l2, p[2]);
        let d2 = r * r + z * z;
        let d = sqrtf(d2);
        let a = (l1 * l1 - l2 * l2 + d2) / (2.0 * d);
        let h2 = l1 * l1 - a * a;
        if d <= 0.0 || h2 < 0.0 {
            return Err(OutOfReach);
        }
        let h = sqrtf(h2);
        // The branch of the home pose: elbow on the (-z, r) side.
        let er = (a * r - h * z) / d;
        let ez = (a * z + h * r) / d;
        let (c2, s2) = (er / l1, ez / l1);
        // Forearm direction (cos phi, sin phi) = (sin q3, -cos q3).
        let (s3, c3) = ((r - er) / l2, -(z - ez) / l2);
        let q = [atan2f(s1, c1), atan2f(s2, c2), atan2f(s3, c3)];
        Ok(Pose {
            q,
            sc: [(s1, c1), (s2, c2), (s3, c3)],
            r: l1 * c2 + l2 * s3,
        })
    }

    /// Encoder counts of the current joint angles (rounded, as a real
    /// encoder quantises).
    #[inline(never)]
    pub fn counts(&self) -> [i32; 3] {
        let mut c = [0; 3];
        for (j, cj) in c.iter_mut().enumerate() {
            *cj = round((self.pose.q[j] - self.home_q[j]) * self.counts_per_rad[j]);
        }
        c
    }

    /// `dq/dy`: joint velocities per unit tip velocity along the rail
    /// (solves `J(q) w = e_axis` by Cramer's rule).
    fn dq_dy(&self) -> [f32; 3] {
        let [(s1, c1), (s2, c2), (s3, c3)] = self.pose.sc;
        let r = self.pose.r;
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
    #[inline(never)]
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
    #[inline(never)]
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
            self.pose = self.pose_at(self.y)?;
        }
        Ok(())
    }
}
