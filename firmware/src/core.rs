//! The pure master control core: one [`MasterCore::tick`] per millisecond.
//!
//! Per tick: kinematics -> model rendering (haptic proxy, paper eq. 4, and
//! the jump rendering of paper section 4.2) or a baseline coupling -> link
//! watchdog and session fades -> force limit -> centering of the two other
//! axes -> `J^T` -> torque limit -> the outgoing packet (task, paper 2.4).
//!
//! Units inside: nm, um/s, uN, uNm (see [`crate::fixed`]). Every gain and
//! time is converted to these units once, in [`MasterCore::new`] and when a
//! `Hello` opens a session; the tick only multiplies, shifts and compares.
//!
//! # Receiving
//! Packets reach the core either through [`TickInput::rx`] (one per tick)
//! or through [`MasterCore::receive`] (any number, in arrival order, before
//! the tick; this is what [`crate::board::Board`] does). A handshake is
//! answered at once; of the `HostToMaster` packets only the newest in-order
//! one is applied, at the next tick, after the encoders are read. A model
//! jump is recognised by a change of `jump_epoch` (or, defensively, of the
//! model kind); several jumps between two ticks render as one.
//!
//! # Sessions
//! Until a `Hello` with our protocol version is accepted the core commands
//! zero torque and sends nothing but answers. A `Hello` (first or re-sent
//! after a host restart) opens a new session: parameters from the `Hello`,
//! model `NoObject`, sequence numbers restart. A new session never steps
//! the force: the force commanded at the switch (`f_carry`) fades out
//! linearly over the new `t_fade`, while the new session's force fades in
//! over `t_fade` from its first `HostToMaster` (the watchdog ramp below
//! starts at 0 in a new session). If the old session rendered a model,
//! the fading push is also capped by the old wall, `Kp_m,old (x_proxy,old -
//! x_m)`: a hand that backs off the old contact point feels nothing, as in
//! a removal (paper 4.2), instead of being pushed by a frozen force. The
//! centering spring fades in over `t_fade` at the first session (and after
//! a safe state).
//!
//! # Watchdog
//! `watchdog` without a valid `HostToMaster` trips the watchdog: the
//! architecture's force fades to zero over `t_fade` (the model stays as it
//! was). When packets resume it fades back in over `t_fade`, starting from
//! wherever the fade out had got to, so neither edge steps the force.
//!
//! # Safe state
//! A handshake with another protocol version (`FrameError::VersionMismatch`
//! from the decoder, or a `Hello` whose version differs) closes the session
//! and commands zero torque at once (motors off), answers
//! `HelloAck{accepted: false}` and `Status{VersionMismatch, detail: peer
//! version}`, then `Status{SafeState}` once a second. Only a `Hello` with
//! our version leaves the safe state.

use crate::config::{si_to_int, Axis, BoardConfig};
use crate::fixed::{div1000_round, lerp, limit, mul_shr, sat, Ramp, ONE_Q30};
use crate::kinematics::Kinematics;
use protocol::frame::FrameError;
use protocol::seq::{SeqEvent, SeqTracker};
use protocol::{
    Architecture, DeviceKind, Force, HelloAck, HostToMaster, MasterParams, MasterToHost, Model,
    Packet, Pos, Status, StatusCode, Vel, PROTOCOL_VERSION,
};

/// Firmware version reported in the `HelloAck`, major * 256 + minor.
pub const FIRMWARE_VERSION: u16 = 0x0100;

/// Period of `Status{SafeState}` while safe, and the shortest interval
/// between two `Status{ForceLimit}`, us.
const STATUS_PERIOD_US: u32 = 1_000_000;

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

/// What the core is doing, for logs and tests. Wire-unit fields round the
/// internal values; the `_nm`/`_un` fields are the internal values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    pub x_m: Pos,
    pub v_m: Vel,
    /// Commanded motor force along the rendered axis (`<= 0` pushes the
    /// hand back), after fades and the force limit.
    pub f_m: Force,
    pub x_proxy: Pos,
    /// Rendered master object `x_obj_m`, `None` = no object.
    pub x_obj: Option<Pos>,
    pub f_task: Force,
    /// The link watchdog has tripped and not recovered yet.
    pub watchdog: bool,
    /// Safe state after a version mismatch.
    pub safe: bool,
    /// Round trip from the newest `t_echo_us`.
    pub rtt_us: Option<u32>,
    /// A session is open.
    pub session: bool,
    pub architecture: Architecture,
    /// A detection or removal transition is being rendered.
    pub transition: bool,
    pub x_m_nm: i32,
    pub x_proxy_nm: i32,
    pub x_obj_nm: Option<i32>,
    pub f_m_un: i32,
    pub f_task_un: i32,
    /// Joint torques of the last tick, uNm.
    pub torques: [i32; 3],
    /// Counters: host packets applied, stale or duplicate dropped, seq gaps.
    pub rx_applied: u32,
    pub rx_dropped: u32,
    pub rx_lost: u32,
}

/// Session parameters in internal units (converted once per `Hello`).
#[derive(Debug, Clone, Copy)]
struct Params {
    arch: Architecture,
    /// Q16 uN/nm.
    kp_m: i32,
    kp_pp: i32,
    /// Q16 uN per um/s.
    kv_pp: i32,
    /// Q16.
    alpha: i32,
    t_move: Ramp,
    t_fade: Ramp,
    watchdog_us: u32,
    /// Cartesian force limit, uN.
    f_max: i32,
}

/// Stiffness mN/m -> Q16 uN/nm (`* 65536 / 1e6` = `* 8192 / 125000`),
/// rounded and saturated. Split so that only 32-bit divisions are needed:
/// a 64-bit one is a ~1 KB library routine on the M4.
fn stiffness_q16(mn_per_m: u32) -> i32 {
    let (q, r) = (mn_per_m / 125_000, mn_per_m % 125_000);
    sat(q as i64 * 8192 + ((r * 8192 + 62_500) / 125_000) as i64)
}

/// `x * 65536 / 1000`, rounded and saturated, with 32-bit divisions only.
fn milli_to_q16(x: u32) -> i32 {
    let (q, r) = (x / 1000, x % 1000);
    sat(q as i64 * 65_536 + ((r * 65_536 + 500) / 1000) as i64)
}

impl Params {
    fn from_hello(arch: Architecture, p: &MasterParams, board_f_max: i32) -> Self {
        let f_host = (p.f_max.raw() as i64 * 1000)
            .unsigned_abs()
            .min(i32::MAX as u64) as i32;
        Self {
            arch,
            kp_m: stiffness_q16(p.kp_m.raw()),
            kp_pp: stiffness_q16(p.kp_pp.raw()),
            // mNs/m -> Q16 (Ns/m = uN per um/s).
            kv_pp: milli_to_q16(p.kv_pp.raw()),
            alpha: milli_to_q16(p.alpha.raw() as u32),
            t_move: Ramp::new(p.t_move.to_us()),
            t_fade: Ramp::new(p.t_fade.to_us()),
            watchdog_us: p.watchdog.to_us(),
            f_max: f_host.min(board_f_max),
        }
    }
}

/// Jump rendering in progress (paper section 4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Transition {
    /// Rendered object follows the received model.
    None,
    /// Detection: from `start` toward the current received object.
    Move { start: i32, t0: u32 },
    /// Removal: from `start` toward the current `x_m`, then no object.
    Fade { start: i32, t0: u32 },
}

/// A linear fade of a Q30 gain toward 0 or 1, started at `t0` from `g0`.
#[derive(Debug, Clone, Copy)]
struct Fade {
    g0: i32,
    t0: u32,
    up: bool,
}

impl Fade {
    const fn at(g: i32, t0: u32, up: bool) -> Self {
        Self { g0: g, t0, up }
    }

    fn gain(&self, now: u32, ramp: &Ramp) -> i32 {
        let s = ramp.progress(now.wrapping_sub(self.t0));
        if self.up {
            self.g0.saturating_add(s).min(ONE_Q30)
        } else {
            self.g0.saturating_sub(s).max(0)
        }
    }
}

/// The force of a closed session, fading out (see "Sessions" above).
#[derive(Debug, Clone, Copy)]
struct Carry {
    f0: i32,
    t0: u32,
    /// Old proxy (nm) and `Kp_m` (Q16) if the old session rendered a model.
    wall: Option<(i32, i32)>,
}

/// Fixed-size outbox for event packets (answers and status).
#[derive(Debug, Clone, Copy)]
struct Outbox {
    q: [Option<Packet>; 4],
}

impl Outbox {
    fn push(&mut self, p: Packet) {
        if let Some(slot) = self.q.iter_mut().find(|s| s.is_none()) {
            *slot = Some(p);
        } else {
            // Full: keep the newest (the last slot is overwritten).
            self.q[3] = Some(p);
        }
    }

    fn pop(&mut self) -> Option<Packet> {
        // Usually empty: skip moving the 4 slots.
        self.q[0].as_ref()?;
        let p = self.q[0].take();
        self.q.rotate_left(1);
        p
    }

    fn clear(&mut self) {
        self.q = [None; 4];
    }
}

/// The master-side controller of the paper (sections 2.3, 2.4, 4.2).
#[derive(Debug, Clone)]
pub struct MasterCore<K: Kinematics> {
    kin: K,
    axis: Axis,
    /// Tip position at encoder counts 0, nm.
    home: [i32; 3],
    /// Q16 uN/nm and Q16 uN per um/s.
    k_center: i32,
    b_center: i32,
    torque_limit: [i32; 3],
    board_f_max: i32,
    device_id: u32,

    // Measurement.
    last_now: Option<u32>,
    p: [i32; 3],
    v: [i32; 3],

    // Session.
    session: Option<Params>,
    safe: bool,
    safe_status_t: u32,
    centering: Option<Fade>,
    carry: Option<Carry>,
    seq_out: u16,
    rx_seq: SeqTracker,
    rx_pending: Option<HostToMaster>,
    rx_applied: u32,
    rx_dropped: u32,
    outbox: Outbox,

    // Watchdog.
    last_rx_us: u32,
    link_up: bool,
    tripped: bool,
    wd: Fade,
    rtt_us: Option<u32>,

    // Host state (applied).
    epoch: Option<u8>,
    target: Option<i32>,
    x_s: i32,
    v_s: i32,
    f_e: i32,

    // Rendering.
    trans: Transition,
    rendered: Option<i32>,
    proxy: i32,
    f_task: i32,
    f_axis: i32,
    limited: bool,
    limit_status_t: Option<u32>,
    torques: [i32; 3],
}

impl<K: Kinematics> MasterCore<K> {
    /// A core for the device `cfg` with kinematics `kin`; no session yet.
    pub fn new(cfg: &BoardConfig, mut kin: K) -> Self {
        let home = kin.forward([0; 3]);
        let mut torque_limit = [0; 3];
        for (t, &l) in torque_limit.iter_mut().zip(cfg.torque_limit.iter()) {
            *t = si_to_int(l.abs(), 1e6);
        }
        Self {
            kin,
            axis: cfg.axis,
            home,
            // N/m -> Q16 uN/nm is * 65536 / 1000; Ns/m -> Q16 is * 65536.
            k_center: si_to_int(cfg.k_center.abs(), 65.536),
            b_center: si_to_int(cfg.b_center.abs(), 65_536.0),
            torque_limit,
            board_f_max: si_to_int(cfg.force_limit.abs(), 1e6),
            device_id: cfg.device_id,
            last_now: None,
            p: [0; 3],
            v: [0; 3],
            session: None,
            safe: false,
            safe_status_t: 0,
            centering: None,
            carry: None,
            seq_out: 0,
            rx_seq: SeqTracker::new(),
            rx_pending: None,
            rx_applied: 0,
            rx_dropped: 0,
            outbox: Outbox { q: [None; 4] },
            last_rx_us: 0,
            link_up: false,
            tripped: false,
            wd: Fade::at(0, 0, false),
            rtt_us: None,
            epoch: None,
            target: None,
            x_s: 0,
            v_s: 0,
            f_e: 0,
            trans: Transition::None,
            rendered: None,
            proxy: 0,
            f_task: 0,
            f_axis: 0,
            limited: false,
            limit_status_t: None,
            torques: [0; 3],
        }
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
            Ok(Packet::HostToMaster(h)) if self.session.is_some() => {
                match self.rx_seq.observe(h.seq) {
                    SeqEvent::InOrder | SeqEvent::Gap { .. } => {
                        self.rx_pending = Some(h);
                        self.last_rx_us = now_us;
                        let rtt = now_us.wrapping_sub(h.t_echo_us);
                        // An echo from before this session would be absurd.
                        self.rtt_us = (rtt < 10_000_000).then_some(rtt);
                    }
                    SeqEvent::Duplicate | SeqEvent::Stale => {
                        self.rx_dropped = self.rx_dropped.saturating_add(1)
                    }
                }
            }
            Ok(_) => {}
        }
    }

    fn enter_safe(&mut self, now_us: u32, got: u16) {
        self.safe = true;
        self.session = None;
        self.centering = None;
        self.rx_pending = None;
        self.carry = None;
        self.reset_model();
        self.safe_status_t = now_us;
        self.outbox.clear();
        self.outbox.push(Packet::HelloAck(HelloAck {
            version: PROTOCOL_VERSION,
            device: DeviceKind::Master,
            device_id: self.device_id,
            firmware: FIRMWARE_VERSION,
            accepted: false,
        }));
        self.outbox.push(Packet::Status(Status {
            device: DeviceKind::Master,
            code: StatusCode::VersionMismatch,
            detail: got as u32,
        }));
    }

    fn reset_model(&mut self) {
        self.epoch = None;
        self.target = None;
        self.trans = Transition::None;
        self.rendered = None;
        self.x_s = self.p[self.axis.index()].saturating_sub(self.home[self.axis.index()]);
        self.v_s = 0;
        self.f_e = 0;
    }

    fn open_session(&mut self, now_us: u32, arch: Architecture, p: &MasterParams) {
        let params = Params::from_hello(arch, p, self.board_f_max);
        // Whatever was commanded fades out over the new t_fade.
        self.carry = match self.session {
            Some(old) if self.f_axis != 0 => Some(Carry {
                f0: self.f_axis,
                t0: now_us,
                wall: (old.arch == Architecture::ModelMediated).then_some((self.proxy, old.kp_m)),
            }),
            _ => None,
        };
        if self.centering.is_none() {
            self.centering = Some(Fade::at(0, now_us, true));
        }
        self.session = Some(params);
        self.safe = false;
        self.seq_out = 0;
        self.rx_seq.reset();
        self.rx_pending = None;
        self.rtt_us = None;
        self.link_up = false;
        self.tripped = false;
        self.wd = Fade::at(0, now_us, false);
        self.reset_model();
        self.outbox.push(Packet::HelloAck(HelloAck {
            version: PROTOCOL_VERSION,
            device: DeviceKind::Master,
            device_id: self.device_id,
            firmware: FIRMWARE_VERSION,
            accepted: true,
        }));
    }

    /// One control period.
    pub fn tick(&mut self, input: &TickInput) -> TickOutput {
        let now = input.now_us;
        if let Some(rx) = input.rx {
            self.receive(now, rx);
        }
        self.measure(now, input.encoders);

        let Some(params) = self.session else {
            self.idle_outputs(now);
            return TickOutput {
                torques: [0; 3],
                tx: self.outbox.pop(),
            };
        };

        // Apply the newest host packet and run the watchdog.
        let x_m = self.x_m_nm();
        if let Some(h) = self.rx_pending.take() {
            self.apply_host(now, x_m, &h, &params);
            self.rx_applied = self.rx_applied.saturating_add(1);
            if !self.link_up {
                self.link_up = true;
                self.wd = Fade::at(self.wd.gain(now, &params.t_fade), now, true);
                if self.tripped {
                    self.tripped = false;
                    self.status(StatusCode::LinkRecovered, 0);
                    self.reintroduce_at_hand(now, x_m, &params);
                }
            }
        } else if self.link_up && now.wrapping_sub(self.last_rx_us) > params.watchdog_us {
            self.link_up = false;
            self.tripped = true;
            self.wd = Fade::at(self.wd.gain(now, &params.t_fade), now, false);
            self.status(StatusCode::WatchdogTimeout, params.watchdog_ms_detail());
        }

        // Model rendering (paper eq. 4 and section 4.2) or a baseline.
        self.render(now, x_m, &params);
        let f_arch = match params.arch {
            Architecture::ModelMediated => {
                mul_shr::<16>(self.proxy.saturating_sub(x_m), params.kp_m)
            }
            Architecture::PositionPosition => {
                let fp = mul_shr::<16>(self.x_s.saturating_sub(x_m), params.kp_pp);
                let fv = mul_shr::<16>(
                    self.v_s.saturating_sub(self.v[self.axis.index()]),
                    params.kv_pp,
                );
                fp.saturating_add(fv)
            }
            // Environment force pushes the hand back, scaled by alpha.
            Architecture::PositionForce => mul_shr::<16>(self.f_e, params.alpha).saturating_neg(),
        };
        let g = self.wd.gain(now, &params.t_fade);
        // Task estimation (paper section 2.4): F_task = Kp_m (x_m - x_proxy),
        // faded and limited like the force actually displayed, so a hand
        // that sank in while the watchdog had the force off does not ask
        // the slave for a push the operator never felt.
        let f_task = mul_shr::<16>(x_m.saturating_sub(self.proxy), params.kp_m);
        self.f_task = limit(mul_shr::<30>(f_task, g), params.f_max);

        let mut f = mul_shr::<30>(f_arch, g);
        if let Some(c) = self.carry {
            let s = params.t_fade.progress(now.wrapping_sub(c.t0));
            let mut fc = mul_shr::<30>(c.f0, ONE_Q30 - s);
            if let Some((x_c, kp)) = c.wall {
                // Never push harder than the old wall would at this x_m.
                fc = fc.max(mul_shr::<16>(x_c.min(x_m).saturating_sub(x_m), kp));
            }
            f = f.saturating_add(fc);
            if s == ONE_Q30 {
                self.carry = None;
            }
        }
        let limited = f > params.f_max || f < -params.f_max;
        let f = limit(f, params.f_max);
        // Reported on the rising edge, at most once a second, so a force
        // hovering at the limit does not crowd out the periodic packets.
        let quiet = self
            .limit_status_t
            .is_none_or(|t| now.wrapping_sub(t) >= STATUS_PERIOD_US);
        if limited && !self.limited && quiet {
            self.limit_status_t = Some(now);
            self.status(StatusCode::ForceLimit, f.unsigned_abs());
        }
        self.limited = limited;
        self.f_axis = f;

        // The two other axes: soft spring-damper about home.
        let mut fc = [0i32; 3];
        let hc = match self.centering {
            Some(c) => c.gain(now, &params.t_fade),
            None => 0,
        };
        for (i, fci) in fc.iter_mut().enumerate() {
            if i == self.axis.index() {
                *fci = f;
            } else {
                let dx = self.home[i].saturating_sub(self.p[i]);
                let spring = mul_shr::<16>(dx, self.k_center);
                let damper = mul_shr::<16>(self.v[i], self.b_center);
                let c = mul_shr::<30>(spring.saturating_sub(damper), hc);
                *fci = limit(c, params.f_max);
            }
        }

        let mut tq = self.kin.jt(fc);
        for (t, &l) in tq.iter_mut().zip(self.torque_limit.iter()) {
            *t = limit(*t, l);
        }
        self.torques = tq;

        let tx = self
            .outbox
            .pop()
            .or_else(|| Some(self.periodic(now, x_m, &params)));
        TickOutput { torques: tq, tx }
    }

    fn idle_outputs(&mut self, now: u32) {
        self.f_axis = 0;
        self.f_task = 0;
        self.proxy = self.x_m_nm();
        self.torques = [0; 3];
        if self.safe && now.wrapping_sub(self.safe_status_t) >= STATUS_PERIOD_US {
            self.safe_status_t = now;
            self.status(StatusCode::SafeState, 0);
        }
    }

    fn status(&mut self, code: StatusCode, detail: u32) {
        self.outbox.push(Packet::Status(Status {
            device: DeviceKind::Master,
            code,
            detail,
        }));
    }

    fn x_m_nm(&self) -> i32 {
        self.p[self.axis.index()].saturating_sub(self.home[self.axis.index()])
    }

    fn measure(&mut self, now: u32, counts: [i32; 3]) {
        let p = self.kin.forward(counts);
        match self.last_now.map(|t| now.wrapping_sub(t)) {
            // Velocity by difference; |dx| <= 2 mm keeps dx * 1000 in i32.
            // At the nominal 1 ms, nm per tick is um/s: no division.
            Some(1000) => {
                for (i, &pi) in p.iter().enumerate() {
                    self.v[i] = pi.saturating_sub(self.p[i]);
                }
            }
            Some(dt) if dt > 0 && dt <= 100_000 => {
                for (i, &pi) in p.iter().enumerate() {
                    let dx = pi.saturating_sub(self.p[i]).clamp(-2_000_000, 2_000_000);
                    self.v[i] = dx * 1000 / dt as i32;
                }
            }
            Some(0) => {}
            _ => self.v = [0; 3],
        }
        self.p = p;
        self.last_now = Some(now);
    }

    /// Apply a host packet: slave state, and the model (paper eq. 3) with
    /// jump detection by epoch.
    fn apply_host(&mut self, now: u32, x_m: i32, h: &HostToMaster, params: &Params) {
        self.x_s = h.x_s.raw().saturating_mul(1000);
        self.v_s = h.v_s.raw();
        self.f_e = h.f_e.raw().saturating_mul(1000);
        let target = match h.model {
            Model::NoObject => None,
            Model::Wall { x_obj } => Some(x_obj.raw().saturating_mul(1000)),
        };
        let jump = self.epoch != Some(h.jump_epoch) || target.is_some() != self.target.is_some();
        // Continuity: every transition starts at the location rendered now.
        let cur = self.rendered_at(now, x_m, params);
        self.epoch = Some(h.jump_epoch);
        self.target = target;
        if !jump || params.arch != Architecture::ModelMediated {
            return;
        }
        let in_contact = matches!(cur, Some(c) if c < x_m);
        self.trans = match (target, cur) {
            // Detection (paper 4.2): hand beyond the new object, or pressing
            // the old one: move from the contact point to the new object.
            (Some(t), _) if x_m > t || in_contact => Transition::Move {
                start: cur.map_or(x_m, |c| c.min(x_m)),
                t0: now,
            },
            // Removal (paper 4.2) while in contact: fade toward the hand.
            (None, Some(c)) if in_contact => Transition::Fade { start: c, t0: now },
            // Out of contact: place or remove at once.
            _ => Transition::None,
        };
    }

    /// After a watchdog outage the hand may be deep in the object (its
    /// force was faded out). Rather than fading the gain back in on that
    /// depth, render it like a detection while beyond the object (paper
    /// 4.2): the object is re-introduced where it gives, at full gain, the
    /// force shown now, and moves to the received location over `t_move`.
    #[cold]
    #[inline(never)]
    fn reintroduce_at_hand(&mut self, now: u32, x_m: i32, params: &Params) {
        if params.arch != Architecture::ModelMediated || self.target.is_none() {
            return;
        }
        if let Some(c) = self.rendered_at(now, x_m, params).filter(|&c| c < x_m) {
            let g = self.wd.gain(now, &params.t_fade);
            self.trans = Transition::Move {
                start: x_m.saturating_sub(mul_shr::<30>(x_m.saturating_sub(c), g)),
                t0: now,
            };
            self.wd = Fade::at(ONE_Q30, now, true);
        }
    }

    /// Rendered object location at `now` for the current transition.
    fn rendered_at(&self, now: u32, x_m: i32, params: &Params) -> Option<i32> {
        match self.trans {
            Transition::None => self.target,
            Transition::Move { start, t0 } => {
                let s = params.t_move.progress(now.wrapping_sub(t0));
                Some(match self.target {
                    Some(t) => lerp(start, t, s),
                    None => start,
                })
            }
            Transition::Fade { start, t0 } => {
                let s = params.t_fade.progress(now.wrapping_sub(t0));
                Some(lerp(start, x_m, s))
            }
        }
    }

    fn render(&mut self, now: u32, x_m: i32, params: &Params) {
        if params.arch != Architecture::ModelMediated {
            self.rendered = None;
            self.proxy = x_m;
            return;
        }
        self.rendered = self.rendered_at(now, x_m, params);
        match self.trans {
            Transition::Move { t0, .. }
                if params.t_move.progress(now.wrapping_sub(t0)) == ONE_Q30 =>
            {
                self.trans = Transition::None
            }
            Transition::Fade { t0, .. }
                if params.t_fade.progress(now.wrapping_sub(t0)) == ONE_Q30 =>
            {
                self.trans = Transition::None;
                self.rendered = self.target;
            }
            _ => {}
        }
        // Haptic proxy, paper eq. (4).
        self.proxy = match self.rendered {
            Some(o) => o.min(x_m),
            None => x_m,
        };
    }

    fn periodic(&mut self, now: u32, x_m: i32, params: &Params) -> Packet {
        let seq = self.seq_out;
        self.seq_out = seq.wrapping_add(1);
        Packet::MasterToHost(MasterToHost {
            seq,
            t_master_us: now,
            x_task: Pos::from_raw(div1000_round(self.proxy)),
            f_task: Force::from_raw(div1000_round(self.f_task)),
            x_m: Pos::from_raw(div1000_round(x_m)),
            v_m: Vel::from_raw(self.v[self.axis.index()]),
            architecture: params.arch,
        })
    }

    /// Current state for logs and tests.
    pub fn telemetry(&self) -> Telemetry {
        let x_m = self.x_m_nm();
        Telemetry {
            x_m: Pos::from_raw(div1000_round(x_m)),
            v_m: Vel::from_raw(self.v[self.axis.index()]),
            f_m: Force::from_raw(div1000_round(self.f_axis)),
            x_proxy: Pos::from_raw(div1000_round(self.proxy)),
            x_obj: self.rendered.map(|o| Pos::from_raw(div1000_round(o))),
            f_task: Force::from_raw(div1000_round(self.f_task)),
            watchdog: self.tripped,
            safe: self.safe,
            rtt_us: self.rtt_us,
            session: self.session.is_some(),
            architecture: self.session.map_or(Architecture::ModelMediated, |p| p.arch),
            transition: self.trans != Transition::None,
            x_m_nm: x_m,
            x_proxy_nm: self.proxy,
            x_obj_nm: self.rendered,
            f_m_un: self.f_axis,
            f_task_un: self.f_task,
            torques: self.torques,
            rx_applied: self.rx_applied,
            rx_dropped: self.rx_dropped,
            rx_lost: self.rx_seq.stats().lost,
        }
    }
}

impl Params {
    fn watchdog_ms_detail(&self) -> u32 {
        self.watchdog_us / 1000
    }
}

#[cfg(test)]
mod tests {
    use super::{milli_to_q16, stiffness_q16};
    use crate::fixed::sat;

    #[test]
    fn handshake_conversions_equal_the_64_bit_formulas() {
        let mut x = 0u32;
        loop {
            let k = sat(((x as u64 * 65_536 + 500_000) / 1_000_000) as i64);
            assert_eq!(stiffness_q16(x), k, "kp {x}");
            let m = sat(((x as u64 * 65_536 + 500) / 1000) as i64);
            assert_eq!(milli_to_q16(x), m, "milli {x}");
            if x == u32::MAX {
                break;
            }
            x = x.saturating_mul(7).saturating_add(13);
        }
    }
}
