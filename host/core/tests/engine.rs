//! The host engine driven without ports: scripted boards exchange frames
//! with it at 1 kHz on a simulated clock.

use protocol::frame::{Decoder, Frame};
use protocol::{
    Architecture, DeviceKind, Feedback, Force, HelloAck, HostToMaster, MasterToHost, Model, Packet,
    Pos, SlaveState, Structure, Surface, Vec3, Vel, PROTOCOL_VERSION,
};
use slave_core::config::Config;
use slave_core::engine::{
    Engine, Event, LinkStats, Refusal, HELLO_RETRY_US, MASTER_TIMEOUT_US, SESSION_TIMEOUT_US,
    SLAVE_TIMEOUT_US, TICK_US,
};
use slave_core::log::{CsvRow, LogRow};
use slave_core::slave::Mode;

fn frame(p: &Packet) -> Vec<u8> {
    let buf = Frame::encode(p);
    buf.as_bytes().to_vec()
}

fn ack(device: DeviceKind) -> Packet {
    Packet::HelloAck(HelloAck {
        version: PROTOCOL_VERSION,
        device,
        device_id: 7,
        firmware: 0x0102,
        accepted: true,
    })
}

/// The engine between a scripted master board and a scripted slave board.
struct Rig {
    eng: Engine,
    now: u64,
    master_rx: Decoder,
    slave_rx: Decoder,
    m_seq: u16,
    s_seq: u16,
    /// What the slave board reports.
    x_s: f64,
    f_sensor: f64,
    /// The sensor's direction (unit; the push along `x` by default).
    f_direction: [f64; 3],
    /// The master's task and hand position along `x`, m.
    x_task: f64,
    /// Master packets stop being sent while false.
    master_on: bool,
    slave_on: bool,
    /// Arrival time at the host of each master packet, by `t_master_us`.
    master_sent_at: Vec<(u32, u64)>,
    /// The transport hands master packets over this many at a time.
    master_bunch: usize,
    /// Master frames made but not yet handed over, and their count.
    master_held: (Vec<u8>, usize),
    /// The slave board's reported velocity, m/s.
    v_s: f64,
    /// The transport hands slave samples over this many at a time.
    slave_bunch: usize,
    slave_held: (Vec<u8>, usize),
}

/// What the boards received in one tick.
#[derive(Default)]
struct Rx {
    master: Vec<Packet>,
    slave: Vec<Packet>,
}

impl Rig {
    fn new(cfg: Config) -> Self {
        Self {
            eng: Engine::new(cfg),
            now: 0,
            master_rx: Decoder::new(),
            slave_rx: Decoder::new(),
            m_seq: 0,
            s_seq: 0,
            x_s: 0.0,
            f_sensor: 0.0,
            f_direction: [1.0, 0.0, 0.0],
            x_task: 0.01,
            master_on: true,
            slave_on: true,
            master_sent_at: Vec::new(),
            master_bunch: 1,
            master_held: (Vec::new(), 0),
            v_s: 0.0,
            slave_bunch: 1,
            slave_held: (Vec::new(), 0),
        }
    }

    /// Boards send their periodic packet (if in session), then the host ticks.
    fn tick(&mut self) -> (Rx, LogRow) {
        if self.master_on && self.eng.stats().master.session {
            let t_master_us = (self.now + 123_456) as u32;
            let p = Packet::MasterToHost(MasterToHost {
                seq: self.m_seq,
                t_master_us,
                x_task: Vec3::along_x(Pos::from_si(self.x_task)),
                f_task: Vec3::ZERO,
                x_m: Vec3::along_x(Pos::from_si(self.x_task)),
                v_m: Vec3::ZERO,
                architecture: Architecture::ModelMediated,
            });
            self.m_seq = self.m_seq.wrapping_add(1);
            self.master_sent_at.push((t_master_us, self.now));
            if let Some(bytes) = hand_over(&mut self.master_held, self.master_bunch, &frame(&p)) {
                self.eng.on_master_bytes(self.now, &bytes);
            }
        }
        if self.slave_on && self.eng.stats().slave.session {
            let p = Packet::SlaveState(SlaveState {
                seq: self.s_seq,
                t_slave_us: self.now as u32,
                x_s: Vec3::along_x(Pos::from_si(self.x_s)),
                v_s: Vec3::along_x(Vel::from_si(self.v_s)),
                f_sensor: Vec3::from_si(self.f_direction.map(|c| c * self.f_sensor)),
            });
            self.s_seq = self.s_seq.wrapping_add(1);
            if let Some(bytes) = hand_over(&mut self.slave_held, self.slave_bunch, &frame(&p)) {
                self.eng.on_slave_bytes(self.now, &bytes);
            }
        }
        let out = self.eng.tick(self.now);
        let mut rx = Rx::default();
        self.master_rx
            .feed(&out.to_master, |r| rx.master.push(r.expect("host frame")));
        self.slave_rx
            .feed(&out.to_slave, |r| rx.slave.push(r.expect("host frame")));
        self.now += TICK_US;
        (rx, out.log)
    }

    /// Answer the first Hellos on both links and run until both sessions are
    /// open.
    fn open(&mut self) {
        let (rx, _) = self.tick();
        assert!(matches!(rx.master[..], [Packet::Hello(_)]));
        assert!(matches!(rx.slave[..], [Packet::Hello(_)]));
        self.eng
            .on_master_bytes(self.now, &frame(&ack(DeviceKind::Master)));
        self.eng
            .on_slave_bytes(self.now, &frame(&ack(DeviceKind::Slave)));
        assert!(self.eng.stats().master.session && self.eng.stats().slave.session);
    }
}

/// A transport that hands frames over `bunch` at a time: queues `frame`
/// in `held` (bytes, frames) and returns all it holds once it has `bunch`.
fn hand_over(held: &mut (Vec<u8>, usize), bunch: usize, frame: &[u8]) -> Option<Vec<u8>> {
    held.0.extend_from_slice(frame);
    held.1 += 1;
    (held.1 >= bunch).then(|| {
        held.1 = 0;
        std::mem::take(&mut held.0)
    })
}

fn hellos(rx: &[Packet]) -> usize {
    rx.iter().filter(|p| matches!(p, Packet::Hello(_))).count()
}

#[test]
fn hello_carries_version_architecture_and_master_params_and_repeats_every_100_ms() {
    let cfg = Config {
        architecture: Architecture::PositionForce,
        ..Config::default()
    };
    let params = cfg.master_params();
    let mut rig = Rig::new(cfg);
    let mut sent_at = Vec::new();
    for _ in 0..350 {
        let t = rig.now;
        let (rx, _) = rig.tick();
        for p in rx.master.iter().chain(&rx.slave) {
            let Packet::Hello(h) = p else {
                panic!("only Hello before a session, got {p:?}")
            };
            assert_eq!(h.version, PROTOCOL_VERSION);
            assert_eq!(h.architecture, Architecture::PositionForce);
            assert_eq!(h.params, params);
        }
        if hellos(&rx.master) > 0 {
            sent_at.push(t);
        }
    }
    assert_eq!(
        sent_at,
        [0, HELLO_RETRY_US, 2 * HELLO_RETRY_US, 3 * HELLO_RETRY_US]
    );
    assert_eq!(rig.eng.stats().slave.hellos_sent, 4);

    rig.eng
        .on_master_bytes(rig.now, &frame(&ack(DeviceKind::Master)));
    let mut after = 0;
    for _ in 0..300 {
        after += hellos(&rig.tick().0.master);
    }
    assert_eq!(after, 0, "no Hello once the master accepted");
    let events = rig.eng.take_events();
    assert!(events.contains(&Event::SessionOpened {
        peer: DeviceKind::Master,
        device_id: 7,
        firmware: 0x0102
    }));
}

#[test]
fn a_board_of_another_protocol_version_is_refused_once_and_counted() {
    let mut rig = Rig::new(Config::default());
    rig.tick();
    let other = frame(&Packet::HelloAck(HelloAck {
        version: PROTOCOL_VERSION + 1,
        device: DeviceKind::Master,
        device_id: 1,
        firmware: 1,
        accepted: true,
    }));
    for _ in 0..3 {
        rig.eng.on_master_bytes(rig.now, &other);
        for _ in 0..100 {
            rig.tick();
        }
    }
    let st = rig.eng.stats().master;
    assert!(!st.session, "no session with a board of another version");
    assert_eq!(st.refusals, 3);
    assert_eq!(st.decode.version_mismatch, 3);
    assert!(st.hellos_sent >= 4, "the Hello keeps being retried");
    let refusals: Vec<_> = rig
        .eng
        .take_events()
        .into_iter()
        .filter(|e| matches!(e, Event::Refused { .. }))
        .collect();
    assert_eq!(
        refusals,
        [Event::Refused {
            peer: DeviceKind::Master,
            reason: Refusal::Version {
                got: PROTOCOL_VERSION + 1
            }
        }]
    );
    let msg = refusals[0].to_string();
    assert!(
        msg.contains(&format!("version {}", PROTOCOL_VERSION + 1)),
        "{msg}"
    );
}

#[test]
fn a_slave_board_on_the_master_port_is_refused() {
    let mut rig = Rig::new(Config::default());
    rig.tick();
    rig.eng
        .on_master_bytes(rig.now, &frame(&ack(DeviceKind::Slave)));
    assert!(!rig.eng.stats().master.session);
    let e = rig.eng.take_events();
    assert_eq!(
        e,
        [Event::Refused {
            peer: DeviceKind::Master,
            reason: Refusal::WrongDevice {
                got: DeviceKind::Slave
            }
        }]
    );
    assert!(e[0].to_string().contains("swapped"));
}

#[test]
fn every_tick_commands_the_slave_and_answers_the_master_at_1_khz() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    let (mut cmds, mut h2m) = (0, 0);
    for _ in 0..1_000 {
        let (rx, _) = rig.tick();
        cmds += rx
            .slave
            .iter()
            .filter(|p| matches!(p, Packet::SlaveCommand(_)))
            .count();
        h2m += rx
            .master
            .iter()
            .filter(|p| matches!(p, Packet::HostToMaster(_)))
            .count();
    }
    assert_eq!(cmds, 1_000);
    assert_eq!(h2m, 1_000);
    let st = rig.eng.stats();
    assert_eq!(st.master.frames_in, 1_001, "1000 periodic + the ack");
    assert_eq!(st.slave.frames_in, 1_001);
    assert_eq!((st.master.seq.lost, st.slave.seq.lost), (0, 0));
    assert_eq!(
        st.master_down_ticks, 1,
        "only the tick before the handshake"
    );
}

#[test]
fn the_master_echo_returns_exactly_both_delays_later() {
    let cfg = Config {
        delay_ms_up: 20.0,
        delay_ms_down: 35.0,
        ..Config::default()
    };
    let mut rig = Rig::new(cfg);
    rig.open();
    let mut echoes: Vec<(HostToMaster, u64)> = Vec::new();
    for _ in 0..500 {
        let t = rig.now;
        let (rx, _) = rig.tick();
        for p in rx.master {
            if let Packet::HostToMaster(h) = p {
                echoes.push((h, t));
            }
        }
    }
    assert!(echoes.len() > 400, "{} echoes", echoes.len());
    for (h, t) in &echoes {
        let sent = rig
            .master_sent_at
            .iter()
            .find(|(tm, _)| *tm == h.t_echo_us)
            .map(|(_, at)| *at)
            .expect("echo of a packet that was sent");
        assert_eq!(t - sent, 55_000, "round trip = 20 ms up + 35 ms down");
    }
    // The first answer leaves only after the whole round trip.
    assert_eq!(echoes[0].1, TICK_US + 55_000);
    let st = rig.eng.stats();
    assert_eq!((st.rtt_min_us, st.rtt_max_us), (Some(55_000), Some(55_000)));
    // Consecutive packets, none dropped by the delay lines.
    for w in echoes.windows(2) {
        assert_eq!(w[1].0.seq, w[0].0.seq.wrapping_add(1));
        assert_eq!(w[1].0.t_echo_us, w[0].0.t_echo_us + TICK_US as u32);
    }
}

#[test]
fn master_packets_the_transport_bunches_are_acted_on_one_per_tick() {
    // The transport holds the master's packets back and hands them over
    // three at a time: the slave controller still acts on a new one every
    // tick, each exactly the delay after the master made it (its stamp),
    // as it would with no bunching.
    let cfg = Config {
        delay_ms_up: 20.0,
        delay_ms_down: 35.0,
        ..Config::default()
    };
    let mut rig = Rig::new(cfg);
    rig.master_bunch = 3;
    rig.open();
    let mut acted: Vec<(u32, u64)> = Vec::new();
    for _ in 0..500 {
        let t = rig.now;
        let (_, log) = rig.tick();
        if let Some(tm) = log.t_master_us {
            acted.push((tm, t));
        }
    }
    assert!(
        acted.len() > 450,
        "{} ticks acted on a master packet",
        acted.len()
    );
    // The first bunch maps the master clock from a late packet; from the
    // first packet on time on, the mapping is exact.
    for w in acted[3..].windows(2) {
        assert_eq!(w[1].0 - w[0].0, TICK_US as u32, "{:?}", &acted[..12]);
    }
    for (tm, t) in &acted[3..] {
        let made = rig
            .master_sent_at
            .iter()
            .find(|(s, _)| s == tm)
            .expect("sent")
            .1;
        assert_eq!(t - made, 20_000, "acted on 20 ms after the master made it");
    }
    // The host's round trip runs from when a packet counts as sent: both
    // delays, also for the packets that came late.
    let st = rig.eng.stats();
    assert_eq!((st.rtt_min_us, st.rtt_max_us), (Some(55_000), Some(55_000)));
}

/// The slave's force command at each of `ticks` ticks (5 ms up delay),
/// the slave transport handing samples over `bunch` at a time from tick
/// `switch` on; `script(rig, k, t)` sets the boards' state before tick `k`
/// at `t` s from the start. Also the link's counters at the end.
fn bunched_run(
    bunch: usize,
    switch: usize,
    ticks: usize,
    script: impl Fn(&mut Rig, usize, f64),
) -> (Vec<f64>, LinkStats) {
    let mut rig = Rig::new(Config {
        delay_ms_up: 5.0,
        ..Config::default()
    });
    rig.open();
    let t0 = rig.now;
    let mut f_cmd = Vec::new();
    for k in 0..ticks {
        if k == switch {
            rig.slave_bunch = bunch;
        }
        let t = (rig.now - t0) as f64 * 1e-6;
        script(&mut rig, k, t);
        f_cmd.push(rig.tick().1.f_cmd);
    }
    (f_cmd, *rig.eng.stats())
}

#[test]
fn slave_samples_the_transport_bunches_are_each_acted_on_in_order() {
    // The slave board accelerates at 2 m/s^2 toward a steady task. After
    // 100 ms, one transport goes on handing its samples over as made, the
    // other three at a time. The controller must do the same with both: at
    // the tick a bunch arrives it has stepped through all three samples,
    // each at its own time, and between bunches it holds its command (a
    // stale sample stepped again, then a jump of three, would step its
    // velocity).
    const SWITCH: usize = 100;
    let run = |bunch: usize| {
        bunched_run(bunch, SWITCH, 400, |rig, _, t| {
            (rig.x_s, rig.v_s) = (0.5 * 2.0 * t * t, 2.0 * t);
        })
    };
    let (plain, plain_stats) = run(1);
    let (bunched, stats) = run(3);
    assert_eq!(plain_stats.slave_held_ticks, 0);
    assert_eq!(stats.slave_held_ticks, 2 * (400 - SWITCH as u64) / 3);
    assert_eq!(stats.slave_samples_skipped, 0);
    // The controller moved the arm: the commands change.
    assert!((plain[399] - plain[SWITCH]).abs() > 1.0, "{plain:?}");
    // Samples made at ticks SWITCH + 3j .. + 2 reach the host at + 2.
    let mut compared = 0;
    for k in (SWITCH + 2..400).step_by(3) {
        assert_eq!(bunched[k], plain[k], "tick {k}: after a bunch");
        if k >= SWITCH + 5 {
            assert_eq!(bunched[k - 1], bunched[k - 3], "tick {k}: held");
            assert_eq!(bunched[k - 2], bunched[k - 3], "tick {k}: held");
        }
        compared += 1;
    }
    assert_eq!(compared, 100);
}

#[test]
fn a_bunched_slave_sample_is_stepped_with_the_task_of_its_own_time() {
    // The task moves at 0.2 m/s with the arm 5 mm behind, then steps 1 cm
    // ahead: past the arm's limits, so the shaper takes over and follows
    // the task's speed, which it reads from the task's past. Three slave
    // samples handed over at once must each be paired with the task of
    // their time: given the newest task three times, then a jump of three
    // ticks, the shaper reads a staircase (0 and 0.6 m/s, not 0.2) and its
    // command steps back and forth by its whole acceleration.
    const SWITCH: usize = 1100;
    const STEP: usize = 1200;
    const END: usize = 1400;
    let run = |bunch: usize| {
        bunched_run(bunch, SWITCH, END, |rig, k, t| {
            (rig.x_s, rig.v_s) = (0.005 + 0.2 * t, 0.2);
            rig.x_task = 0.01 + 0.2 * t + if k >= STEP { 0.01 } else { 0.0 };
        })
        .0
    };
    let (plain, bunched) = (run(1), run(3));
    // The shaper took over: the 1 cm step (20 N of the position law) is
    // not in the command.
    let law_step = 2000.0 * 0.01;
    assert!(
        (plain[STEP + 1] - plain[STEP - 1]).abs() < law_step / 2.0,
        "{:?}",
        &plain[STEP - 2..STEP + 3]
    );
    // Samples made at ticks SWITCH + 3j .. + 2 reach the host at + 2.
    for k in (SWITCH + 2..END).step_by(3) {
        assert_eq!(bunched[k], plain[k], "tick {k}: after a bunch");
    }
}

#[test]
fn the_slave_holds_position_while_the_master_link_is_down_and_follows_again_after() {
    let cfg = Config {
        delay_ms_up: 10.0,
        ..Config::default()
    };
    let mut rig = Rig::new(cfg);
    rig.open();
    for _ in 0..300 {
        rig.tick();
    }
    assert!(rig.eng.master_link_up());
    rig.master_on = false;
    let stop = rig.now;
    let mut down_at = None;
    for _ in 0..300 {
        let t = rig.now;
        let (_, log) = rig.tick();
        if down_at.is_none() && log.mode == Some(Mode::Hold) {
            down_at = Some(t);
            assert_eq!(log.x_task, None, "no master task while the link is down");
        }
    }
    // Newest packet arrived at stop - 1 ms; out of the delay 10 ms later;
    // down once it is older than the timeout.
    let expected = stop - TICK_US + 10_000 + MASTER_TIMEOUT_US + TICK_US;
    assert_eq!(down_at, Some(expected));
    assert!(rig.eng.take_events().contains(&Event::MasterLinkDown));
    rig.master_on = true;
    let mut modes = Vec::new();
    for _ in 0..50 {
        modes.push(rig.tick().1.mode);
    }
    assert_eq!(modes[..10], [Some(Mode::Hold); 10], "delayed by 10 ms");
    assert_eq!(modes[10], Some(Mode::Position));
    assert!(rig.eng.take_events().contains(&Event::MasterLinkUp));
}

#[test]
fn after_a_master_outage_no_bunched_sample_gets_a_task_from_before_it() {
    // The master link is down for 300 ms while the hand moves 4 cm; the
    // slave transport hands its samples over three at a time. Whatever the
    // phase of the bunches against the link's return, the slave's command
    // comes back as it does with samples one by one, never stepping the
    // 4 cm (80 N of the position law) that a sample paired with the task
    // from before the outage would.
    let largest_step = |bunch: usize, outage: usize| {
        let (f_cmd, _) = bunched_run(bunch, 0, 1000 + outage, |rig, k, _| {
            rig.master_on = !(500..500 + outage).contains(&k);
            if k >= 500 {
                rig.x_task = 0.05;
            }
        });
        f_cmd[500 + outage..]
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max)
    };
    for outage in [300, 301, 302] {
        let plain = largest_step(1, outage);
        let bunched = largest_step(3, outage);
        assert!(
            bunched <= plain + 1.0,
            "outage {outage} ms: {bunched} N in one tick, {plain} N one by one"
        );
    }
}

#[test]
fn a_silent_slave_board_gets_zero_force_until_it_speaks_again() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    // Arm 5 mm behind the task: position mode pushes it forward.
    rig.x_s = 0.005;
    for _ in 0..100 {
        rig.tick();
    }
    let pushing = rig.eng.last_output().expect("stepped").f_cmd;
    assert!(
        pushing > 1.0,
        "position law pushes toward the task: {pushing} N"
    );
    rig.slave_on = false;
    let mut forces = Vec::new();
    for _ in 0..200 {
        let (rx, log) = rig.tick();
        for p in rx.slave {
            if let Packet::SlaveCommand(c) = p {
                forces.push((c.force.x, log.mode));
            }
        }
    }
    assert_eq!(forces.len(), 200, "commands keep flowing");
    let silent_from = (SLAVE_TIMEOUT_US / TICK_US) as usize;
    assert!(forces[..silent_from].iter().all(|(f, _)| f.to_si() > 1.0));
    assert!(forces[silent_from..]
        .iter()
        .all(|&(f, m)| f == Force::ZERO && m.is_none()));
    assert!(rig.eng.take_events().contains(&Event::SlaveSilent));
    rig.slave_on = true;
    rig.tick();
    assert!(rig.eng.take_events().contains(&Event::SlaveBack));
    assert!(rig.eng.last_output().expect("stepped").f_cmd > 1.0);
}

#[test]
fn garbage_on_the_line_costs_only_itself() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    for _ in 0..100 {
        rig.tick();
    }
    let oversized = vec![0x55u8; 200];
    // A valid frame with one data byte changed (kept non-zero, so the
    // COBS structure holds and only the CRC can catch it).
    let mut corrupt = frame(&ack(DeviceKind::Master));
    let i = first_cobs_data_byte(&corrupt);
    corrupt[i] = corrupt[i].wrapping_add(1).max(1);
    // Too short, oversized, idle delimiters (not a frame), bad CRC.
    for junk in [&[1u8, 2, 3, 0][..], &oversized, &[0x00, 0x00][..], &corrupt] {
        rig.eng.on_master_bytes(rig.now, junk);
        rig.eng.on_slave_bytes(rig.now, junk);
        rig.tick();
    }
    let mut h2m = 0;
    for _ in 0..100 {
        h2m += rig.tick().0.master.len();
    }
    assert_eq!(h2m, 100);
    let st = rig.eng.stats();
    // The oversized run ends at the next frame's delimiter, so it takes
    // that frame with it: one lost master and one lost slave packet.
    assert_eq!(st.master.bad(), 3, "{:?}", st.master.decode);
    assert_eq!(st.master.decode.too_short, 1);
    assert_eq!(st.master.decode.oversized, 1);
    assert_eq!(st.master.decode.crc, 1, "{:?}", st.master.decode);
    assert_eq!(st.slave.bad(), 3);
    assert_eq!(st.master.seq.lost, 1);
    assert_eq!(st.slave.seq.lost, 1);
}

/// Index of the first byte of a COBS frame that is data, not a code byte.
fn first_cobs_data_byte(f: &[u8]) -> usize {
    let mut i = 0;
    while f[i] == 1 {
        i += 1;
    }
    i + 1
}

#[test]
fn sequence_gaps_and_duplicates_are_counted() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    for _ in 0..10 {
        rig.tick();
    }
    rig.m_seq = rig.m_seq.wrapping_add(5);
    rig.tick();
    rig.m_seq = rig.m_seq.wrapping_sub(1);
    rig.tick();
    let s = rig.eng.stats().master.seq;
    assert_eq!((s.lost, s.duplicates), (5, 1));
}

#[test]
fn a_reconnect_keeps_the_detected_object() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    // Press on an object 5 N at x = 12 mm: the model detects it.
    rig.x_s = 0.012;
    rig.f_sensor = 5.0;
    for _ in 0..200 {
        rig.tick();
    }
    let model = rig.eng.core().model().x_obj().expect("object detected");
    let epoch = rig.eng.core().jump_epoch();
    assert_eq!(epoch, 1);
    rig.eng.reset_link(DeviceKind::Master);
    rig.eng.reset_link(DeviceKind::Slave);
    assert!(!rig.eng.stats().master.session);
    let (rx, _) = rig.tick();
    assert_eq!(hellos(&rx.master), 1, "Hello right after the reconnect");
    assert_eq!(hellos(&rx.slave), 1);
    rig.eng
        .on_master_bytes(rig.now, &frame(&ack(DeviceKind::Master)));
    rig.eng
        .on_slave_bytes(rig.now, &frame(&ack(DeviceKind::Slave)));
    let mut last = None;
    for _ in 0..50 {
        for p in rig.tick().0.master {
            if let Packet::HostToMaster(h) = p {
                last = Some(h);
            }
        }
    }
    let h = last.expect("model sent after the reconnect");
    assert_eq!(
        h.feedback,
        Feedback::Model(Model::single(
            Some(Surface::along_x(Pos::from_si(model), Structure::Wall)),
            epoch
        ))
    );
    assert_eq!(rig.eng.stats().master.sessions, 2);
}

#[test]
fn a_push_on_a_tilted_surface_goes_to_the_master_as_that_surface() {
    use slave_core::config::NormalSource;
    let cfg = Config {
        surface_normals: NormalSource::Estimated,
        ..Config::default()
    };
    let mut rig = Rig::new(cfg);
    rig.open();
    // 5 N into a table tilted 30 deg about y (outward normal n, push -n).
    let a = 30f64.to_radians();
    let n = [a.sin(), 0.0, a.cos()];
    (rig.x_s, rig.f_sensor, rig.f_direction) = (0.012, 5.0, n.map(|c| -c));
    let mut last = None;
    for _ in 0..300 {
        for p in rig.tick().0.master {
            if let Packet::HostToMaster(h) = p {
                last = Some(h);
            }
        }
    }
    let Some(HostToMaster {
        feedback: Feedback::Model(m),
        ..
    }) = last
    else {
        panic!("no model sent: {last:?}");
    };
    assert_eq!(m.jump_count(), 1);
    let s = m.slots[0].surface.expect("the surface in slot 0");
    let got = s.normal.to_si();
    let dot: f64 = got.iter().zip(n).map(|(g, n)| g * n).sum();
    assert!(dot.acos().to_degrees() < 0.1, "{got:?}");
    assert!(m.slots[1].surface.is_none() && m.slots[2].surface.is_none());
}

#[test]
fn a_silent_session_is_closed_and_the_hello_retried() {
    let mut rig = Rig::new(Config::default());
    rig.open();
    rig.master_on = false;
    let mut hello_at = None;
    for _ in 0..(SESSION_TIMEOUT_US / TICK_US + 10) {
        let t = rig.now;
        if hellos(&rig.tick().0.master) > 0 && hello_at.is_none() {
            hello_at = Some(t);
        }
    }
    // Ack heard at t = 1 ms; the session closes once it is older than the
    // timeout.
    assert_eq!(hello_at, Some(TICK_US + SESSION_TIMEOUT_US + TICK_US));
    assert!(rig.eng.take_events().contains(&Event::SessionLost {
        peer: DeviceKind::Master
    }));
}

#[test]
fn every_csv_row_has_one_field_per_header_column() {
    let mut rig = Rig::new(Config::default());
    let cols = LogRow::csv_header().split(',').count();
    let mut w = slave_core::log::LogWriter::new(Vec::new()).unwrap();
    let (_, before) = rig.tick();
    w.write(&before).unwrap();
    rig.eng
        .on_master_bytes(rig.now, &frame(&ack(DeviceKind::Master)));
    rig.eng
        .on_slave_bytes(rig.now, &frame(&ack(DeviceKind::Slave)));
    for _ in 0..20 {
        w.write(&rig.tick().1).unwrap();
    }
    w.flush().unwrap();
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    assert_eq!(text.lines().count(), 22);
    assert_eq!(text.lines().next(), Some(LogRow::csv_header().as_str()));
    for line in text.lines() {
        assert_eq!(line.split(',').count(), cols, "{line}");
    }
    assert!(text.lines().last().unwrap().contains(",position,"));
}

#[test]
fn the_engine_hands_over_every_task_packet_it_decodes_and_the_newest_model_it_sends() {
    let mut rig = Rig::new(Config::default());
    let task = |seq| {
        frame(&Packet::MasterToHost(MasterToHost {
            seq,
            t_master_us: 1000 * seq as u32,
            x_task: Vec3::along_x(Pos::from_si(0.01)),
            f_task: Vec3::ZERO,
            x_m: Vec3::along_x(Pos::from_si(0.01)),
            v_m: Vec3::ZERO,
            architecture: Architecture::ModelMediated,
        }))
    };
    // Before a session too, and a repeated one: the master log keeps all.
    let bytes = [task(3), task(4), task(4)].concat();
    let seqs: Vec<u16> = rig
        .eng
        .on_master_bytes(0, &bytes)
        .iter()
        .map(|m| m.seq)
        .collect();
    assert_eq!(seqs, [3, 4, 4]);
    assert!(rig
        .eng
        .on_master_bytes(0, &frame(&ack(DeviceKind::Slave)))
        .is_empty());

    rig.open();
    let mut models = 0;
    for _ in 0..50 {
        let out = rig.eng.tick(rig.now);
        let mut newest = None;
        rig.master_rx.feed(&out.to_master, |r| {
            if let Ok(Packet::HostToMaster(h)) = r {
                newest = Some(h);
            }
        });
        assert_eq!(out.to_master_newest, newest);
        models += usize::from(newest.is_some());
        rig.eng.on_master_bytes(rig.now, &task(100 + models as u16));
        rig.now += TICK_US;
    }
    assert!(models > 0, "models were sent");
}
