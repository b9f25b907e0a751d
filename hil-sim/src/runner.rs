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

use std::time::Instant;

use slave_core::engine::Engine;

use crate::faults::{FaultStage, LinkFaults};
use crate::link::{FrameMeter, PerDir};
use crate::rig::{Rig, SimError};
use crate::scenario::Scenario;
use crate::trace::{JumpLog, RunInfo, Sample, Trace};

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

/// A host process that the fault script kills and restarts (lockstep
/// stand-in for `mmt-host`); the counters of killed engines are kept.
struct Host {
    cfg: slave_core::config::Config,
    engine: Option<Engine>,
    kill_us: Option<u64>,
    restart_us: Option<u64>,
    killed: bool,
    dead_lost: u64,
    dead_bad: u64,
    /// Detections and removals of the killed engines.
    jumps_before: (u32, u32),
}

impl Host {
    fn new(s: &Scenario) -> Self {
        let kill_us = s.faults.kill_host_at.map(|t| (t * 1e6).round() as u64);
        let restart_us = kill_us.and_then(|k| {
            s.faults
                .restart_host_after
                .map(|d| k + (d * 1e6).round() as u64)
        });
        Self {
            cfg: s.controller.clone(),
            engine: Some(Engine::new(s.controller.clone())),
            kill_us,
            restart_us,
            killed: false,
            dead_lost: 0,
            dead_bad: 0,
            jumps_before: (0, 0),
        }
    }

    /// Kill or restart the engine when the fault script says so.
    fn faults(&mut self, now_us: u64) {
        if !self.killed && self.kill_us.is_some_and(|k| now_us >= k) {
            if let Some(e) = self.engine.take() {
                let (lost, bad) = link_counts(&e);
                self.dead_lost += lost;
                self.dead_bad += bad;
                let o = e.last_output();
                self.jumps_before.0 += o.map_or(0, |o| o.detections);
                self.jumps_before.1 += o.map_or(0, |o| o.removals);
            }
            self.killed = true;
        }
        if self.killed && self.engine.is_none() && self.restart_us.is_some_and(|r| now_us >= r) {
            self.engine = Some(Engine::new(self.cfg.clone()));
        }
    }

    /// The slave-controller fields of a sample.
    fn fill(&self, smp: &mut Sample) {
        let so = self.engine.as_ref().and_then(|e| e.last_output().copied());
        smp.x_obj_slave = so.and_then(|o| o.model.x_obj());
        smp.force_mode = so.is_some_and(|o| o.force_mode);
        smp.k_estimate = so.and_then(|o| o.k_estimate);
        smp.structure_changes = so.map_or(0, |o| o.structure_changes);
        smp.detections = self.jumps_before.0 + so.map_or(0, |o| o.detections);
        smp.removals = self.jumps_before.1 + so.map_or(0, |o| o.removals);
        if let Some(o) = so {
            smp.set_estimated_surfaces(
                o.model3
                    .slots
                    .map(|slot| slot.surface.map(|s| (s.normal.0, s.offset_m))),
            );
        }
    }

    /// Sequence gaps and refused frames seen by every engine of the run.
    fn lost_and_bad(&self) -> (u64, u64) {
        let (lost, bad) = self.engine.as_ref().map_or((0, 0), link_counts);
        (self.dead_lost + lost, self.dead_bad + bad)
    }
}

fn link_counts(e: &Engine) -> (u64, u64) {
    let st = e.stats();
    (
        st.master.seq.lost as u64 + st.slave.seq.lost as u64,
        st.master.bad() as u64 + st.slave.bad() as u64,
    )
}

/// The pipes of the four link directions, seeded apart.
fn pipes(s: &Scenario) -> PerDir<Pipe> {
    let seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    PerDir::from_fn(|d| Pipe::new(s.faults.link(d), seed ^ (d.index() as u64 + 1)))
}

/// The byte buffers of the lockstep links, kept from tick to tick so that
/// they are allocated once per run, not once per tick.
#[derive(Debug, Default)]
struct Wires {
    /// Host bytes for a board (master side, then slave side).
    rx: Vec<u8>,
    /// What the master board writes in a tick.
    tx: Vec<u8>,
    /// Board bytes for the host.
    bytes_m: Vec<u8>,
    bytes_s: Vec<u8>,
    /// What the slave board writes in a tick: its replies to the host's
    /// bytes of the tick before (`reply`), then its state frame.
    raw_s: Vec<u8>,
    reply: Vec<u8>,
}

/// One tick `k` in the order of the module comment, steps 1 to 4;
/// returns the sample of `t_k`.
fn tick(
    k: u64,
    rig: &mut Rig,
    host: &mut Host,
    p: &mut PerDir<Pipe>,
    w: &mut Wires,
) -> Result<Sample, SimError> {
    let now_us = k * 1000;
    let t = k as f64 * 1e-3;
    host.faults(now_us);

    // 1. Master board.
    w.rx.clear();
    p.down.recv(now_us, &mut w.rx);
    w.tx.clear();
    rig.master_tick(now_us, t, &w.rx, &mut w.tx)?;
    p.up.send(now_us, &w.tx);

    // 2. Slave board.
    w.raw_s.clear();
    w.raw_s.append(&mut w.reply);
    let f_sensor = rig.slave_tick(now_us, &mut w.raw_s);
    p.slave_up.send(now_us, &w.raw_s);

    // 3. Host (its slave command reaches the board in this tick).
    w.bytes_m.clear();
    w.bytes_s.clear();
    p.up.recv(now_us, &mut w.bytes_m);
    p.slave_up.recv(now_us, &mut w.bytes_s);
    if let Some(e) = host.engine.as_mut() {
        e.on_master_bytes(now_us, &w.bytes_m);
        e.on_slave_bytes(now_us, &w.bytes_s);
        let out = e.tick(now_us);
        p.down.send(now_us, &out.to_master);
        p.slave_down.send(now_us, &out.to_slave);
    }
    w.rx.clear();
    p.slave_down.recv(now_us, &mut w.rx);
    rig.slave_receive(now_us, &w.rx, &mut w.reply);

    // 4. Record.
    let mut smp = rig.sample(t, f_sensor);
    host.fill(&mut smp);
    Ok(smp)
}

/// Run `s` in lockstep and record every tick.
pub fn run_lockstep(s: &Scenario) -> Result<Trace, SimError> {
    s.validate()?;
    let wall0 = Instant::now();
    let bcfg = s.board_config()?;
    let mut rig = Rig::new(s, &bcfg)?;
    let mut host = Host::new(s);
    let mut pipes = pipes(s);

    let n_ticks = (s.duration * 1000.0).round() as u64;
    let mut samples = Vec::with_capacity(n_ticks as usize);
    let mut jumps = JumpLog::default();
    let mut wires = Wires::default();
    for k in 0..n_ticks {
        let smp = tick(k, &mut rig, &mut host, &mut pipes, &mut wires)?;
        jumps.record(&smp);
        samples.push(smp);
        // 5. Physics over [t_k, t_k+1).
        rig.step(k as f64 * 1e-3)?;
    }

    let (lost, bad) = host.lost_and_bad();
    let tel = rig.telemetry();
    let frames_bad = bad
        + rig.board.decoder().stats().bad() as u64
        + rig.slave_board.decoder().stats().bad() as u64;
    let p = &pipes;
    let info = RunInfo {
        frame_bytes_max_up: p.up.meter.max.max(p.slave_up.meter.max),
        frame_bytes_max_down: p.down.meter.max.max(p.slave_down.meter.max),
        frames_up: p.up.meter.frames + p.slave_up.meter.frames,
        frames_down: p.down.meter.frames + p.slave_down.meter.frames,
        // Seen by the receivers as sequence gaps (includes the pipes' drops).
        frames_lost: lost + tel.rx_lost as u64,
        frames_bad,
        detection_events: jumps.events,
        sim_time: n_ticks as f64 * 1e-3,
        wall_time: wall0.elapsed().as_secs_f64(),
        ..s.run_info(&bcfg, rig.truth())
    };
    Ok(Trace { info, samples })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::ScenarioError;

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
