//! The whole host behaviour without ports (sans-I/O): framing, handshake,
//! counters, the artificial delay lines and the slave controller. The
//! `mmt-host` binary feeds it bytes from serial ports and the wall clock;
//! the hil-sim lockstep runner feeds it bytes from simulated boards and a
//! simulated clock. Both run this same code.
//!
//! Timing (all times are the caller's clock, us):
//! - master packets enter the up delay line when the master made them (its
//!   stamps mapped onto this clock by [`crate::playout`], so a transport
//!   that bunches them does not) and reach the slave controller `delay_up`
//!   later (the paper's `T_d`, section 5.1), never before they arrive;
//! - every [`Engine::tick`] (1 kHz) runs [`SlaveCore::step3`] on the 3-D
//!   task once for each slave state that arrived since the last tick, in
//!   order (none: the last command is held), sends the 3-D force as a
//!   [`SlaveCommand`] to the slave board and puts a [`HostToMaster`] into
//!   the down delay line,
//!   which releases it `delay_down` later: the model as its surfaces, slot
//!   by slot with their epochs (model mediation), or the slave's state (the
//!   baselines);
//! - the slave board is local to the host: that link has no artificial delay.
//!
//! Link states:
//! - a link without an accepted handshake gets a [`Hello`] every
//!   [`HELLO_RETRY_US`]; a board that speaks another protocol version, refuses
//!   the session or is of the wrong kind is reported once as an [`Event`] and
//!   counted, and the Hello keeps being retried (a reflashed board is found);
//! - the master link is *down* when its session is closed or no delayed master
//!   packet is newer than [`MASTER_TIMEOUT_US`]: the controller gets
//!   `master: None` and holds the arm where it is;
//! - the slave board is *silent* when no slave state is newer than
//!   [`SLAVE_TIMEOUT_US`]: with no sensor data there is no feedback, so the
//!   controller is not stepped and the arm is commanded zero force (a
//!   constant force without feedback would accelerate the arm into whatever
//!   is there; zero leaves it to its own friction, 3 N on the PR2);
//! - a session silent for [`SESSION_TIMEOUT_US`] is closed and the Hello
//!   retried, so a board that was reset is picked up again.

use protocol::frame::{DecodeStats, Decoder, Frame, FrameError};
use protocol::seq::{SeqEvent, SeqStats, SeqTracker};
use protocol::{
    Architecture, DeviceKind, Feedback, Force, Hello, HelloAck, HostToMaster, MasterToHost, Packet,
    SlaveCommand, SlaveState, Vec3 as WireVec3, PROTOCOL_VERSION,
};

use crate::config::{Config, NOMINAL_DT};
use crate::delay::DelayLine;
use crate::log::LogRow;
use crate::model::MAX_SURFACES;
use crate::playout::Playout;
use crate::slave::{MasterSample3, SlaveCore, SlaveInput3, SlaveOutput};
use crate::vec3::Vec3;
use std::collections::VecDeque;

mod events;
pub use events::{link_name, Event, Refusal};

/// Control period, us (1 kHz).
pub const TICK_US: u64 = 1_000;
/// Interval between Hello retries while a link has no session, us.
pub const HELLO_RETRY_US: u64 = 100_000;
/// Age of the newest delayed master packet after which the master link is
/// down and the slave holds position, us.
pub const MASTER_TIMEOUT_US: u64 = 100_000;
/// Age of the newest slave state after which the slave board is silent, us.
pub const SLAVE_TIMEOUT_US: u64 = 100_000;
/// Silence after which a session is closed and the Hello retried, us.
pub const SESSION_TIMEOUT_US: u64 = 1_000_000;
/// Events kept until [`Engine::take_events`]; later ones are counted only.
pub const MAX_PENDING_EVENTS: usize = 256;

/// Counters of one link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PeerStats {
    pub bytes_in: u64,
    pub bytes_out: u64,
    /// Valid frames received (any kind).
    pub frames_in: u64,
    /// Frames sent (any kind).
    pub frames_out: u64,
    /// Refused frames by kind; `decode.bad()` is the total.
    pub decode: DecodeStats,
    /// Sequence numbers of the periodic packets received in the session.
    pub seq: SeqStats,
    pub hellos_sent: u32,
    /// Handshakes accepted.
    pub sessions: u32,
    /// Handshakes refused (any reason).
    pub refusals: u32,
    /// Valid frames that this link does not carry or that came outside a
    /// session.
    pub ignored: u32,
    /// Session open now.
    pub session: bool,
}

impl PeerStats {
    /// Refused frames, all kinds.
    pub fn bad(&self) -> u32 {
        self.decode.bad()
    }
}

/// Counters of the whole host.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub master: PeerStats,
    pub slave: PeerStats,
    pub ticks: u64,
    /// Ticks with the master link down (slave holding).
    pub master_down_ticks: u64,
    /// Ticks with the slave board silent (zero force).
    pub slave_silent_ticks: u64,
    /// Ticks with the slave board alive but no new sample: its command was
    /// held (a late or bunching transport).
    pub slave_held_ticks: u64,
    /// Slave samples never acted on: more arrived in one tick than
    /// [`MAX_SLAVE_STEPS_PER_TICK`].
    pub slave_samples_skipped: u64,
    /// Round trip seen by the host, us, of the latest [`HostToMaster`] sent:
    /// from when the master packet it echoes counts as sent (its stamp on
    /// this clock, [`crate::playout`]) to its own departure. This is
    /// `delay_up + delay_down` plus the waits for the ticks; the wire
    /// time each way is not visible to the host (the master measures the
    /// whole echo round trip from `t_echo_us`).
    pub rtt_us: Option<u64>,
    pub rtt_min_us: Option<u64>,
    pub rtt_max_us: Option<u64>,
    /// Events dropped because nobody took them.
    pub events_dropped: u32,
}

impl LinkStats {
    fn peer_mut(&mut self, peer: DeviceKind) -> &mut PeerStats {
        match peer {
            DeviceKind::Master => &mut self.master,
            DeviceKind::Slave => &mut self.slave,
        }
    }

    pub fn peer(&self, peer: DeviceKind) -> &PeerStats {
        match peer {
            DeviceKind::Master => &self.master,
            DeviceKind::Slave => &self.slave,
        }
    }
}

/// Per-link protocol state.
#[derive(Debug, Clone)]
struct LinkState {
    decoder: Decoder,
    seq: SeqTracker,
    session: bool,
    last_hello_us: Option<u64>,
    /// Arrival of the newest valid frame of the session.
    last_heard_us: u64,
    refusal: Option<Refusal>,
    tx_seq: u16,
}

impl LinkState {
    fn new() -> Self {
        Self {
            decoder: Decoder::new(),
            seq: SeqTracker::new(),
            session: false,
            last_hello_us: None,
            last_heard_us: 0,
            refusal: None,
            tx_seq: 0,
        }
    }

    fn next_seq(&mut self) -> u16 {
        let s = self.tx_seq;
        self.tx_seq = s.wrapping_add(1);
        s
    }
}

/// A packet as the slave controller sees it.
#[derive(Debug, Clone, Copy)]
struct Arrived<T> {
    /// When it reached the host.
    at_us: u64,
    /// When it counts as sent, on this clock: a master packet's stamp
    /// mapped by [`Playout`] (at most `at_us`); else its arrival. A packet
    /// in the down line carries that of the master packet it echoes.
    sent_us: u64,
    pkt: T,
}

/// What the slave controller takes of a master packet.
fn master_input(m: &MasterToHost) -> MasterSample3 {
    MasterSample3 {
        x_task: Vec3(m.x_task.to_si()),
        f_task: Vec3(m.f_task.to_si()),
        x_m: Vec3(m.x_m.to_si()),
        v_m: Vec3(m.v_m.to_si()),
    }
}

/// Most slave samples acted on in one tick; older ones of a longer bunch
/// are skipped (counted). Eight covers a transport stalled for 8 ms.
const MAX_SLAVE_STEPS_PER_TICK: usize = 8;

/// A bunched sample is placed at most this long before the newest, us (a
/// slave clock that jumped must not move a step far into the past).
const MAX_SLAVE_STEP_AGE_US: u32 = 20_000;

/// Output of one tick.
#[derive(Debug, Clone, Default)]
pub struct TickOut {
    /// Whole frames for the master port.
    pub to_master: Vec<u8>,
    /// Whole frames for the slave port.
    pub to_slave: Vec<u8>,
    /// The newest model packet in `to_master`, for the master log.
    pub to_master_newest: Option<HostToMaster>,
    /// What this tick did, for the CSV log.
    pub log: LogRow,
}

/// The host: slave controller, delay lines, handshake and counters.
#[derive(Debug, Clone)]
pub struct Engine {
    cfg: Config,
    core: SlaveCore,
    master: LinkState,
    slave: LinkState,
    up: DelayLine<Arrived<MasterToHost>>,
    /// The master's clock on the host's: the up line delays each packet
    /// from when the master made it, not from when the transport handed
    /// it over.
    playout: Playout,
    down: DelayLine<Arrived<HostToMaster>>,
    /// Newest master packet out of the up delay line (the one acted on).
    acted_on: Option<Arrived<MasterToHost>>,
    /// The master packets out of the up line within the last
    /// [`MAX_SLAVE_STEP_AGE_US`], each with when it fell due, oldest first
    /// (and the one before them): a bunched slave sample is paired with
    /// the task of its own time, so bunching does not hand the controller
    /// one task for several steps and then a jump.
    recent_up: VecDeque<(u64, Arrived<MasterToHost>)>,
    newest_slave: Option<Arrived<SlaveState>>,
    /// Slave samples that arrived since the last tick, oldest first: each
    /// is one step of the slave controller (a transport that hands them
    /// over in bunches must not give the controller a stale sample for
    /// some ticks and skip others: its velocity would step).
    fresh_slave: VecDeque<SlaveState>,
    last_out: Option<SlaveOutput>,
    master_up: bool,
    slave_alive: bool,
    stats: LinkStats,
    events: Vec<Event>,
    /// Task packets decoded by the latest [`Engine::on_master_bytes`].
    task_packets: Vec<MasterToHost>,
}

impl Engine {
    /// An engine with no session on either link; `cfg` should have passed
    /// [`Config::validate`].
    pub fn new(cfg: Config) -> Self {
        Self {
            core: SlaveCore::new(&cfg),
            up: DelayLine::new(cfg.delay_up_us()),
            playout: Playout::default(),
            down: DelayLine::new(cfg.delay_down_us()),
            cfg,
            master: LinkState::new(),
            slave: LinkState::new(),
            acted_on: None,
            recent_up: VecDeque::new(),
            newest_slave: None,
            fresh_slave: VecDeque::with_capacity(MAX_SLAVE_STEPS_PER_TICK),
            last_out: None,
            master_up: false,
            slave_alive: false,
            stats: LinkStats::default(),
            events: Vec::new(),
            task_packets: Vec::new(),
        }
    }

    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The slave controller (its state survives port reconnects).
    pub fn core(&self) -> &SlaveCore {
        &self.core
    }

    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// Output of the latest controller step.
    pub fn last_output(&self) -> Option<&SlaveOutput> {
        self.last_out.as_ref()
    }

    /// Whether the slave controller currently gets master packets.
    pub fn master_link_up(&self) -> bool {
        self.master_up
    }

    /// Events since the last call, oldest first.
    pub fn take_events(&mut self) -> Vec<Event> {
        std::mem::take(&mut self.events)
    }

    /// Bytes from the master port that arrived at `now_us`; returns every
    /// task packet decoded from them, in or out of a session, acted on or
    /// not (the master log keeps them all).
    pub fn on_master_bytes(&mut self, now_us: u64, bytes: &[u8]) -> &[MasterToHost] {
        self.task_packets.clear();
        self.on_bytes(DeviceKind::Master, now_us, bytes);
        &self.task_packets
    }

    /// Bytes from the slave port that arrived at `now_us`.
    pub fn on_slave_bytes(&mut self, now_us: u64, bytes: &[u8]) {
        self.on_bytes(DeviceKind::Slave, now_us, bytes);
    }

    /// The port of `peer` was reopened (or replaced): drop any partial frame
    /// and start a new session. The controller keeps its state.
    pub fn reset_link(&mut self, peer: DeviceKind) {
        let link = self.link_mut(peer);
        link.decoder.reset();
        link.seq.reset();
        link.session = false;
        link.last_hello_us = None;
        self.stats.peer_mut(peer).session = false;
    }

    fn link_mut(&mut self, peer: DeviceKind) -> &mut LinkState {
        match peer {
            DeviceKind::Master => &mut self.master,
            DeviceKind::Slave => &mut self.slave,
        }
    }

    fn event(&mut self, e: Event) {
        if self.events.len() < MAX_PENDING_EVENTS {
            self.events.push(e);
        } else {
            self.stats.events_dropped = self.stats.events_dropped.saturating_add(1);
        }
    }

    fn on_bytes(&mut self, peer: DeviceKind, now_us: u64, bytes: &[u8]) {
        self.stats.peer_mut(peer).bytes_in += bytes.len() as u64;
        // One delimiter at most per piece, so one result at most: the
        // decoder runs over whole blocks and `on_packet` borrows `self`.
        for piece in bytes.split_inclusive(|&b| b == 0) {
            let mut got = None;
            self.link_mut(peer).decoder.feed(piece, |r| got = Some(r));
            let Some(r) = got else {
                continue;
            };
            match r {
                Ok(pkt) => {
                    self.stats.peer_mut(peer).frames_in += 1;
                    if let (DeviceKind::Master, Packet::MasterToHost(m)) = (peer, pkt) {
                        self.task_packets.push(m);
                    }
                    self.on_packet(peer, now_us, pkt);
                }
                Err(FrameError::VersionMismatch { got }) => {
                    self.refuse(peer, Refusal::Version { got });
                }
                // Counted by the decoder; it is back in step at the next delimiter.
                Err(_) => {}
            }
        }
        let link = match peer {
            DeviceKind::Master => &self.master,
            DeviceKind::Slave => &self.slave,
        };
        let (decode, seq) = (*link.decoder.stats(), *link.seq.stats());
        let s = self.stats.peer_mut(peer);
        s.decode = decode;
        s.seq = seq;
    }

    fn refuse(&mut self, peer: DeviceKind, reason: Refusal) {
        self.stats.peer_mut(peer).refusals += 1;
        let link = self.link_mut(peer);
        let new = link.refusal != Some(reason);
        link.refusal = Some(reason);
        if new {
            self.event(Event::Refused { peer, reason });
        }
    }

    fn on_packet(&mut self, peer: DeviceKind, now_us: u64, pkt: Packet) {
        match (peer, pkt) {
            (_, Packet::HelloAck(ack)) => self.on_ack(peer, now_us, ack),
            (_, Packet::Status(status)) => {
                self.link_mut(peer).last_heard_us = now_us;
                self.event(Event::Status { peer, status });
            }
            (DeviceKind::Master, Packet::MasterToHost(m)) if self.master.session => {
                self.master.last_heard_us = now_us;
                if fresh(self.master.seq.observe(m.seq)) {
                    let sent_us = self.playout.sent_us(now_us, m.t_master_us);
                    self.up.push(
                        sent_us,
                        Arrived {
                            at_us: now_us,
                            sent_us,
                            pkt: m,
                        },
                    );
                }
            }
            (DeviceKind::Slave, Packet::SlaveState(s)) if self.slave.session => {
                self.slave.last_heard_us = now_us;
                if fresh(self.slave.seq.observe(s.seq)) {
                    if self.fresh_slave.len() == MAX_SLAVE_STEPS_PER_TICK {
                        self.fresh_slave.pop_front();
                        self.stats.slave_samples_skipped += 1;
                    }
                    self.fresh_slave.push_back(s);
                    self.newest_slave = Some(Arrived {
                        at_us: now_us,
                        sent_us: now_us,
                        pkt: s,
                    });
                }
            }
            _ => self.stats.peer_mut(peer).ignored += 1,
        }
    }

    fn on_ack(&mut self, peer: DeviceKind, now_us: u64, ack: HelloAck) {
        // The decoder already refused other protocol versions.
        if !ack.accepted {
            return self.refuse(peer, Refusal::NotAccepted);
        }
        if ack.device != peer {
            return self.refuse(peer, Refusal::WrongDevice { got: ack.device });
        }
        // Every Hello starts a new session on the board, whose sequence
        // numbers and clock may restart.
        if peer == DeviceKind::Master {
            self.playout.reset();
        }
        let link = self.link_mut(peer);
        link.seq.reset();
        link.last_heard_us = now_us;
        link.refusal = None;
        if !link.session {
            link.session = true;
            let s = self.stats.peer_mut(peer);
            s.session = true;
            s.sessions += 1;
            self.event(Event::SessionOpened {
                peer,
                device_id: ack.device_id,
                firmware: ack.firmware,
            });
        }
    }

    fn hello(&self) -> Packet {
        Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: self.cfg.architecture,
            params: self.cfg.master_params(),
        })
    }

    /// Close a silent session and send the Hello when it is due.
    fn handshake(&mut self, peer: DeviceKind, now_us: u64, out: &mut Vec<u8>) {
        let link = self.link_mut(peer);
        if link.session && now_us.saturating_sub(link.last_heard_us) > SESSION_TIMEOUT_US {
            link.session = false;
            link.last_hello_us = None;
            self.stats.peer_mut(peer).session = false;
            self.event(Event::SessionLost { peer });
        }
        let link = self.link_mut(peer);
        let due = link
            .last_hello_us
            .is_none_or(|t| now_us.saturating_sub(t) >= HELLO_RETRY_US);
        if !link.session && due {
            link.last_hello_us = Some(now_us);
            self.stats.peer_mut(peer).hellos_sent += 1;
            let hello = self.hello();
            self.send(peer, &hello, out);
        }
    }

    fn send(&mut self, peer: DeviceKind, pkt: &Packet, out: &mut Vec<u8>) {
        let buf = Frame::encode(pkt);
        out.extend_from_slice(buf.as_bytes());
        let s = self.stats.peer_mut(peer);
        s.frames_out += 1;
        s.bytes_out += buf.len() as u64;
    }

    /// One control tick at `now_us` (call at 1 kHz).
    pub fn tick(&mut self, now_us: u64) -> TickOut {
        self.stats.ticks += 1;
        let mut to_master = Vec::new();
        let mut to_slave = Vec::new();
        self.handshake(DeviceKind::Master, now_us, &mut to_master);
        self.handshake(DeviceKind::Slave, now_us, &mut to_slave);

        let master = self.master_sample(now_us);
        let slave_alive = self.slave_alive(now_us);

        let out = match slave_alive {
            true => self.step_slave(now_us),
            false => {
                self.fresh_slave.clear();
                self.stats.slave_silent_ticks += 1;
                None
            }
        };
        let f_cmd = out.map_or(Vec3::ZERO, |o| o.f_cmd3);

        if self.slave.session {
            let cmd = Packet::SlaveCommand(SlaveCommand {
                seq: self.slave.next_seq(),
                t_host_us: now_us as u32,
                force: WireVec3::<Force>::from_si(f_cmd.0),
            });
            self.send(DeviceKind::Slave, &cmd, &mut to_slave);
        }

        let to_master_newest = self.send_down(now_us, &mut to_master);

        let log = self.log_row(now_us, master, out, f_cmd.x());
        TickOut {
            to_master,
            to_slave,
            to_master_newest,
            log,
        }
    }

    /// The slave controller stepped once for each slave sample that
    /// arrived since the last tick, in order, each at its time on the
    /// slave's clock relative to the newest (which is `now_us`) and with
    /// the master's task of that time (none while the master link is down:
    /// [`Engine::master_sample`], called first, then keeps no packets); a
    /// tick with none holds the last output. With one sample a tick, as a
    /// steady link gives, this is one step at `now_us` with the newest
    /// task.
    fn step_slave(&mut self, now_us: u64) -> Option<SlaveOutput> {
        let Some(t_newest) = self.fresh_slave.back().map(|s| s.t_slave_us) else {
            self.stats.slave_held_ticks += 1;
            return self.last_out;
        };
        while let Some(s) = self.fresh_slave.pop_front() {
            let before_us = t_newest
                .wrapping_sub(s.t_slave_us)
                .min(MAX_SLAVE_STEP_AGE_US);
            let t_us = now_us.saturating_sub(u64::from(before_us));
            let input = SlaveInput3 {
                t: t_us as f64 * 1e-6,
                // Ticks are paced at the nominal rate; the real-time jitter
                // is not fed into the discretised filters.
                dt: NOMINAL_DT,
                master: self.master_at(t_us),
                x_s: Vec3(s.x_s.to_si()),
                v_s: Vec3(s.v_s.to_si()),
                f_sensor: Vec3(s.f_sensor.to_si()),
            };
            self.last_out = Some(self.core.step3(&input));
        }
        self.last_out
    }

    /// The newest master packet whose delay has elapsed (paper 5.1, T_d),
    /// `None` while the master link is down.
    fn master_sample(&mut self, now_us: u64) -> Option<MasterSample3> {
        while let Some((due_us, m)) = self.up.pop_ready_due(now_us) {
            self.acted_on = Some(m);
            self.recent_up.push_back((due_us, m));
        }
        let horizon_us = now_us.saturating_sub(u64::from(MAX_SLAVE_STEP_AGE_US));
        while self
            .recent_up
            .get(1)
            .is_some_and(|&(due, _)| due <= horizon_us)
        {
            self.recent_up.pop_front();
        }
        let delay_up = self.up.delay_us();
        let master_up = self.master.session
            && self
                .acted_on
                .is_some_and(|m| now_us.saturating_sub(m.at_us + delay_up) <= MASTER_TIMEOUT_US);
        if master_up != self.master_up {
            self.master_up = master_up;
            self.event(if master_up {
                Event::MasterLinkUp
            } else {
                Event::MasterLinkDown
            });
        }
        if !master_up {
            self.stats.master_down_ticks += 1;
            // A sample just after the link is back must not be paired
            // with a task from before it went.
            self.recent_up.clear();
        }
        self.acted_on
            .filter(|_| master_up)
            .map(|m| master_input(&m.pkt))
    }

    /// The master packet acted on at `t_us` (within the last
    /// [`MAX_SLAVE_STEP_AGE_US`]): the newest one due by then, else the
    /// oldest kept.
    fn master_at(&self, t_us: u64) -> Option<MasterSample3> {
        let m = self
            .recent_up
            .iter()
            .rev()
            .find(|&&(due, _)| due <= t_us)
            .or(self.recent_up.front())?;
        Some(master_input(&m.1.pkt))
    }

    /// Whether the slave board spoke recently; reports the changes.
    fn slave_alive(&mut self, now_us: u64) -> bool {
        let slave_alive = self.slave.session
            && self
                .newest_slave
                .is_some_and(|s| now_us.saturating_sub(s.at_us) <= SLAVE_TIMEOUT_US);
        if slave_alive != self.slave_alive {
            // Report silence only after the board has spoken once.
            if slave_alive || self.newest_slave.is_some() {
                self.event(if slave_alive {
                    Event::SlaveBack
                } else {
                    Event::SlaveSilent
                });
            }
            self.slave_alive = slave_alive;
        }
        slave_alive
    }

    /// What goes back to the master: the model for model mediation, the
    /// slave's state for the baselines.
    fn feedback(&self) -> Feedback {
        match self.cfg.architecture {
            Architecture::ModelMediated => Feedback::Model(self.core.model3().to_wire()),
            Architecture::PositionPosition | Architecture::PositionForce => {
                let (x_s, v_s, f_e) = self
                    .newest_slave
                    .map_or((WireVec3::ZERO, WireVec3::ZERO, WireVec3::ZERO), |s| {
                        (s.pkt.x_s, s.pkt.v_s, s.pkt.f_sensor)
                    });
                Feedback::Slave { x_s, v_s, f_e }
            }
        }
    }

    /// Model and slave state into the down delay line; what it releases
    /// now goes to the master (the newest of it is returned).
    fn send_down(&mut self, now_us: u64, to_master: &mut Vec<u8>) -> Option<HostToMaster> {
        let mut newest = None;
        // Model and slave state go back to the master once the host has
        // acted on a master packet, so `t_echo_us` is always a real echo.
        if let (true, Some(m)) = (self.master.session, self.acted_on) {
            let feedback = self.feedback();
            let h = HostToMaster {
                seq: self.master.next_seq(),
                t_echo_us: m.pkt.t_master_us & protocol::ECHO_MASK,
                feedback,
            };
            self.down.push(
                now_us,
                Arrived {
                    at_us: now_us,
                    sent_us: m.sent_us,
                    pkt: h,
                },
            );
        }
        while let Some(h) = self.down.pop_ready(now_us) {
            // A packet made in a closed session is stale for the master.
            if self.master.session {
                self.send(DeviceKind::Master, &Packet::HostToMaster(h.pkt), to_master);
                newest = Some(h.pkt);
                // From when the echoed packet counts as sent: both delays
                // and the waits for the ticks, never less.
                let rtt = now_us.saturating_sub(h.sent_us);
                let st = &mut self.stats;
                st.rtt_us = Some(rtt);
                st.rtt_min_us = Some(st.rtt_min_us.map_or(rtt, |r| r.min(rtt)));
                st.rtt_max_us = Some(st.rtt_max_us.map_or(rtt, |r| r.max(rtt)));
            }
        }
        newest
    }

    /// Frames to send when the host stops: a zero-force command, so the arm
    /// is not left pushing with the last force it was given.
    pub fn shutdown(&mut self, now_us: u64) -> Vec<u8> {
        let mut to_slave = Vec::new();
        if self.slave.session {
            let cmd = Packet::SlaveCommand(SlaveCommand {
                seq: self.slave.next_seq(),
                t_host_us: now_us as u32,
                force: WireVec3::ZERO,
            });
            self.send(DeviceKind::Slave, &cmd, &mut to_slave);
        }
        to_slave
    }

    fn log_row(
        &self,
        now_us: u64,
        master: Option<MasterSample3>,
        out: Option<SlaveOutput>,
        f_cmd: f64,
    ) -> LogRow {
        let slave = self.newest_slave.map(|s| s.pkt);
        // The packet acted on, while the link is up.
        let acted_on = self.acted_on.filter(|_| master.is_some());
        let model = self.core.model();
        let st = &self.stats;
        let mut row = LogRow {
            t: now_us as f64 * 1e-6,
            x_s: slave.map(|s| s.x_s.x.to_si()),
            v_s: slave.map(|s| s.v_s.x.to_si()),
            f_sensor: slave.map(|s| s.f_sensor.x.to_si()),
            f_cmd,
            x_task: master.map(|m| m.x_task.x()),
            f_task: master.map(|m| m.f_task.x()),
            x_m: master.map(|m| m.x_m.x()),
            v_m: master.map(|m| m.v_m.x()),
            architecture: acted_on.map(|m| m.pkt.architecture),
            master_age_us: acted_on.map(|m| now_us.saturating_sub(m.at_us)),
            t_master_us: acted_on.map(|m| m.pkt.t_master_us),
            x_obj: model.x_obj(),
            k_obj: model.k_obj(),
            jump_epoch: self.core.jump_epoch(),
            mode: out.map(|o| o.mode),
            x_cmd: out.map(|o| o.x_cmd),
            f_e_filtered: out.map(|o| o.f_e_filtered),
            in_contact: out.is_some_and(|o| o.in_contact),
            detections: out.map_or(0, |o| o.detections),
            removals: out.map_or(0, |o| o.removals),
            master_session: self.master.session,
            slave_session: self.slave.session,
            master_in: st.master.frames_in,
            master_out: st.master.frames_out,
            master_bad: st.master.bad(),
            master_lost: st.master.seq.lost,
            slave_in: st.slave.frames_in,
            slave_out: st.slave.frames_out,
            slave_bad: st.slave.bad(),
            slave_lost: st.slave.seq.lost,
            rtt_us: st.rtt_us,
            // The link clock columns are the slave site's to fill.
            ..LogRow::default()
        };
        let force_slots = out.map_or([false; MAX_SURFACES], |o| o.force_slots);
        row.set_surfaces(&self.core.model3(), force_slots);
        (row.x_s_y, row.x_s_z) = (
            slave.map(|s| s.x_s.y.to_si()),
            slave.map(|s| s.x_s.z.to_si()),
        );
        (row.f_sensor_y, row.f_sensor_z) = (
            slave.map(|s| s.f_sensor.y.to_si()),
            slave.map(|s| s.f_sensor.z.to_si()),
        );
        (row.x_task_y, row.x_task_z) =
            (master.map(|m| m.x_task.0[1]), master.map(|m| m.x_task.0[2]));
        (row.f_task_y, row.f_task_z) =
            (master.map(|m| m.f_task.0[1]), master.map(|m| m.f_task.0[2]));
        (row.x_m_y, row.x_m_z) = (master.map(|m| m.x_m.0[1]), master.map(|m| m.x_m.0[2]));
        row
    }
}

/// Packets worth acting on: in order or after a gap, not repeated or late.
fn fresh(e: SeqEvent) -> bool {
    matches!(e, SeqEvent::InOrder | SeqEvent::Gap { .. })
}
