//! Real-time software-in-the-loop: `hil-sim realtime FILE.toml`.
//!
//! The emulated master board (the real [`firmware::Board`] on simulated
//! encoders, motors and serial) and the emulated slave board (robot arm and
//! environment) run here, paced by the wall clock at 1 kHz with absolute
//! deadlines ([`host::pacing::Pacer`]). Each board has its own
//! pseudo-terminal pair; the real `mmt-host` binary runs as a child process
//! on the far ends, exactly as it would against hardware. A
//! [`FaultStage`](crate::faults) sits on each direction of each
//! link, between the board and its pty.
//!
//! Per tick (board clock `now_us`, run time `t = k ms`):
//! 1. kill or restart `mmt-host` when the fault script says so;
//! 2. read what the host wrote on each pty, pass it through the link's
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
//! The slave controller's own state (model, mode, jump counters) lives in
//! `mmt-host`; it comes from the host's `--log` CSV. Every `SlaveCommand`
//! carries the host tick time it was made in (`t_host_us`), and the log row
//! of that tick has the same time, so each sample takes the host state that
//! produced the command acting on the arm at that moment: no clock offset
//! estimate is needed. After a kill the counters of the next host process
//! continue from the last logged ones (a killed process loses the unflushed
//! end of its log, at most its 64 KiB buffer, about 0.4 s).
//!
//! A scenario file is a lockstep scenario plus an optional `[faults]` table
//! ([`crate::faults`]) and `[realtime]` table ([`RealtimeSpec`]). `mmt-host`
//! is found through [`HOST_BIN_ENV`] or next to the current executable (see
//! [`find_host_bin`]); it gets the scenario's `[controller]` as its
//! `--config`, is stopped with SIGINT (the `kill` command) so it flushes its
//! log and prints its summary, and is restarted on fresh pty pairs.
//!
//! Timing on a shared machine: the loop and `mmt-host` are ordinary
//! processes; other load shows as tick lateness. For the timing figures of
//! the hardware case run under a real-time policy, for example
//! `chrt -f 10 hil-sim realtime ...` (root or CAP_SYS_NICE).

use std::collections::HashMap;
use std::fmt;
use std::fs::File;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clap::Args;
use host::pacing::Pacer;
use protocol::frame::{DecodeStats, Decoder};
use protocol::seq::SeqTracker;
use protocol::Packet;
use serde::{Deserialize, Serialize};
use serialport::{SerialPort, TTYPort};

use crate::boards::{master_board, motor_torques, torque_limits_unm, SlaveBoard};
use crate::faults::{FaultConfig, FaultError, FaultStage, FaultStats, LinkFaults};
use crate::metrics::{self, Metrics};
use crate::plant::{Environment, MasterDevice, PhantomGeometry, SlaveArm};
use crate::report;
use crate::runner;
use crate::scenario::{Scenario, ScenarioError};
use crate::trace::{JumpEvent, RunInfo, Trace};

/// Environment variable naming the `mmt-host` binary to run.
pub const HOST_BIN_ENV: &str = "MMT_HOST_BIN";

/// Bytes a pty may hold back before the oldest are dropped (a UART with
/// nobody listening loses its bytes; a pty would block instead).
const MAX_BACKLOG: usize = 4096;

/// Every this many ticks the loop watches the lines for the rest of the
/// tick and stamps when the host's next frame arrives (see [`LinkFigures`]).
const PROBE_EVERY: u64 = 10;
/// A probe stops this long before the next deadline.
const PROBE_MARGIN: Duration = Duration::from_micros(100);

/// How long a stopped `mmt-host` gets to flush its log and exit.
const STOP_GRACE: Duration = Duration::from_secs(3);

/// The `[realtime]` table of a scenario file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealtimeSpec {
    /// Baud rate passed to `mmt-host` (a pty carries bytes at any rate).
    pub baud: u32,
    /// Longest wait for both handshakes after `mmt-host` starts, s.
    pub startup_timeout: f64,
}

impl Default for RealtimeSpec {
    fn default() -> Self {
        Self {
            baud: 460_800,
            startup_timeout: 5.0,
        }
    }
}

/// A scenario for a real-time run: the lockstep [`Scenario`] plus the
/// `[faults]` and `[realtime]` tables.
#[derive(Debug, Clone, PartialEq)]
pub struct RealtimeScenario {
    pub scenario: Scenario,
    pub faults: FaultConfig,
    pub realtime: RealtimeSpec,
}

impl RealtimeScenario {
    /// Parse a scenario file: `[faults]` and `[realtime]` are taken out, the
    /// rest must be a valid [`Scenario`].
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        let mut table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| ScenarioError::Parse(e.to_string()))?;
        let has_extra = table.contains_key("faults") || table.contains_key("realtime");
        let faults: FaultConfig = match table.remove("faults") {
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[faults]: {e}")))?,
            None => FaultConfig::default(),
        };
        let realtime: RealtimeSpec = match table.remove("realtime") {
            Some(v) => v
                .try_into()
                .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[realtime]: {e}")))?,
            None => RealtimeSpec::default(),
        };
        // Without the extra tables the file itself is a lockstep scenario,
        // and its errors point at its own lines.
        let scenario = if has_extra {
            let rest = toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))?;
            Scenario::from_toml_str(&rest)?
        } else {
            Scenario::from_toml_str(text)?
        };
        faults
            .validate()
            .map_err(|FaultError { key, reason }| ScenarioError::Invalid { key, reason })?;
        if !(realtime.startup_timeout.is_finite()
            && (0.1..=60.0).contains(&realtime.startup_timeout))
        {
            return Err(ScenarioError::Invalid {
                key: "realtime.startup_timeout".into(),
                reason: format!(
                    "must be between 0.1 and 60 s (got {})",
                    realtime.startup_timeout
                ),
            });
        }
        if realtime.baud == 0 {
            return Err(ScenarioError::Invalid {
                key: "realtime.baud".into(),
                reason: "must be positive".into(),
            });
        }
        Ok(Self {
            scenario,
            faults,
            realtime,
        })
    }

    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Self::from_toml_str(&text).map_err(|e| match e {
            ScenarioError::Parse(m) => ScenarioError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// The real-time scenarios shipped in `hil-sim/scenarios/realtime/`.
    pub fn builtin() -> Vec<(&'static str, &'static str)> {
        vec![
            ("rt-clean", include_str!("../scenarios/realtime/clean.toml")),
            (
                "rt-jitter",
                include_str!("../scenarios/realtime/jitter.toml"),
            ),
            (
                "rt-loss10",
                include_str!("../scenarios/realtime/loss10.toml"),
            ),
            ("rt-burst", include_str!("../scenarios/realtime/burst.toml")),
            (
                "rt-garbage",
                include_str!("../scenarios/realtime/garbage.toml"),
            ),
            (
                "rt-cut200",
                include_str!("../scenarios/realtime/cut200.toml"),
            ),
            (
                "rt-host-restart",
                include_str!("../scenarios/realtime/host-restart.toml"),
            ),
        ]
    }
}

/// Why a real-time run failed.
#[derive(Debug)]
pub enum RealtimeError {
    Scenario(ScenarioError),
    /// `mmt-host` not found or not startable.
    Host(String),
    /// A pseudo-terminal could not be created or used.
    Pty(String),
    /// No handshake within the startup timeout.
    Handshake(String),
    /// The plants left their valid range.
    Sim(String),
    Io(String),
}

impl fmt::Display for RealtimeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RealtimeError::Scenario(e) => write!(f, "{e}"),
            RealtimeError::Host(m) => write!(f, "mmt-host: {m}"),
            RealtimeError::Pty(m) => write!(f, "pseudo-terminal: {m}"),
            RealtimeError::Handshake(m) => write!(f, "handshake: {m}"),
            RealtimeError::Sim(m) => write!(f, "simulation: {m}"),
            RealtimeError::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for RealtimeError {}

impl From<ScenarioError> for RealtimeError {
    fn from(e: ScenarioError) -> Self {
        RealtimeError::Scenario(e)
    }
}

/// Locate `mmt-host`: `$MMT_HOST_BIN`, else next to the current executable
/// or one directory up (a test binary lives in `target/<profile>/deps/`,
/// the binaries in `target/<profile>/`). Build it with
/// `cargo build -p host --bin mmt-host` (same profile and target dir).
pub fn find_host_bin() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os(HOST_BIN_ENV) {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("{HOST_BIN_ENV}={} is not a file", p.display()))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("current executable unknown: {e}"))?;
    let name = format!("mmt-host{}", std::env::consts::EXE_SUFFIX);
    let mut tried = Vec::new();
    for dir in exe
        .parent()
        .into_iter()
        .flat_map(|d| [Some(d), d.parent()])
        .flatten()
    {
        let c = dir.join(&name);
        if c.is_file() {
            return Ok(c);
        }
        tried.push(c.display().to_string());
    }
    Err(format!(
        "binary not found (tried {}); build it with `cargo build -p host --bin mmt-host` \
         (same profile) or set {HOST_BIN_ENV}=/path/to/mmt-host",
        tried.join(", ")
    ))
}

/// One serial line: the board's end of a pty pair, and the far end the
/// host opens, kept open here so the line never hangs up while the host
/// is restarted.
struct Line {
    port: TTYPort,
    far: TTYPort,
    path: String,
    backlog: Vec<u8>,
    tx_dropped: u64,
    errors: u64,
}

impl Line {
    fn open() -> Result<Self, RealtimeError> {
        let (mut port, mut far) = TTYPort::pair()
            .map_err(|e| RealtimeError::Pty(format!("cannot create a pair: {e}")))?;
        let path = far
            .name()
            .ok_or_else(|| RealtimeError::Pty("the pty has no device name".into()))?;
        for p in [&mut port, &mut far] {
            p.set_timeout(Duration::ZERO)
                .map_err(|e| RealtimeError::Pty(format!("{path}: {e}")))?;
        }
        Ok(Self {
            port,
            far,
            path,
            backlog: Vec::new(),
            tx_dropped: 0,
            errors: 0,
        })
    }

    /// Everything the host has written so far.
    fn read(&mut self, out: &mut Vec<u8>) {
        read_ready(&mut self.port, out, &mut self.errors);
    }

    /// Bytes are waiting (without taking them).
    fn pending(&self) -> bool {
        self.port.bytes_to_read().is_ok_and(|n| n > 0)
    }

    /// Queue `bytes` and put as much on the line as it takes.
    fn write(&mut self, bytes: &[u8]) {
        self.backlog.extend_from_slice(bytes);
        if !self.backlog.is_empty() {
            match self.port.write(&self.backlog) {
                Ok(n) => {
                    self.backlog.drain(..n);
                }
                Err(e) if is_would_block(&e) => {}
                Err(_) => self.errors += 1,
            }
        }
        if self.backlog.len() > MAX_BACKLOG {
            let excess = self.backlog.len() - MAX_BACKLOG;
            self.backlog.drain(..excess);
            self.tx_dropped += excess as u64;
        }
    }

    /// With no host on the far end the bytes go nowhere, as on a UART.
    fn discard_far(&mut self) {
        let mut sink = Vec::new();
        let mut errors = 0;
        read_ready(&mut self.far, &mut sink, &mut errors);
    }
}

fn is_would_block(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
    )
}

fn read_ready(port: &mut TTYPort, out: &mut Vec<u8>, errors: &mut u64) {
    let mut buf = [0u8; 1024];
    loop {
        match port.bytes_to_read() {
            Ok(0) => return,
            Ok(_) => {}
            Err(_) => {
                *errors += 1;
                return;
            }
        }
        match port.read(&mut buf) {
            Ok(0) => return,
            Ok(n) => out.extend_from_slice(&buf[..n]),
            Err(e) if is_would_block(&e) => return,
            Err(_) => {
                *errors += 1;
                return;
            }
        }
    }
}

/// The four directions of the two links.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dir {
    Up,
    Down,
    SlaveUp,
    SlaveDown,
}

impl Dir {
    const ALL: [Dir; 4] = [Dir::Up, Dir::Down, Dir::SlaveUp, Dir::SlaveDown];

    fn faults(self, f: &FaultConfig) -> &LinkFaults {
        match self {
            Dir::Up => &f.up,
            Dir::Down => &f.down,
            Dir::SlaveUp => &f.slave_up,
            Dir::SlaveDown => &f.slave_down,
        }
    }
}

/// A decoder watching one direction (after its fault stage), for counts,
/// frame sizes and timestamps.
#[derive(Debug, Default)]
struct Tap {
    decoder: Decoder,
    partial: usize,
    max_frame: usize,
    seq: SeqTracker,
}

impl Tap {
    fn feed(&mut self, bytes: &[u8], mut f: impl FnMut(&Packet)) {
        for &b in bytes {
            self.partial += 1;
            if b == 0 {
                self.max_frame = self.max_frame.max(self.partial);
                self.partial = 0;
            }
            if let Some(Ok(p)) = self.decoder.push(b) {
                if let Some(s) = p.periodic_seq() {
                    self.seq.observe(s);
                }
                f(&p);
            }
        }
    }
}

/// One `mmt-host` process of the run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct HostRun {
    pub log: PathBuf,
    pub stderr: PathBuf,
    /// Run time it was started at, s (negative: before `t = 0`).
    pub started_at: f64,
    /// Run time it was killed at, s (`None`: stopped at the end with SIGINT).
    pub killed_at: Option<f64>,
    /// Exit status as text.
    pub exit: String,
    /// `key=value` pairs of its `summary` line (missing when killed).
    pub summary: HashMap<String, String>,
}

impl HostRun {
    fn num(&self, key: &str) -> u64 {
        self.summary
            .get(key)
            .and_then(|v| v.parse().ok())
            .unwrap_or(0)
    }
}

struct HostProc {
    child: Child,
    run: HostRun,
}

/// A run that ends early (an error, a panic) must not leave `mmt-host`
/// running: it has no `--duration`.
impl Drop for HostProc {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// Percentiles of a set of microsecond values.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Spread {
    pub count: usize,
    pub p50_us: Option<f64>,
    pub p99_us: Option<f64>,
    pub max_us: Option<f64>,
}

impl Spread {
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let pct = |p: f64| -> Option<f64> {
            if v.is_empty() {
                return None;
            }
            let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
            Some(v[rank - 1])
        };
        Self {
            count: v.len(),
            p50_us: pct(0.5),
            p99_us: pct(0.99),
            max_us: v.last().copied(),
        }
    }
}

/// Frame counts of one direction of one link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct DirFigures {
    /// Frames the sender wrote (before the fault stage).
    pub sent: u64,
    /// Frames the receiver decoded as valid.
    pub received: u64,
    /// Refused frames counted by the receiver's decoder.
    pub bad: u64,
    /// Sequence gaps of periodic packets seen by the receiver.
    pub lost: u64,
}

/// Link figures of a real-time run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct LinkFigures {
    /// Master board -> host.
    pub up: DirFigures,
    /// Host -> master board.
    pub down: DirFigures,
    /// Slave board -> host.
    pub slave_up: DirFigures,
    /// Host -> slave board.
    pub slave_down: DirFigures,
    /// Lateness of the boards' 1 kHz ticks against their absolute deadlines.
    pub tick_lateness: Spread,
    pub ticks: u64,
    /// Ticks more than `host::pacing::LATE_US` late.
    pub late_ticks: u64,
    /// Deadlines given up after falling far behind.
    pub skipped_ticks: u64,
    /// mmt-host's own tick lateness (first process), us.
    pub host_lateness_p50_us: Option<f64>,
    pub host_lateness_p99_us: Option<f64>,
    pub host_lateness_max_us: Option<f64>,
    /// Master board -> host -> master board on the wall clock, from
    /// `HostToMaster.t_echo_us` (the board tick that wrote the echoed
    /// packet), minus the configured delays: board write to board decode.
    pub round_trip: Spread,
    /// One-way legs of that round trip, split where the host's reply
    /// reaches the board's line. Every 10th tick the loop spins
    /// on the lines for the rest of the tick and stamps the arrival of the
    /// host's next frame, so each probe yields one sample of each leg.
    ///
    /// Up: master board write to the arrival of the host reply echoing it,
    /// minus the configured delays (the host's wait for its own tick and
    /// its processing included).
    pub up_one_way: Spread,
    /// Down: arrival of a `HostToMaster` on the board's line to its decode
    /// in a board tick (the wait for the board tick, plus any injected
    /// delay or jitter).
    pub down_one_way: Spread,
    /// The same for `SlaveCommand` on the slave board's line.
    pub slave_down_one_way: Spread,
    /// Bytes dropped because a pty would not take them.
    pub pty_tx_dropped: u64,
    pub pty_errors: u64,
}

/// Everything a real-time run produced.
#[derive(Debug, Clone)]
pub struct RealtimeRun {
    pub trace: Trace,
    pub link: LinkFigures,
    /// Injected faults per direction: up, down, slave_up, slave_down.
    pub faults: [FaultStats; 4],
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
}

/// Slave-side state of one host tick, from the host's CSV log.
#[derive(Debug, Clone, Copy, Default)]
struct HostRow {
    x_obj: Option<f64>,
    force_mode: bool,
    detections: u32,
    removals: u32,
}

/// Read the host log: rows by host tick time (us). A truncated last line
/// (killed process) is skipped.
fn read_host_log(path: &Path) -> Result<Vec<(u64, HostRow)>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("reading {}: {e}", path.display())),
    };
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return Ok(Vec::new());
    };
    let cols: Vec<&str> = header.split(',').collect();
    let col = |name: &str| {
        cols.iter()
            .position(|c| *c == name)
            .ok_or_else(|| format!("{}: no column `{name}`", path.display()))
    };
    let (ct, cx, cm, cd, cr) = (
        col("t")?,
        col("x_obj")?,
        col("mode")?,
        col("detections")?,
        col("removals")?,
    );
    let mut rows = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != cols.len() {
            continue;
        }
        let Ok(t) = f[ct].parse::<f64>() else {
            continue;
        };
        let (Ok(d), Ok(r)) = (f[cd].parse(), f[cr].parse()) else {
            continue;
        };
        rows.push((
            (t * 1e6).round() as u64,
            HostRow {
                x_obj: f[cx].parse().ok(),
                force_mode: f[cm] == "force",
                detections: d,
                removals: r,
            },
        ));
    }
    Ok(rows)
}

fn parse_summary(stderr: &Path) -> HashMap<String, String> {
    let text = std::fs::read_to_string(stderr).unwrap_or_default();
    let Some(line) = text.lines().rev().find(|l| l.contains("mmt-host: summary")) else {
        return HashMap::new();
    };
    line.split_whitespace()
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// SCHED_FIFO for the current thread while it lives.
struct RtGuard;

impl RtGuard {
    fn enter(priority: u8) -> Self {
        match host::pacing::set_realtime_priority(priority) {
            Ok(()) => eprintln!("hil-sim realtime: board emulators under SCHED_FIFO {priority}"),
            Err(e) => eprintln!("hil-sim realtime: warning: {e}; running at normal priority"),
        }
        RtGuard
    }
}

impl Drop for RtGuard {
    fn drop(&mut self) {
        host::pacing::clear_realtime_priority();
    }
}

struct HostLauncher<'a> {
    bin: &'a Path,
    dir: &'a Path,
    id: &'a str,
    config: PathBuf,
    baud: u32,
    rt_priority: Option<u8>,
}

impl HostLauncher<'_> {
    fn spawn(&self, index: usize, lines: [&Line; 2], t: f64) -> Result<HostProc, RealtimeError> {
        let log = self.dir.join(format!("{}-host{index}.csv", self.id));
        let stderr = self.dir.join(format!("{}-host{index}.log", self.id));
        let err_file = File::create(&stderr)
            .map_err(|e| RealtimeError::Io(format!("creating {}: {e}", stderr.display())))?;
        let mut cmd = Command::new(self.bin);
        if let Some(p) = self.rt_priority {
            cmd.arg("--rt-priority").arg(p.to_string());
        }
        let child = cmd
            .arg("--master")
            .arg(&lines[0].path)
            .arg("--slave")
            .arg(&lines[1].path)
            .arg("--baud")
            .arg(self.baud.to_string())
            .arg("--config")
            .arg(&self.config)
            .arg("--log")
            .arg(&log)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err_file)
            .spawn()
            .map_err(|e| {
                RealtimeError::Host(format!("cannot start {}: {e}", self.bin.display()))
            })?;
        Ok(HostProc {
            child,
            run: HostRun {
                log,
                stderr,
                started_at: t,
                ..Default::default()
            },
        })
    }
}

/// SIGINT (Ctrl-C) so the host flushes its log and prints its summary;
/// SIGKILL if it has not exited after [`STOP_GRACE`].
fn stop_host(mut p: HostProc) -> HostRun {
    let pid = p.child.id().to_string();
    let interrupted = Command::new("kill")
        .args(["-INT", &pid])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let deadline = Instant::now() + STOP_GRACE;
    let mut status = None;
    while interrupted && Instant::now() < deadline {
        match p.child.try_wait() {
            Ok(Some(s)) => {
                status = Some(s);
                break;
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(_) => break,
        }
    }
    if status.is_none() {
        let _ = p.child.kill();
        status = p.child.wait().ok();
    }
    let mut run = std::mem::take(&mut p.run);
    run.exit = status.map_or("unknown".into(), |s| s.to_string());
    run.summary = parse_summary(&run.stderr);
    run
}

fn kill_host(mut p: HostProc, t: f64) -> HostRun {
    let _ = p.child.kill();
    let mut run = std::mem::take(&mut p.run);
    run.exit = p
        .child
        .wait()
        .map_or("unknown".into(), |s| format!("{s} (killed)"));
    run.killed_at = Some(t);
    run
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
    };
    // The board emulators run on this thread: give it the same real-time
    // priority as the host for the run, and normal scheduling afterwards.
    let _rt = opts.rt_priority.map(RtGuard::enter);

    // Plants and boards, as the lockstep runner builds them.
    let bcfg = s
        .board
        .config()
        .map_err(|e| RealtimeError::Sim(e.to_string()))?;
    let geom = PhantomGeometry::from_board(&bcfg);
    let hand = s.operator.hand();
    let ws = |x: f64, t: f64| {
        RealtimeError::Sim(format!(
            "master device out of its workspace at t = {t:.3} s (x = {x:.4} m)"
        ))
    };
    let mut master = MasterDevice::new(s.master, geom, hand.mass).map_err(|e| ws(e.x, 0.0))?;
    let mut board = master_board(&bcfg);
    let limits = torque_limits_unm(&bcfg);
    let mut arm = SlaveArm::new(s.slave, s.seed);
    let mut slave_board = SlaveBoard::new(s.slave.command_timeout);
    let mut env = Environment::new(&s.environment);

    let seed = s.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut stages: Vec<FaultStage> = Dir::ALL
        .iter()
        .enumerate()
        .map(|(i, d)| {
            // Run time stays 0 until the sessions are up (`set_t0` below).
            FaultStage::new(
                d.faults(&rs.faults).clone(),
                seed ^ (i as u64 + 11),
                u64::MAX,
            )
        })
        .collect();
    let mut taps: Vec<Tap> = (0..4).map(|_| Tap::default()).collect();

    let mut lines = [Line::open()?, Line::open()?];
    let start = Instant::now();
    let mut host = Some(launcher.spawn(0, [&lines[0], &lines[1]], f64::NAN)?);
    let mut hosts: Vec<HostRun> = Vec::new();
    let mut next_host = 1;

    let n_ticks = (s.duration * 1000.0).round() as u64;
    let delay_us = (s.controller.delay_ms_up + s.controller.delay_ms_down) * 1e3;
    let kill_at = rs.faults.kill_host_at;
    let restart_at = kill_at
        .zip(rs.faults.restart_host_after)
        .map(|(k, r)| k + r);

    let mut pacer = Pacer::new(Duration::from_micros(1000), start);
    let startup_ticks = (rs.realtime.startup_timeout * 1000.0).round() as u64;
    let mut started: Option<u64> = None;
    let mut preroll = 0u64;
    let mut k = 0u64;
    let mut iter = 0u64;
    let mut tick_wall: Vec<u64> = Vec::with_capacity(n_ticks as usize + 1000);

    let mut samples = Vec::with_capacity(n_ticks as usize);
    let mut sample_cmd: Vec<Option<(usize, u64)>> = Vec::with_capacity(n_ticks as usize);
    let mut last_cmd: Option<(usize, u64)> = None;
    let mut rtts = Vec::new();
    let mut master_hellos = Vec::new();
    let mut slave_hellos = Vec::new();
    let mut rx = Vec::with_capacity(1024);
    let mut probe: [Option<u64>; 2] = [None, None];
    let mut probe_in = PROBE_EVERY;
    let mut up_lat = Vec::new();
    let mut down_lat = Vec::new();
    let mut slave_down_lat = Vec::new();
    // Arrival on the pty of each periodic host frame, by sequence number,
    // decoded before the fault stage.
    let mut pre = [Decoder::new(), Decoder::new()];
    let mut arrivals: [HashMap<u16, u64>; 2] = [HashMap::new(), HashMap::new()];
    let mut passed = Vec::with_capacity(1024);
    let mut slave_out = Vec::with_capacity(128);

    while k < n_ticks {
        let wall_us = pacer.wait().duration_since(start).as_micros() as u64;
        tick_wall.push(wall_us);
        // The boards keep their own clock, one tick per deadline, as a
        // timer-driven board would: a late tick delays their I/O but never
        // stretches their ramps and watchdogs against the 1 ms physics step.
        iter += 1;
        let now_us = iter * 1000;
        let running = started.is_some();
        let t = k as f64 * 1e-3;
        let host_index = hosts.len();

        // 1. Host process faults.
        if running {
            if host.is_some() && kill_at.is_some_and(|ka| t >= ka) && hosts.is_empty() {
                if let Some(p) = host.take() {
                    hosts.push(kill_host(p, t));
                }
            }
            if host.is_none() && restart_at.is_some_and(|ra| t >= ra) && next_host == 1 {
                // Fresh lines, like a replugged adapter: the old far ends
                // may still be exclusive (TIOCEXCL outlives the dead host
                // while we hold them open), which refuses a non-root open.
                lines = [Line::open()?, Line::open()?];
                host = Some(launcher.spawn(next_host, [&lines[0], &lines[1]], t)?);
                next_host += 1;
            }
        }
        if let Some(p) = host.as_mut() {
            if let Ok(Some(status)) = p.child.try_wait() {
                let stderr = p.run.stderr.clone();
                return Err(RealtimeError::Host(format!(
                    "exited early ({status}); its last output:\n{}",
                    tail(&stderr, 10)
                )));
            }
        } else {
            for l in lines.iter_mut() {
                l.discard_far();
            }
        }
        let t_hello = if running { t } else { -1e-3 * preroll as f64 };

        // 2. Host -> boards.
        rx.clear();
        lines[0].read(&mut rx);
        // The first frame of what arrived after a probe arrived at the
        // probe's stamp.
        if let Some(at) = probe[0].take() {
            pre[0].reset();
            let arr = &mut arrivals[0];
            let mut first = true;
            pre[0].feed(&rx, |r| {
                if let (Ok(Packet::HostToMaster(h)), true) = (r, first) {
                    arr.insert(h.seq, at);
                    first = false;
                }
            });
        }
        stages[1].push(now_us, &rx);
        passed.clear();
        stages[1].pop_ready(now_us, &mut passed);
        taps[1].feed(&passed, |p| match p {
            Packet::HostToMaster(h) if running => {
                // Wall time from the board tick that wrote the echoed
                // packet: to this tick (round trip), to the reply's
                // arrival on the line (up, host included), and from there
                // to this tick (down).
                let echo_tick = (h.t_echo_us / 1000) as usize;
                let sent = echo_tick.checked_sub(1).and_then(|i| tick_wall.get(i));
                let arrived = arrivals[0].remove(&h.seq);
                if let Some(&sent) = sent {
                    rtts.push(wall_us.saturating_sub(sent) as f64 - delay_us);
                    if let Some(a) = arrived {
                        up_lat.push(a.saturating_sub(sent) as f64 - delay_us);
                    }
                }
                if let Some(a) = arrived {
                    down_lat.push(wall_us.saturating_sub(a) as f64);
                }
            }
            Packet::Hello(_) => master_hellos.push(t_hello),
            _ => {}
        });
        board.serial_mut().rx.push(&passed);

        rx.clear();
        lines[1].read(&mut rx);
        if let Some(at) = probe[1].take() {
            pre[1].reset();
            let arr = &mut arrivals[1];
            let mut first = true;
            pre[1].feed(&rx, |r| {
                if let (Ok(Packet::SlaveCommand(c)), true) = (r, first) {
                    arr.insert(c.seq, at);
                    first = false;
                }
            });
        }
        stages[3].push(now_us, &rx);
        passed.clear();
        stages[3].pop_ready(now_us, &mut passed);
        taps[3].feed(&passed, |p| match p {
            Packet::SlaveCommand(c) => {
                last_cmd = Some((host_index, c.t_host_us as u64));
                if let Some(a) = arrivals[1].remove(&c.seq) {
                    if running {
                        slave_down_lat.push(wall_us.saturating_sub(a) as f64);
                    }
                }
            }
            Packet::Hello(_) => slave_hellos.push(t_hello),
            _ => {}
        });
        slave_out.clear();
        slave_board.receive(now_us, &passed, &mut arm, &mut slave_out);

        // 3. Boards -> host.
        master.update_joints().map_err(|e| ws(e.x, t))?;
        board.encoders_mut().counts = master.encoder_counts();
        // The emulated parts are infallible.
        let _ = board.tick(now_us as u32);
        master.set_torques(motor_torques(&mut board, limits));
        let tx = board.serial_mut().tx.as_slice().to_vec();
        board.serial_mut().tx.clear();
        stages[0].push(now_us, &tx);
        passed.clear();
        stages[0].pop_ready(now_us, &mut passed);
        taps[0].feed(&passed, |_| {});
        lines[0].write(&passed);

        let f_sensor = slave_board.tick(now_us, &mut arm, &mut slave_out);
        stages[2].push(now_us, &slave_out);
        passed.clear();
        stages[2].pop_ready(now_us, &mut passed);
        taps[2].feed(&passed, |_| {});
        lines[1].write(&passed);

        if !running {
            preroll += 1;
            if board.core().telemetry().session && slave_board.session() {
                started = Some(now_us);
                for st in stages.iter_mut() {
                    st.set_t0(now_us);
                }
                if let Some(p) = host.as_mut() {
                    p.run.started_at = -1e-3 * preroll as f64;
                }
            } else if preroll > startup_ticks {
                let stderr = host.as_ref().map(|p| p.run.stderr.clone());
                if let Some(p) = host.take() {
                    stop_host(p);
                }
                return Err(RealtimeError::Handshake(format!(
                    "no session within {} s (master board: {}, slave board: {}); mmt-host said:\n{}",
                    rs.realtime.startup_timeout,
                    if board.core().telemetry().session { "up" } else { "none" },
                    if slave_board.session() { "up" } else { "none" },
                    stderr.map(|p| tail(&p, 10)).unwrap_or_default()
                )));
            }
            continue;
        }

        // 4. Record, then integrate over [t, t + 1 ms).
        let tel = board.core().telemetry();
        // The slave-side fields come from the host's log afterwards.
        samples.push(runner::plant_sample(
            t, &hand, &master, &arm, &env, &tel, f_sensor,
        ));
        sample_cmd.push(last_cmd);
        runner::step_plants(t, s.substeps, &hand, &mut master, &mut arm, &mut env);
        if !(master.x.is_finite() && arm.x.is_finite() && arm.x_tool.is_finite()) {
            return Err(RealtimeError::Sim(format!(
                "plant diverged at t = {t:.3} s"
            )));
        }
        k += 1;

        // Stamp the arrival of the host's next frames: watch the lines
        // until shortly before the next deadline. A line that already has
        // bytes waiting is left out (their arrival time is unknown).
        probe_in -= 1;
        if probe_in == 0 {
            probe_in = PROBE_EVERY;
            let next = start + Duration::from_micros(1000 * (pacer.ticks + pacer.skipped + 1));
            let until = next.checked_sub(PROBE_MARGIN).unwrap_or(next);
            let mut watch = [!lines[0].pending(), !lines[1].pending()];
            while watch.iter().any(|w| *w) {
                let now = Instant::now();
                if now >= until {
                    break;
                }
                for (i, w) in watch.iter_mut().enumerate() {
                    if *w && lines[i].pending() {
                        probe[i] = Some(now.duration_since(start).as_micros() as u64);
                        *w = false;
                    }
                }
                std::hint::spin_loop();
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(p) = host.take() {
        hosts.push(stop_host(p));
    }

    // Slave-side state from the host logs, matched by the host tick time
    // carried in each command.
    let mut logs = Vec::new();
    for h in &hosts {
        let rows = read_host_log(&h.log).map_err(RealtimeError::Io)?;
        let by_t: HashMap<u64, HostRow> = rows.iter().copied().collect();
        let last = rows.last().map(|r| r.1).unwrap_or_default();
        logs.push((by_t, last));
    }
    let mut base = vec![(0u32, 0u32); logs.len()];
    for i in 1..logs.len() {
        let (d, r) = base[i - 1];
        base[i] = (d + logs[i - 1].1.detections, r + logs[i - 1].1.removals);
    }
    let mut prev = HostRow::default();
    let mut prev_host = None;
    let mut events = Vec::new();
    let mut last_det = 0;
    let mut host_of_sample = Vec::with_capacity(samples.len());
    for (smp, cmd) in samples.iter_mut().zip(&sample_cmd) {
        let row = cmd.and_then(|(h, t_us)| {
            let (by_t, _) = logs.get(h)?;
            let r = by_t.get(&t_us)?;
            Some((h, *r))
        });
        if let Some((h, r)) = row {
            prev = HostRow {
                detections: r.detections + base[h].0,
                removals: r.removals + base[h].1,
                ..r
            };
            prev_host = Some(h);
        }
        host_of_sample.push(cmd.map(|c| c.0).or(prev_host));
        smp.x_obj_slave = prev.x_obj;
        smp.force_mode = prev.force_mode;
        smp.detections = prev.detections;
        smp.removals = prev.removals;
        if prev.detections > last_det {
            events.push(JumpEvent {
                t: smp.t,
                x_m: smp.x_m,
                x_s: smp.x_s,
            });
        }
        last_det = prev.detections;
    }

    // Link figures.
    let sum = |key: &str| hosts.iter().map(|h| h.num(key)).sum::<u64>();
    let tel = board.core().telemetry();
    let master_rx = *board.decoder().stats();
    let slave_rx = *slave_board.decoder().stats();
    let first = hosts.first();
    let host_pct = |key: &str| {
        first
            .and_then(|h| h.summary.get(key))
            .and_then(|v| v.parse::<f64>().ok())
    };
    let lat = &pacer.lateness;
    let link = LinkFigures {
        up: DirFigures {
            sent: stages[0].stats().frames_in,
            received: sum("master_in"),
            bad: sum("master_bad"),
            lost: sum("master_lost"),
        },
        down: DirFigures {
            sent: sum("master_out"),
            received: master_rx.frames_ok as u64,
            bad: master_rx.bad() as u64,
            lost: tel.rx_lost as u64,
        },
        slave_up: DirFigures {
            sent: stages[2].stats().frames_in,
            received: sum("slave_in"),
            bad: sum("slave_bad"),
            lost: sum("slave_lost"),
        },
        slave_down: DirFigures {
            sent: sum("slave_out"),
            received: slave_rx.frames_ok as u64,
            bad: slave_rx.bad() as u64,
            lost: taps[3].seq.stats().lost as u64,
        },
        tick_lateness: Spread {
            count: lat.count() as usize,
            p50_us: lat.percentile(0.5).map(|v| v as f64),
            p99_us: lat.percentile(0.99).map(|v| v as f64),
            max_us: (lat.count() > 0).then_some(lat.max() as f64),
        },
        ticks: pacer.ticks,
        late_ticks: pacer.late,
        skipped_ticks: pacer.skipped,
        host_lateness_p50_us: host_pct("lateness_p50_us"),
        host_lateness_p99_us: host_pct("lateness_p99_us"),
        host_lateness_max_us: host_pct("lateness_max_us"),
        round_trip: Spread::of(&rtts),
        up_one_way: Spread::of(&up_lat),
        down_one_way: Spread::of(&down_lat),
        slave_down_one_way: Spread::of(&slave_down_lat),
        pty_tx_dropped: lines.iter().map(|l| l.tx_dropped).sum(),
        pty_errors: lines.iter().map(|l| l.errors).sum(),
    };

    let info = RunInfo {
        frame_bytes_max_up: taps[0].max_frame.max(taps[2].max_frame),
        frame_bytes_max_down: taps[1].max_frame.max(taps[3].max_frame),
        frames_up: link.up.sent + link.slave_up.sent,
        frames_down: link.down.sent + link.slave_down.sent,
        frames_lost: link.up.lost + link.down.lost + link.slave_up.lost + link.slave_down.lost,
        frames_bad: link.up.bad + link.down.bad + link.slave_up.bad + link.slave_down.bad,
        detection_events: events,
        sim_time: n_ticks as f64 * 1e-3,
        wall_time: wall,
        ..runner::scenario_info(s, &bcfg)
    };
    let faults = [
        *stages[0].stats(),
        *stages[1].stats(),
        *stages[2].stats(),
        *stages[3].stats(),
    ];
    Ok(RealtimeRun {
        trace: Trace { info, samples },
        link,
        faults,
        master_rx,
        slave_rx,
        hosts,
        master_hellos,
        slave_hellos,
        host_of_sample,
    })
}

/// One metric of the realtime-against-lockstep comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Agreement {
    pub key: &'static str,
    pub realtime: Option<f64>,
    pub lockstep: Option<f64>,
    /// Largest accepted `|realtime - lockstep|`, in the metric's unit.
    pub bound: f64,
    pub held: bool,
}

/// Compare the metrics of a real-time run with a lockstep run of the same
/// scenario. The bounds allow for what real time adds: the host ticks on
/// its own clock, so each hop gains up to one tick (1 ms) of latency and
/// the loops meet at a phase the lockstep runner does not have.
pub fn compare(rt: &Metrics, ls: &Metrics) -> Vec<Agreement> {
    let b = |v: bool| Some(if v { 1.0 } else { 0.0 });
    let rows: [(&'static str, Option<f64>, Option<f64>, f64); 9] = [
        ("stable", b(rt.stable), b(ls.stable), 0.0),
        ("force_scale", rt.force_scale, ls.force_scale, 0.05),
        (
            "free_space_force_rms",
            rt.free_space_force_rms,
            ls.free_space_force_rms,
            0.1,
        ),
        (
            "contact_force_error_rms",
            rt.contact_force_error_rms,
            ls.contact_force_error_rms,
            0.3,
        ),
        (
            "position_error_rms",
            rt.position_error_rms,
            ls.position_error_rms,
            0.002,
        ),
        (
            "detections",
            Some(rt.detections as f64),
            Some(ls.detections as f64),
            0.0,
        ),
        (
            "removals",
            Some(rt.removals as f64),
            Some(ls.removals as f64),
            0.0,
        ),
        (
            "max_master_force",
            Some(rt.max_master_force),
            Some(ls.max_master_force),
            1.0,
        ),
        (
            "detection_lag_mean",
            mean(&rt.detection_lag),
            mean(&ls.detection_lag),
            0.003,
        ),
    ];
    rows.into_iter()
        .map(|(key, r, l, bound)| Agreement {
            key,
            realtime: r,
            lockstep: l,
            bound,
            held: match (r, l) {
                (Some(r), Some(l)) => (r - l).abs() <= bound + 1e-12,
                (None, None) => true,
                _ => false,
            },
        })
        .collect()
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn num(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.4}"))
}

/// The comparison as a Markdown section body.
pub fn comparison_markdown(rows: &[Agreement]) -> String {
    let held = rows.iter().filter(|r| r.held).count();
    let mut s = format!(
        "{held} of {} metrics agree within their bounds. Same scenario file, same seed; \
         the lockstep run has none of the real-time `[faults]`, so faults that change the \
         course of the run (a link cut, a host restart) show up here as differences. The \
         bounds allow for what real time adds: the host ticks on its own clock, so each hop \
         gains up to one tick (1 ms) of latency and the loops meet at a phase lockstep \
         does not have.\n\n\
         | metric | real time | lockstep | bound | result |\n| --- | --- | --- | --- | --- |\n",
        rows.len()
    );
    for r in rows {
        s += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            r.key,
            num(r.realtime),
            num(r.lockstep),
            r.bound,
            if r.held { "agrees" } else { "**differs**" }
        );
    }
    s
}

fn us(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{:.0}", x))
}

/// The link figures as a Markdown section body.
pub fn link_markdown(run: &RealtimeRun) -> String {
    let l = &run.link;
    let mut s = String::from(
        "| direction | sent | received valid | bad (refused) | lost (seq gaps) |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    for (name, d) in [
        ("master board -> host", l.up),
        ("host -> master board", l.down),
        ("slave board -> host", l.slave_up),
        ("host -> slave board", l.slave_down),
    ] {
        s += &format!(
            "| {name} | {} | {} | {} | {} |\n",
            d.sent, d.received, d.bad, d.lost
        );
    }
    let sp = |name: &str, x: &Spread| {
        format!(
            "| {name} | {} | {} | {} | {} |\n",
            x.count,
            us(x.p50_us),
            us(x.p99_us),
            us(x.max_us)
        )
    };
    s += "\n| timing (us) | samples | p50 | p99 | max |\n| --- | --- | --- | --- | --- |\n";
    s += &sp("board tick lateness", &l.tick_lateness);
    s += &sp(
        "master link round trip (minus configured delay)",
        &l.round_trip,
    );
    s += &sp(
        "one way up: board write to the host's echo on the line",
        &l.up_one_way,
    );
    s += &sp(
        "one way down: arrival on the line to board decode",
        &l.down_one_way,
    );
    s += &sp("one way down, slave link", &l.slave_down_one_way);
    s += &format!(
        "\nBoard ticks: {} ({} late by more than {} us, {} skipped). mmt-host tick lateness \
         p50/p99/max: {}/{}/{} us. Bytes a pty would not take: {}; pty errors: {}.\n",
        l.ticks,
        l.late_ticks,
        host::pacing::LATE_US,
        l.skipped_ticks,
        us(l.host_lateness_p50_us),
        us(l.host_lateness_p99_us),
        us(l.host_lateness_max_us),
        l.pty_tx_dropped,
        l.pty_errors
    );
    s += "\n| injected | up | down | slave up | slave down |\n| --- | --- | --- | --- | --- |\n";
    let f = &run.faults;
    let row = |name: &str, g: &dyn Fn(&FaultStats) -> u64| {
        format!(
            "| {name} | {} | {} | {} | {} |\n",
            g(&f[0]),
            g(&f[1]),
            g(&f[2]),
            g(&f[3])
        )
    };
    s += &row("frames in", &|x| x.frames_in);
    s += &row("dropped (random)", &|x| x.dropped_random);
    s += &row("dropped (burst)", &|x| x.dropped_burst);
    s += &row("dropped (cut)", &|x| x.dropped_cut);
    s += &row("frames corrupted", &|x| x.frames_corrupted);
    s += &row("bytes corrupted", &|x| x.bytes_corrupted);
    s += &row("garbage bursts", &|x| x.garbage_bursts);
    s += &row("frames intact", &|x| x.frames_intact);
    if run.hosts.iter().any(|h| h.killed_at.is_some()) {
        s += "\nThe host-side counts (sent down, received up) are those of the mmt-host \
              processes that exited normally: a killed process takes its counters with it.\n";
    }
    for (i, h) in run.hosts.iter().enumerate() {
        s += &format!(
            "\nmmt-host process {i}: started at t = {:.3} s{}, {}.",
            h.started_at,
            h.killed_at
                .map_or(String::new(), |t| format!(", killed at t = {t:.3} s")),
            h.exit
        );
    }
    s.push('\n');
    s
}

/// Arguments of `hil-sim realtime`.
#[derive(Debug, Clone, Args)]
pub struct RealtimeArgs {
    /// Real-time scenario file (TOML: a lockstep scenario plus optional
    /// `[faults]` and `[realtime]` tables, see hil-sim/scenarios/realtime/).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// Cut the scenario to at most this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Output directory: metrics, CSV, plots, report and the host's logs.
    #[arg(long, value_name = "DIR", default_value = "out/realtime")]
    pub out: PathBuf,
    /// Run the board emulators and mmt-host under SCHED_FIFO with this
    /// priority (1-99; needs root or CAP_SYS_NICE), so other load on the
    /// machine does not show up as tick lateness. If refused, a warning is
    /// printed and the run goes on at normal priority.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,
}

/// `hil-sim realtime FILE.toml [--duration S] [--out DIR]`: run the
/// scenario in real time against `mmt-host`, then the same scenario in
/// lockstep, and write `DIR/<id>.json` (metrics and link figures),
/// `<id>.csv`, `<id>.png`, `report.md` and the host's files.
pub fn cli_main(args: RealtimeArgs) -> Result<(), String> {
    let mut rs = RealtimeScenario::load(&args.file).map_err(|e| e.to_string())?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!(
                "--duration must be a positive number of seconds (got {d})"
            ));
        }
        rs.scenario.duration = rs.scenario.duration.min(d);
    }
    let host_bin = find_host_bin().map_err(|e| format!("mmt-host: {e}"))?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("creating {}: {e}", args.out.display()))?;
    let opts = RealtimeOptions {
        host_bin,
        work_dir: args.out.clone(),
        rt_priority: args.rt_priority,
    };
    eprintln!(
        "hil-sim realtime: {} for {} s at 1 kHz against {}",
        rs.scenario.id,
        rs.scenario.duration,
        opts.host_bin.display()
    );
    let run = run_realtime(&rs, &opts).map_err(|e| e.to_string())?;
    let m = metrics::compute(&run.trace);
    let files = report::write_run(&args.out, &run.trace)?;

    let lock = runner::run_lockstep(&rs.scenario).map_err(|e| format!("lockstep: {e}"))?;
    let lm = metrics::compute(&lock);
    let agreement = compare(&m, &lm);

    let json = serde_json::json!({
        "metrics": m,
        "link": run.link,
        "faults": {
            "up": run.faults[0], "down": run.faults[1],
            "slave_up": run.faults[2], "slave_down": run.faults[3],
        },
        "hosts": run.hosts,
        "lockstep": lm,
        "agreement": agreement,
    });
    let json_path = args.out.join(format!("{}.json", rs.scenario.id));
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n",
    )
    .map_err(|e| format!("writing {}: {e}", json_path.display()))?;

    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rep = report::Report {
        title: format!("hil-sim realtime: {}", rs.scenario.id),
        intro: format!(
            "Real-time run of `{}` at 1 kHz on the wall clock against the `mmt-host` binary \
             over pseudo-terminals, {:.1} s, on a machine with {cores} cores shared with \
             other work (timing figures depend on its load).",
            args.file.display(),
            rs.scenario.duration
        ),
        results: vec![(rs.scenario.id.clone(), m.clone())],
        claims: Vec::new(),
        plots: vec![(rs.scenario.id.clone(), files.plots.clone())],
        sections: vec![
            ("Link figures".into(), link_markdown(&run)),
            (
                "Real time against lockstep".into(),
                comparison_markdown(&agreement),
            ),
            (
                "Every metric, real time and lockstep".into(),
                report::compare_table("real time", &m, "lockstep", &lm),
            ),
        ],
    };
    rep.write(&args.out)
        .map_err(|e| format!("writing {}: {e}", args.out.join("report.md").display()))?;

    print!("{}", report::metrics_text(&m));
    let l = &run.link;
    println!(
        "link: up {}/{} (bad {}, lost {}), down {}/{} (bad {}, lost {}), slave up {}/{} \
         (bad {}, lost {}), slave down {}/{} (bad {}, lost {})",
        l.up.received,
        l.up.sent,
        l.up.bad,
        l.up.lost,
        l.down.received,
        l.down.sent,
        l.down.bad,
        l.down.lost,
        l.slave_up.received,
        l.slave_up.sent,
        l.slave_up.bad,
        l.slave_up.lost,
        l.slave_down.received,
        l.slave_down.sent,
        l.slave_down.bad,
        l.slave_down.lost
    );
    println!(
        "tick lateness p50/p99/max {}/{}/{} us ({} late, {} skipped); round trip p50/p99/max \
         {}/{}/{} us",
        us(l.tick_lateness.p50_us),
        us(l.tick_lateness.p99_us),
        us(l.tick_lateness.max_us),
        l.late_ticks,
        l.skipped_ticks,
        us(l.round_trip.p50_us),
        us(l.round_trip.p99_us),
        us(l.round_trip.max_us)
    );
    let agree = agreement.iter().filter(|a| a.held).count();
    println!(
        "agreement with lockstep: {agree} of {} metrics; wrote {}",
        agreement.len(),
        args.out.join("report.md").display()
    );
    let _ = io::stdout().flush();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_realtime_scenarios_parse() {
        for (id, text) in RealtimeScenario::builtin() {
            let rs = RealtimeScenario::from_toml_str(text).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(rs.scenario.id, id);
        }
    }

    #[test]
    fn fault_tables_are_checked_with_their_key() {
        let base = "id = \"x\"\nduration = 1.0\n";
        let e = RealtimeScenario::from_toml_str(&format!("{base}[faults.up]\nloss = 2.0\n"))
            .unwrap_err();
        assert!(e.to_string().contains("faults.up.loss"), "{e}");
        let e =
            RealtimeScenario::from_toml_str(&format!("{base}[faults]\nkill = 1.0\n")).unwrap_err();
        assert!(e.to_string().contains("kill"), "{e}");
        let e =
            RealtimeScenario::from_toml_str(&format!("{base}[realtime]\nbaud = 0\n")).unwrap_err();
        assert!(e.to_string().contains("realtime.baud"), "{e}");
        let e = RealtimeScenario::from_toml_str(&format!("{base}bogus = 1\n")).unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
    }

    #[test]
    fn host_config_round_trips_through_toml() {
        let rs = RealtimeScenario::from_toml_str(
            "id = \"x\"\nduration = 1.0\n[controller]\ndelay_ms_up = 75\nt_fade = 0.12\n",
        )
        .unwrap();
        let text = toml::to_string(&rs.scenario.controller).unwrap();
        let back = host::config::Config::from_toml_str(&text).unwrap();
        assert_eq!(back, rs.scenario.controller);
    }

    #[test]
    fn spread_percentiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Spread::of(&v);
        assert_eq!(
            (s.p50_us, s.p99_us, s.max_us),
            (Some(50.0), Some(99.0), Some(100.0))
        );
        assert_eq!(Spread::of(&[]).p50_us, None);
    }
}
