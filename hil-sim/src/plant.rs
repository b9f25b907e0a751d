//! The simulated plants, from the `plant` crate (shared with the board
//! self-test and the host tests), in f64.

pub use plant::*;

/// The master device's geometry on its rendered axis.
pub type PhantomGeometry = plant::Rail<f64>;
