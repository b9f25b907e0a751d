//! The pure master control core: one [`MasterCore::tick`] per millisecond.
//!
//! Per tick ([`MasterCore::tick`] is this pipeline, one module per part):
//! kinematics ([`measure`]) -> the newest host packet and the link watchdog
//! ([`session`], [`watchdog`]) -> each surface rendered through its model
//! jumps along its normal (paper section 4.2, [`jump`]) with passive
//! spring updates ([`stiffness`]) -> the 3-D haptic proxy over them (paper
//! eq. 4; a spring of stiffness `k <= Kp_m` puts its plane at its
//! deformed surface) ([`surfaces`]) -> its force or a baseline coupling,
//! and the task (paper 2.4) ([`render`]) -> session fades, the force limit
//! on the vector and, in the 1-D special case, centering of the two other
//! axes ([`force`]) -> `J^T` -> torque limit -> the outgoing packet
//! ([`packet`]).
//!
//! The model, the task and the wire are in the task frame: the device
//! frame turned so that its `x` is the configured axis (`BoardConfig::axis`,
//! [`Axis::to_task`]). The paper's 1-DOF model is one surface with the
//! normal `-x` and renders exactly as along that axis.
//!
//! Units inside: nm, um/s, uN, uNm (see [`crate::fixed`]). Every gain and
//! time is converted to these units once, in [`MasterCore::new`] and when a
//! `Hello` opens a session; the tick only multiplies, shifts and compares.
//!
//! # Receiving
//! Packets reach the core either through [`TickInput::rx`] (one per tick)
//! or through [`MasterCore::receive`] (any number, in arrival order, before
//! the tick; this is what the board adapter, `Board`, does). A handshake is
//! answered at once; of the `HostToMaster` packets only the newest in-order
//! one is applied, at the next tick, after the encoders are read. A model
//! jump is recognised by a change of `jump_epoch` (or, defensively, of the
//! model structure: no object, wall, spring); several jumps between two
//! ticks render as one.
//!
//! # Sessions
//! Until a `Hello` with our protocol version is accepted the core commands
//! zero torque and sends nothing but answers. A `Hello` (first or re-sent
//! after a host restart) opens a new session: parameters from the `Hello`,
//! model `NoObject`, sequence numbers restart. A new session never steps
//! the force: the force commanded at the switch (`f_carry`) fades out
//! linearly over the new session's carry fade, while the new session's
//! force fades in over the watchdog fade from its first `HostToMaster` (the
//! watchdog ramp below starts at 0 in a new session). If the old session rendered a model,
//! the fading push is also capped by the old wall, `Kp_m,old (x_proxy,old -
//! x_m)`: a hand that backs off the old contact point feels nothing, as in
//! a removal (paper 4.2), instead of being pushed by a frozen force. The
//! centering spring fades in over the centering fade at the first session
//! (and after a safe state). The five fades (these three, the removal of
//! paper 4.2 and a spring's stiffness decrease) each have their own name in
//! [`params`]; the handshake's `t_fade` sets all of them.
//!
//! # Watchdog
//! `watchdog` without a valid `HostToMaster` trips the watchdog: the
//! architecture's force fades to zero over the watchdog fade (the model
//! stays as it was). When packets resume it fades back in over the same
//! fade, starting from
//! wherever the fade out had got to, so neither edge steps the force.
//!
//! # Safe state
//! A handshake with another protocol version (`FrameError::VersionMismatch`
//! from the decoder, or a `Hello` whose version differs) closes the session
//! and commands zero torque at once (motors off), answers
//! `HelloAck{accepted: false}` and `Status{VersionMismatch, detail: peer
//! version}`, then `Status{SafeState}` once a second. Only a `Hello` with
//! our version leaves the safe state.

mod force;
mod jump;
mod measure;
mod packet;
mod params;
mod render;
mod session;
mod stiffness;
mod surfaces;
mod telemetry;
mod watchdog;

pub use jump::{jump_start, JumpStart};
pub use session::FIRMWARE_VERSION;
pub use surfaces::{MAX_SURFACES, NORMAL_JUMP_COS_Q30};
pub use telemetry::{Space, Telemetry};

use crate::config::{Axis, BoardConfig};
use crate::fixed::{limit, scale_q30};
use crate::kinematics::Kinematics;
use crate::spatial::Nm3;
use force::{Carry, Centering, ForceLimit};
use measure::Measurement;
use packet::{Outgoing, TaskReport};
use params::SessionParams;
use protocol::frame::FrameError;
use protocol::{
    Architecture, Feedback, MasterParams, Model, Packet, StatusCode, Structure, PROTOCOL_VERSION,
};
use render::{architecture_force_un, task_force_un, SlaveFeedback};
use session::{hello_ack, Session};
use surfaces::{SlotIn, SurfaceIn, Surfaces};
use watchdog::{LinkEvent, LinkWatchdog};

/// The slots of a received model, as the renderer takes them (nm).
fn slots(m: &Model) -> [SlotIn; 3] {
    m.slots.map(|s| SlotIn {
        epoch: s.epoch,
        surface: s.surface.map(|f| SurfaceIn {
            normal_q14: f.normal.q14(),
            offset_nm: f.offset.raw().saturating_mul(1000),
            k_n_per_m: match f.structure {
                Structure::Wall => None,
                Structure::Spring { k } => Some(k.raw()),
            },
        }),
    })
}

/// Inputs of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickInput {
    /// Board clock, us (wraps).
    pub now_us: u32,
    /// Joint encoder counts.
    pub encoders: [i32; 3],
    /// A packet (or refused frame) that arrived since the last tick.
    pub rx: Option<Result<Packet, FrameError>>,
}

/// Outputs of one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickOutput {
    /// Joint torque commands, uNm, within the configured torque limits.
    pub torques: [i32; 3],
    /// The packet to send this tick.
    pub tx: Option<Packet>,
}

/// What the last tick rendered (telemetry, and the force a new session
/// carries over).
#[derive(Debug, Clone, Copy)]
struct Shown {
    proxy_nm: [i32; 3],
    f_task_un: [i32; 3],
    /// The architecture's force after fades and limit (without centering), uN.
    f_m_un: [i32; 3],
    torques_unm: [i32; 3],
}

/// The master-side controller of the paper (sections 2.3, 2.4, 4.2).
#[derive(Debug, Clone)]
pub struct MasterCore<K: Kinematics> {
    kin: K,
    /// The axis that renders the model (an enum, so indexing with it
    /// needs no bounds check).
    axis: Axis,
    /// Tip position at encoder counts 0, nm.
    home_nm: [i32; 3],
    torque_limit_unm: [i32; 3],
    board_f_max_un: i32,
    device_id: u32,
    meas: Measurement,
    session: Session,
    watchdog: LinkWatchdog,
    surfaces: Surfaces,
    slave_feedback: SlaveFeedback,
    carry: Option<Carry>,
    force_limit: ForceLimit,
    centering: Centering,
    out: Outgoing,
    shown: Shown,
}

impl<K: Kinematics> MasterCore<K> {
    /// A core for the device `cfg` with kinematics `kin`; no session yet.
    pub fn new(cfg: &BoardConfig, mut kin: K) -> Self {
        let home_nm = kin.forward([0; 3]);
        let axis = cfg.axis;
        let (k_center_q16, b_center_q16) = cfg.centering_q16();
        let mut torque_limit_unm = [0i32; 3];
        for (t, &l) in torque_limit_unm
            .iter_mut()
            .zip(cfg.torque_limits_unm().iter())
        {
            *t = l.min(i32::MAX as u32) as i32;
        }
        Self {
            kin,
            axis,
            home_nm,
            torque_limit_unm,
            board_f_max_un: cfg.force_limit_un(),
            device_id: cfg.device_id,
            meas: Measurement::new(),
            session: Session::new(),
            watchdog: LinkWatchdog::new(0),
            surfaces: Surfaces::new(),
            slave_feedback: SlaveFeedback::at(0),
            carry: None,
            force_limit: ForceLimit::new(),
            centering: Centering::new(axis, home_nm, k_center_q16, b_center_q16),
            out: Outgoing::new(),
            shown: Shown {
                proxy_nm: [0; 3],
                f_task_un: [0; 3],
                f_m_un: [0; 3],
                torques_unm: [0; 3],
            },
        }
    }

    /// Joint torque limits, uNm (`BoardConfig::torque_limit`, converted).
    pub fn torque_limits_unm(&self) -> [u32; 3] {
        let mut l = [0u32; 3];
        for (l, &t) in l.iter_mut().zip(self.torque_limit_unm.iter()) {
            *l = t.unsigned_abs();
        }
        l
    }

    /// The kinematics (for example to read its configuration).
    pub fn kinematics(&self) -> &K {
        &self.kin
    }

    /// Take one received packet or refused frame (see the module docs).
    pub fn receive(&mut self, now_us: u32, rx: Result<Packet, FrameError>) {
        match rx {
            Err(FrameError::VersionMismatch { got }) => self.enter_safe(now_us, got),
            // Other refused frames are counted by the decoder; the watchdog
            // covers a link that only delivers garbage.
            Err(_) => {}
            Ok(Packet::Hello(h)) if h.version != PROTOCOL_VERSION => {
                self.enter_safe(now_us, h.version)
            }
            Ok(Packet::Hello(h)) => self.open_session(now_us, h.architecture, &h.params),
            Ok(Packet::HostToMaster(h)) => {
                if self.session.receive(now_us, h) {
                    self.watchdog.heard(now_us);
                }
            }
            Ok(_) => {}
        }
    }

    /// One control period.
    pub fn tick(&mut self, input: &TickInput) -> TickOutput {
        let now = input.now_us;
        if let Some(rx) = input.rx {
            self.receive(now, rx);
        }
        self.meas.update(&mut self.kin, now, input.encoders);
        let Some(params) = self.session.params() else {
            return self.idle(now);
        };
        let x_m = self.x_m3_nm();
        self.apply_host(now, x_m, &params);
        let contact = self.surfaces.render(now, x_m, &params);
        let f_model = contact.force_un(params.kp_m_q16);
        let v_m = self.axis.to_task(self.meas.v_um_s);
        let fb = &self.slave_feedback;
        let f_arch = architecture_force_un(&params, f_model, x_m.0[0], v_m[0], fb);
        let gain = self.watchdog.gain_q30(now, params.watchdog_fade());
        let f_task = task_force_un(&params, f_model, gain);
        let f_m = self.limited_force_un(now, x_m, f_arch.map(|c| scale_q30(c, gain)), &params);
        let f = self.centering.forces_un(
            now,
            params.centering_fade(),
            self.axis.from_task(f_m),
            params.f_max_un,
            &self.meas,
        );
        let torques = self.joint_torques_unm(f);
        self.shown = Shown {
            proxy_nm: contact.proxy.0,
            f_task_un: f_task,
            f_m_un: f_m,
            torques_unm: torques,
        };
        let report = TaskReport {
            x_task_nm: contact.proxy.0,
            f_task_un: f_task,
            x_m_nm: x_m.0,
            v_m_um_s: v_m,
            arch: params.arch,
        };
        TickOutput {
            torques,
            tx: Some(self.out.next(now, &report)),
        }
    }

    /// No session: zero torque, only answers (and the safe state's status).
    #[cold]
    #[inline(never)]
    fn idle(&mut self, now_us: u32) -> TickOutput {
        self.shown = Shown {
            proxy_nm: self.x_m3_nm().0,
            f_task_un: [0; 3],
            f_m_un: [0; 3],
            torques_unm: [0; 3],
        };
        if self.session.safe_status_due(now_us) {
            self.out.status(StatusCode::SafeState, 0);
        }
        TickOutput {
            torques: [0; 3],
            tx: self.out.pop_event(),
        }
    }

    /// The hand relative to home, nm, in the task frame (`x` along the
    /// configured axis, see [`Axis::to_task`]).
    fn x_m3_nm(&self) -> Nm3 {
        let d = [0, 1, 2].map(|i| self.meas.p_nm[i].saturating_sub(self.home_nm[i]));
        Nm3(self.axis.to_task(d))
    }

    /// Applies the newest host packet (slave feedback, and the model of paper
    /// eq. 3 through the jump renderer) and runs the watchdog.
    fn apply_host(&mut self, now_us: u32, x_m: Nm3, p: &SessionParams) {
        let applied = match self.session.take_pending() {
            Some(h) => {
                match h.feedback {
                    Feedback::Model(m) => self.surfaces.receive(now_us, x_m, &slots(&m), p),
                    Feedback::Slave { x_s, v_s, f_e } => {
                        self.slave_feedback = SlaveFeedback::from_wire(&x_s, &v_s, &f_e)
                    }
                }
                true
            }
            None => false,
        };
        match self
            .watchdog
            .on_tick(now_us, applied, p.watchdog_us, p.watchdog_fade())
        {
            LinkEvent::None => {}
            LinkEvent::Recovered => {
                self.out.status(StatusCode::LinkRecovered, 0);
                let gain = self.watchdog.gain_q30(now_us, p.watchdog_fade());
                if self.surfaces.reintroduce_at_hand(now_us, x_m, gain, p) {
                    self.watchdog.restore_full(now_us);
                }
            }
            LinkEvent::TimedOut => self
                .out
                .status(StatusCode::WatchdogTimeout, p.watchdog_us / 1000),
        }
    }

    /// The faded architecture force plus a closed session's fading force,
    /// within the force limit (scaled, direction kept).
    fn limited_force_un(
        &mut self,
        now_us: u32,
        x_m: Nm3,
        f_un: [i32; 3],
        p: &SessionParams,
    ) -> [i32; 3] {
        let mut f = f_un;
        if let Some(c) = self.carry {
            let (f_carry, done) = c.force_un(now_us, x_m.0, p.carry_fade());
            for (fi, ci) in f.iter_mut().zip(f_carry) {
                *fi = fi.saturating_add(ci);
            }
            if done {
                self.carry = None;
            }
        }
        let (f, status) = self.force_limit.apply(now_us, f, p.f_max_un);
        if let Some(detail) = status {
            self.out.status(StatusCode::ForceLimit, detail);
        }
        f
    }

    /// `J^T` and the torque limit.
    fn joint_torques_unm(&self, f_un: [i32; 3]) -> [i32; 3] {
        let mut tq = self.kin.jt(f_un);
        for (t, &l) in tq.iter_mut().zip(self.torque_limit_unm.iter()) {
            *t = limit(*t, l);
        }
        tq
    }

    /// Model `NoObject`, slave at the hand.
    fn reset_model(&mut self) {
        self.surfaces = Surfaces::new();
        self.slave_feedback = SlaveFeedback::at(self.x_m3_nm().0[0]);
    }

    #[cold]
    #[inline(never)]
    fn enter_safe(&mut self, now_us: u32, got: u16) {
        self.session.enter_safe(now_us);
        self.centering.stop();
        self.carry = None;
        self.reset_model();
        self.out.clear_events();
        self.out.push(hello_ack(self.device_id, false));
        self.out.status(StatusCode::VersionMismatch, got as u32);
    }

    #[cold]
    #[inline(never)]
    fn open_session(&mut self, now_us: u32, arch: Architecture, p: &MasterParams) {
        let params = SessionParams::from_hello(arch, p, self.board_f_max_un);
        // Whatever was commanded fades out over the new session's carry fade.
        self.carry = match self.session.params() {
            Some(old) if self.shown.f_m_un != [0; 3] => Some(Carry::new(
                self.shown.f_m_un,
                now_us,
                old.model_mediated()
                    .then_some((self.shown.proxy_nm, old.kp_m_q16)),
            )),
            _ => None,
        };
        self.centering.start(now_us);
        self.session.open(params);
        self.out.restart_seq();
        self.watchdog.restart(now_us);
        self.reset_model();
        self.out.push(hello_ack(self.device_id, true));
    }

    /// Current state for logs and tests.
    pub fn telemetry(&self) -> Telemetry {
        let (rx_applied, rx_dropped, rx_lost) = self.session.rx_counters();
        let params = self.session.params();
        let x_m3 = self.x_m3_nm().0;
        let x_m = x_m3[0];
        Telemetry {
            x_m_nm: x_m,
            v_m_um_s: self.axis.to_task(self.meas.v_um_s)[0],
            f_m_un: self.shown.f_m_un[0],
            x_proxy_nm: self.shown.proxy_nm[0],
            x_obj_nm: self.surfaces.rendered_nm(0),
            f_task_un: self.shown.f_task_un[0],
            torques_unm: self.shown.torques_unm,
            watchdog: self.watchdog.tripped(),
            safe: self.session.safe(),
            rtt_us: self.session.rtt_us(),
            session: params.is_some(),
            architecture: params.map_or(Architecture::ModelMediated, |p| p.arch),
            transition: self.surfaces.in_transition(),
            k_model_q16: params.and_then(|p| self.surfaces.rendered_spring_k_q16(0, p.kp_m_q16)),
            space: Space {
                x_m_nm: x_m3,
                x_proxy_nm: self.shown.proxy_nm,
                f_m_un: self.shown.f_m_un,
                f_task_un: self.shown.f_task_un,
            },
            rx_applied,
            rx_dropped,
            rx_lost,
        }
    }
}
