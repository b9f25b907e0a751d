//! The normal of a rough table (outward `+z`, Coulomb friction `mu`) as
//! the slave estimates it while the tool starts to slide and when it
//! rebounds off a wall: friction tilts the force by `atan(mu)` inside its
//! cone, and a velocity off the tangent plane must not tilt the normal.

use slave_core::normal3::{NormalEstimator, NormalSettings};
use slave_core::vec3::Vec3;

const DT_S: f64 = 1e-3;
/// Push into the table, N.
const PRESS_N: f64 = 8.0;
const MU: f64 = 0.3;

fn up() -> Vec3 {
    Vec3::new(0.0, 0.0, 1.0)
}

/// The tool's push on the table: `PRESS_N` into it and the friction drag
/// `mu PRESS_N` along the unit tangent `u`.
fn push(u: Vec3) -> Vec3 {
    up() * -PRESS_N + u * (MU * PRESS_N)
}

fn error_deg(e: &NormalEstimator) -> f64 {
    e.normal().angle_to(up()).to_degrees()
}

#[test]
fn a_slip_starting_below_the_sliding_speed_does_not_tilt_the_normal() {
    let x_dir = Vec3::new(1.0, 0.0, 0.0);
    let mut e = NormalEstimator::new(NormalSettings::default(), up());
    let (mut x, mut worst) = (Vec3::ZERO, 0.0f64);
    // Kinetic friction drags at full strength at any speed: the slip
    // starts at 1 mm/s (slower is rest, where static friction may lie
    // anywhere in its cone), speeds up to 1 cm/s over 0.1 s and slides on.
    for k in 0..300 {
        let v = x_dir * (0.001 + 0.009 * (k as f64 / 100.0).min(1.0));
        x += v * DT_S;
        e.step(DT_S, x, v, push(x_dir));
        worst = worst.max(error_deg(&e));
    }
    let tilt_deg = MU.atan().to_degrees();
    assert!(
        worst < 1.0,
        "{worst} deg off while the slip started (friction tilts the force {tilt_deg} deg)"
    );
}

#[test]
fn a_rebound_off_the_tangent_plane_does_not_tilt_the_normal() {
    let x_dir = Vec3::new(1.0, 0.0, 0.0);
    let mut e = NormalEstimator::new(NormalSettings::default(), up());
    let mut x = Vec3::ZERO;
    let v = x_dir * 0.05;
    for _ in 0..200 {
        x += v * DT_S;
        e.step(DT_S, x, v, push(x_dir));
    }
    assert!(error_deg(&e) < 0.5, "{} deg after sliding", error_deg(&e));
    // Thrown back off a wall ahead: 4 cm/s back along x and 2 cm/s up,
    // 26 deg off the table's plane, pressing straight into the table.
    let rebound = Vec3::new(-0.04, 0.0, 0.02);
    let mut worst = 0.0f64;
    for _ in 0..60 {
        x += rebound * DT_S;
        e.step(DT_S, x, rebound, up() * -PRESS_N);
        worst = worst.max(error_deg(&e));
    }
    assert!(worst < 1.0, "{worst} deg off during the rebound");
}
