//! The slave-side controller as a pure core: model estimation (paper 2.2,
//! 4.1) and task execution (paper 2.5, 4.3), plus the slave sides of the
//! position-position and position-force baselines. No I/O, no clock: the
//! caller passes time, the newest (delayed) master task and the arm's
//! state, and gets the actuator force back. SI units, f64.
//!
//! Continuity: every change of control law (mode switch, removal offset,
//! link loss and recovery) is made bumpless: the new law starts with a force
//! offset equal to the previous tick's command minus its own output, faded
//! to zero over `t_switch` (half cosine), so the commanded force never
//! steps.
//!
//! Master link down (`SlaveInput::master == None`): position control at the
//! place where the link went down. When it comes back, the position command
//! glides from there to the task over `max(t_fade, |offset| /
//! link_recovery_speed)`.
//!
//! The model estimator runs in every architecture (its jumps are counted in
//! the baselines too); only model-mediated execution uses it.

use protocol::{Architecture, Force, Pos};

use crate::config::Config;
use crate::contact::{ContactDetector, ContactSettings};
use crate::selection::{Choice, ModelSelector};

pub use filter::Biquad;

/// Nominal control period, s (1 kHz).
pub const NOMINAL_DT: f64 = 1e-3;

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

/// Inputs of one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlaveInput {
    /// Time of this tick, s (recorded with jumps; the law uses `dt`).
    pub t: f64,
    /// Time since the previous tick, s (nominally 0.001).
    pub dt: f64,
    /// Newest master task after the delay line; `None` = master link down:
    /// the arm holds where it was when the link went down.
    pub master: Option<MasterSample>,
    /// Arm (tool) position and velocity, m and m/s.
    pub x_s: f64,
    pub v_s: f64,
    /// Wrist force sensor along `x`, N (push on the object > 0).
    pub f_sensor: f64,
}

/// A discrete model jump (paper 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Jump {
    /// An unknown object was found: `x_obj := x_s`.
    Detection,
    /// The expected object is gone: no object.
    Removal,
    /// The object's model changed structure, wall to spring (DESIGN.md
    /// section 11): a jump for the master, but the same object.
    Structure,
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

/// Outputs of one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlaveOutput {
    /// Actuator force command, N, clamped to `slave_force_limit`.
    pub f_cmd: f64,
    /// Slave model `x_obj`, m; `None` = no object.
    pub model: Option<f64>,
    /// Stiffness of the model, N/m, when it is a spring (DESIGN.md section
    /// 11); `None` = a wall (or no object).
    pub spring_k: Option<f64>,
    /// Newest online stiffness estimate, N/m (`model` = `spring` or `auto`).
    pub k_estimate: Option<f64>,
    /// Incremented (wrapping) on every jump.
    pub jump_epoch: u8,
    /// Force mode (paper 2.5 grey zone) this tick.
    pub force_mode: bool,
    /// Position command of the position law (task + offsets), m; in force
    /// mode the task position.
    pub x_cmd: f64,
    /// Low-passed sensor force `F_e` used by the detector and the force law.
    pub f_e_filtered: f64,
    /// Contact detector output (paper eq. 1).
    pub in_contact: bool,
    /// Jumps so far.
    pub detections: u32,
    pub removals: u32,
    /// Changes of model structure (wall to spring) so far.
    pub structure_changes: u32,
    /// The jump of this tick, if any.
    pub jump: Option<Jump>,
    /// The law in charge.
    pub mode: Mode,
}

/// Slave-side controller state.
#[derive(Debug, Clone)]
pub struct SlaveCore {
    p: Params,
    detector: ContactDetector,
    /// Time the removal condition has held without a break, s.
    free_for: f64,
    /// Time the present contact has lasted, s (0 out of contact).
    contact_for: f64,
    /// `(dt, 1 - exp(-lambda dt))` of the last tick (eq. 2 discretised).
    adjust_gain: (f64, f64),
    model: Option<f64>,
    /// Structure of the model and the spring estimate (DESIGN.md 11).
    selector: ModelSelector,
    jump_epoch: u8,
    detections: u32,
    removals: u32,
    structure_changes: u32,
    last_jump_t: Option<f64>,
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
    /// Last finite inputs, used when an input is not finite.
    last_x: f64,
    last_v: f64,
    last_f: f64,
}

#[derive(Debug, Clone, Copy)]
struct Params {
    architecture: Architecture,
    lambda: f64,
    removal_confirm: f64,
    redetect_confirm: f64,
    dx0: f64,
    k_task: f64,
    kp_s: f64,
    kv_s: f64,
    mass_ratio: f64,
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

impl SlaveCore {
    /// A core at rest: no object, position mode, epoch 0. `cfg` should have
    /// passed [`Config::validate`]; out-of-range values are still handled
    /// without panicking.
    pub fn new(cfg: &Config) -> Self {
        let p = Params {
            architecture: cfg.architecture,
            lambda: cfg.lambda(),
            removal_confirm: cfg.removal_confirm_ms * 1e-3,
            redetect_confirm: cfg.redetect_confirm_ms * 1e-3,
            dx0: cfg.dx0,
            k_task: cfg.k_task,
            kp_s: cfg.kp_s,
            kv_s: cfg.kv_s,
            mass_ratio: cfg.arm_mass / cfg.m_d,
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
        SlaveCore {
            p,
            detector: ContactDetector::new(ContactSettings {
                f_threshold: cfg.f_threshold,
                lpf_hz: cfg.force_lpf.then_some(cfg.force_lpf_hz),
                tool_mass: cfg.tool_mass,
                noise_sigmas: cfg.contact_noise_sigmas,
                release: cfg.contact_release,
                dt: NOMINAL_DT,
            }),
            free_for: 0.0,
            contact_for: 0.0,
            adjust_gain: (NOMINAL_DT, 1.0 - (-p.lambda * NOMINAL_DT).exp()),
            model: None,
            selector: ModelSelector::new(cfg),
            jump_epoch: 0,
            detections: 0,
            removals: 0,
            structure_changes: 0,
            last_jump_t: None,
            mode: Mode::Position,
            hold_pos: 0.0,
            pos_offset: Fade::ZERO,
            task_force_offset: Fade::ZERO,
            switch_offset: Fade::ZERO,
            last_cmd: None,
            last_x: 0.0,
            last_v: 0.0,
            last_f: 0.0,
        }
    }

    /// Current slave model, `None` = no object.
    pub fn model(&self) -> Option<f64> {
        self.model
    }

    /// Stiffness of the current model, N/m, when it is a spring.
    pub fn spring_k(&self) -> Option<f64> {
        self.model.and(self.selector.spring()).map(|e| e.k)
    }

    /// Current jump epoch.
    pub fn jump_epoch(&self) -> u8 {
        self.jump_epoch
    }

    /// Time (`SlaveInput::t`) of the latest jump.
    pub fn last_jump_t(&self) -> Option<f64> {
        self.last_jump_t
    }

    /// One control tick (1 kHz).
    pub fn step(&mut self, input: &SlaveInput) -> SlaveOutput {
        let dt = if input.dt.is_finite() && input.dt > 0.0 {
            input.dt.min(0.1)
        } else {
            NOMINAL_DT
        };
        // Inputs limited to what the wire can carry (+-134 m, m/s, kN).
        let (x_max, f_max) = (Pos::MAX.to_si(), Force::MAX.to_si());
        let x_s = finite_or(input.x_s, &mut self.last_x).clamp(-x_max, x_max);
        let v_s = finite_or(input.v_s, &mut self.last_v).clamp(-x_max, x_max);
        let f_sensor = finite_or(input.f_sensor, &mut self.last_f).clamp(-f_max, f_max);

        // Contact detector (paper eq. 1), see crate::contact.
        let contact = self.detector.step(dt, x_s, v_s, f_sensor);
        let (f_e, in_contact) = (contact.f_sensor_filtered, contact.in_contact);

        let firm = contact.f_contact >= contact.threshold;
        let jump = self.estimate(input.t, dt, x_s, (in_contact, firm), contact.x_onset);
        let jump = jump.or_else(|| self.select(input.t, dt, (x_s, v_s), firm, contact.f_contact));

        // A task that is not finite is treated like a silent link.
        let master = input.master.filter(|m| {
            m.x_task.is_finite() && m.f_task.is_finite() && m.x_m.is_finite() && m.v_m.is_finite()
        });
        let (mode, x_cmd, raw, jumped) = self.execute(master, jump, x_s, v_s, f_e);
        let f_cmd = self.hand_over(jumped || mode != self.mode, raw);
        self.mode = mode;

        self.pos_offset.advance(dt);
        self.task_force_offset.advance(dt);
        self.switch_offset.advance(dt);

        SlaveOutput {
            f_cmd,
            model: self.model,
            spring_k: self.spring_k(),
            k_estimate: self.selector.k_estimate(),
            jump_epoch: self.jump_epoch,
            force_mode: mode == Mode::Force,
            x_cmd,
            f_e_filtered: f_e,
            in_contact,
            detections: self.detections,
            removals: self.removals,
            structure_changes: self.structure_changes,
            jump,
            mode,
        }
    }

    /// Task execution (paper 2.5, 4.3 and the baselines of 5.2): the law in
    /// charge, its position command and its raw force, and whether a jump
    /// changed the law's terms this tick.
    fn execute(
        &mut self,
        master: Option<MasterSample>,
        jump: Option<Jump>,
        x_s: f64,
        v_s: f64,
        f_e: f64,
    ) -> (Mode, f64, f64, bool) {
        let mut jumped = false;
        let out = match master {
            None => {
                if self.mode != Mode::Hold {
                    self.hold_pos = x_s;
                    self.pos_offset = Fade::ZERO;
                }
                let f = self.p.kp_s * (self.hold_pos - x_s) - self.p.kv_s * v_s;
                (Mode::Hold, self.hold_pos, f)
            }
            Some(m) => {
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
                            jumped = true;
                            self.on_jump_task(j, &m, x_s, f_e);
                        }
                        let out = self.model_mediated(&m, x_s, v_s, f_e);
                        self.leave_spring(out, &m, x_s, v_s, f_e)
                    }
                    Architecture::PositionPosition => {
                        let x_cmd = m.x_m + self.pos_offset.value();
                        // Each side tracks the other's position (paper 5.2).
                        let f = self.p.kp_pp * (x_cmd - x_s) + self.p.kv_pp * (m.v_m - v_s);
                        (Mode::Position, x_cmd, f)
                    }
                    Architecture::PositionForce => {
                        let x_cmd = m.x_m + self.pos_offset.value();
                        let f = self.p.kp_s * (x_cmd - x_s) - self.p.kv_s * v_s;
                        (Mode::Position, x_cmd, f)
                    }
                }
            }
        };
        (out.0, out.1, out.2, jumped)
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

    /// Model estimation: continuous adjustment (paper eq. 2) and jumps
    /// (paper 4.1), with the jumps kept isolated (paper section 4):
    /// - a detection places the object where the contact began (`x_onset`);
    /// - only a new contact can be a detection: while one contact lasts the
    ///   object is the same, and the model follows it continuously even when
    ///   the arm, pressing through its compliant tool mount, is thrown back
    ///   more than `dx0`;
    /// - with a model in place, a new contact must last `redetect_confirm`
    ///   before it moves the model: the tool ringing on its mount after an
    ///   impact reads as a short contact;
    /// - the model follows the contact (eq. 2) only while the force is above
    ///   the entry threshold: inside the hysteresis band the contact is
    ///   kept, but a tool ringing after a release must not drag the model
    ///   along with an arm that moves on into free space;
    /// - a removal needs free space beyond the object for `removal_confirm`
    ///   without a break, so one dip of force during an impact rebound is
    ///   not taken for a removed object.
    fn estimate(
        &mut self,
        t: f64,
        dt: f64,
        x_s: f64,
        (in_contact, firm): (bool, bool),
        x_onset: f64,
    ) -> Option<Jump> {
        let dx0 = self.p.dx0;
        let confirm = if self.model.is_some() {
            self.p.redetect_confirm
        } else {
            0.0
        };
        let before = self.contact_for;
        self.contact_for = if in_contact { before + dt } else { 0.0 };
        // True on the one tick at which the present contact has lasted `confirm`.
        let new_contact = in_contact && before <= confirm && self.contact_for > confirm;
        let beyond = matches!(self.model, Some(x_obj) if !in_contact && x_s > x_obj + dx0);
        self.free_for = if beyond { self.free_for + dt } else { 0.0 };
        let jump = match (in_contact, self.model) {
            (true, None) => Some(Jump::Detection),
            (true, Some(x_obj)) if new_contact && x_s < x_obj - dx0 => Some(Jump::Detection),
            // A spring's surface is its estimate (see `select`), not eq. 2.
            (true, Some(_)) if self.selector.spring().is_some() => None,
            (true, Some(x_obj)) if firm => {
                if self.adjust_gain.0 != dt {
                    self.adjust_gain = (dt, 1.0 - (-self.p.lambda * dt).exp());
                }
                self.model = Some(x_obj + self.adjust_gain.1 * (x_s - x_obj));
                None
            }
            (false, Some(_)) if beyond && self.free_for >= self.p.removal_confirm => {
                Some(Jump::Removal)
            }
            _ => None,
        };
        match jump {
            Some(Jump::Detection) => {
                self.model = Some(x_onset);
                self.selector.on_detection(x_onset);
                self.detections = self.detections.wrapping_add(1);
            }
            Some(Jump::Removal) => {
                self.model = None;
                self.selector.on_removal();
                self.removals = self.removals.wrapping_add(1);
            }
            Some(Jump::Structure) | None => return None,
        }
        self.mark_jump(t);
        jump
    }

    fn mark_jump(&mut self, t: f64) {
        self.jump_epoch = self.jump_epoch.wrapping_add(1);
        self.last_jump_t = Some(t);
    }

    /// Model structure and spring estimate (DESIGN.md section 11): in firm
    /// contact the contact force and the arm position update the recursive
    /// least-squares estimate (Ljung and Soderstrom 1983, with forgetting),
    /// which chooses the structure once per object; while a spring, the
    /// model surface is the estimate's. Wall to spring is a jump.
    fn select(
        &mut self,
        t: f64,
        dt: f64,
        arm: (f64, f64),
        firm: bool,
        f_contact: f64,
    ) -> Option<Jump> {
        if !(firm && self.model.is_some()) {
            return None;
        }
        let choice = self.selector.update(arm, f_contact, dt);
        if let Some(e) = self.selector.spring() {
            self.model = Some(e.x_obj);
        }
        (choice == Choice::BecameSpring).then(|| {
            self.structure_changes = self.structure_changes.wrapping_add(1);
            self.mark_jump(t);
            Jump::Structure
        })
    }

    /// Task-execution measures at a jump (paper 4.3).
    fn on_jump_task(&mut self, jump: Jump, m: &MasterSample, x_s: f64, f_e: f64) {
        match jump {
            // The arm is dx0 past the old task position: command where it is
            // and fade back to the task.
            Jump::Removal => self.pos_offset = Fade::start(x_s - m.x_task, self.p.t_fade),
            // F_e is about F_threshold while F_task is still zero.
            Jump::Detection if self.p.detection_force_offset => {
                self.task_force_offset = Fade::start(f_e - m.f_task, self.p.t_fade)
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
    fn leave_spring(
        &mut self,
        out: (Mode, f64, f64),
        m: &MasterSample,
        x_s: f64,
        v_s: f64,
        f_e: f64,
    ) -> (Mode, f64, f64) {
        let leaving = self.mode == Mode::Force && out.0 == Mode::Position;
        if !(leaving && self.selector.spring().is_some()) {
            return out;
        }
        self.pos_offset = Fade::start(x_s - m.x_task, self.p.t_fade);
        self.model_mediated(m, x_s, v_s, f_e)
    }

    /// Model-mediated task execution (paper 2.5): grey-zone switch, position
    /// PD or natural admittance. The same grey zone serves a spring model:
    /// the master's task lies on the spring (`F_task` its force at
    /// `x_task`), so a task the model puts in contact is executed in force
    /// mode with that `F_task` (DESIGN.md section 11).
    fn model_mediated(&self, m: &MasterSample, x_s: f64, v_s: f64, f_e: f64) -> (Mode, f64, f64) {
        let p = &self.p;
        let force_mode = match self.model {
            Some(x_obj) => m.f_task > p.k_task * (x_obj - m.x_task - p.dx0),
            None => false,
        };
        if force_mode {
            let f_task = m.f_task + self.task_force_offset.value();
            let err = f_task - f_e;
            // m_d dv/dt + G_v v = F_task - F_e with the arm's mass M_s.
            let admittance = f_e + p.mass_ratio * (err - p.g_v * v_s);
            let friction = p.friction_force * (err / p.friction_width).tanh();
            (Mode::Force, m.x_task, admittance + friction)
        } else {
            let x_cmd = m.x_task + self.pos_offset.value();
            (Mode::Position, x_cmd, p.kp_s * (x_cmd - x_s) - p.kv_s * v_s)
        }
    }
}

fn finite_or(v: f64, last: &mut f64) -> f64 {
    if v.is_finite() {
        *last = v;
        v
    } else {
        *last
    }
}

/// A value that fades from `start` to zero along a half cosine (no step in
/// value or slope at the start).
#[derive(Debug, Clone, Copy)]
struct Fade {
    start: f64,
    elapsed: f64,
    duration: f64,
}

impl Fade {
    const ZERO: Fade = Fade {
        start: 0.0,
        elapsed: 0.0,
        duration: 1.0,
    };

    fn start(value: f64, duration: f64) -> Fade {
        Fade {
            start: if value.is_finite() { value } else { 0.0 },
            elapsed: 0.0,
            duration: duration.max(1e-6),
        }
    }

    fn value(&self) -> f64 {
        if self.elapsed >= self.duration {
            0.0
        } else {
            let u = self.elapsed / self.duration;
            self.start * 0.5 * (1.0 + (std::f64::consts::PI * u).cos())
        }
    }

    fn advance(&mut self, dt: f64) {
        if self.elapsed < self.duration {
            self.elapsed += dt;
        }
    }
}

/// Filters used by the core (and by hil-sim's metrics).
pub mod filter {
    /// Response of a [`Biquad`].
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    enum Pass {
        Low,
        High,
    }

    /// Second-order Butterworth IIR section (bilinear transform, direct
    /// form II transposed, `a0 = 1`), streaming ([`Biquad::filter`]) or
    /// over a whole record ([`Biquad::run`]).
    #[derive(Debug, Clone, Copy)]
    pub struct Biquad {
        pass: Pass,
        cutoff_hz: f64,
        dt: f64,
        b: [f64; 3],
        a: [f64; 2],
        z1: f64,
        z2: f64,
        primed: bool,
    }

    impl Biquad {
        /// Low-pass at `cutoff_hz` for sample period `dt`; the cut-off is
        /// kept below 0.45 of the sample rate.
        pub fn butterworth_lowpass(cutoff_hz: f64, dt: f64) -> Biquad {
            Self::new(Pass::Low, cutoff_hz, dt)
        }

        /// High-pass at `cutoff_hz` for sample period `dt`.
        pub fn butterworth_highpass(cutoff_hz: f64, dt: f64) -> Biquad {
            Self::new(Pass::High, cutoff_hz, dt)
        }

        fn new(pass: Pass, cutoff_hz: f64, dt: f64) -> Biquad {
            let mut b = Biquad {
                pass,
                cutoff_hz,
                dt,
                b: [1.0, 0.0, 0.0],
                a: [0.0, 0.0],
                z1: 0.0,
                z2: 0.0,
                primed: false,
            };
            b.design(dt);
            b
        }

        fn design(&mut self, dt: f64) {
            self.dt = dt;
            let fc = self.cutoff_hz.clamp(1e-6, 0.45 / dt);
            let k = (std::f64::consts::PI * fc * dt).tan();
            let sq2 = std::f64::consts::SQRT_2;
            let norm = 1.0 / (1.0 + sq2 * k + k * k);
            self.b = match self.pass {
                Pass::Low => {
                    let b0 = k * k * norm;
                    [b0, 2.0 * b0, b0]
                }
                Pass::High => [norm, -2.0 * norm, norm],
            };
            self.a = [2.0 * (k * k - 1.0) * norm, (1.0 - sq2 * k + k * k) * norm];
        }

        /// Steady state of a constant input `x0`, so the first samples
        /// carry no start-up transient.
        fn prime(&mut self, x0: f64) {
            let ([b0, b1, b2], [a1, a2]) = (self.b, self.a);
            let y0 = (b0 + b1 + b2) / (1.0 + a1 + a2) * x0;
            self.z2 = b2 * x0 - a2 * y0;
            self.z1 = b1 * x0 - a1 * y0 + self.z2;
            self.primed = true;
        }

        /// Forget the past: the next sample primes the filter again.
        pub fn reset(&mut self) {
            self.primed = false;
            self.z1 = 0.0;
            self.z2 = 0.0;
        }

        /// Filter one sample taken `dt` after the previous one. The first
        /// sample sets the filter to steady state at that value.
        pub fn filter(&mut self, x: f64, dt: f64) -> f64 {
            if (dt - self.dt).abs() > 1e-3 * self.dt {
                self.design(dt);
            }
            self.step(x)
        }

        /// One sample at the period of the design; the first primes.
        #[inline]
        fn step(&mut self, x: f64) -> f64 {
            if !self.primed {
                self.prime(x);
            }
            let ([b0, b1, b2], [a1, a2]) = (self.b, self.a);
            let y = b0 * x + self.z1;
            self.z1 = b1 * x - a1 * y + self.z2;
            self.z2 = b2 * x - a2 * y;
            y
        }

        /// Filter a whole record sampled every `dt` of the design, from a
        /// fresh state primed at its first sample (no period check per
        /// sample: the record's period is the design's).
        pub fn run(&self, x: &[f64]) -> Vec<f64> {
            let mut f = *self;
            f.primed = false;
            x.iter().map(|&v| f.step(v)).collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn input(x_s: f64, f_sensor: f64, master: Option<MasterSample>) -> SlaveInput {
        SlaveInput {
            t: 0.0,
            dt: NOMINAL_DT,
            master,
            x_s,
            v_s: 0.0,
            f_sensor,
        }
    }

    #[test]
    fn butterworth_has_unit_dc_gain_and_minus_3_db_at_cutoff() {
        for (f, want) in [(0.0, 1.0), (50.0, std::f64::consts::FRAC_1_SQRT_2)] {
            let mut lp = Biquad::butterworth_lowpass(50.0, NOMINAL_DT);
            let w = 2.0 * std::f64::consts::PI * f;
            let mut peak: f64 = 0.0;
            for i in 0..4000 {
                let t = i as f64 * NOMINAL_DT;
                let y = lp.filter((w * t).cos(), NOMINAL_DT);
                if i > 2000 {
                    peak = peak.max(y.abs());
                }
            }
            assert!((peak - want).abs() < 0.01, "{f} Hz: {peak}");
        }
    }

    #[test]
    fn command_is_clamped_to_the_slave_force_limit() {
        let cfg = Config::default();
        let mut core = SlaveCore::new(&cfg);
        let far = MasterSample {
            x_task: 10.0,
            ..Default::default()
        };
        let out = core.step(&input(0.0, 0.0, Some(far)));
        assert_eq!(out.f_cmd, cfg.slave_force_limit);
    }

    #[test]
    fn a_saturated_command_is_handed_over_without_windup() {
        // Saturated toward a task 10 m away, then the link drops: the hold
        // law starts at the limit and the hand-over fades from there.
        let cfg = Config::default();
        let mut core = SlaveCore::new(&cfg);
        let far = MasterSample {
            x_task: 10.0,
            ..Default::default()
        };
        for _ in 0..10 {
            core.step(&input(0.0, 0.0, Some(far)));
        }
        let mut prev = cfg.slave_force_limit;
        let bound = cfg.slave_force_limit * std::f64::consts::FRAC_PI_2 * NOMINAL_DT / cfg.t_switch;
        for i in 0..100 {
            let out = core.step(&input(0.0, 0.0, None));
            if i == 0 {
                assert_eq!(out.f_cmd, prev);
            }
            assert!(
                (out.f_cmd - prev).abs() <= bound + 1e-9,
                "tick {i}: {prev} -> {}",
                out.f_cmd
            );
            prev = out.f_cmd;
        }
        assert!(prev.abs() < 1e-9, "held at rest: {prev}");
    }

    #[test]
    fn jump_epoch_wraps() {
        let mut core = SlaveCore::new(&Config::default());
        // Alternate hard contact far behind the model (detection) and free
        // space far ahead of it (removal): one jump per phase.
        for k in 0..300u32 {
            let x = if k % 2 == 0 { 0.0 } else { 1.0 };
            let f = if k % 2 == 0 { 50.0 } else { 0.0 };
            // The arm arrives, then the force begins (contact onset is
            // where the force rose) or stays away long enough for a removal.
            for i in 0..40 {
                core.step(&input(x, if i < 10 { 0.0 } else { f }, None));
            }
        }
        assert_eq!(core.jump_epoch(), (300u32 % 256) as u8);
    }

    #[test]
    fn a_soft_object_becomes_a_spring_in_one_jump_and_keeps_its_detection_count() {
        use crate::config::ModelChoice;
        let cfg = Config {
            model: ModelChoice::Spring,
            ..Config::default()
        };
        let mut core = SlaveCore::new(&cfg);
        // Free approach, then a 600 N/m object at 30 mm (behind the 10 kN/m
        // mount) pressed 0-15 mm deep at 1 Hz, the task following the arm.
        let (k, mount, surface) = (600.0, cfg.tool_mount_stiffness, 0.03);
        let mut last = SlaveOutput::default();
        let mut epochs = Vec::new();
        for n in 0..3000 {
            let t = n as f64 * NOMINAL_DT;
            let tool = surface - 0.01 + 0.0125 * (1.0 - (std::f64::consts::PI * t).cos());
            let f = k * (tool - surface).max(0.0);
            let v = 0.0125 * std::f64::consts::PI * (std::f64::consts::PI * t).sin();
            let x_s = tool + f / mount;
            let m = MasterSample {
                x_task: x_s,
                f_task: f,
                x_m: x_s,
                v_m: v,
            };
            last = core.step(&SlaveInput {
                t,
                dt: NOMINAL_DT,
                master: Some(m),
                x_s,
                v_s: v,
                f_sensor: f,
            });
            if last.jump.is_some() {
                epochs.push((last.jump, last.jump_epoch));
            }
        }
        assert_eq!(
            epochs,
            vec![(Some(Jump::Detection), 1), (Some(Jump::Structure), 2)]
        );
        assert_eq!((last.detections, last.structure_changes), (1, 1));
        let k_model = last.spring_k.expect("a spring");
        assert!((k_model / k - 1.0).abs() < 0.05, "{k_model}");
        let x_obj = last.model.expect("an object");
        assert!((x_obj - surface).abs() < 5e-4, "{x_obj}");
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e3..1e3f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(1e300),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn any_input_gives_a_finite_bounded_command(
            seq in proptest::collection::vec(
                (any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any::<bool>()),
                1..60,
            )
        ) {
            let cfg = Config::default();
            let mut core = SlaveCore::new(&cfg);
            for (dt, x, v, f, xt, ft, link) in seq {
                let out = core.step(&SlaveInput {
                    t: 0.0,
                    dt,
                    master: link.then_some(MasterSample { x_task: xt, f_task: ft, x_m: xt, v_m: v }),
                    x_s: x,
                    v_s: v,
                    f_sensor: f,
                });
                prop_assert!(out.f_cmd.is_finite());
                prop_assert!(out.f_cmd.abs() <= cfg.slave_force_limit);
                prop_assert!(out.x_cmd.is_finite() && out.f_e_filtered.is_finite());
                prop_assert!(out.model.is_none_or(f64::is_finite));
            }
        }
    }
}
