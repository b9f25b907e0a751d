//! The environment model the slave estimates and the master renders, in SI
//! units: the paper's rigid wall at `x_obj`, a spring `k_obj (x - x_obj)`
//! estimated online (beyond the paper, see [`crate::selection`]), or no
//! object. Its wire form is [`protocol::Model`].

use protocol::{Pos, SpringStiffness};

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

    /// A model as it came over the wire.
    pub fn from_wire(m: &protocol::Model) -> Self {
        match *m {
            protocol::Model::NoObject => ObjectModel::NoObject,
            protocol::Model::Wall { x_obj } => ObjectModel::Wall {
                x_obj: x_obj.to_si(),
            },
            protocol::Model::Spring { x_obj, k } => ObjectModel::Spring {
                x_obj: x_obj.to_si(),
                k_obj: k.to_si(),
            },
        }
    }

    /// The model as it is sent to the master.
    pub fn to_wire(&self) -> protocol::Model {
        match *self {
            ObjectModel::NoObject => protocol::Model::NoObject,
            ObjectModel::Wall { x_obj } => protocol::Model::Wall {
                x_obj: Pos::from_si(x_obj),
            },
            ObjectModel::Spring { x_obj, k_obj } => protocol::Model::Spring {
                x_obj: Pos::from_si(x_obj),
                k: SpringStiffness::from_si(k_obj),
            },
        }
    }
}
