//! The `mmt-host` child processes of a real-time run: finding the binary,
//! starting it on the lines, stopping it so it flushes its log and writes
//! its summary, and killing it when the fault script says so.

use std::fs::File;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde::Serialize;
use slave_core::log::Summary;

use super::error::RealtimeError;
use super::pty::Line;

/// Environment variable naming the `mmt-host` binary to run.
pub const HOST_BIN_ENV: &str = "MMT_HOST_BIN";

/// How long a stopped `mmt-host` gets to flush its log and exit.
const STOP_GRACE: Duration = Duration::from_secs(3);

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

/// One `mmt-host` process of the run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct HostRun {
    pub log: PathBuf,
    /// The one-PC mode's `--master-log` (every task packet of the master
    /// board; the master site's is its `log`).
    pub master_log: Option<PathBuf>,
    /// Its `--mcap` recording of the same rows.
    pub mcap: Option<PathBuf>,
    pub stderr: PathBuf,
    /// Where it writes its exit summary.
    pub summary_file: PathBuf,
    /// Run time it was started at, s (negative: before `t = 0`).
    pub started_at: f64,
    /// Run time it was killed at, s (`None`: stopped at the end with SIGINT).
    pub killed_at: Option<f64>,
    /// Exit status as text.
    pub exit: String,
    /// Its exit summary (`--summary` JSON; `None` when killed).
    pub summary: Option<Summary>,
    /// Its CPU time just before it was stopped (`None` when killed, or
    /// where the kernel does not say).
    pub cpu: Option<super::cpu::HostCpu>,
}

pub(super) struct HostProc {
    pub child: Child,
    pub run: HostRun,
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

pub(super) fn tail(path: &Path, n: usize) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// SCHED_FIFO for the current thread while it lives.
pub(super) struct RtGuard;

impl RtGuard {
    pub fn enter(priority: u8) -> Self {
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

pub(super) struct HostLauncher<'a> {
    pub bin: &'a Path,
    pub dir: &'a Path,
    pub id: &'a str,
    pub config: PathBuf,
    pub baud: u32,
    pub rt_priority: Option<u8>,
    /// Two sites: `--rekey-interval` of both roles (unset: their default).
    pub rekey_interval_s: Option<f64>,
    /// `--mcap` beside the CSV logs.
    pub mcap: bool,
    /// `--foxglove` of the host running the controller.
    pub foxglove: Option<SocketAddr>,
}

/// How one `mmt-host` process is started.
pub(super) enum HostRole<'l> {
    /// The one-PC mode on the master and slave lines.
    Local([&'l Line; 2]),
    /// `master-site` on the master line, sending to `peer`.
    MasterSite(&'l Line, SocketAddr),
    /// `slave-site` on the slave line, listening on `listen`.
    SlaveSite(&'l Line, SocketAddr),
}

impl HostLauncher<'_> {
    /// Start process `index` (its files are named after it) in `role`;
    /// `keys` are the two-site roles' own private key file and the peer's
    /// public key file.
    pub fn spawn(
        &self,
        index: usize,
        role: HostRole<'_>,
        keys: Option<(&Path, &Path)>,
        t: f64,
    ) -> Result<HostProc, RealtimeError> {
        let name = match role {
            HostRole::Local(_) | HostRole::SlaveSite(..) => format!("host{index}"),
            HostRole::MasterSite(..) => format!("master-site{index}"),
        };
        let log = self.dir.join(format!("{}-{name}.csv", self.id));
        let mcap = self
            .mcap
            .then(|| self.dir.join(format!("{}-{name}.mcap", self.id)));
        let stderr = self.dir.join(format!("{}-{name}.log", self.id));
        let summary = self.dir.join(format!("{}-{name}-summary.json", self.id));
        // A summary left by an earlier run must not pass for this one's.
        let _ = std::fs::remove_file(&summary);
        let err_file = File::create(&stderr)
            .map_err(|e| RealtimeError::Io(format!("creating {}: {e}", stderr.display())))?;
        let mut cmd = Command::new(self.bin);
        let mut master_log = None;
        match role {
            HostRole::Local(lines) => {
                let path = self.dir.join(format!("{}-{name}-master.csv", self.id));
                cmd.arg("--master-log").arg(&path);
                master_log = Some(path);
                if let Some(p) = self.rt_priority {
                    cmd.arg("--rt-priority").arg(p.to_string());
                }
                cmd.arg("--master").arg(&lines[0].path);
                cmd.arg("--slave").arg(&lines[1].path);
            }
            HostRole::MasterSite(line, peer) => {
                cmd.arg("master-site").arg("--master").arg(&line.path);
                cmd.arg("--peer").arg(peer.to_string());
            }
            HostRole::SlaveSite(line, listen) => {
                cmd.arg("slave-site").arg("--slave").arg(&line.path);
                cmd.arg("--listen").arg(listen.to_string());
            }
        }
        if let Some((own, peer)) = keys {
            cmd.arg("--key").arg(own).arg("--peer-key").arg(peer);
            if let Some(s) = self.rekey_interval_s {
                cmd.arg("--rekey-interval").arg(s.to_string());
            }
        }
        // The master site runs no controller: no config, and its log holds
        // the board's task packets.
        if !matches!(role, HostRole::MasterSite(..)) {
            cmd.arg("--config").arg(&self.config);
        }
        cmd.arg("--log").arg(&log);
        if let Some(m) = &mcap {
            cmd.arg("--mcap").arg(m);
        }
        if let (Some(a), false) = (self.foxglove, matches!(role, HostRole::MasterSite(..))) {
            cmd.arg("--foxglove").arg(a.to_string());
        }
        let child = cmd
            .arg("--baud")
            .arg(self.baud.to_string())
            .arg("--summary")
            .arg(&summary)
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
                master_log,
                mcap,
                stderr,
                summary_file: summary,
                started_at: t,
                ..Default::default()
            },
        })
    }
}

/// SIGINT (Ctrl-C) so the host flushes its log and prints its summary;
/// SIGKILL if it has not exited after [`STOP_GRACE`].
pub(super) fn stop_host(mut p: HostProc) -> HostRun {
    let cpu = super::cpu::host_cpu(p.child.id());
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
    run.summary = Summary::read_json(&run.summary_file).ok();
    run.cpu = cpu;
    run
}

pub(super) fn kill_host(mut p: HostProc, t: f64) -> HostRun {
    let _ = p.child.kill();
    let mut run = std::mem::take(&mut p.run);
    run.exit = p
        .child
        .wait()
        .map_or("unknown".into(), |s| format!("{s} (killed)"));
    run.killed_at = Some(t);
    run
}
