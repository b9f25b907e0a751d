//! Slave-side controller (model estimation and task execution) and the
//! link manager of `mmt-host`.
//!
//! - [`config`]: every parameter, from TOML, with the paper's defaults;
//! - [`slave`]: the slave controller as a pure core;
//! - [`contact`]: its contact detector (inertia, noise, hysteresis, onset);
//! - [`stiffness`]: online least-squares estimate of a spring model;
//! - [`selection`]: per-contact choice of wall or spring (DESIGN.md 11);
//! - [`delay`]: the artificial one-way delay (`T_d`);
//! - [`engine`]: the whole host without ports (framing, handshake,
//!   counters, delay lines, controller, log row), shared by `mmt-host` and
//!   the hil-sim lockstep runner;
//! - [`log`]: the per-tick CSV log row and the exit summary, the types
//!   mmt-host writes and hil-sim reads;
//! - [`link`]: serial ports that reopen after errors;
//! - [`pacing`]: the 1 kHz wall-clock loop and its lateness histogram.
//! - [`net`]: the authenticated, encrypted UDP link of the two-site mode.
//! - [`site`]: the `master-site`, `slave-site` and `keygen` commands.

pub mod config;
pub mod contact;
pub mod delay;
pub mod engine;
pub mod link;
pub mod log;
pub mod master_log;
pub mod net;
pub mod pacing;
pub mod selection;
pub mod site;
pub mod slave;
pub mod stiffness;
