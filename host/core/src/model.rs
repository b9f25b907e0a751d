//! The environment model the slave estimates and the master renders, in SI
//! units: the paper's rigid wall at `x_obj`, a spring `k_obj (x - x_obj)`
//! estimated online (beyond the paper, see [`crate::selection`]), or no
//! object. Its wire form is [`protocol::Model`].
//!
//! In 3-D the model is up to [`MAX_SURFACES`] half-space objects
//! ([`Model3`]), each in its own slot with its own jump epoch; the 1-D
//! object is the special case of one surface with outward normal `-x`,
//! whose offset along the normal is `-x_obj`.

use protocol::{Pos, SpringStiffness, Structure, Surface};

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

    /// A model as it came over the wire: its first surface, taken as
    /// lying across the paper's axis (normal `-x`).
    pub fn from_wire(m: &protocol::Model) -> Self {
        let Some((_, s)) = m.surfaces().next() else {
            return ObjectModel::NoObject;
        };
        let x_obj = -s.offset.to_si();
        match s.structure {
            Structure::Wall => ObjectModel::Wall { x_obj },
            Structure::Spring { k } => ObjectModel::Spring {
                x_obj,
                k_obj: k.to_si(),
            },
        }
    }

    /// The model as it is sent to the master: one surface across the
    /// paper's axis, its jumps counted by `epoch`.
    pub fn to_wire(&self, epoch: u8) -> protocol::Model {
        let surface = match *self {
            ObjectModel::NoObject => None,
            ObjectModel::Wall { x_obj } => {
                Some(Surface::along_x(Pos::from_si(x_obj), Structure::Wall))
            }
            ObjectModel::Spring { x_obj, k_obj } => Some(Surface::along_x(
                Pos::from_si(x_obj),
                Structure::Spring {
                    k: SpringStiffness::from_si(k_obj),
                },
            )),
        };
        protocol::Model::single(surface, epoch)
    }
}
