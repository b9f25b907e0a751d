//! The simulated plants, from the `plant` crate (shared with the board
//! self-test and the host tests), in f64.

pub use plant::*;
