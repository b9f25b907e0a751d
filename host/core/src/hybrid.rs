//! The split of task space of hybrid force/position control (Raibert and
//! Craig, *Hybrid Position/Force Control of Manipulators*, 1981): the
//! directions under force control, an orthonormal basis of the push
//! directions (`-n`) of the surfaces in force mode, and their complement,
//! under position control.
//!
//! The first axis is the first surface's push direction as it is (not
//! renormalised), so with one surface facing `-x` the force axis is `x`
//! and every law along it is the 1-D law, bit for bit.

use crate::model::MAX_SURFACES;
use crate::vec3::Vec3;

/// Below this length a further push direction adds no new axis (it lies
/// in the span of the ones before, as for two parallel surfaces).
const MIN_NEW_AXIS: f64 = 1e-6;

/// The force-controlled directions: unit, orthogonal, each with the slot
/// whose push direction it came from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceAxes {
    axes: [(Vec3, usize); MAX_SURFACES],
    len: usize,
}

impl ForceAxes {
    /// Gram-Schmidt over the push directions `-n` of the surfaces in force
    /// mode, in slot order.
    pub fn new(normals: impl IntoIterator<Item = (usize, Vec3)>) -> Self {
        let mut f = ForceAxes::default();
        for (slot, n) in normals {
            if f.len == MAX_SURFACES {
                break;
            }
            let u = -n;
            let axis = if f.len == 0 {
                Some(u)
            } else {
                let r = f.position_part(u);
                (r.norm() > MIN_NEW_AXIS).then(|| r.unit()).flatten()
            };
            if let Some(a) = axis {
                f.axes[f.len] = (a, slot);
                f.len += 1;
            }
        }
        f
    }

    /// The axes and their slots.
    pub fn iter(&self) -> impl Iterator<Item = (Vec3, usize)> + '_ {
        self.axes[..self.len].iter().copied()
    }

    /// No direction under force control.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `v` without its components along the force axes: the part under
    /// position control.
    pub fn position_part(&self, v: Vec3) -> Vec3 {
        self.iter().fold(v, |r, (a, _)| r - a * a.dot(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_wall_along_x_leaves_y_and_z_to_position_control() {
        let f = ForceAxes::new([(0, Vec3::MINUS_X)]);
        let (a, slot) = f.iter().next().unwrap();
        assert_eq!((a.x(), slot), (1.0, 0));
        let v = Vec3::new(3.0, -2.0, 5.0);
        let p = f.position_part(v);
        assert_eq!(p.x(), 0.0);
        assert_eq!((p.0[1], p.0[2]), (-2.0, 5.0));
    }

    #[test]
    fn a_corner_of_two_tilted_surfaces_spans_a_plane_and_a_parallel_one_adds_nothing() {
        let table = Vec3::new(0.0, 0.0, 1.0);
        let wall = Vec3::new(-0.8, 0.0, 0.6);
        let f = ForceAxes::new([(0, table), (1, wall), (2, table)]);
        assert_eq!(f.iter().count(), 2);
        let y = f.position_part(Vec3::new(0.0, 1.0, 0.0));
        assert!((y.0[1] - 1.0).abs() < 1e-12);
        assert!(f.position_part(wall).norm() < 1e-12);
    }
}
