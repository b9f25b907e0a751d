//! The slave arm (paper section 5.1: PR2 arm with a wrist force sensor
//! and a flexible tool mount) and its environment, in f64.

use crate::contact::spring_damper_one_sided;
use crate::master::friction_step;
use crate::real::Real;
use alloc::vec::Vec;
use firmware::config::{check_range, OutOfRange};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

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
        let r = (-2.0 * u1.ln_r()).sqrt_r();
        let (sin, cos) = (core::f64::consts::TAU * u2).sin_cos_r();
        self.spare = Some(r * sin);
        r * cos
    }
}

/// Slave arm parameters (paper section 5.1: PR2 arm, about 7 kg, 3 N
/// friction, wrist force/torque sensor; flexibility and backlash of a few
/// mm between arm and gripper).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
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

impl SlaveArmParams {
    /// Refuse values the arm model cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_range("mass", self.mass, 1e-3, 1e3)?;
        check_range("friction", self.friction, 0.0, 1e3)?;
        check_range("friction_static", self.friction_static, 0.0, 1e3)?;
        check_range("damping", self.damping, 0.0, 1e5)?;
        check_range("force_limit", self.force_limit, 0.0, 1e4)?;
        check_range("tool_mass", self.tool_mass, 1e-3, 100.0)?;
        check_range("tool_stiffness", self.tool_stiffness, 1.0, 1e7)?;
        check_range("tool_damping", self.tool_damping, 0.0, 1e5)?;
        check_range("backlash", self.backlash, 0.0, 0.05)?;
        check_range("sensor_noise", self.sensor_noise, 0.0, 100.0)?;
        check_range("command_timeout", self.command_timeout, 0.001, 10.0)?;
        check_range("x0", self.x0, -1.0, 1.0)
    }
}

/// One element of the environment; several may be combined.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)
)]
pub enum EnvElement {
    /// Stiff, damped, immovable wall with its surface at `x`.
    Wall {
        x: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_wall_k"))]
        stiffness: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_wall_c"))]
        damping: f64,
        /// Time at which the wall is (secretly) taken away, s.
        #[cfg_attr(feature = "serde", serde(default))]
        removed_at: Option<f64>,
    },
    /// Soft spring (one-sided) with its rest surface at `x`.
    Spring {
        x: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_soft_k"))]
        stiffness: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_soft_c"))]
        damping: f64,
        #[cfg_attr(feature = "serde", serde(default))]
        removed_at: Option<f64>,
    },
    /// Hard object of mass `mass` resting at `x` on a surface with Coulomb
    /// friction; the tool can push it toward +x.
    Sliding {
        x: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_obj_m"))]
        mass: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_obj_fr"))]
        friction: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_obj_fs"))]
        friction_static: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_wall_k"))]
        stiffness: f64,
        #[cfg_attr(feature = "serde", serde(default = "default_wall_c"))]
        damping: f64,
    },
}

#[cfg(feature = "serde")]
fn default_wall_k() -> f64 {
    30_000.0
}
#[cfg(feature = "serde")]
fn default_wall_c() -> f64 {
    30.0
}
#[cfg(feature = "serde")]
fn default_soft_k() -> f64 {
    600.0
}
#[cfg(feature = "serde")]
fn default_soft_c() -> f64 {
    2.0
}
#[cfg(feature = "serde")]
fn default_obj_m() -> f64 {
    0.5
}
#[cfg(feature = "serde")]
fn default_obj_fr() -> f64 {
    6.0
}
#[cfg(feature = "serde")]
fn default_obj_fs() -> f64 {
    6.5
}

impl EnvElement {
    /// Refuse values the contact model cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        match *self {
            EnvElement::Wall {
                x,
                stiffness,
                damping,
                removed_at,
            }
            | EnvElement::Spring {
                x,
                stiffness,
                damping,
                removed_at,
            } => {
                check_range("x", x, -1.0, 1.0)?;
                check_range("stiffness", stiffness, 0.0, 1e7)?;
                check_range("damping", damping, 0.0, 1e5)?;
                if let Some(t) = removed_at {
                    check_range("removed_at", t, 0.0, 1e4)?;
                }
                Ok(())
            }
            EnvElement::Sliding {
                x,
                mass,
                friction,
                friction_static,
                stiffness,
                damping,
            } => {
                check_range("x", x, -1.0, 1.0)?;
                check_range("mass", mass, 1e-3, 1e3)?;
                check_range("friction", friction, 0.0, 1e4)?;
                check_range("friction_static", friction_static, 0.0, 1e4)?;
                check_range("stiffness", stiffness, 0.0, 1e7)?;
                check_range("damping", damping, 0.0, 1e5)
            }
        }
    }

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
    spring_damper_one_sided(k, c, penetration, v_rel)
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
        let (k, c) = (p.tool_stiffness, p.tool_damping);
        if d < -half {
            // Pulled the other way: the same law mirrored (0 - f keeps a
            // released mount at +0).
            0.0 - spring_damper_one_sided(k, c, -(d + half), -dv)
        } else {
            spring_damper_one_sided(k, c, d - half, dv)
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
