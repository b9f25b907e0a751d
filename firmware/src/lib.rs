//! Master-board firmware of model-mediated teleoperation (after *Stability
//! of Model-Mediated Teleoperation: Discussion and Experiments*, sections
//! 2 and 4): a pure, fixed-point control core run once per
//! millisecond, device kinematics, and a board adapter over
//! `embedded-hal` 1.0 / `embedded-io` traits.
//!
//! - [`config`]: the board's SI configuration ([`config::BoardConfig`]).
//! - [`kinematics`]: [`kinematics::Kinematics`], the PHANToM-style default
//!   [`kinematics::Phantom`] and [`kinematics::Linear1Dof`].
//! - [`master`]: [`master::MasterCore`], model rendering (paper eq. 4,
//!   section 4.2), task estimation (section 2.4), the baselines, watchdog,
//!   safety; one module per part of the tick.
//! - [`board`]: [`board::Board`] and the hardware traits.
//! - [`fixed`]: the integer formats and helpers the tick uses.
//! - `emulated` (feature `emulated`): in-memory encoders, PWM channels,
//!   pins and serial port for simulators and tests.
//! - Glue for real boards: [`counts`] (16-bit
//!   encoder timers extended to `i32`), [`motor_signs`], [`estop`] (the
//!   emergency stop), [`serial_queue`] (UART interrupt -> tick bytes).
//!
//! # Numbers
//! Inside the tick: positions in nm, velocities in um/s, forces in uN,
//! torques in uNm (`i32`, saturating), gains in Q16, fades and trig in Q30
//! (see [`fixed`]). Products go through one 32x32->64 multiply; there are
//! no floats, no 64-bit divisions, no `i128` and no allocation in the tick
//! (checked in the `thumbv7em-none-eabihf` release assembly). SI values
//! from [`BoardConfig`] and the host's `MasterParams` are converted once, in
//! [`MasterCore::new`] and when a `Hello` opens a session; reciprocals of
//! `t_move` and `t_fade` (the handshake's one duration of the five fades,
//! see `master::params`) are taken there too. Trigonometry is a 256-entry
//! Q30 sine table plus a third-order angle-addition correction
//! ([`fixed::sincos`], error below 3e-8), so neither `micromath` (f32) nor
//! `cordic` is needed.
//!
//! # Driving it
//! Each millisecond: pass every packet (or refused frame) the decoder
//! produced to [`MasterCore::receive`] in arrival order, then call
//! [`MasterCore::tick`] with the time and the encoder counts; apply the
//! returned joint torques and send the returned packet. [`Board::tick`]
//! does exactly this over `embedded-hal` / `embedded-io` hardware; the
//! motor duty mapping a simulator must invert is in [`board`].
#![no_std]
#![forbid(unsafe_code)]

pub mod board;
pub mod config;
pub mod counts;
#[cfg(feature = "emulated")]
pub mod emulated;
pub mod estop;
pub mod fixed;
pub mod kinematics;
pub mod master;
pub mod motor_signs;
pub mod serial_queue;
pub mod spatial;

pub use crate::board::{Board, BoardError, Encoders, MotorDrive, PwmDirMotors};
pub use crate::config::{Axis, BoardConfig};
pub use crate::kinematics::{Kinematics, Linear1Dof, Phantom};
pub use crate::master::{MasterCore, Telemetry, TickInput, TickOutput};
