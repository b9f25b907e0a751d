//! Software-in-the-loop harness: the real firmware core and the real host
//! core wired together over the real protocol, against simulated plants.

pub mod analyze;
pub mod boards;
pub mod claims;
pub mod csv;
pub mod faults;
pub mod link;
pub mod metrics;
#[cfg(feature = "mujoco")]
pub mod mujoco;
pub mod mujoco_report;
pub mod path_plot;
pub mod plant;
pub mod plot;
pub mod realtime;
pub mod recording;
pub mod report;
pub mod rig;
pub mod runner;
pub mod scenario;
pub mod slave_plant;
pub mod slave_robot;
pub mod spatial_report;
pub mod spring_report;
pub mod sweep;
pub mod trace;
