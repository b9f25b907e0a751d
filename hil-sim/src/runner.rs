//! Lockstep runner: one simulated clock drives the real firmware board, the
//! real host engine and the simulated plants, 1 kHz control and
//! `substeps` physics steps per tick. Every packet crosses as bytes through
//! the real framing and streaming decoders; the host's delay lines give
//! `T_d` each way. Nothing of the controllers is re-implemented here.
//!
//! Order within tick `k` (time `t_k = k ms`):
//! 1. the master board reads its encoders (plant at `t_k`), decodes the
//!    bytes the host sent in tick `k-1`, runs the firmware core, sets its
//!    PWM and writes its frame;
//! 2. the slave board checks its command watchdog, samples the wrist
//!    sensor and writes its state frame;
//! 3. the host engine takes both boards' bytes and ticks; its slave command
//!    reaches the slave board at once (the slave link is local to the
//!    host), its master frames reach the master board in tick `k+1`;
//! 4. the sample of `t_k` is recorded;
//! 5. the plants integrate over `[t_k, t_{k+1})` with the motor torques and
//!    actuator force held (zero-order hold).

use std::fmt;
use std::time::Instant;

use host::config::architecture_serde;
use host::engine::Engine;

use crate::boards::{master_board, motor_torques, torque_limits_unm, SlaveBoard};
use crate::faults::{FaultStage, LinkFaults};
use crate::plant::{
    EnvElement, Environment, Hand, MasterDevice, OutOfWorkspace, PhantomGeometry, SlaveArm,
};
use crate::scenario::{Scenario, ScenarioError};
use crate::trace::{JumpEvent, RunInfo, Sample, Trace};
use firmware::core::Telemetry;
use firmware::BoardConfig;

/// Why a run could not be completed.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The scenario does not validate.
    Scenario(ScenarioError),
    /// The master device left the reachable workspace (inverse kinematics
    /// has no solution).
    Workspace { t: f64, x: f64 },
    /// A plant state became non-finite.
    Diverged { t: f64, what: &'static str },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Scenario(e) => write!(f, "{e}"),
            SimError::Workspace { t, x } => write!(
                f,
                "master device out of its workspace at t = {t:.3} s (x = {x:.4} m)"
            ),
            SimError::Diverged { t, what } => {
                write!(f, "simulation diverged at t = {t:.3} s: {what} not finite")
            }
        }
    }
}

impl std::error::Error for SimError {}

impl From<ScenarioError> for SimError {
    fn from(e: ScenarioError) -> Self {
        SimError::Scenario(e)
    }
}

/// Largest frame and frame count of a byte stream (as the sender wrote it).
#[derive(Debug, Default)]
struct FrameMeter {
    len: usize,
    max: usize,
    frames: u64,
}

impl FrameMeter {
    fn feed(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.len += 1;
            if b == 0 {
                self.max = self.max.max(self.len);
                self.frames += 1;
                self.len = 0;
            }
        }
    }
}

/// One direction of one link: what the sender wrote, then the faults (a
/// clean link passes the bytes straight through).
#[derive(Debug)]
struct Pipe {
    meter: FrameMeter,
    stage: Option<FaultStage>,
    clean: Vec<u8>,
}

impl Pipe {
    fn new(faults: &LinkFaults, seed: u64) -> Self {
        Self {
            meter: FrameMeter::default(),
            stage: (!faults.is_clean()).then(|| FaultStage::new(faults.clone(), seed, 0)),
            clean: Vec::new(),
        }
    }

    fn send(&mut self, now_us: u64, bytes: &[u8]) {
        self.meter.feed(bytes);
        match self.stage.as_mut() {
            Some(st) => st.push(now_us, bytes),
            None => self.clean.extend_from_slice(bytes),
        }
    }

    fn recv(&mut self, now_us: u64, out: &mut Vec<u8>) {
        match self.stage.as_mut() {
            Some(st) => st.pop_ready(now_us, out),
            None => out.append(&mut self.clean),
        }
    }
}

fn finite(t: f64, v: f64, what: &'static str) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::Diverged { t, what })
    }
}

/// The plant side of one tick's sample (master device, firmware telemetry,
/// arm, environment); the slave-controller fields stay at their defaults
/// for the caller to fill. Shared by the lockstep and real-time runners.
pub(crate) fn plant_sample(
    t: f64,
    hand: &Hand,
    master: &MasterDevice,
    arm: &SlaveArm,
    env: &Environment,
    tel: &Telemetry,
    f_sensor: f64,
) -> Sample {
    Sample {
        t,
        x_hand_ref: hand.target(t),
        f_hand: hand.force(t, master.x, master.v),
        x_m: master.x,
        v_m: master.v,
        f_m: master.f_motor,
        x_proxy: tel.x_proxy.to_si(),
        x_obj_master: tel.x_obj.map(|p| p.to_si()),
        x_s: arm.x,
        v_s: arm.v,
        f_e: env.force(arm.x_tool, arm.v_tool),
        f_sensor,
        x_env: env.surface(),
        x_task: tel.x_proxy.to_si(),
        f_task: tel.f_task.to_si(),
        f_cmd: arm.f_cmd,
        watchdog: tel.watchdog,
        ..Sample::default()
    }
}

/// Physics over `[t, t + 1 ms)` in `n_sub` substeps. Shared by the
/// lockstep and real-time runners.
pub(crate) fn step_plants(
    t: f64,
    n_sub: u32,
    hand: &Hand,
    master: &mut MasterDevice,
    arm: &mut SlaveArm,
    env: &mut Environment,
) {
    let n_sub = n_sub.max(1);
    let dt = 1e-3 / n_sub as f64;
    for i in 0..n_sub {
        let ts = t + i as f64 * dt;
        env.update_presence(ts);
        let f_hand = hand.force(ts, master.x, master.v);
        master.step(dt, f_hand);
        arm.step(dt, env);
    }
}

/// Run `s` in lockstep and record every tick.
pub fn run_lockstep(s: &Scenario) -> Result<Trace, SimError> {
    s.validate()?;
    let wall0 = Instant::now();
    let cfg = &s.controller;
    let bcfg = s.board.config()?;
    let geom = PhantomGeometry::from_board(&bcfg);
    let hand = s.operator.hand();
    let ws = |e: OutOfWorkspace, t: f64| SimError::Workspace { t, x: e.x };

    let mut master = MasterDevice::new(s.master, geom, hand.mass).map_err(|e| ws(e, 0.0))?;
    let mut board = master_board(&bcfg);
    let limits = torque_limits_unm(&bcfg);
    let mut arm = SlaveArm::new(s.slave, s.seed);
    let mut slave_board = SlaveBoard::new(s.slave.command_timeout);
    let mut env = Environment::new(&s.environment);
    let mut engine = Some(Engine::new(cfg.clone()));
    // Host process kill and restart (lockstep stand-in for `mmt-host`).
    let kill_us = s.faults.kill_host_at.map(|t| (t * 1e6).round() as u64);
    let restart_us = kill_us.and_then(|k| {
        s.faults
            .restart_host_after
            .map(|d| k + (d * 1e6).round() as u64)
    });
    let mut host_killed = false;

    let seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let f = &s.faults;
    let mut up_m = Pipe::new(&f.up, seed ^ 1);
    let mut down_m = Pipe::new(&f.down, seed ^ 2);
    let mut up_s = Pipe::new(&f.slave_up, seed ^ 3);
    let mut down_s = Pipe::new(&f.slave_down, seed ^ 4);
    // Counters of engines that were killed.
    let (mut dead_lost, mut dead_bad, mut jumps_before) = (0u64, 0u64, (0u32, 0u32));

    let n_ticks = (s.duration * 1000.0).round() as u64;
    let mut samples = Vec::with_capacity(n_ticks as usize);
    let mut events = Vec::new();
    let mut rx: Vec<u8> = Vec::with_capacity(64);
    let mut slave_reply: Vec<u8> = Vec::new();
    let mut bytes_m = Vec::with_capacity(64);
    let mut bytes_s = Vec::with_capacity(64);
    let mut last_detections = 0u32;

    for k in 0..n_ticks {
        let now_us = k * 1000;
        let t = k as f64 * 1e-3;

        // Host process kill / restart.
        if !host_killed && kill_us.is_some_and(|k| now_us >= k) {
            if let Some(e) = engine.take() {
                let st = e.stats();
                dead_lost += st.master.seq.lost as u64 + st.slave.seq.lost as u64;
                dead_bad += st.master.bad() as u64 + st.slave.bad() as u64;
                let o = e.last_output();
                jumps_before.0 += o.map_or(0, |o| o.detections);
                jumps_before.1 += o.map_or(0, |o| o.removals);
            }
            host_killed = true;
        }
        if host_killed && engine.is_none() && restart_us.is_some_and(|r| now_us >= r) {
            engine = Some(Engine::new(cfg.clone()));
        }

        // 1. Master board.
        master.update_joints().map_err(|e| ws(e, t))?;
        board.encoders_mut().counts = master.encoder_counts();
        rx.clear();
        down_m.recv(now_us, &mut rx);
        board.serial_mut().rx.extend(rx.iter().copied());
        // The emulated parts are infallible.
        let _ = board.tick(now_us as u32);
        master.set_torques(motor_torques(&mut board, limits));
        up_m.send(now_us, &std::mem::take(&mut board.serial_mut().tx));

        // 2. Slave board.
        let mut raw_s = std::mem::take(&mut slave_reply);
        let f_sensor = slave_board.tick(now_us, &mut arm, &mut raw_s);
        up_s.send(now_us, &raw_s);

        // 3. Host (its slave command reaches the board in this tick).
        bytes_m.clear();
        up_m.recv(now_us, &mut bytes_m);
        bytes_s.clear();
        up_s.recv(now_us, &mut bytes_s);
        if let Some(e) = engine.as_mut() {
            e.on_master_bytes(now_us, &bytes_m);
            e.on_slave_bytes(now_us, &bytes_s);
            let out = e.tick(now_us);
            down_m.send(now_us, &out.to_master);
            down_s.send(now_us, &out.to_slave);
        }
        rx.clear();
        down_s.recv(now_us, &mut rx);
        slave_board.receive(now_us, &rx, &mut arm, &mut slave_reply);

        // 4. Record.
        let tel = board.core().telemetry();
        let so = engine.as_ref().and_then(|e| e.last_output().copied());
        let detections = jumps_before.0 + so.map_or(0, |o| o.detections);
        if detections > last_detections {
            events.push(JumpEvent {
                t,
                x_m: master.x,
                x_s: arm.x,
            });
        }
        last_detections = detections;
        samples.push(Sample {
            x_obj_slave: so.and_then(|o| o.model),
            force_mode: so.is_some_and(|o| o.force_mode),
            detections,
            removals: jumps_before.1 + so.map_or(0, |o| o.removals),
            ..plant_sample(t, &hand, &master, &arm, &env, &tel, f_sensor)
        });

        // 5. Physics over [t_k, t_k+1).
        step_plants(t, s.substeps, &hand, &mut master, &mut arm, &mut env);
        finite(t, master.x, "master position")?;
        finite(t, arm.x, "slave arm position")?;
        finite(t, arm.x_tool, "slave tool position")?;
    }

    let (live_lost, live_bad) = engine.as_ref().map_or((0, 0), |e| {
        let st = e.stats();
        (
            st.master.seq.lost as u64 + st.slave.seq.lost as u64,
            st.master.bad() as u64 + st.slave.bad() as u64,
        )
    });
    let tel = board.core().telemetry();
    let frames_bad = dead_bad
        + live_bad
        + board.decoder().stats().bad() as u64
        + slave_board.decoder().stats().bad() as u64;
    let frames_lost = dead_lost + live_lost + tel.rx_lost as u64;
    let info = RunInfo {
        frame_bytes_max_up: up_m.meter.max.max(up_s.meter.max),
        frame_bytes_max_down: down_m.meter.max.max(down_s.meter.max),
        frames_up: up_m.meter.frames + up_s.meter.frames,
        frames_down: down_m.meter.frames + down_s.meter.frames,
        // Seen by the receivers as sequence gaps (includes the pipes' drops).
        frames_lost,
        frames_bad,
        detection_events: events,
        sim_time: n_ticks as f64 * 1e-3,
        wall_time: wall0.elapsed().as_secs_f64(),
        ..scenario_info(s, &bcfg)
    };
    Ok(Trace { info, samples })
}

/// The facts of a run that come from its scenario (id, architecture, delay,
/// true stiffness, force limits); the runners add the link figures.
pub(crate) fn scenario_info(s: &Scenario, bcfg: &BoardConfig) -> RunInfo {
    let cfg = &s.controller;
    RunInfo {
        id: s.id.clone(),
        architecture: architecture_serde::name(cfg.architecture).to_string(),
        round_trip_delay: s.round_trip_delay(),
        transition_render_time: cfg.delay_ms_down * 1e-3 + cfg.t_fade,
        true_stiffness: s.environment.iter().find_map(|e| match *e {
            EnvElement::Spring { stiffness, .. } => Some(stiffness),
            _ => None,
        }),
        master_force_limit: cfg.master_force_limit.min(bcfg.force_limit as f64),
        slave_force_limit: cfg.slave_force_limit.min(s.slave.force_limit),
        ..RunInfo::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short(id: &str, secs: f64) -> Scenario {
        let mut s = Scenario::builtin_by_id(id)
            .expect("shipped")
            .expect("parses");
        s.duration = secs;
        s
    }

    fn fingerprint(t: &Trace) -> Vec<String> {
        t.samples.iter().map(|s| format!("{s:?}")).collect()
    }

    #[test]
    fn same_scenario_and_seed_give_the_same_run() {
        let s = short("fig3d", 1.5);
        let a = run_lockstep(&s).expect("run");
        let b = run_lockstep(&s).expect("run");
        assert_eq!(a.samples.len(), 1500);
        assert_eq!(fingerprint(&a), fingerprint(&b));
        let mut s2 = s.clone();
        s2.seed += 1;
        let c = run_lockstep(&s2).expect("run");
        assert_ne!(
            fingerprint(&a),
            fingerprint(&c),
            "the seed drives the sensor noise"
        );
    }

    #[test]
    fn a_lossy_link_is_counted_and_the_run_goes_on() {
        let mut s = short("fig2c", 1.5);
        s.faults.up.loss = 0.05;
        s.faults.down.corrupt = 0.002;
        let t = run_lockstep(&s).expect("run");
        assert!(t.info.frames_lost > 0, "{:?}", t.info);
        assert!(t.info.frames_bad > 0, "{:?}", t.info);
        // The firmware and host still hold the session: the master renders
        // the object found in contact.
        assert!(t.samples.last().is_some_and(|p| p.x_obj_master.is_some()));
    }

    #[test]
    fn a_killed_host_trips_both_watchdogs_and_a_restarted_one_takes_over() {
        let mut s = short("fig2c", 4.0);
        s.faults.kill_host_at = Some(2.0);
        s.faults.restart_host_after = Some(0.5);
        let t = run_lockstep(&s).expect("run");
        let at = |time: f64| &t.samples[(time * 1000.0).round() as usize];
        // In contact and rendering the object before the kill.
        assert!(at(1.9).x_obj_master.is_some() && at(1.9).f_m < -1.0);
        // The master watchdog (50 ms) trips and fades the force out; the
        // slave board (50 ms command timeout) ramps the actuator to zero
        // over the next 100 ms.
        assert!(at(2.1).watchdog, "master watchdog");
        assert!(at(2.45).f_m.abs() < 0.05, "master force {}", at(2.45).f_m);
        assert_eq!(at(2.16).f_cmd, 0.0);
        // The new host opens new sessions, finds the object again and the
        // master renders it.
        assert!(!at(3.9).watchdog);
        assert!(at(3.9).x_obj_master.is_some());
        assert!(at(3.9).detections >= 2, "detections {}", at(3.9).detections);
    }

    #[test]
    fn bad_scenarios_are_refused_before_running() {
        let mut s = short("fig2c", 1.0);
        s.operator.damping = f64::NAN;
        match run_lockstep(&s) {
            Err(SimError::Scenario(ScenarioError::Invalid { key, .. })) => {
                assert_eq!(key, "operator.damping")
            }
            other => panic!("{other:?}"),
        }
    }
}
