//! Simulated plants (DESIGN.md section 5): the master device with its
//! PHANToM-style 3-DOF geometry, the operator's hand, the slave arm with a
//! flexible tool and wrist sensor, and the environment. All in f64 SI.
//!
//! Integration: semi-implicit (symplectic) Euler at `1 / dt` (10 kHz by
//! default, 10 substeps per 1 ms control tick). Coulomb friction and
//! stiction are handled by [`friction_step`], which never overshoots zero
//! velocity, so the friction itself cannot make the integrator unstable.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// Velocity after one step of `m dv/dt = f - friction` with Coulomb
/// friction `f_kin` and stiction `f_static` (>= `f_kin`).
///
/// A body at rest stays at rest while `|f| <= f_static`; a moving body is
/// stopped exactly at zero when the friction impulse would reverse it.
pub fn friction_step(v: f64, f: f64, m: f64, dt: f64, f_kin: f64, f_static: f64) -> f64 {
    if v == 0.0 {
        if f.abs() <= f_static {
            return 0.0;
        }
        return v + dt * (f - f.signum() * f_kin) / m;
    }
    let v_new = v + dt * (f - v.signum() * f_kin) / m;
    if v_new.signum() != v.signum() {
        // Friction would reverse the motion within this step: stick, and
        // let the next step decide with the static limit.
        return 0.0;
    }
    v_new
}

/// Piecewise interpolation through `(t, value)` waypoints, held constant
/// before the first and after the last.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Waypoints {
    pts: Vec<(f64, f64)>,
    smooth: bool,
}

impl Waypoints {
    /// `smooth` uses a quintic smoothstep between waypoints (zero velocity
    /// and acceleration at each waypoint); otherwise linear.
    pub fn new(pts: Vec<(f64, f64)>, smooth: bool) -> Self {
        Self { pts, smooth }
    }

    pub fn is_empty(&self) -> bool {
        self.pts.is_empty()
    }

    pub fn points(&self) -> &[(f64, f64)] {
        &self.pts
    }

    /// Value and time derivative at `t` (0 for an empty list).
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let Some(&(t0, v0)) = self.pts.first() else {
            return (0.0, 0.0);
        };
        if t <= t0 {
            return (v0, 0.0);
        }
        for w in self.pts.windows(2) {
            let ((ta, a), (tb, b)) = (w[0], w[1]);
            if t < tb {
                let span = tb - ta;
                if span <= 0.0 {
                    return (b, 0.0);
                }
                let u = (t - ta) / span;
                return if self.smooth {
                    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
                    let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u);
                    (a + (b - a) * s, (b - a) * ds / span)
                } else {
                    (a + (b - a) * u, (b - a) / span)
                };
            }
        }
        (self.pts[self.pts.len() - 1].1, 0.0)
    }
}

/// Standard normal samples from a seeded ChaCha stream (Box-Muller), so a
/// run is reproducible for its seed.
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    pub fn sample(&mut self) -> f64 {
        use rand::Rng;
        if let Some(s) = self.spare.take() {
            return s;
        }
        // u1 in (0, 1] so the log is finite.
        let u1: f64 = 1.0 - self.rng.gen::<f64>();
        let u2: f64 = self.rng.gen::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let a = core::f64::consts::TAU * u2;
        self.spare = Some(r * a.sin());
        r * a.cos()
    }
}

// ---------------------------------------------------------------------------
// Master device
// ---------------------------------------------------------------------------

/// PHANToM-style 3-DOF geometry (DESIGN.md section 6) in f64:
/// `x = cos q1 (l1 cos q2 + l2 sin q3)`, `y = sin q1 (l1 cos q2 + l2 sin q3)`,
/// `z = l1 sin q2 - l2 cos q3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhantomGeometry {
    pub l1: f64,
    pub l2: f64,
    /// Joint angles at encoder count 0, rad.
    pub home_q: [f64; 3],
    /// Encoder counts per joint revolution.
    pub counts_per_rev: [f64; 3],
    /// Unit vector of the rendered axis in Cartesian space.
    pub axis: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solve `a x = b` (3x3) by Cramer's rule; None if singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if !d.is_finite() || d.abs() < 1e-12 {
        return None;
    }
    let mut x = [0.0; 3];
    for (i, xi) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][i] = b[r];
        }
        *xi = det(m) / d;
    }
    Some(x)
}

impl PhantomGeometry {
    /// The geometry of the firmware's board configuration (same link
    /// lengths, home pose, encoder resolution and rendered axis).
    pub fn from_board(cfg: &firmware::BoardConfig) -> Self {
        let mut counts_per_rev = [0.0; 3];
        let mut home_q = [0.0; 3];
        for j in 0..3 {
            counts_per_rev[j] = match cfg.encoder_counts_per_rev[j] {
                0 => firmware::config::DEFAULT_COUNTS_PER_REV as f64,
                n => n as f64,
            };
            home_q[j] = cfg.home_q[j] as f64;
        }
        let mut axis = [0.0; 3];
        axis[cfg.axis.index()] = 1.0;
        Self {
            l1: cfg.l1 as f64,
            l2: cfg.l2 as f64,
            home_q,
            counts_per_rev,
            axis,
        }
    }

    /// Forward kinematics, m.
    pub fn fk(&self, q: [f64; 3]) -> [f64; 3] {
        let r = self.l1 * q[1].cos() + self.l2 * q[2].sin();
        [
            q[0].cos() * r,
            q[0].sin() * r,
            self.l1 * q[1].sin() - self.l2 * q[2].cos(),
        ]
    }

    /// Jacobian `J[i][j] = d p_i / d q_j`.
    pub fn jacobian(&self, q: [f64; 3]) -> [[f64; 3]; 3] {
        let (s1, c1) = q[0].sin_cos();
        let (s2, c2) = q[1].sin_cos();
        let (s3, c3) = q[2].sin_cos();
        let r = self.l1 * c2 + self.l2 * s3;
        [
            [-s1 * r, -c1 * self.l1 * s2, c1 * self.l2 * c3],
            [c1 * r, -s1 * self.l1 * s2, s1 * self.l2 * c3],
            [0.0, self.l1 * c2, self.l2 * s3],
        ]
    }

    /// Cartesian point of the device at 1-DOF position `x` along the axis
    /// (the other two directions held at the workspace centre).
    pub fn point_at(&self, x: f64) -> [f64; 3] {
        let p0 = self.fk(self.home_q);
        [
            p0[0] + x * self.axis[0],
            p0[1] + x * self.axis[1],
            p0[2] + x * self.axis[2],
        ]
    }

    /// Inverse kinematics by Newton iteration from `guess` (the previous
    /// solution, so the branch stays the home branch).
    pub fn ik(&self, p: [f64; 3], guess: [f64; 3]) -> Option<[f64; 3]> {
        let mut q = guess;
        for _ in 0..20 {
            let f = self.fk(q);
            let e = [p[0] - f[0], p[1] - f[1], p[2] - f[2]];
            if dot(e, e).sqrt() < 1e-12 {
                return Some(q);
            }
            let dq = solve3(self.jacobian(q), e)?;
            for i in 0..3 {
                q[i] += dq[i];
            }
        }
        let f = self.fk(q);
        let e = [p[0] - f[0], p[1] - f[1], p[2] - f[2]];
        (dot(e, e).sqrt() < 1e-9).then_some(q)
    }

    /// Encoder counts of joint angles `q` (rounded to whole counts).
    pub fn counts(&self, q: [f64; 3]) -> [i32; 3] {
        let mut c = [0i32; 3];
        for i in 0..3 {
            let n = (q[i] - self.home_q[i]) / core::f64::consts::TAU * self.counts_per_rev[i];
            c[i] = n.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32;
        }
        c
    }

    /// Cartesian force produced by joint torques: solves `J^T F = tau`.
    pub fn force_from_torques(&self, q: [f64; 3], tau: [f64; 3]) -> Option<[f64; 3]> {
        let j = self.jacobian(q);
        let jt = [
            [j[0][0], j[1][0], j[2][0]],
            [j[0][1], j[1][1], j[2][1]],
            [j[0][2], j[1][2], j[2][2]],
        ];
        solve3(jt, tau)
    }
}

/// Master device plant parameters (paper section 5.1: about 0.4 kg and
/// 1 N friction, low impedance).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MasterDeviceParams {
    /// Moving mass along the axis, kg (hand mass is added from the operator).
    pub mass: f64,
    /// Coulomb friction, N.
    pub friction: f64,
    /// Static friction, N (>= friction).
    pub friction_static: f64,
    /// Viscous damping, Ns/m.
    pub damping: f64,
    /// Start position along the axis, m.
    pub x0: f64,
    /// Mechanical end stops at `+-travel`, m (inelastic).
    pub travel: f64,
}

impl Default for MasterDeviceParams {
    fn default() -> Self {
        Self {
            mass: 0.4,
            friction: 1.0,
            friction_static: 1.0,
            damping: 0.0,
            x0: 0.0,
            travel: 0.12,
        }
    }
}

/// The master device constrained to the rendered axis. Joint angles come
/// from inverse kinematics of the 1-DOF position; the motor torques become
/// the axis force by solving `J^T F = tau`.
#[derive(Debug, Clone)]
pub struct MasterDevice {
    pub params: MasterDeviceParams,
    pub geom: PhantomGeometry,
    /// Total moving mass (device + hand), kg.
    mass: f64,
    pub x: f64,
    pub v: f64,
    q: [f64; 3],
    /// Axis force of the motors, held over a control tick, N.
    pub f_motor: f64,
}

/// The device left its reachable workspace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutOfWorkspace {
    pub x: f64,
}

impl MasterDevice {
    pub fn new(
        params: MasterDeviceParams,
        geom: PhantomGeometry,
        hand_mass: f64,
    ) -> Result<Self, OutOfWorkspace> {
        let q = geom
            .ik(geom.point_at(params.x0), geom.home_q)
            .ok_or(OutOfWorkspace { x: params.x0 })?;
        Ok(Self {
            params,
            geom,
            mass: params.mass + hand_mass,
            x: params.x0,
            v: 0.0,
            q,
            f_motor: 0.0,
        })
    }

    /// Joint angles at the current position (updated by [`Self::update_joints`]).
    pub fn joints(&self) -> [f64; 3] {
        self.q
    }

    /// Recompute the joint angles for the current position.
    pub fn update_joints(&mut self) -> Result<(), OutOfWorkspace> {
        self.q = self
            .geom
            .ik(self.geom.point_at(self.x), self.q)
            .ok_or(OutOfWorkspace { x: self.x })?;
        Ok(())
    }

    /// Encoder counts at the current joint angles.
    pub fn encoder_counts(&self) -> [i32; 3] {
        self.geom.counts(self.q)
    }

    /// Set the motor torques (Nm) for the coming tick; the axis force is
    /// the axis component of `J^-T tau` (the constraint takes the rest).
    pub fn set_torques(&mut self, tau: [f64; 3]) {
        self.f_motor = self
            .geom
            .force_from_torques(self.q, tau)
            .map(|f| dot(f, self.geom.axis))
            .unwrap_or(0.0);
    }

    /// One physics substep with the hand force `f_hand`.
    pub fn step(&mut self, dt: f64, f_hand: f64) {
        let f = self.f_motor + f_hand - self.params.damping * self.v;
        self.v = friction_step(
            self.v,
            f,
            self.mass,
            dt,
            self.params.friction,
            self.params.friction_static.max(self.params.friction),
        );
        self.x += dt * self.v;
        let lim = self.params.travel;
        if self.x.abs() > lim {
            self.x = self.x.clamp(-lim, lim);
            self.v = 0.0;
        }
    }
}

// ---------------------------------------------------------------------------
// Operator
// ---------------------------------------------------------------------------

/// The operator's hand: a spring-damper pulling the device toward a
/// scripted position, plus a scripted push force.
#[derive(Debug, Clone, PartialEq)]
pub struct Hand {
    pub stiffness: f64,
    pub damping: f64,
    pub mass: f64,
    pub trajectory: Waypoints,
    pub push: Waypoints,
}

impl Hand {
    /// Target position (NaN when there is no trajectory).
    pub fn target(&self, t: f64) -> f64 {
        if self.trajectory.is_empty() {
            f64::NAN
        } else {
            self.trajectory.eval(t).0
        }
    }

    /// Force of the hand on the device at time `t`, device at `x`, `v`.
    pub fn force(&self, t: f64, x: f64, v: f64) -> f64 {
        let mut f = self.push.eval(t).0;
        if !self.trajectory.is_empty() {
            let (xr, vr) = self.trajectory.eval(t);
            f += self.stiffness * (xr - x) + self.damping * (vr - v);
        } else {
            f -= self.damping * v;
        }
        f
    }
}

// ---------------------------------------------------------------------------
// Slave arm and environment
// ---------------------------------------------------------------------------

/// Slave arm parameters (paper section 5.1: PR2 arm, about 7 kg, 3 N
/// friction, wrist force/torque sensor; flexibility and backlash of a few
/// mm between arm and gripper).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SlaveArmParams {
    /// Arm mass along the axis, kg.
    pub mass: f64,
    /// Coulomb friction, N.
    pub friction: f64,
    /// Static friction, N (>= friction).
    pub friction_static: f64,
    /// Viscous joint damping, Ns/m.
    pub damping: f64,
    /// Actuator force limit, N.
    pub force_limit: f64,
    /// Tool (gripper) mass beyond the wrist sensor, kg.
    pub tool_mass: f64,
    /// Stiffness of the arm-tool coupling, N/m.
    pub tool_stiffness: f64,
    /// Damping of the arm-tool coupling while engaged, Ns/m.
    pub tool_damping: f64,
    /// Total backlash (play) of the arm-tool coupling, m.
    pub backlash: f64,
    /// Wrist sensor noise, N rms (white, seeded).
    pub sensor_noise: f64,
    /// Actuator force is set to zero after this long without a command, s.
    pub command_timeout: f64,
    /// Start position of the arm, m.
    pub x0: f64,
}

impl Default for SlaveArmParams {
    fn default() -> Self {
        Self {
            mass: 7.0,
            friction: 3.0,
            friction_static: 3.5,
            // Joint damping of the arm; at 15 Ns/m or less the rebound after
            // a 150 ms-delayed impact carries the arm more than dx0 back and
            // the tool's inertial force on the wrist sensor reads as a new
            // contact (measured: 2-4 detections in fig2d).
            damping: 30.0,
            force_limit: 60.0,
            tool_mass: 0.3,
            tool_stiffness: 10_000.0,
            // Lossy gripper mount (pads): damps the impact bounce.
            tool_damping: 60.0,
            backlash: 0.0,
            sensor_noise: 0.2,
            command_timeout: 0.05,
            x0: 0.0,
        }
    }
}

/// One element of the environment; several may be combined.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum EnvElement {
    /// Stiff, damped, immovable wall with its surface at `x`.
    Wall {
        x: f64,
        #[serde(default = "default_wall_k")]
        stiffness: f64,
        #[serde(default = "default_wall_c")]
        damping: f64,
        /// Time at which the wall is (secretly) taken away, s.
        #[serde(default)]
        removed_at: Option<f64>,
    },
    /// Soft spring (one-sided) with its rest surface at `x`.
    Spring {
        x: f64,
        #[serde(default = "default_soft_k")]
        stiffness: f64,
        #[serde(default = "default_soft_c")]
        damping: f64,
        #[serde(default)]
        removed_at: Option<f64>,
    },
    /// Hard object of mass `mass` resting at `x` on a surface with Coulomb
    /// friction; the tool can push it toward +x.
    Sliding {
        x: f64,
        #[serde(default = "default_obj_m")]
        mass: f64,
        #[serde(default = "default_obj_fr")]
        friction: f64,
        #[serde(default = "default_obj_fs")]
        friction_static: f64,
        #[serde(default = "default_wall_k")]
        stiffness: f64,
        #[serde(default = "default_wall_c")]
        damping: f64,
    },
}

fn default_wall_k() -> f64 {
    30_000.0
}
fn default_wall_c() -> f64 {
    30.0
}
fn default_soft_k() -> f64 {
    600.0
}
fn default_soft_c() -> f64 {
    2.0
}
fn default_obj_m() -> f64 {
    0.5
}
fn default_obj_fr() -> f64 {
    6.0
}
fn default_obj_fs() -> f64 {
    6.5
}

impl EnvElement {
    /// Contact stiffness of the element, N/m.
    pub fn stiffness(&self) -> f64 {
        match *self {
            EnvElement::Wall { stiffness, .. }
            | EnvElement::Spring { stiffness, .. }
            | EnvElement::Sliding { stiffness, .. } => stiffness,
        }
    }
}

/// State of one environment element during a run.
#[derive(Debug, Clone, Copy)]
struct EnvState {
    el: EnvElement,
    /// Current surface position (moves for a sliding object).
    x: f64,
    v: f64,
    present: bool,
}

/// Environment: the sum of its elements' contact forces on the tool.
#[derive(Debug, Clone)]
pub struct Environment {
    els: Vec<EnvState>,
}

impl Environment {
    pub fn new(els: &[EnvElement]) -> Self {
        let els = els
            .iter()
            .map(|&el| {
                let x = match el {
                    EnvElement::Wall { x, .. }
                    | EnvElement::Spring { x, .. }
                    | EnvElement::Sliding { x, .. } => x,
                };
                EnvState {
                    el,
                    x,
                    v: 0.0,
                    present: true,
                }
            })
            .collect();
        Self { els }
    }

    /// Take away elements whose removal time has come.
    pub fn update_presence(&mut self, t: f64) {
        for s in &mut self.els {
            let removed_at = match s.el {
                EnvElement::Wall { removed_at, .. } | EnvElement::Spring { removed_at, .. } => {
                    removed_at
                }
                EnvElement::Sliding { .. } => None,
            };
            if let Some(tr) = removed_at {
                if t >= tr {
                    s.present = false;
                }
            }
        }
    }

    /// Nearest surface location of the elements present (None = free space).
    pub fn surface(&self) -> Option<f64> {
        self.els
            .iter()
            .filter(|s| s.present)
            .map(|s| s.x)
            .min_by(f64::total_cmp)
    }

    /// Contact force (>= 0) on the tool at `x`, `v`, without moving anything.
    pub fn force(&self, x: f64, v: f64) -> f64 {
        self.els
            .iter()
            .filter(|s| s.present)
            .map(|s| contact(&s.el, x - s.x, v - s.v))
            .sum()
    }

    /// Advance the movable elements one substep under the tool at `x`, `v`;
    /// returns the contact force used.
    pub fn step(&mut self, dt: f64, x: f64, v: f64) -> f64 {
        let mut total = 0.0;
        for s in self.els.iter_mut().filter(|s| s.present) {
            let f = contact(&s.el, x - s.x, v - s.v);
            total += f;
            if let EnvElement::Sliding {
                mass,
                friction,
                friction_static,
                ..
            } = s.el
            {
                s.v = friction_step(s.v, f, mass, dt, friction, friction_static.max(friction));
                s.x += dt * s.v;
            }
        }
        total
    }
}

/// One-sided spring-damper contact; never pulls.
fn contact(el: &EnvElement, penetration: f64, v_rel: f64) -> f64 {
    if penetration <= 0.0 {
        return 0.0;
    }
    let (k, c) = match *el {
        EnvElement::Wall {
            stiffness, damping, ..
        }
        | EnvElement::Spring {
            stiffness, damping, ..
        }
        | EnvElement::Sliding {
            stiffness, damping, ..
        } => (stiffness, damping),
    };
    (k * penetration + c * v_rel).max(0.0)
}

/// The slave arm (encoder position `x`), the tool behind a flexible,
/// backlashed coupling, and the wrist sensor measuring that coupling force.
#[derive(Debug, Clone)]
pub struct SlaveArm {
    pub params: SlaveArmParams,
    pub x: f64,
    pub v: f64,
    pub x_tool: f64,
    pub v_tool: f64,
    /// Actuator force command (clipped to the limit), N.
    pub f_cmd: f64,
    /// Force through the wrist (push on the tool toward +x), N.
    pub f_coupling: f64,
    /// Contact force of the last substep, N.
    pub f_contact: f64,
    noise: Gaussian,
}

impl SlaveArm {
    pub fn new(params: SlaveArmParams, seed: u64) -> Self {
        Self {
            params,
            x: params.x0,
            v: 0.0,
            x_tool: params.x0,
            v_tool: 0.0,
            f_cmd: 0.0,
            f_coupling: 0.0,
            f_contact: 0.0,
            noise: Gaussian::new(seed),
        }
    }

    /// Set the actuator force for the coming tick (clipped at the limit).
    pub fn command(&mut self, f: f64) {
        let lim = self.params.force_limit;
        self.f_cmd = if f.is_finite() {
            f.clamp(-lim, lim)
        } else {
            0.0
        };
    }

    /// Coupling force of the tool mount: spring outside the play, damping
    /// while engaged.
    fn coupling(&self) -> f64 {
        let p = &self.params;
        let d = self.x - self.x_tool;
        let half = 0.5 * p.backlash;
        let dv = self.v - self.v_tool;
        if d > half {
            (p.tool_stiffness * (d - half) + p.tool_damping * dv).max(0.0)
        } else if d < -half {
            (p.tool_stiffness * (d + half) + p.tool_damping * dv).min(0.0)
        } else {
            0.0
        }
    }

    /// One physics substep against `env`.
    pub fn step(&mut self, dt: f64, env: &mut Environment) {
        let p = self.params;
        let fc = self.coupling();
        let fe = env.step(dt, self.x_tool, self.v_tool);
        let f_arm = self.f_cmd - fc - p.damping * self.v;
        self.v = friction_step(
            self.v,
            f_arm,
            p.mass,
            dt,
            p.friction,
            p.friction_static.max(p.friction),
        );
        self.x += dt * self.v;
        self.v_tool += dt * (fc - fe) / p.tool_mass;
        self.x_tool += dt * self.v_tool;
        self.f_coupling = fc;
        self.f_contact = fe;
    }

    /// Wrist sensor reading: the coupling force plus seeded white noise.
    pub fn sensor(&mut self) -> f64 {
        self.f_coupling + self.params.sensor_noise * self.noise.sample()
    }
}

/// Largest `|eigenvalue|` of semi-implicit Euler on `m x'' + c x' + k x = 0`
/// with step `dt`; the step is stable iff it is below 1.
pub fn symplectic_euler_spectral_radius(m: f64, c: f64, k: f64, dt: f64) -> f64 {
    // v' = v + dt(-k x - c v)/m ; x' = x + dt v'
    let a = 1.0 - dt * c / m;
    let b = -dt * k / m;
    // [[x'],[v']] = [[1 + dt b, dt a], [b, a]] [[x],[v]]
    let m11 = 1.0 + dt * b;
    let m12 = dt * a;
    let m21 = b;
    let m22 = a;
    let tr = m11 + m22;
    let det = m11 * m22 - m12 * m21;
    let disc = tr * tr - 4.0 * det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        ((tr + s) / 2.0).abs().max(((tr - s) / 2.0).abs())
    } else {
        det.sqrt()
    }
}
