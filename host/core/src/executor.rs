//! Task execution on the slave (paper sections 2.5 and 4.3), and the slave
//! sides of the position-position and position-force baselines (paper 5.2).
//!
//! Model-mediated: the grey zone of the model (paper 2.5) chooses between
//! position control of the task position and natural-admittance force
//! control of the task force. At a jump (paper 4.3) a removal commands the
//! arm where it is and fades back to the task; a detection may offset the
//! task force by the force already felt and fade it out.
//!
//! Continuity: every change of control law (mode switch, removal offset,
//! link loss and recovery) is bumpless: the new law starts with a force
//! offset equal to the previous tick's command minus its own output, faded
//! to zero over `t_switch` (half cosine), so the commanded force never
//! steps.
//!
//! Within the arm's limits: the model-mediated position command is shaped
//! online to `max_speed` and `max_accel` ([`crate::shaper`]), so a hand
//! faster than the arm does not drive the position law into the actuator
//! limit, and the arm reaches an object no faster than `max_speed`. A
//! command within the limits passes bit for bit. The shaping takes over
//! from where the arm is, and while it holds the command back the position
//! law follows the shaped motion with its feedforward, `M_s a` and damping
//! of the velocity error, since the underdamped position PD alone (Kp_s
//! 2000 N/m, Kv_s 10 Ns/m on 7 kg: damping ratio 0.04) would ring at
//! 2.7 Hz after each change of the command's acceleration. The change
//! between the two laws is bumpless. The baselines (paper 5.2) are left as
//! the paper's couplings: the position-position command is the master's
//! spring, through which the operator feels the arm, and the
//! position-force slave follows the master as in the paper, whose
//! instability under delay is what that baseline shows.
//!
//! In 3-D the execution is hybrid (Raibert and Craig 1981, [`crate::hybrid`]):
//! along the normal of each surface the grey-zone rule picks force or
//! position, the tangent directions stay under position control, and the
//! removal offset is taken along the removed surface's normal only. The
//! command is a vector in the device frame; the offsets, the hand-over and
//! the shaping run per axis, the actuator limit is per axis. One surface
//! facing `-x` is the 1-D executor, bit for bit.
//!
//! Master link down (no task): position control at the place where the
//! link went down. When it comes back, the position command glides from
//! there to the task over `max(t_fade, |offset| / link_recovery_speed)`.

use protocol::Architecture;

use crate::config::Config;
use crate::estimator::Jump;
use crate::fade::{Fade, Fades};
use crate::hybrid::ForceAxes;
use crate::model::{Model3, SurfaceModel, MAX_SURFACES};
use crate::shaper::Shaper;
use crate::vec3::Vec3;

/// The master's task as it arrives at the slave, after the delay line,
/// along `x` (the paper's 1-DOF case).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MasterSample {
    /// Task position `x_task = x_proxy`, m (paper 2.4).
    pub x_task: f64,
    /// Task force `F_task >= 0`, N (paper 2.4).
    pub f_task: f64,
    /// Master position, m (baselines).
    pub x_m: f64,
    /// Master velocity, m/s (baselines).
    pub v_m: f64,
}

/// The master's task in 3-D, in the device frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MasterSample3 {
    /// Task position `x_task = x_proxy`, m.
    pub x_task: Vec3,
    /// Task force `F_task = Kp_m (x_m - x_proxy)`, N: the hand's push into
    /// the model.
    pub f_task: Vec3,
    /// Master position, m, and velocity, m/s (baselines).
    pub x_m: Vec3,
    pub v_m: Vec3,
}

impl From<MasterSample> for MasterSample3 {
    fn from(m: MasterSample) -> Self {
        MasterSample3 {
            x_task: Vec3::along_x(m.x_task),
            f_task: Vec3::along_x(m.f_task),
            x_m: Vec3::along_x(m.x_m),
            v_m: Vec3::along_x(m.v_m),
        }
    }
}

impl MasterSample3 {
    /// Every component finite.
    pub fn is_finite(&self) -> bool {
        self.x_task.is_finite()
            && self.f_task.is_finite()
            && self.x_m.is_finite()
            && self.v_m.is_finite()
    }
}

/// Which law produced the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Position control (model-mediated position mode or a baseline).
    #[default]
    Position,
    /// Natural-admittance force control along at least one surface's
    /// normal (model-mediated only).
    Force,
    /// Master link down: position control at the place the link went down.
    Hold,
}

/// What the arm is told this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The law in charge.
    pub mode: Mode,
    /// Position command of the position law (task + offsets, shaped to the
    /// arm's limits), m; along a force axis the task position.
    pub x_cmd: Vec3,
    /// Actuator force, N, each axis clamped to `slave_force_limit`.
    pub f_cmd: Vec3,
    /// The slots under force control along their normal.
    pub force_slots: [bool; MAX_SURFACES],
}

/// The arm's state as the laws see it: position m, velocity m/s, low-passed
/// sensor force `F_e` N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    pub x_s: Vec3,
    pub v_s: Vec3,
    pub f_e: Vec3,
}

/// A law's choice before the hand-over.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Law {
    mode: Mode,
    x_cmd: Vec3,
    f: Vec3,
    force_slots: [bool; MAX_SURFACES],
}

impl Law {
    fn position(mode: Mode, x_cmd: Vec3, f: Vec3) -> Law {
        Law {
            mode,
            x_cmd,
            f,
            force_slots: [false; MAX_SURFACES],
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Gains {
    architecture: Architecture,
    dx0: f64,
    k_task: f64,
    kp_s: f64,
    kv_s: f64,
    mass_ratio: f64,
    arm_mass: f64,
    g_v: f64,
    friction_force: f64,
    friction_width: f64,
    t_fade: f64,
    t_switch: f64,
    recovery_speed: f64,
    detection_force_offset: bool,
    kp_pp: f64,
    kv_pp: f64,
    force_limit: f64,
}

/// Task executor state.
#[derive(Debug, Clone)]
pub struct TaskExecutor {
    p: Gains,
    mode: Mode,
    /// The slots under force control the previous tick.
    force_slots: [bool; MAX_SURFACES],
    /// The model of the previous tick (a removed surface's normal).
    model: Model3,
    hold_pos: Vec3,
    /// Added to the position command (removal, link recovery; paper 4.3).
    pos_offset: Fades,
    /// Added to `F_task` along each slot's normal in the force law
    /// (detection, paper 4.3).
    task_force_offset: [Fade; MAX_SURFACES],
    /// Bumpless-transfer force offset.
    switch_offset: Fades,
    /// Previous command; `None` before the first tick.
    last_cmd: Option<Vec3>,
    /// The position command within the arm's speed and acceleration, per
    /// axis.
    shapers: [Shaper; 3],
    /// The shaper held the previous command back.
    shaping: bool,
}

impl TaskExecutor {
    /// Position mode, no offsets.
    pub fn new(cfg: &Config) -> Self {
        let p = Gains {
            architecture: cfg.architecture,
            dx0: cfg.dx0,
            k_task: cfg.k_task,
            kp_s: cfg.kp_s,
            kv_s: cfg.kv_s,
            mass_ratio: cfg.arm_mass / cfg.m_d,
            arm_mass: cfg.arm_mass,
            g_v: cfg.g_v,
            friction_force: if cfg.friction_comp {
                cfg.friction_comp_force
            } else {
                0.0
            },
            friction_width: cfg.friction_comp_width.max(1e-9),
            t_fade: cfg.t_fade,
            t_switch: cfg.t_switch,
            recovery_speed: cfg.link_recovery_speed.max(1e-6),
            detection_force_offset: cfg.detection_force_offset,
            kp_pp: cfg.kp_pp,
            kv_pp: cfg.kv_pp,
            force_limit: cfg.slave_force_limit.abs(),
        };
        TaskExecutor {
            p,
            mode: Mode::Position,
            force_slots: [false; MAX_SURFACES],
            model: Model3::default(),
            hold_pos: Vec3::ZERO,
            pos_offset: Fades::ZERO,
            task_force_offset: [Fade::ZERO; MAX_SURFACES],
            switch_offset: Fades::ZERO,
            last_cmd: None,
            shapers: std::array::from_fn(|_| Shaper::new(cfg.max_speed, cfg.max_accel)),
            shaping: false,
        }
    }

    /// One tick of `dt` s: the task (`None` = master link down), the model
    /// and the jumps of this tick per slot, and the arm.
    pub fn step(
        &mut self,
        dt: f64,
        master: Option<MasterSample3>,
        (model, jumps): (&Model3, [Option<Jump>; MAX_SURFACES]),
        arm: Arm,
    ) -> Command {
        let (law, jumped) = self.execute(master, model, jumps, arm);
        let was_shaping = self.shaping;
        let law = self.shape(dt, law, arm);
        let reshaped = self.shaping != was_shaping;
        let switched = (law.mode, law.force_slots) != (self.mode, self.force_slots);
        let f_cmd = self.hand_over(jumped || reshaped || switched, law.f);
        (self.mode, self.force_slots, self.model) = (law.mode, law.force_slots, *model);
        self.pos_offset.advance(dt);
        for f in &mut self.task_force_offset {
            f.advance(dt);
        }
        self.switch_offset.advance(dt);
        Command {
            mode: law.mode,
            x_cmd: law.x_cmd,
            f_cmd,
            force_slots: law.force_slots,
        }
    }

    /// The law in charge, and whether a jump changed its terms this tick.
    fn execute(
        &mut self,
        master: Option<MasterSample3>,
        model: &Model3,
        jumps: [Option<Jump>; MAX_SURFACES],
        arm: Arm,
    ) -> (Law, bool) {
        let Some(m) = master else {
            if self.mode != Mode::Hold {
                self.hold_pos = arm.x_s;
                self.pos_offset = Fades::ZERO;
            }
            let f = self.position_law(self.hold_pos, arm);
            return (Law::position(Mode::Hold, self.hold_pos, f), false);
        };
        if self.mode == Mode::Hold {
            // Link back: start from the held place, fade to the task.
            let base = match self.p.architecture {
                Architecture::ModelMediated => m.x_task,
                _ => m.x_m,
            };
            let offset = self.hold_pos - base;
            let glide = self.p.t_fade.max(offset.norm() / self.p.recovery_speed);
            self.pos_offset = Fades::start(offset, glide);
        }
        match self.p.architecture {
            Architecture::ModelMediated => {
                for (slot, j) in jumps.iter().enumerate() {
                    if let Some(j) = j {
                        self.on_jump(slot, *j, &m, model, arm);
                    }
                }
                let law = self.model_mediated(&m, model, arm);
                (
                    self.leave_spring(law, &m, model, arm),
                    jumps.iter().any(Option::is_some),
                )
            }
            Architecture::PositionPosition => {
                let x_cmd = m.x_m + self.pos_offset.value();
                // Each side tracks the other's position (paper 5.2).
                let f = (x_cmd - arm.x_s) * self.p.kp_pp + (m.v_m - arm.v_s) * self.p.kv_pp;
                (Law::position(Mode::Position, x_cmd, f), false)
            }
            Architecture::PositionForce => {
                let x_cmd = m.x_m + self.pos_offset.value();
                let f = self.position_law(x_cmd, arm);
                (Law::position(Mode::Position, x_cmd, f), false)
            }
        }
    }

    /// Bumpless transfer: after a change of law, start the new one where the
    /// old command was (the clamped one, so a saturated law hands over no
    /// windup) and fade the difference; then clamp to the force limit.
    fn hand_over(&mut self, discontinuity: bool, raw: Vec3) -> Vec3 {
        if discontinuity {
            if let Some(prev) = self.last_cmd {
                self.switch_offset = Fades::start(prev - raw, self.p.t_switch);
            }
        }
        let raw = raw + self.switch_offset.value();
        let last = self.last_cmd.unwrap_or(Vec3::ZERO);
        let limit = self.p.force_limit;
        let f_cmd = Vec3(std::array::from_fn(|k| {
            let f = raw.0[k];
            if f.is_finite() {
                f.clamp(-limit, limit)
            } else {
                last.0[k]
            }
        }));
        self.last_cmd = Some(f_cmd);
        f_cmd
    }

    /// Task-execution measures at a jump of `slot` (paper 4.3).
    fn on_jump(&mut self, slot: usize, jump: Jump, m: &MasterSample3, model: &Model3, arm: Arm) {
        match jump {
            // The arm is dx0 past the old task position along the removed
            // surface's normal: command where it is there and fade back.
            Jump::Removal => {
                if let Some(old) = self.model.slots[slot].surface {
                    self.offset_along(old.normal, arm.x_s - m.x_task);
                }
            }
            // F_e is about F_threshold while F_task is still zero.
            Jump::Detection if self.p.detection_force_offset => {
                if let Some(s) = model.slots[slot].surface {
                    let offset = s.push_n(arm.f_e) - s.push_n(m.f_task);
                    self.task_force_offset[slot] = Fade::start(offset, self.p.t_fade);
                }
            }
            Jump::Detection | Jump::Structure => {}
        }
    }

    /// The position offset takes `d`'s component along the unit `n` in
    /// place of its own, the rest unchanged, and fades over `t_fade`.
    fn offset_along(&mut self, n: Vec3, d: Vec3) {
        let cur = self.pos_offset.value();
        let offset = cur - n * n.dot(cur) + n * n.dot(d);
        self.pos_offset = Fades::start(offset, self.p.t_fade);
    }

    /// Leaving force mode on a spring: the arm is still as deep in the
    /// object as the force it pushed with, while the hand has left the
    /// spring (it may be centimetres out on a soft object); as at a removal
    /// (paper 4.3) the position command starts where the arm is and fades
    /// to the task over `t_fade`, instead of a PD step that saturates the
    /// actuator. A wall keeps the paper's behaviour.
    fn leave_spring(&mut self, law: Law, m: &MasterSample3, model: &Model3, arm: Arm) -> Law {
        let mut left = false;
        for (slot, s) in model.surfaces() {
            let leaving = self.force_slots[slot] && !law.force_slots[slot];
            if leaving && s.k_obj.is_some() {
                self.offset_along(s.normal, arm.x_s - m.x_task);
                left = true;
            }
        }
        if left {
            self.model_mediated(m, model, arm)
        } else {
            law
        }
    }

    /// Model-mediated task execution (paper 2.5), hybrid: the grey-zone
    /// switch along each surface's normal, natural admittance along the
    /// force axes, position PD along the rest. The same grey zone serves a
    /// spring model: the master's task lies on the spring (`F_task` its
    /// force at `x_task`), so a task the model puts in contact is executed
    /// in force mode with that `F_task`.
    fn model_mediated(&self, m: &MasterSample3, model: &Model3, arm: Arm) -> Law {
        let p = &self.p;
        let mut force_slots = [false; MAX_SURFACES];
        for (slot, s) in model.surfaces() {
            force_slots[slot] = grey_zone_force(s, m, p.k_task, p.dx0);
        }
        let axes = ForceAxes::new(
            model
                .surfaces()
                .filter(|(slot, _)| force_slots[*slot])
                .map(|(slot, s)| (slot, s.normal)),
        );
        let x_cmd = m.x_task + axes.position_part(self.pos_offset.value());
        let f_pos = self.position_law(x_cmd, arm);
        if axes.is_empty() {
            return Law::position(Mode::Position, x_cmd, f_pos);
        }
        let mut f = axes.position_part(f_pos);
        for (a, slot) in axes.iter() {
            let f_task = a.dot(m.f_task) + self.task_force_offset[slot].value();
            let f_e = a.dot(arm.f_e);
            let err = f_task - f_e;
            // m_d dv/dt + G_v v = F_task - F_e with the arm's mass M_s.
            let admittance = f_e + p.mass_ratio * (err - p.g_v * a.dot(arm.v_s));
            let friction = p.friction_force * (err / p.friction_width).tanh();
            f += a * (admittance + friction);
        }
        Law {
            mode: Mode::Force,
            x_cmd,
            f,
            force_slots,
        }
    }

    /// The slave's position PD, N: `Kp_s (x_cmd - x_s) - Kv_s v_s`.
    fn position_law(&self, x_cmd: Vec3, arm: Arm) -> Vec3 {
        (x_cmd - arm.x_s) * self.p.kp_s - arm.v_s * self.p.kv_s
    }

    /// The position command within the arm's speed and acceleration (the
    /// model-mediated position law, every direction under position
    /// control), per axis; any other law resets the shapers, so the next
    /// position law starts from its own command. Held back, the command is
    /// followed with its feedforward.
    fn shape(&mut self, dt: f64, mut law: Law, arm: Arm) -> Law {
        let shaped =
            law.mode == Mode::Position && self.p.architecture == Architecture::ModelMediated;
        // A fading offset (removal, leaving a spring, link recovery, paper
        // 4.3) already starts where the arm is and moves it smoothly.
        let fading = self.pos_offset.value().0.iter().any(|&v| v != 0.0);
        self.shaping = false;
        if !shaped || fading {
            for s in &mut self.shapers {
                s.reset();
            }
            return law;
        }
        let (kp, kv, m) = (self.p.kp_s, self.p.kv_s, self.p.arm_mass);
        for (k, shaper) in self.shapers.iter_mut().enumerate() {
            let (x_s, v_s) = (arm.x_s.0[k], arm.v_s.0[k]);
            if let Some(s) = shaper.step(dt, law.x_cmd.0[k], (x_s, v_s)) {
                self.shaping = true;
                law.x_cmd.0[k] = s.x;
                law.f.0[k] = kp * (s.x - x_s) - kv * v_s + kv * s.v + m * s.a;
            }
        }
        law
    }
}

/// The grey zone (paper 2.5) along one surface's normal: force mode iff
/// `F_task > K_task (x_obj - x_task - dx0)`, with depths along `-n`.
fn grey_zone_force(s: &SurfaceModel, m: &MasterSample3, k_task: f64, dx0: f64) -> bool {
    s.push_n(m.f_task) > k_task * (s.boundary_depth_m() - s.depth_m(m.x_task) - dx0)
}
