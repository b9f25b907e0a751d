//! Slave-side controller (model estimation and task execution) and the
//! link manager of `mmt-host`.

pub mod config;
pub mod delay;
pub mod engine;
pub mod link;
pub mod pacing;
pub mod slave;
