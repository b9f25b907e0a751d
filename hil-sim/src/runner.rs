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

use firmware::BoardConfig;
use host::config::architecture_serde;
use host::engine::Engine;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::boards::{master_board, motor_torques, torque_limits_unm, SlaveBoard};
use crate::plant::{EnvElement, Environment, MasterDevice, OutOfWorkspace, PhantomGeometry, SlaveArm};
use crate::scenario::{LinkSpec, Scenario, ScenarioError};
use crate::trace::{JumpEvent, RunInfo, Sample, Trace};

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

/// Frame-level impairments of one direction of one link, and its counters.
#[derive(Debug)]
struct Pipe {
    spec: LinkSpec,
    rng: ChaCha8Rng,
    /// Bytes of the frame being assembled.
    partial: Vec<u8>,
    max_frame: usize,
    frames: u64,
    dropped: u64,
}

impl Pipe {
    fn new(spec: LinkSpec, seed: u64) -> Self {
        Self {
            spec,
            rng: ChaCha8Rng::seed_from_u64(seed),
            partial: Vec::new(),
            max_frame: 0,
            frames: 0,
            dropped: 0,
        }
    }

    /// Move `bytes` across, frame by frame, dropping or corrupting frames
    /// with the configured probabilities; appends to `out`.
    fn carry(&mut self, bytes: &[u8], out: &mut Vec<u8>) {
        let impaired = self.spec.loss > 0.0 || self.spec.corrupt > 0.0;
        for &b in bytes {
            self.partial.push(b);
            if b != 0 {
                continue;
            }
            self.frames += 1;
            self.max_frame = self.max_frame.max(self.partial.len());
            if impaired && self.rng.gen::<f64>() < self.spec.loss {
                self.dropped += 1;
            } else {
                if impaired && self.partial.len() > 1 && self.rng.gen::<f64>() < self.spec.corrupt {
                    let i = self.rng.gen_range(0..self.partial.len() - 1);
                    let bit = 1u8 << self.rng.gen_range(0..8);
                    self.partial[i] ^= bit;
                }
                out.extend_from_slice(&self.partial);
            }
            self.partial.clear();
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

/// Run `s` in lockstep and record every tick.
pub fn run_lockstep(s: &Scenario) -> Result<Trace, SimError> {
    s.validate()?;
    let wall0 = Instant::now();
    let cfg = &s.controller;
    let bcfg = BoardConfig::default();
    let geom = PhantomGeometry::from_board(&bcfg);
    let hand = s.operator.hand();
    let ws = |e: OutOfWorkspace, t: f64| SimError::Workspace { t, x: e.x };

    let mut master = MasterDevice::new(s.master, geom, hand.mass).map_err(|e| ws(e, 0.0))?;
    let mut board = master_board(&bcfg);
    let limits = torque_limits_unm(&bcfg);
    let mut arm = SlaveArm::new(s.slave, s.seed);
    let mut slave_board = SlaveBoard::new(s.slave.command_timeout);
    let mut env = Environment::new(&s.environment);
    let mut engine = Engine::new(cfg.clone());

    let seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut up_m = Pipe::new(s.link, seed ^ 1);
    let mut down_m = Pipe::new(s.link, seed ^ 2);
    let mut up_s = Pipe::new(s.link, seed ^ 3);
    let mut down_s = Pipe::new(s.link, seed ^ 4);

    let n_ticks = (s.duration * 1000.0).round() as u64;
    let n_sub = s.substeps.max(1);
    let dt = 1e-3 / n_sub as f64;

    let mut samples = Vec::with_capacity(n_ticks as usize);
    let mut events = Vec::new();
    let mut to_master_next: Vec<u8> = Vec::new();
    let mut slave_reply: Vec<u8> = Vec::new();
    let mut bytes_m = Vec::with_capacity(64);
    let mut bytes_s = Vec::with_capacity(64);
    let mut last_detections = 0u32;

    for k in 0..n_ticks {
        let now_us = k * 1000;
        let t = k as f64 * 1e-3;

        // 1. Master board.
        master.update_joints().map_err(|e| ws(e, t))?;
        board.encoders_mut().counts = master.encoder_counts();
        board.serial_mut().rx.extend(to_master_next.drain(..));
        // The emulated parts are infallible.
        let _ = board.tick(now_us as u32);
        master.set_torques(motor_torques(&mut board, limits));
        bytes_m.clear();
        up_m.carry(&std::mem::take(&mut board.serial_mut().tx), &mut bytes_m);

        // 2. Slave board.
        let mut raw_s = std::mem::take(&mut slave_reply);
        let f_sensor = slave_board.tick(now_us, &mut arm, &mut raw_s);
        bytes_s.clear();
        up_s.carry(&raw_s, &mut bytes_s);

        // 3. Host.
        engine.on_master_bytes(now_us, &bytes_m);
        engine.on_slave_bytes(now_us, &bytes_s);
        let out = engine.tick(now_us);
        down_m.carry(&out.to_master, &mut to_master_next);
        let mut cmd = Vec::new();
        down_s.carry(&out.to_slave, &mut cmd);
        slave_board.receive(now_us, &cmd, &mut arm, &mut slave_reply);

        // 4. Record.
        let tel = board.core().telemetry();
        let so = engine.last_output().copied();
        let detections = so.map_or(0, |o| o.detections);
        if detections > last_detections {
            events.push(JumpEvent {
                t,
                x_m: master.x,
                x_s: arm.x,
            });
        }
        last_detections = detections;
        samples.push(Sample {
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
            x_obj_slave: so.and_then(|o| o.model),
            x_env: env.surface(),
            x_task: tel.x_proxy.to_si(),
            f_task: tel.f_task.to_si(),
            force_mode: so.is_some_and(|o| o.force_mode),
            f_cmd: arm.f_cmd,
            detections,
            removals: so.map_or(0, |o| o.removals),
            watchdog: tel.watchdog,
        });

        // 5. Physics over [t_k, t_k+1).
        for i in 0..n_sub {
            let ts = t + i as f64 * dt;
            env.update_presence(ts);
            let f_hand = hand.force(ts, master.x, master.v);
            master.step(dt, f_hand);
            arm.step(dt, &mut env);
        }
        finite(t, master.x, "master position")?;
        finite(t, arm.x, "slave arm position")?;
        finite(t, arm.x_tool, "slave tool position")?;
    }

    let st = engine.stats();
    let tel = board.core().telemetry();
    let frames_bad = st.master.bad() as u64
        + st.slave.bad() as u64
        + board.decoder().stats().bad() as u64
        + slave_board.decoder().stats().bad() as u64;
    let frames_lost = st.master.seq.lost as u64 + st.slave.seq.lost as u64 + tel.rx_lost as u64;
    let true_stiffness = s.environment.iter().find_map(|e| match *e {
        EnvElement::Spring { stiffness, .. } => Some(stiffness),
        _ => None,
    });
    let info = RunInfo {
        id: s.id.clone(),
        architecture: architecture_serde::name(cfg.architecture).to_string(),
        round_trip_delay: s.round_trip_delay(),
        true_stiffness,
        master_force_limit: cfg.master_force_limit.min(bcfg.force_limit as f64),
        slave_force_limit: cfg.slave_force_limit.min(s.slave.force_limit),
        frame_bytes_max_up: up_m.max_frame.max(up_s.max_frame),
        frame_bytes_max_down: down_m.max_frame.max(down_s.max_frame),
        frames_up: up_m.frames + up_s.frames,
        frames_down: down_m.frames + down_s.frames,
        // Seen by the receivers as sequence gaps (includes the pipes' drops).
        frames_lost,
        frames_bad,
        detection_events: events,
        sim_time: n_ticks as f64 * 1e-3,
        wall_time: wall0.elapsed().as_secs_f64(),
    };
    Ok(Trace { info, samples })
}
