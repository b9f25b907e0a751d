//! The slave side's plants and the operator's hand in 3-D. The device is a
//! 3-DOF interface; the study of *Stability of Model-Mediated
//! Teleoperation* (section 1: "a single degree of freedom case study") is
//! the special case of one surface with normal `-x`.
//!
//! Vectors are in the device frame: x toward the object, z up. The
//! equations are the 1-D plants' ([`crate::friction_step`], the one-sided
//! spring-damper contact, the hand's spring-damper), applied along the
//! direction they act in. With one surface of normal `-x`, no friction
//! and motion along `x` they are the paper's 1-D plants (a run's
//! trajectory is the same to the last bit, so the paper's scenarios need
//! no plants of their own).

mod arm;
mod friction;
mod hand;
mod master;
mod surface;
mod vec3;

pub use arm::{limited_force, SlaveArm3};
pub use friction::friction_step_3d;
pub use hand::{waypoints_3d, BadWaypointRow, Hand3};
pub use master::{from_cartesian, to_cartesian, MasterDevice3, MasterPlant};
pub use surface::{Environment3, SlidingObject, Surface, SurfaceForce, SurfaceKind};
pub use vec3::Vec3;
