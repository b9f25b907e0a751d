//! Slave-side controller (model estimation and task execution) and the
//! link manager of `mmt-host`.
//!
//! - [`config`]: every parameter, from TOML, with the paper's defaults;
//! - [`slave`]: the slave controller as a pure core;
//! - [`delay`]: the artificial one-way delay (`T_d`);
//! - [`engine`]: the whole host without ports (framing, handshake,
//!   counters, delay lines, controller, log row), shared by `mmt-host` and
//!   the hil-sim lockstep runner;
//! - [`log`]: the per-tick CSV log row and the exit summary, the types
//!   mmt-host writes and hil-sim reads;
//! - [`link`]: serial ports that reopen after errors;
//! - [`pacing`]: the 1 kHz wall-clock loop and its lateness histogram.

pub mod config;
pub mod delay;
pub mod engine;
pub mod link;
pub mod log;
pub mod pacing;
pub mod slave;
