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
//! Master link down (no task): position control at the place where the
//! link went down. When it comes back, the position command glides from
//! there to the task over `max(t_fade, |offset| / link_recovery_speed)`.

use protocol::Architecture;

use crate::config::Config;
use crate::estimator::Jump;
use crate::fade::Fade;
use crate::model::ObjectModel;
use crate::shaper::Shaper;

/// The master's task as it arrives at the slave, after the delay line.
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

/// Which law produced the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Position control (model-mediated position mode or a baseline).
    #[default]
    Position,
    /// Natural-admittance force control (model-mediated only).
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
    /// arm's limits), m; in force mode the task position.
    pub x_cmd: f64,
    /// Actuator force, N, clamped to `slave_force_limit`.
    pub f_cmd: f64,
}

/// The arm's state as the laws see it: position m, velocity m/s, low-passed
/// sensor force `F_e` N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    pub x_s: f64,
    pub v_s: f64,
    pub f_e: f64,
}

/// A law's choice before the hand-over: mode, position command m, raw
/// force N.
type Law = (Mode, f64, f64);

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
    hold_pos: f64,
    /// Added to the position command (removal, link recovery; paper 4.3).
    pos_offset: Fade,
    /// Added to `F_task` in the force law (detection, paper 4.3).
    task_force_offset: Fade,
    /// Bumpless-transfer force offset.
    switch_offset: Fade,
    /// Previous command; `None` before the first tick.
    last_cmd: Option<f64>,
    /// The position command within the arm's speed and acceleration.
    shaper: Shaper,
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
            hold_pos: 0.0,
            pos_offset: Fade::ZERO,
            task_force_offset: Fade::ZERO,
            switch_offset: Fade::ZERO,
            last_cmd: None,
            shaper: Shaper::new(cfg.max_speed, cfg.max_accel),
            shaping: false,
        }
    }

    /// One tick of `dt` s: the task (`None` = master link down), the model
    /// and the jump of this tick, and the arm.
    pub fn step(
        &mut self,
        dt: f64,
        master: Option<MasterSample>,
        (model, jump): (ObjectModel, Option<Jump>),
        arm: Arm,
    ) -> Command {
        let (law, jumped) = self.execute(master, model, jump, arm);
        let was_shaping = self.shaping;
        let law = self.shape(dt, law, arm);
        let reshaped = self.shaping != was_shaping;
        let f_cmd = self.hand_over(jumped || reshaped || law.0 != self.mode, law.2);
        self.mode = law.0;
        self.pos_offset.advance(dt);
        self.task_force_offset.advance(dt);
        self.switch_offset.advance(dt);
        Command {
            mode: law.0,
            x_cmd: law.1,
            f_cmd,
        }
    }

    /// The law in charge, and whether a jump changed its terms this tick.
    fn execute(
        &mut self,
        master: Option<MasterSample>,
        model: ObjectModel,
        jump: Option<Jump>,
        arm: Arm,
    ) -> (Law, bool) {
        let Some(m) = master else {
            if self.mode != Mode::Hold {
                self.hold_pos = arm.x_s;
                self.pos_offset = Fade::ZERO;
            }
            let f = self.position_law(self.hold_pos, arm);
            return ((Mode::Hold, self.hold_pos, f), false);
        };
        if self.mode == Mode::Hold {
            // Link back: start from the held place, fade to the task.
            let base = match self.p.architecture {
                Architecture::ModelMediated => m.x_task,
                _ => m.x_m,
            };
            let offset = self.hold_pos - base;
            let glide = self.p.t_fade.max(offset.abs() / self.p.recovery_speed);
            self.pos_offset = Fade::start(offset, glide);
        }
        match self.p.architecture {
            Architecture::ModelMediated => {
                if let Some(j) = jump {
                    self.on_jump(j, &m, arm);
                }
                let law = self.model_mediated(&m, model, arm);
                (self.leave_spring(law, &m, model, arm), jump.is_some())
            }
            Architecture::PositionPosition => {
                let x_cmd = m.x_m + self.pos_offset.value();
                // Each side tracks the other's position (paper 5.2).
                let f = self.p.kp_pp * (x_cmd - arm.x_s) + self.p.kv_pp * (m.v_m - arm.v_s);
                ((Mode::Position, x_cmd, f), false)
            }
            Architecture::PositionForce => {
                let x_cmd = m.x_m + self.pos_offset.value();
                (
                    (Mode::Position, x_cmd, self.position_law(x_cmd, arm)),
                    false,
                )
            }
        }
    }

    /// Bumpless transfer: after a change of law, start the new one where the
    /// old command was (the clamped one, so a saturated law hands over no
    /// windup) and fade the difference; then clamp to the force limit.
    fn hand_over(&mut self, discontinuity: bool, raw: f64) -> f64 {
        if discontinuity {
            if let Some(prev) = self.last_cmd {
                self.switch_offset = Fade::start(prev - raw, self.p.t_switch);
            }
        }
        let raw = raw + self.switch_offset.value();
        let f_cmd = if raw.is_finite() {
            raw.clamp(-self.p.force_limit, self.p.force_limit)
        } else {
            self.last_cmd.unwrap_or(0.0)
        };
        self.last_cmd = Some(f_cmd);
        f_cmd
    }

    /// Task-execution measures at a jump (paper 4.3).
    fn on_jump(&mut self, jump: Jump, m: &MasterSample, arm: Arm) {
        match jump {
            // The arm is dx0 past the old task position: command where it is
            // and fade back to the task.
            Jump::Removal => self.pos_offset = Fade::start(arm.x_s - m.x_task, self.p.t_fade),
            // F_e is about F_threshold while F_task is still zero.
            Jump::Detection if self.p.detection_force_offset => {
                self.task_force_offset = Fade::start(arm.f_e - m.f_task, self.p.t_fade)
            }
            Jump::Detection | Jump::Structure => {}
        }
    }

    /// Leaving force mode on a spring: the arm is still as deep in the
    /// object as the force it pushed with, while the hand has left the
    /// spring (it may be centimetres out on a soft object); as at a removal
    /// (paper 4.3) the position command starts where the arm is and fades
    /// to the task over `t_fade`, instead of a PD step that saturates the
    /// actuator. A wall keeps the paper's behaviour.
    fn leave_spring(&mut self, law: Law, m: &MasterSample, model: ObjectModel, arm: Arm) -> Law {
        let leaving = self.mode == Mode::Force && law.0 == Mode::Position;
        if !(leaving && model.k_obj().is_some()) {
            return law;
        }
        self.pos_offset = Fade::start(arm.x_s - m.x_task, self.p.t_fade);
        self.model_mediated(m, model, arm)
    }

    /// Model-mediated task execution (paper 2.5): grey-zone switch, position
    /// PD or natural admittance. The same grey zone serves a spring model:
    /// the master's task lies on the spring (`F_task` its force at
    /// `x_task`), so a task the model puts in contact is executed in force
    /// mode with that `F_task`.
    fn model_mediated(&self, m: &MasterSample, model: ObjectModel, arm: Arm) -> Law {
        let p = &self.p;
        let force_mode = match model.x_obj() {
            Some(x_obj) => m.f_task > p.k_task * (x_obj - m.x_task - p.dx0),
            None => false,
        };
        if force_mode {
            let f_task = m.f_task + self.task_force_offset.value();
            let err = f_task - arm.f_e;
            // m_d dv/dt + G_v v = F_task - F_e with the arm's mass M_s.
            let admittance = arm.f_e + p.mass_ratio * (err - p.g_v * arm.v_s);
            let friction = p.friction_force * (err / p.friction_width).tanh();
            (Mode::Force, m.x_task, admittance + friction)
        } else {
            let x_cmd = m.x_task + self.pos_offset.value();
            (Mode::Position, x_cmd, self.position_law(x_cmd, arm))
        }
    }

    /// The slave's position PD, N: `Kp_s (x_cmd - x_s) - Kv_s v_s`.
    fn position_law(&self, x_cmd: f64, arm: Arm) -> f64 {
        self.p.kp_s * (x_cmd - arm.x_s) - self.p.kv_s * arm.v_s
    }

    /// The position command within the arm's speed and acceleration (the
    /// model-mediated position law); any other law resets the shaper, so
    /// the next position law starts from its own command. Held back, the
    /// command is followed with its feedforward.
    fn shape(&mut self, dt: f64, law: Law, arm: Arm) -> Law {
        let shaped = law.0 == Mode::Position && self.p.architecture == Architecture::ModelMediated;
        // A fading offset (removal, leaving a spring, link recovery, paper
        // 4.3) already starts where the arm is and moves it smoothly.
        let fading = self.pos_offset.value() != 0.0;
        if !shaped || fading {
            self.shaper.reset();
            self.shaping = false;
            return law;
        }
        let Some(s) = self.shaper.step(dt, law.1, (arm.x_s, arm.v_s)) else {
            self.shaping = false;
            return law;
        };
        self.shaping = true;
        let f = self.position_law(s.x, arm) + self.p.kv_s * s.v + self.p.arm_mass * s.a;
        (law.0, s.x, f)
    }
}
