//! The shipped fig2d script (hard wall at 3 cm, secretly removed at 7 s
//! while pressed) as the envelope tests vary it.

use hil_sim::scenario::Scenario;

/// The shipped fig2d scenario.
pub fn fig2d() -> Scenario {
    Scenario::builtin_by_id("fig2d")
        .expect("fig2d ships")
        .expect("fig2d parses")
}

/// The hand's target reaches 5 cm, from its start at 0.2 s, at a mean
/// `speed` m/s.
pub fn set_approach_speed(s: &mut Scenario, speed: f64) {
    let w = s
        .operator
        .trajectory
        .iter_mut()
        .find(|w| w[1] == 0.05)
        .expect("fig2d approaches to 5 cm");
    w[0] = 0.2 + 0.05 / speed;
}
