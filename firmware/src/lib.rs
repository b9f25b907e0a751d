//! Master-board firmware of model-mediated teleoperation (DESIGN.md
//! sections 3 and 6): a pure, fixed-point control core run once per
//! millisecond, device kinematics, and a board adapter over
//! `embedded-hal` 1.0 / `embedded-io` traits.
//!
//! - [`config`]: the board's SI configuration ([`config::BoardConfig`]).
//! - [`kinematics`]: [`kinematics::Kinematics`], the PHANToM-style default
//!   [`kinematics::Phantom`] and [`kinematics::Linear1Dof`].
//! - [`core`]: [`core::MasterCore`], model rendering (paper eq. 4, section
//!   4.2), task estimation (section 2.4), the baselines, watchdog, safety.
//! - [`board`]: [`board::Board`] and the hardware traits.
//! - [`fixed`]: the integer formats and helpers the tick uses.
#![no_std]
#![forbid(unsafe_code)]

pub mod board;
pub mod config;
pub mod core;
pub mod fixed;
pub mod kinematics;

pub use crate::board::{Board, BoardError, Encoders, MotorDrive, PwmDirMotors};
pub use crate::config::{Axis, BoardConfig};
pub use crate::core::{MasterCore, Telemetry, TickInput, TickOutput};
pub use crate::kinematics::{Kinematics, Linear1Dof, Phantom};
