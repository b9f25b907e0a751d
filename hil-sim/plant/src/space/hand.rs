//! The operator's hand in 3-D: on each axis the 1-D [`Hand`]'s
//! spring-damper toward that axis of the scripted waypoints.

use super::vec3::Vec3;
use crate::waypoints::{Hand, Waypoints};
use alloc::vec::Vec;

/// A waypoint row that is neither `[t, x]` nor `[t, x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BadWaypointRow {
    /// Index of the row.
    pub index: usize,
    /// Its number of elements.
    pub len: usize,
}

impl core::fmt::Display for BadWaypointRow {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "waypoint {} has {} elements (expected [t, x] or [t, x, y, z])",
            self.index, self.len
        )
    }
}

/// Per-axis waypoints of `[t, x]` (y = z = 0) or `[t, x, y, z]` rows
/// (positions, m, or push forces, N).
pub fn waypoints_3d(rows: &[&[f64]], smooth: bool) -> Result<[Waypoints; 3], BadWaypointRow> {
    let mut axes: [Vec<(f64, f64)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for (index, row) in rows.iter().enumerate() {
        let (t, p) = match **row {
            [t, x] => (t, [x, 0.0, 0.0]),
            [t, x, y, z] => (t, [x, y, z]),
            _ => {
                return Err(BadWaypointRow {
                    index,
                    len: row.len(),
                })
            }
        };
        for (axis, c) in axes.iter_mut().zip(p) {
            axis.push((t, c));
        }
    }
    Ok(axes.map(|pts| Waypoints::new(pts, smooth)))
}

/// The hand: one 1-D hand per axis, sharing stiffness, damping and mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Hand3 {
    axes: [Hand; 3],
}

impl Hand3 {
    /// A hand of `stiffness` (N/m), `damping` (Ns/m) and `mass` (kg)
    /// following `trajectory` and pushing with `push` (per axis, m and N,
    /// from [`waypoints_3d`]).
    pub fn new(
        stiffness: f64,
        damping: f64,
        mass: f64,
        trajectory: [Waypoints; 3],
        push: [Waypoints; 3],
    ) -> Self {
        let [tx, ty, tz] = trajectory;
        let [px, py, pz] = push;
        let axis = |trajectory, push| Hand {
            stiffness,
            damping,
            mass,
            trajectory,
            push,
        };
        Self {
            axes: [axis(tx, px), axis(ty, py), axis(tz, pz)],
        }
    }

    /// The 1-D hand along x, held at y = z = 0 by the same spring (its
    /// push stays on x).
    pub fn along_x(hand: Hand) -> Self {
        let zeros = |h: &Hand| {
            let pts = h.trajectory.points().iter().map(|&(t, _)| (t, 0.0));
            Hand {
                trajectory: Waypoints::new(pts.collect(), false),
                push: Waypoints::default(),
                ..h.clone()
            }
        };
        let (y, z) = (zeros(&hand), zeros(&hand));
        Self { axes: [hand, y, z] }
    }

    /// Mass of the hand, kg.
    pub fn mass(&self) -> f64 {
        self.axes[0].mass
    }

    /// Target position, m (NaN when there is no trajectory).
    pub fn target(&self, t: f64) -> Vec3 {
        let [x, y, z] = &self.axes;
        Vec3::new(x.target(t), y.target(t), z.target(t))
    }

    /// Force of the hand on the device at `x_m`, `v_m_s`, N.
    pub fn force(&self, t: f64, x_m: Vec3, v_m_s: Vec3) -> Vec3 {
        let [hx, hy, hz] = &self.axes;
        Vec3::new(
            hx.force(t, x_m.x, v_m_s.x),
            hy.force(t, x_m.y, v_m_s.y),
            hz.force(t, x_m.z, v_m_s.z),
        )
    }
}
