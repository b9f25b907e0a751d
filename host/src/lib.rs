//! `mmt-host`, the slave side of model-mediated teleoperation on real
//! ports: the pure controller and host engine of [`slave_core`] run against
//! the wall clock, the boards' serial ports and, at two sites, an
//! authenticated, encrypted UDP link. Every loop of the application is
//! here; the control itself is in [`slave_core`].
//!
//! - [`cli`]: the one command line (one-PC flags, `local`, `slave-site`,
//!   `master-site`, `keygen`);
//! - [`local`]: the one-PC mode, both boards on this PC;
//! - [`site`]: the two-site roles and `keygen`;
//! - [`link`]: serial ports that reopen after errors;
//! - [`pacing`]: the 1 kHz wall-clock loop and its lateness histogram;
//! - [`net`]: the two-site UDP link (sessions, sealing, replay window,
//!   clock estimate);
//! - [`master_log`]: the `--master-log` / `master-site --log` writer;
//! - [`mcap`]: MCAP recordings of the logs (`--mcap`);
//! - [`live`]: the Foxglove WebSocket live view (`--foxglove`);
//! - [`summary`]: the exit summary from the loops' counters;
//! - [`run_control`]: Ctrl-C, `--duration` and logs that stop alone.

pub mod cli;
pub mod link;
pub mod live;
pub mod local;
pub mod master_log;
pub mod mcap;
pub mod net;
pub mod outputs;
pub mod pacing;
pub mod run_control;
pub mod site;
pub mod summary;
