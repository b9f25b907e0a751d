//! Simulated plants: the master device with its PHANToM-style 3-DOF
//! geometry, on a rail along the rendered axis ([`MasterDevice`]) or free
//! in 3-D ([`MasterDevice3`]), the operator's hand, the slave arm with a
//! flexible tool and wrist sensor, and the environment's surfaces.
//!
//! One implementation serves the simulator (f64, with `std`), the Cortex-M4
//! self-test (f32, `no_std`, no allocator) and the host tests. Everything
//! a board needs (the [`Rail`] kinematics and the [`MasterDevice`]) is
//! generic over [`Real`] and needs neither `alloc` nor `std`; the slave
//! side and the scripted hand use `Vec` and are f64 (feature `alloc`).
//!
//! Integration: semi-implicit (symplectic) Euler, 10 substeps per 1 ms
//! control tick by default. Coulomb friction and stiction are handled by
//! [`friction_step`], which never overshoots zero velocity, so the friction
//! itself cannot make the integrator unstable.
#![no_std]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "alloc")]
mod contact;
mod master;
mod rail;
mod real;
#[cfg(feature = "alloc")]
mod slave;
#[cfg(feature = "alloc")]
mod space;
#[cfg(feature = "alloc")]
mod waypoints;

pub use master::{friction_step, MasterDevice, MasterDeviceParams, OutOfWorkspace};
pub use rail::{OutOfReach, Pose, Rail};
pub use real::{round_i32, Real};
#[cfg(feature = "alloc")]
pub use slave::{Gaussian, SlaveArmParams};
#[cfg(feature = "alloc")]
pub use space::{
    friction_step_3d, from_cartesian, limited_force, to_cartesian, waypoints_3d, BadWaypointRow,
    Environment3, Hand3, MasterDevice3, MasterPlant, SlaveArm3, SlidingObject, Surface,
    SurfaceForce, SurfaceKind, Vec3,
};
#[cfg(feature = "alloc")]
pub use waypoints::{Hand, Waypoints};

/// Largest `|eigenvalue|` of semi-implicit Euler on `m x'' + c x' + k x = 0`
/// with step `dt`; the step is stable iff it is below 1.
pub fn symplectic_euler_spectral_radius(m: f64, c: f64, k: f64, dt: f64) -> f64 {
    // v' = v + dt(-k x - c v)/m ; x' = x + dt v'
    let a = 1.0 - dt * c / m;
    let b = -dt * k / m;
    // [[x'],[v']] = [[1 + dt b, dt a], [b, a]] [[x],[v]]
    let m11 = 1.0 + dt * b;
    let m12 = dt * a;
    let m21 = b;
    let m22 = a;
    let tr = m11 + m22;
    let det = m11 * m22 - m12 * m21;
    let disc = tr * tr - 4.0 * det;
    if disc >= 0.0 {
        let s = disc.sqrt_r();
        ((tr + s) / 2.0).abs().max(((tr - s) / 2.0).abs())
    } else {
        det.sqrt_r()
    }
}
