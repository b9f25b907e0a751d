//! The environment model the slave estimates and the master renders, in SI
//! units: the paper's rigid wall at `x_obj`, a spring `k_obj (x - x_obj)`
//! estimated online (beyond the paper, see [`crate::selection`]), or no
//! object. Its wire form is [`protocol::Model`].
//!
//! In 3-D the model is up to [`MAX_SURFACES`] half-space objects
//! ([`Model3`]), each in its own slot with its own jump epoch; the 1-D
//! object is the special case of one surface with outward normal `-x`,
//! whose offset along the normal is `-x_obj`.

use protocol::{Pos, SpringStiffness, Structure, Surface, UnitNormal};

use crate::vec3::Vec3;

/// Surfaces the slave estimates and the master renders at once.
pub const MAX_SURFACES: usize = 3;

/// `1 + n_x` at most this for a normal to count as `-x` (1e-9: 4.5 urad).
const ALONG_X_TOLERANCE: f64 = 1e-9;

/// One half-space object: free space is `n . x >= offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceModel {
    /// Outward unit normal, pointing into free space.
    pub normal: Vec3,
    /// `n . p` for a point `p` on the boundary, m (1-D: `-x_obj`).
    pub offset_m: f64,
    /// Stiffness of a spring model, N/m; `None` = a wall.
    pub k_obj: Option<f64>,
}

impl SurfaceModel {
    /// How deep `x` lies along the push direction `-n`, m (1-D: `x`).
    pub fn depth_m(&self, x: Vec3) -> f64 {
        -self.normal.dot(x)
    }

    /// Depth of the boundary, m (1-D: `x_obj`).
    pub fn boundary_depth_m(&self) -> f64 {
        -self.offset_m
    }

    /// The component of a force along the push direction `-n`, N (1-D:
    /// the force along `x`).
    pub fn push_n(&self, f: Vec3) -> f64 {
        -self.normal.dot(f)
    }

    /// The 1-D object this surface is, if its normal is `-x` (to rounding:
    /// an estimated normal of forces along `x` alone).
    pub fn along_x(&self) -> Option<ObjectModel> {
        let x_obj = self.boundary_depth_m();
        let facing_minus_x = 1.0 + self.normal.x() <= ALONG_X_TOLERANCE;
        facing_minus_x.then_some(match self.k_obj {
            Some(k_obj) => ObjectModel::Spring { x_obj, k_obj },
            None => ObjectModel::Wall { x_obj },
        })
    }
}

/// A surface's slot: its identity, and an epoch incremented (wrapping) on
/// every discrete jump of that slot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceSlot {
    pub epoch: u8,
    pub surface: Option<SurfaceModel>,
}

/// The slave's model in 3-D: up to three surfaces, each in its slot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Model3 {
    pub slots: [SurfaceSlot; MAX_SURFACES],
}

impl Model3 {
    /// The surfaces present, with their slot.
    pub fn surfaces(&self) -> impl Iterator<Item = (usize, &SurfaceModel)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.surface.as_ref().map(|m| (i, m)))
    }

    /// The model as it is sent to the master: each slot's surface (its
    /// normal rounded to Q14, its offset to 1 um) and epoch.
    pub fn to_wire(&self) -> protocol::Model {
        let mut m = protocol::Model::EMPTY;
        for (wire, slot) in m.slots.iter_mut().zip(&self.slots) {
            wire.epoch = slot.epoch;
            wire.surface = slot.surface.and_then(|s| {
                Some(Surface {
                    normal: UnitNormal::from_si(s.normal.0)?,
                    offset: Pos::from_si(s.offset_m),
                    structure: match s.k_obj {
                        Some(k) => Structure::Spring {
                            k: SpringStiffness::from_si(k),
                        },
                        None => Structure::Wall,
                    },
                })
            });
        }
        m
    }

    /// A model as it came over the wire.
    pub fn from_wire(m: &protocol::Model) -> Model3 {
        let mut out = Model3::default();
        for (slot, wire) in out.slots.iter_mut().zip(&m.slots) {
            slot.epoch = wire.epoch;
            slot.surface = wire.surface.map(|s| SurfaceModel {
                normal: Vec3(s.normal.to_si()),
                offset_m: s.offset.to_si(),
                k_obj: match s.structure {
                    Structure::Spring { k } => Some(k.to_si()),
                    Structure::Wall => None,
                },
            });
        }
        out
    }

    /// The 1-D object: the first surface whose normal is `-x`.
    pub fn along_x(&self) -> ObjectModel {
        self.surfaces()
            .find_map(|(_, s)| s.along_x())
            .unwrap_or(ObjectModel::NoObject)
    }
}

/// The slave's model of the object.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ObjectModel {
    /// No object: free space.
    #[default]
    NoObject,
    /// A rigid wall whose surface is at `x_obj`, m.
    Wall { x_obj: f64 },
    /// A spring whose force `k_obj (x - x_obj)` starts at `x_obj` m, with
    /// stiffness `k_obj` N/m.
    Spring { x_obj: f64, k_obj: f64 },
}

impl ObjectModel {
    /// Surface of the object, m; `None` = no object.
    pub fn x_obj(&self) -> Option<f64> {
        match *self {
            ObjectModel::NoObject => None,
            ObjectModel::Wall { x_obj } | ObjectModel::Spring { x_obj, .. } => Some(x_obj),
        }
    }

    /// Stiffness of a spring model, N/m; `None` = a wall or no object.
    pub fn k_obj(&self) -> Option<f64> {
        match *self {
            ObjectModel::Spring { k_obj, .. } => Some(k_obj),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Values on the wire's grid (1 um, 1 N/m), so reading back is exact.
    #[test]
    fn the_1d_object_goes_on_the_wire_as_the_one_axis_surface_does() {
        for x_obj in [0.05, -0.012346, 0.0] {
            for k_obj in [None, Some(612.0)] {
                let object = match k_obj {
                    Some(k_obj) => ObjectModel::Spring { x_obj, k_obj },
                    None => ObjectModel::Wall { x_obj },
                };
                let mut m = Model3::default();
                m.slots[0] = SurfaceSlot {
                    epoch: 7,
                    surface: Some(SurfaceModel {
                        normal: Vec3::MINUS_X,
                        offset_m: -x_obj,
                        k_obj,
                    }),
                };
                let structure = match k_obj {
                    Some(k) => Structure::Spring {
                        k: SpringStiffness::from_si(k),
                    },
                    None => Structure::Wall,
                };
                let surface = Surface::along_x(Pos::from_si(x_obj), structure);
                let wire = protocol::Model::single(Some(surface), 7);
                assert_eq!(m.to_wire(), wire);
                assert_eq!(Model3::from_wire(&wire).along_x(), object);
            }
        }
        assert_eq!(Model3::default().to_wire(), protocol::Model::EMPTY);
    }

    #[test]
    fn a_tilted_surface_reads_back_within_the_q14_rounding() {
        let n = Vec3::new(-0.6, 0.0, 0.8);
        let mut m = Model3::default();
        m.slots[2].surface = Some(SurfaceModel {
            normal: n,
            offset_m: 0.0321,
            k_obj: None,
        });
        let back = Model3::from_wire(&m.to_wire()).slots[2].surface.unwrap();
        assert!(back.normal.angle_to(n) < 1e-4);
        assert!((back.offset_m - 0.0321).abs() < 1e-6);
    }
}
