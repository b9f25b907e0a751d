//! The environment model the slave estimates and the master renders, in SI
//! units: the paper's rigid wall at `x_obj`, a spring `k_obj (x - x_obj)`
//! estimated online (beyond the paper, see [`crate::selection`]), or no
//! object. Its wire form is [`protocol::Model`].

use protocol::{Pos, SpringStiffness, Structure, Surface};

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
