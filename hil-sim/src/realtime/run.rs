//! The real-time loop: the [`Rig`] paced by the wall clock at 1 kHz,
//! talking to `mmt-host` over the ptys through the fault stages.
//!
//! Per tick (board clock `now_us`, run time `t = k ms`):
//! 1. kill or restart `mmt-host` when the fault script says so;
//! 2. read what the host wrote on each pty, pass it through the line's
//!    down fault stage into the board (the master board decodes it inside
//!    its own `tick`, the slave board at once);
//! 3. tick the master board (encoders from the plant, PWM back to the
//!    plant) and the slave board (sensor sample, state report); their
//!    frames go through the up fault stages onto the ptys;
//! 4. record the sample of `t` and integrate the plants over one tick.
//!
//! The boards' clock (`now_us`) and the plants advance exactly 1 ms per
//! tick whatever the tick's lateness: lateness is measured and reported,
//! and to the host it looks like link jitter, as a late UART interrupt
//! would; it never stretches a firmware ramp against the physics step.
//! Before `t = 0` the boards tick with the plants frozen until both
//! handshakes are done (at most `[realtime] startup_timeout`).
//!
//! `mmt-host` gets the scenario's `[controller]` as its `--config`, is
//! stopped with SIGINT so it flushes its log and writes its summary
//! (`--summary`), and a killed one is restarted on fresh pty pairs.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use host::pacing::Pacer;
use protocol::frame::{DecodeStats, Decoder};
use protocol::Packet;

use super::error::RealtimeError;
use super::host_log::fill_slave_side;
use super::host_process::{
    kill_host, stop_host, tail, HostLauncher, HostProc, HostRole, HostRun, RtGuard,
};
use super::links::{DirFigures, LinkFigures, Spread, Tap};
use super::network::{NetworkRun, Relay};
use super::pty::Line;
use super::rekey::rekey_figures;
use super::scenario::{Deployment, RealtimeScenario};
use crate::faults::{FaultStage, FaultStats};
use crate::link::{Dir, PerDir};
use crate::rig::Rig;
use crate::trace::{RunInfo, Sample, Trace};

/// Everything a real-time run produced.
#[derive(Debug, Clone)]
pub struct RealtimeRun {
    pub trace: Trace,
    pub link: LinkFigures,
    /// Injected faults per direction.
    pub faults: PerDir<FaultStats>,
    /// Decoder counters of the emulated boards.
    pub master_rx: DecodeStats,
    pub slave_rx: DecodeStats,
    pub hosts: Vec<HostRun>,
    /// Run times at which a `Hello` reached the master board.
    pub master_hellos: Vec<f64>,
    /// Run times at which a `Hello` reached the slave board.
    pub slave_hellos: Vec<f64>,
    /// Per sample: index of the host process whose command drove the arm.
    pub host_of_sample: Vec<Option<usize>>,
    /// Two sites: the network between them (`None` in the one-PC mode).
    pub network: Option<NetworkRun>,
}

/// Where the run puts the host's files.
#[derive(Debug, Clone)]
pub struct RealtimeOptions {
    pub host_bin: PathBuf,
    /// Directory for the host config, logs and stderr.
    pub work_dir: PathBuf,
    /// SCHED_FIFO priority for the board emulators and `mmt-host`
    /// (`--rt-priority`); None = normal scheduling.
    pub rt_priority: Option<u8>,
    /// Give each host `--mcap` (its logs also as MCAP, beside the CSVs).
    pub mcap: bool,
    /// Give the one-PC host (or the slave site) `--foxglove` on this
    /// address.
    pub foxglove: Option<SocketAddr>,
}

/// Every this many ticks the loop watches the lines for the rest of the
/// tick and stamps when the host's next frame arrives (see [`LinkFigures`]).
const PROBE_EVERY: u64 = 10;
/// A probe stops this long before the next deadline.
const PROBE_MARGIN: Duration = Duration::from_micros(100);

/// Wall-clock stamps of a run and the latencies taken from them, us.
#[derive(Default)]
struct Timing {
    /// Wall time of every board tick.
    tick_wall: Vec<u64>,
    rtts: Vec<f64>,
    up_lat: Vec<f64>,
    down_lat: Vec<f64>,
    slave_down_lat: Vec<f64>,
    /// Wall time at which a probe saw bytes arrive on each line.
    probe: [Option<u64>; 2],
    /// Arrival on the pty of each periodic host frame, by sequence
    /// number, decoded before the fault stage.
    pre: [Decoder; 2],
    arrivals: [HashMap<u16, u64>; 2],
}

impl Timing {
    /// The first frame of what arrived after a probe arrived at the
    /// probe's stamp; `seq` picks the periodic host packet of that line.
    fn stamp_arrival(&mut self, line: usize, rx: &[u8], seq: impl Fn(&Packet) -> Option<u16>) {
        let Some(at) = self.probe[line].take() else {
            return;
        };
        self.pre[line].reset();
        let arr = &mut self.arrivals[line];
        let mut first = true;
        self.pre[line].feed(rx, |r| {
            if let (Ok(p), true) = (r, first) {
                if let Some(s) = seq(&p) {
                    arr.insert(s, at);
                    first = false;
                }
            }
        });
    }
}

/// The `mmt-host` processes of a run and the fault script that kills and
/// restarts them.
struct Hosts<'a> {
    launcher: HostLauncher<'a>,
    current: Option<HostProc>,
    done: Vec<HostRun>,
    next: usize,
    kill_at: Option<f64>,
    restart_at: Option<f64>,
    /// Two sites: the `master-site` process (`current` is the slave site).
    master_site: Option<HostProc>,
}

/// Two sites: the relay between them and each site's key pair (private
/// key file; its public key is beside it, `FILE.pub`).
struct TwoSite {
    relay: Relay,
    slave_key: std::path::PathBuf,
    master_key: std::path::PathBuf,
}

/// The state of a real-time run between ticks.
struct RtLoop<'a> {
    rs: &'a RealtimeScenario,
    rig: Rig,
    stages: PerDir<FaultStage>,
    taps: PerDir<Tap>,
    lines: [Line; 2],
    hosts: Hosts<'a>,
    two_site: Option<TwoSite>,
    timing: Timing,
    start: Instant,
    pacer: Pacer,
    /// Configured round-trip delay, us.
    delay_us: f64,
    samples: Vec<Sample>,
    /// Per sample: the last command the slave board took (host index,
    /// `t_host_us`).
    sample_cmd: Vec<Option<(usize, u64)>>,
    last_cmd: Option<(usize, u64)>,
    master_hellos: Vec<f64>,
    slave_hellos: Vec<f64>,
    /// Board clock at which both sessions were up (run time 0).
    started: Option<u64>,
    /// Ticks before `t = 0`.
    preroll: u64,
    /// Run ticks done.
    k: u64,
    /// Board ticks done (preroll included).
    iter: u64,
    probe_in: u64,
}

/// Run `rs` in real time against the `mmt-host` at `opts.host_bin`.
pub fn run_realtime(
    rs: &RealtimeScenario,
    opts: &RealtimeOptions,
) -> Result<RealtimeRun, RealtimeError> {
    let s = &rs.scenario;
    s.validate()?;
    std::fs::create_dir_all(&opts.work_dir)
        .map_err(|e| RealtimeError::Io(format!("creating {}: {e}", opts.work_dir.display())))?;
    let config_path = opts.work_dir.join(format!("{}-host.toml", s.id));
    let config_text = toml::to_string(&s.controller)
        .map_err(|e| RealtimeError::Io(format!("controller config as TOML: {e}")))?;
    std::fs::write(&config_path, config_text)
        .map_err(|e| RealtimeError::Io(format!("writing {}: {e}", config_path.display())))?;
    let launcher = HostLauncher {
        bin: &opts.host_bin,
        dir: &opts.work_dir,
        id: &s.id,
        config: config_path,
        baud: rs.realtime.baud,
        rt_priority: opts.rt_priority,
        rekey_interval_s: rs.realtime.rekey_interval_s,
        mcap: opts.mcap,
        foxglove: opts.foxglove,
    };
    // The board emulators run on this thread: give it the same real-time
    // priority as the host for the run, and normal scheduling afterwards.
    let _rt = opts.rt_priority.map(RtGuard::enter);
    let mut lp = RtLoop::new(rs, launcher)?;
    let n_ticks = (s.duration * 1000.0).round() as u64;
    while lp.k < n_ticks {
        lp.tick()?;
    }
    lp.finish()
}

impl<'a> RtLoop<'a> {
    fn new(rs: &'a RealtimeScenario, launcher: HostLauncher<'a>) -> Result<Self, RealtimeError> {
        let s = &rs.scenario;
        let bcfg = s
            .board_config()
            .map_err(|e| RealtimeError::Sim(e.to_string()))?;
        let rig = Rig::new(s, &bcfg)?;
        let seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // Run time stays 0 until the sessions are up (`set_t0`).
        let stages = PerDir::from_fn(|d| {
            let faults = rs.faults.link(d).clone();
            FaultStage::new(faults, seed ^ (d.index() as u64 + 11), u64::MAX)
        });
        let lines = [Line::open()?, Line::open()?];
        let start = Instant::now();
        let (first, master_site, two_site) = match rs.realtime.deployment {
            Deployment::OnePc => {
                let role = HostRole::Local([&lines[0], &lines[1]]);
                (launcher.spawn(0, role, None, f64::NAN)?, None, None)
            }
            Deployment::TwoSite => {
                let ts = start_two_site(rs, &launcher, start, seed)?;
                let slave = HostRole::SlaveSite(&lines[1], ts.relay.slave_listen);
                let slave_peer = host::net::key::public_path(&ts.master_key);
                let master_peer = host::net::key::public_path(&ts.slave_key);
                let keys = Some((ts.slave_key.as_path(), slave_peer.as_path()));
                let first = launcher.spawn(0, slave, keys, f64::NAN)?;
                let master = HostRole::MasterSite(&lines[0], ts.relay.master_facing);
                let keys = Some((ts.master_key.as_path(), master_peer.as_path()));
                let m = launcher.spawn(0, master, keys, f64::NAN)?;
                (first, Some(m), Some(ts))
            }
        };
        let n_ticks = (s.duration * 1000.0).round() as u64;
        let kill_at = rs.faults.kill_host_at;
        let mut timing = Timing::default();
        timing.tick_wall.reserve(n_ticks as usize + 1000);
        Ok(Self {
            rs,
            rig,
            stages,
            taps: PerDir::default(),
            lines,
            hosts: Hosts {
                launcher,
                current: Some(first),
                done: Vec::new(),
                next: 1,
                kill_at,
                restart_at: kill_at
                    .zip(rs.faults.restart_host_after)
                    .map(|(k, r)| k + r),
                master_site,
            },
            two_site,
            timing,
            start,
            pacer: Pacer::new(Duration::from_micros(1000), start),
            delay_us: (s.controller.delay_ms_up + s.controller.delay_ms_down) * 1e3
                + rs.network_round_trip_us(),
            samples: Vec::with_capacity(n_ticks as usize),
            sample_cmd: Vec::with_capacity(n_ticks as usize),
            last_cmd: None,
            master_hellos: Vec::new(),
            slave_hellos: Vec::new(),
            started: None,
            preroll: 0,
            k: 0,
            iter: 0,
            probe_in: PROBE_EVERY,
        })
    }

    /// One board tick on the next deadline.
    fn tick(&mut self) -> Result<(), RealtimeError> {
        let wall_us = self.pacer.wait().duration_since(self.start).as_micros() as u64;
        self.timing.tick_wall.push(wall_us);
        // The boards keep their own clock, one tick per deadline, as a
        // timer-driven board would: a late tick delays their I/O but never
        // stretches their ramps and watchdogs against the 1 ms physics step.
        self.iter += 1;
        let now_us = self.iter * 1000;
        let running = self.started.is_some();
        let t = self.k as f64 * 1e-3;
        let host_index = self.hosts.done.len();

        // 1. Host process faults.
        self.host_faults(running, t)?;
        let t_hello = if running {
            t
        } else {
            -1e-3 * self.preroll as f64
        };

        // 2. Host -> boards.
        let to_master = self.host_to_master(now_us, wall_us, running, t_hello);
        let mut slave_out = Vec::with_capacity(128);
        self.host_to_slave(
            now_us,
            wall_us,
            running,
            t_hello,
            host_index,
            &mut slave_out,
        );

        // 3. Boards -> host.
        let mut tx = Vec::new();
        self.rig.master_tick(now_us, t, &to_master, &mut tx)?;
        self.send(Dir::Up, now_us, &tx);
        let f_sensor = self.rig.slave_tick(now_us, &mut slave_out);
        self.send(Dir::SlaveUp, now_us, &slave_out);

        if !running {
            return self.preroll_tick(now_us);
        }

        // 4. Record, then integrate over [t, t + 1 ms).
        // The slave-side fields come from the host's log afterwards.
        self.samples.push(self.rig.sample(t, f_sensor));
        self.sample_cmd.push(self.last_cmd);
        self.rig.step(t)?;
        self.k += 1;
        self.probe();
        Ok(())
    }

    /// Kill or restart `mmt-host` when the fault script says so; a host
    /// that exits on its own ends the run.
    fn host_faults(&mut self, running: bool, t: f64) -> Result<(), RealtimeError> {
        let h = &mut self.hosts;
        if running {
            if h.current.is_some() && h.kill_at.is_some_and(|ka| t >= ka) && h.done.is_empty() {
                if let Some(p) = h.current.take() {
                    h.done.push(kill_host(p, t));
                }
            }
            if h.current.is_none() && h.restart_at.is_some_and(|ra| t >= ra) && h.next == 1 {
                // Fresh lines, like a replugged adapter: the old far ends
                // may still be exclusive (TIOCEXCL outlives the dead host
                // while we hold them open), which refuses a non-root open.
                self.lines = [Line::open()?, Line::open()?];
                let lines = HostRole::Local([&self.lines[0], &self.lines[1]]);
                h.current = Some(h.launcher.spawn(h.next, lines, None, t)?);
                h.next += 1;
            }
        }
        if let Some(p) = h.master_site.as_mut() {
            if let Ok(Some(status)) = p.child.try_wait() {
                return Err(RealtimeError::Host(format!(
                    "master-site exited early ({status}); its last output:\n{}",
                    tail(&p.run.stderr, 10)
                )));
            }
        }
        if let Some(p) = h.current.as_mut() {
            if let Ok(Some(status)) = p.child.try_wait() {
                return Err(RealtimeError::Host(format!(
                    "exited early ({status}); its last output:\n{}",
                    tail(&p.run.stderr, 10)
                )));
            }
        } else {
            for l in self.lines.iter_mut() {
                l.discard_far();
            }
        }
        Ok(())
    }

    /// What the host wrote on the master line, through the down fault
    /// stage and its tap; the bytes for the master board.
    fn host_to_master(
        &mut self,
        now_us: u64,
        wall_us: u64,
        running: bool,
        t_hello: f64,
    ) -> Vec<u8> {
        let mut rx = Vec::with_capacity(1024);
        self.lines[0].read(&mut rx);
        self.timing.stamp_arrival(0, &rx, |p| match p {
            Packet::HostToMaster(h) => Some(h.seq),
            _ => None,
        });
        let passed = self.pass(Dir::Down, now_us, &rx);
        let (timing, delay_us) = (&mut self.timing, self.delay_us);
        let hellos = &mut self.master_hellos;
        self.taps.down.feed(&passed, |p| match p {
            Packet::HostToMaster(h) if running => {
                // Wall time from the board tick that wrote the echoed
                // packet: to this tick (round trip), to the reply's
                // arrival on the line (up, host included), and from there
                // to this tick (down).
                let echo_tick = (h.t_echo_us / 1000) as usize;
                let sent = echo_tick
                    .checked_sub(1)
                    .and_then(|i| timing.tick_wall.get(i))
                    .copied();
                let arrived = timing.arrivals[0].remove(&h.seq);
                if let Some(sent) = sent {
                    timing
                        .rtts
                        .push(wall_us.saturating_sub(sent) as f64 - delay_us);
                    if let Some(a) = arrived {
                        timing.up_lat.push(a.saturating_sub(sent) as f64 - delay_us);
                    }
                }
                if let Some(a) = arrived {
                    timing.down_lat.push(wall_us.saturating_sub(a) as f64);
                }
            }
            Packet::Hello(_) => hellos.push(t_hello),
            _ => {}
        });
        passed
    }

    /// What the host wrote on the slave line, through its fault stage and
    /// tap, into the slave board; its replies go to `slave_out`.
    fn host_to_slave(
        &mut self,
        now_us: u64,
        wall_us: u64,
        running: bool,
        t_hello: f64,
        host_index: usize,
        slave_out: &mut Vec<u8>,
    ) {
        let mut rx = Vec::with_capacity(1024);
        self.lines[1].read(&mut rx);
        self.timing.stamp_arrival(1, &rx, |p| match p {
            Packet::SlaveCommand(c) => Some(c.seq),
            _ => None,
        });
        let passed = self.pass(Dir::SlaveDown, now_us, &rx);
        let timing = &mut self.timing;
        let (last_cmd, hellos) = (&mut self.last_cmd, &mut self.slave_hellos);
        self.taps.slave_down.feed(&passed, |p| match p {
            Packet::SlaveCommand(c) => {
                *last_cmd = Some((host_index, c.t_host_us as u64));
                if let Some(a) = timing.arrivals[1].remove(&c.seq) {
                    if running {
                        timing.slave_down_lat.push(wall_us.saturating_sub(a) as f64);
                    }
                }
            }
            Packet::Hello(_) => hellos.push(t_hello),
            _ => {}
        });
        self.rig.slave_receive(now_us, &passed, slave_out);
    }

    /// `bytes` through the fault stage of `dir`: what comes out now.
    fn pass(&mut self, dir: Dir, now_us: u64, bytes: &[u8]) -> Vec<u8> {
        let st = &mut self.stages[dir];
        st.push(now_us, bytes);
        let mut passed = Vec::with_capacity(1024);
        st.pop_ready(now_us, &mut passed);
        passed
    }

    /// A board's bytes through the up fault stage and its tap onto its line.
    fn send(&mut self, dir: Dir, now_us: u64, bytes: &[u8]) {
        let passed = self.pass(dir, now_us, bytes);
        self.taps[dir].feed(&passed, |_| {});
        let line = if dir == Dir::Up { 0 } else { 1 };
        self.lines[line].write(&passed);
    }

    /// Before `t = 0`: start the run once both handshakes are done, give
    /// up after the startup timeout.
    fn preroll_tick(&mut self, now_us: u64) -> Result<(), RealtimeError> {
        self.preroll += 1;
        let master_up = self.rig.telemetry().session;
        let slave_up = self.rig.slave_board.session();
        if master_up && slave_up {
            self.started = Some(now_us);
            for st in self.stages.iter_mut() {
                st.set_t0(now_us);
            }
            if let Some(ts) = &self.two_site {
                ts.relay.set_t0(self.start.elapsed().as_micros() as u64);
            }
            for p in [&mut self.hosts.current, &mut self.hosts.master_site]
                .into_iter()
                .flatten()
            {
                p.run.started_at = -1e-3 * self.preroll as f64;
            }
            return Ok(());
        }
        let startup_ticks = (self.rs.realtime.startup_timeout * 1000.0).round() as u64;
        if self.preroll <= startup_ticks {
            return Ok(());
        }
        let stderr = self.hosts.current.as_ref().map(|p| p.run.stderr.clone());
        if let Some(p) = self.hosts.current.take() {
            stop_host(p);
        }
        if let Some(p) = self.hosts.master_site.take() {
            stop_host(p);
        }
        let up = |b: bool| if b { "up" } else { "none" };
        Err(RealtimeError::Handshake(format!(
            "no session within {} s (master board: {}, slave board: {}); mmt-host said:\n{}",
            self.rs.realtime.startup_timeout,
            up(master_up),
            up(slave_up),
            stderr.map(|p| tail(&p, 10)).unwrap_or_default()
        )))
    }

    /// Every [`PROBE_EVERY`] ticks, stamp the arrival of the host's next
    /// frames: watch the lines until shortly before the next deadline. A
    /// line that already has bytes waiting is left out (their arrival time
    /// is unknown).
    fn probe(&mut self) {
        self.probe_in -= 1;
        if self.probe_in != 0 {
            return;
        }
        self.probe_in = PROBE_EVERY;
        let p = &self.pacer;
        let next = self.start + Duration::from_micros(1000 * (p.ticks + p.skipped + 1));
        let until = next.checked_sub(PROBE_MARGIN).unwrap_or(next);
        let mut watch = [!self.lines[0].pending(), !self.lines[1].pending()];
        while watch.iter().any(|w| *w) {
            let now = Instant::now();
            if now >= until {
                break;
            }
            for (i, w) in watch.iter_mut().enumerate() {
                if *w && self.lines[i].pending() {
                    self.timing.probe[i] = Some(now.duration_since(self.start).as_micros() as u64);
                    *w = false;
                }
            }
            std::hint::spin_loop();
        }
    }

    /// Stop the host, take the slave-side state from the logs, and sum up.
    fn finish(mut self) -> Result<RealtimeRun, RealtimeError> {
        let wall = self.start.elapsed().as_secs_f64();
        if let Some(ts) = &self.two_site {
            ts.relay.end_attacks();
        }
        if let Some(p) = self.hosts.current.take() {
            self.hosts.done.push(stop_host(p));
        }
        let master_site = self.hosts.master_site.take().map(stop_host);
        let hosts = std::mem::take(&mut self.hosts.done);
        let round_trip_s = self.rs.network_round_trip_us() * 1e-6;
        let network = self.two_site.take().zip(master_site).map(|(ts, m)| {
            let (relay, answers_us) = ts.relay.finish();
            NetworkRun {
                rekeys: rekey_figures(&self.samples, &answers_us, round_trip_s),
                ..NetworkRun::new(&self.rs.network, relay, m, hosts.first())
            }
        });
        let side = fill_slave_side(&mut self.samples, &self.sample_cmd, &hosts)?;
        let link = self.link_figures(&hosts);
        let (taps, d) = (&self.taps, &link.dirs);
        let n_ticks = self.samples.len() as u64;
        let bcfg = self
            .rs
            .scenario
            .board_config()
            .map_err(|e| RealtimeError::Sim(e.to_string()))?;
        let info = RunInfo {
            frame_bytes_max_up: taps.up.meter.max.max(taps.slave_up.meter.max),
            frame_bytes_max_down: taps.down.meter.max.max(taps.slave_down.meter.max),
            frames_up: d.up.sent + d.slave_up.sent,
            frames_down: d.down.sent + d.slave_down.sent,
            frames_lost: d.iter().map(|f| f.lost).sum(),
            frames_bad: d.iter().map(|f| f.bad).sum(),
            detection_events: side.events,
            sim_time: n_ticks as f64 * 1e-3,
            wall_time: wall,
            // With two sites the delay is the network's: the run's facts
            // (round trip, the master's render time after a transition)
            // are those of the lockstep twin, which adds it.
            ..self.rs.lockstep_twin().run_info(&bcfg, self.rig.truth())
        };
        Ok(RealtimeRun {
            trace: Trace {
                info,
                samples: self.samples,
            },
            link,
            faults: self.stages.map(|st| *st.stats()),
            master_rx: *self.rig.board.decoder().stats(),
            slave_rx: *self.rig.slave_board.decoder().stats(),
            hosts,
            master_hellos: self.master_hellos,
            slave_hellos: self.slave_hellos,
            host_of_sample: side.host_of_sample,
            network,
        })
    }

    /// The link figures: board-side counts here, host-side counts from the
    /// summaries of the processes that exited normally.
    fn link_figures(&self, hosts: &[HostRun]) -> LinkFigures {
        let sum = |f: &dyn Fn(&slave_core::log::Summary) -> u64| {
            hosts
                .iter()
                .filter_map(|h| h.summary.as_ref())
                .map(f)
                .sum::<u64>()
        };
        let host_pct = |f: &dyn Fn(&slave_core::log::Summary) -> Option<u64>| {
            hosts
                .first()
                .and_then(|h| h.summary.as_ref())
                .and_then(f)
                .map(|v| v as f64)
        };
        let tel = self.rig.telemetry();
        let master_rx = *self.rig.board.decoder().stats();
        let slave_rx = *self.rig.slave_board.decoder().stats();
        let (lat, t) = (&self.pacer.lateness, &self.timing);
        LinkFigures {
            dirs: PerDir {
                up: DirFigures {
                    sent: self.stages.up.stats().frames_in,
                    received: sum(&|s| s.master.frames_in),
                    bad: sum(&|s| s.master.bad as u64),
                    lost: sum(&|s| s.master.lost as u64),
                },
                down: DirFigures {
                    sent: sum(&|s| s.master.frames_out),
                    received: master_rx.frames_ok as u64,
                    bad: master_rx.bad() as u64,
                    lost: tel.rx_lost as u64,
                },
                slave_up: DirFigures {
                    sent: self.stages.slave_up.stats().frames_in,
                    received: sum(&|s| s.slave.frames_in),
                    bad: sum(&|s| s.slave.bad as u64),
                    lost: sum(&|s| s.slave.lost as u64),
                },
                slave_down: DirFigures {
                    sent: sum(&|s| s.slave.frames_out),
                    received: slave_rx.frames_ok as u64,
                    bad: slave_rx.bad() as u64,
                    lost: self.taps.slave_down.seq.stats().lost as u64,
                },
            },
            tick_lateness: Spread {
                count: lat.count() as usize,
                p50_us: lat.percentile(0.5).map(|v| v as f64),
                p99_us: lat.percentile(0.99).map(|v| v as f64),
                max_us: (lat.count() > 0).then_some(lat.max() as f64),
            },
            ticks: self.pacer.ticks,
            late_ticks: self.pacer.late,
            skipped_ticks: self.pacer.skipped,
            host_lateness_p50_us: host_pct(&|s| s.lateness_p50_us),
            host_lateness_p99_us: host_pct(&|s| s.lateness_p99_us),
            host_lateness_max_us: host_pct(&|s| Some(s.lateness_max_us)),
            round_trip: Spread::of(&t.rtts),
            up_one_way: Spread::of(&t.up_lat),
            down_one_way: Spread::of(&t.down_lat),
            slave_down_one_way: Spread::of(&t.slave_down_lat),
            pty_tx_dropped: self.lines.iter().map(|l| l.tx_dropped).sum(),
            pty_errors: self.lines.iter().map(|l| l.errors).sum(),
        }
    }
}

/// A fresh key pair per site in the work directory and the relay on
/// loopback (it knows the slave site's public key, as any attacker may).
fn start_two_site(
    rs: &RealtimeScenario,
    launcher: &HostLauncher<'_>,
    start: Instant,
    seed: u64,
) -> Result<TwoSite, RealtimeError> {
    let pair = |site: &str| {
        let key = launcher.dir.join(format!("{}-{site}.key", launcher.id));
        // `keygen` never overwrites: a stale key of an earlier run goes first.
        let _ = std::fs::remove_file(&key);
        let _ = std::fs::remove_file(host::net::key::public_path(&key));
        host::net::keygen(&key)
            .map(|public| (key, public))
            .map_err(|e| RealtimeError::Io(format!("link key: {e}")))
    };
    let (slave_key, slave_public) = pair("slave-site")?;
    let (master_key, _) = pair("master-site")?;
    let relay = Relay::start(&rs.network, start, seed, slave_public)
        .map_err(|e| RealtimeError::Io(format!("UDP relay on 127.0.0.1: {e}")))?;
    Ok(TwoSite {
        relay,
        slave_key,
        master_key,
    })
}
