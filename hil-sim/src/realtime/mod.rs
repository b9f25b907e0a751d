//! Real-time software-in-the-loop: `hil-sim realtime FILE.toml`.
//!
//! The emulated master board (the real [`firmware::Board`] on simulated
//! encoders, motors and serial) and the emulated slave board (robot arm and
//! environment) run here, paced by the wall clock at 1 kHz with absolute
//! deadlines ([`host::pacing::Pacer`]); the plants and boards are the
//! lockstep runner's, [`crate::rig::Rig`]. Each board has its own
//! pseudo-terminal pair and the real `mmt-host` binary runs as a child
//! process on the far ends, as it would against hardware, with a fault
//! stage ([`crate::faults`]) on each direction of each line. The slave
//! controller's state (model, mode, jump counters) comes from the host's
//! `--log`.
//!
//! With `[realtime] deployment = "two-site"`, `mmt-host master-site` runs
//! on the master line and `mmt-host slave-site` on the slave line, with a
//! link key written for the run and a UDP relay on 127.0.0.1 between them
//! that applies the fault model to datagrams and can play an attacker
//! ([`network`]). The master link's `[faults.up]`/`[faults.down]` are then
//! `[network.up]`/`[network.down]`.
//!
//! Other load on the machine shows as tick lateness, which the run
//! measures and reports; `--rt-priority` runs the board emulators and
//! `mmt-host` under SCHED_FIFO where that is allowed.
//!
//! Modules: [`scenario`] (the file), [`pty`] (the lines), [`host_process`]
//! (the child processes), [`host_log`] (the slave-side state from their
//! logs), [`links`] (what the lines measure), [`network`] (the two-site
//! relay), [`rekey`] (re-keys inside a run), [`run`] (the loop and its results), [`error`], [`comparison`]
//! (against lockstep), [`cpu`] (the host's CPU time), [`cli`] (the command).

pub mod cli;
pub mod comparison;
pub mod cpu;
pub mod error;
pub mod host_log;
pub mod host_process;
pub mod links;
pub mod network;
pub mod pty;
pub mod rekey;
pub mod run;
pub mod scenario;

pub use cli::{cli_main, RealtimeArgs};
pub use comparison::{compare, comparison_markdown, link_markdown, Agreement};
pub use cpu::HostCpu;
pub use error::RealtimeError;
pub use host_process::{find_host_bin, HostRun, HOST_BIN_ENV};
pub use links::{DirFigures, LinkFigures, Spread};
pub use network::{NetworkRun, NetworkSpec, Relay};
pub use rekey::RekeyFigures;
pub use run::{run_realtime, RealtimeOptions, RealtimeRun};
pub use scenario::{Deployment, RealtimeScenario, RealtimeSpec};
