//! Three axes: fixed-point 3-D vectors, half-space surfaces of any
//! orientation, and the 3-D haptic proxy over up to three of them (the
//! paper's 1-DOF wall, *Stability of Model-Mediated Teleoperation*,
//! eq. 4, is the case of one surface with normal `-x`).
//!
//! - [`vec3`]: [`Nm3`] positions and [`UnitNormal`] normals.
//! - [`proxy`]: [`FreeSpace`], its [`Contact`] and the rendered force.
//! - `geometry`, `scaled`, `arith`: what the proxy precomputes from the
//!   normals, and the integer helpers.
//!
//! # Numbers
//! Positions and displacements are the tick's: nm in `i32` per axis
//! (the wire's 1 um, times 1000), clamped to `±REACH_NM` (537 mm);
//! forces uN, stiffness Q16 uN/nm, as in [`crate::fixed`].
//!
//! Normals travel as three Q14 `i16` components (`1.0 = 16384`): Q14
//! holds `±1.0` with room (Q15 cannot hold `+1.0`), and three of them are
//! 6 bytes. Rounding each component to `2^-14` moves a unit vector by at
//! most `(sqrt 3 / 2) 2^-14 = 5.3e-5` rad, 0.003 deg; a plane tilted by
//! that moves 2.6 um at 50 mm from its point and 15 um at the reach of
//! the default device (`l1 + l2` = 280 mm). With the point placed at the
//! contact, where the hand is, it moves 0.5 um under a hand 10 mm away.
//! The rounded triple is up to `5.3e-5` off unit length: used as it is,
//! every distance would be scaled by as much and the foot of the hand on
//! the plane, `x_m - d n`, would miss the plane by twice that (1 um at a
//! 10 mm push). So [`UnitNormal::from_q14`] renormalises to Q30 (`|n| = 1`
//! within `2^-28`), and the proxy's own arithmetic adds a few nm, far
//! below the 1 um resolution. Any nonzero triple decodes (only its
//! direction counts); the zero triple is no surface.
//!
//! # Cost
//! [`UnitNormal::from_q14`] and the lines and vertex of a free space (a
//! normal changed) run integer square roots and 32-bit divisions:
//! [`FreeSpace::new`] builds them all, [`FreeSpace::start`] each the first
//! time a proxy needs it (or one per [`FreeSpace::build_one`]).
//! [`FreeSpace::set_offset`] (a surface moved) and [`FreeSpace::proxy`]
//! (every tick, once those are built) only multiply, shift and compare;
//! the proxy tries up to eight active sets, [`FreeSpace::proxy_from`] the
//! last tick's first.

pub(crate) mod arith;
mod geometry;
pub mod proxy;
mod scaled;
pub mod vec3;

pub use geometry::{COPLANAR_DET_Q30, PARALLEL_SIN_Q30};
pub use proxy::{Contact, FreeSpace, Surface, MAX_STEP_NM};
pub use vec3::{Nm3, UnitNormal, REACH_NM};
