//! The self-test's script: how long it runs, when the host's wall turns
//! into a spring, where the wall is, how the operator's hand moves, and the
//! simulated device and hand.

use crate::plant::PlantParams;
use protocol::defaults::MASTER_PARAMS;

/// 3.5 simulated seconds at 1 kHz.
pub const TICKS: u32 = 3500;
/// From this tick the host's model is a spring of `SPRING_K` N/m at the
/// wall's surface (a change of structure, paper 4.2).
pub const SPRING_TICK: u32 = 2000;
pub const SPRING_K: u16 = 600;
/// Control period, us.
pub const PERIOD_US: u32 = 1000;
/// Host-side wall, um from the home position along the rendered axis.
pub const WALL_UM: i32 = 15_000;
/// The hand's target ends this far beyond the wall, m.
pub const HAND_PAST_WALL: f32 = 0.010;
/// The hand starts moving at this time, s, at this speed, m/s.
pub const HAND_START: f32 = 0.2;
pub const HAND_SPEED: f32 = 0.05;
/// Steady contact is judged over the last this many ticks of each model.
pub const STEADY_TICKS: u32 = 200;
/// Plant integration steps per control period.
pub const SUBSTEPS: u32 = 10;
/// `t_move` of the session, ticks.
pub const T_MOVE_TICKS: u32 = MASTER_PARAMS.t_move.to_us() / PERIOD_US;

/// The device on its rail (0.4 kg, 1 Ns/m) and the operator's hand
/// (300 N/m, 10 Ns/m).
pub const PLANT: PlantParams = PlantParams {
    mass: 0.4,
    b_device: 1.0,
    k_hand: 300.0,
    b_hand: 10.0,
};
