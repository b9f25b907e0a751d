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
//! `mmt-host`; it comes from the host's `--log` CSV, read through the
//! host crate's own row type ([`slave_core::log::LogRow`]). Every `SlaveCommand`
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
//! log and writes its summary ([`slave_core::log::Summary`], `--summary` JSON),
//! and is restarted on fresh pty pairs.
//!
//! Two sites (`[realtime] deployment = "two-site"`, DESIGN.md section 12):
//! `mmt-host master-site` on the master line and `mmt-host slave-site` on
//! the slave line, with a link key written for the run and a UDP relay on
//! 127.0.0.1 between them ([`network`]: the serial fault model on
//! datagrams, plus an attacker). The slave site's log is the host log
//! above; both sites' summaries give the datagrams by kind and their clock
//! origins, from which the run knows the true clock offset. The master
//! link's `[faults.up]`/`[faults.down]` are then `[network.up]`/`[network.down]`.
//!
//! Modules: [`scenario`] (the file), [`pty`] (the lines), [`host_process`]
//! (the child processes), [`host_log`] (the slave-side state from their
//! logs), [`links`] (what the links measure), [`network`] (the two-site
//! relay), [`run`] (the loop),
//! [`comparison`] (against lockstep), [`cli`] (the command). The plants and
//! boards are the lockstep runner's, [`crate::rig::Rig`].
//!
//! Timing on a shared machine: the loop and `mmt-host` are ordinary
//! processes; other load shows as tick lateness. For the timing figures of
//! the hardware case run under a real-time policy, for example
//! `chrt -f 10 hil-sim realtime ...` (root or CAP_SYS_NICE).

use std::fmt;
use std::path::PathBuf;

use protocol::frame::DecodeStats;

use crate::faults::FaultStats;
use crate::runner::SimError;
use crate::scenario::ScenarioError;
use crate::trace::Trace;

pub mod cli;
pub mod comparison;
pub mod host_log;
pub mod host_process;
pub mod links;
pub mod network;
pub mod pty;
pub mod run;
pub mod scenario;

pub use cli::{cli_main, RealtimeArgs};
pub use comparison::{compare, comparison_markdown, link_markdown, Agreement};
pub use host_process::{find_host_bin, HostRun, HOST_BIN_ENV};
pub use links::{DirFigures, LinkFigures, Spread};
pub use network::{NetworkRun, NetworkSpec, Relay};
pub use run::run_realtime;
pub use scenario::{Deployment, RealtimeScenario, RealtimeSpec};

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

impl From<SimError> for RealtimeError {
    fn from(e: SimError) -> Self {
        RealtimeError::Sim(e.to_string())
    }
}

impl From<ScenarioError> for RealtimeError {
    fn from(e: ScenarioError) -> Self {
        RealtimeError::Scenario(e)
    }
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
    /// Two sites: the network between them (`None` in the one-PC mode).
    pub network: Option<network::NetworkRun>,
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
