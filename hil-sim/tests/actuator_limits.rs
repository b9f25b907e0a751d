//! The slave within its actuator limits: fast approaches of the shipped
//! fig2d script (hard wall at 3 cm, secretly removed at 7 s) at 0, 150 and
//! 1000 ms round trip. The hand's target goes 5 cm at a mean 0.25 or
//! 0.5 m/s (peaks 0.47 and 0.95 m/s), faster than the arm's `max_speed`;
//! the shaped position command keeps the arm off its force limit and meets
//! the wall at no more than `max_speed` (plus [`IMPACT_SPEED_MARGIN`]),
//! while the jumps stay contained (the sweeps' envelope requirements).

mod fig2d;

use std::thread;

use hil_sim::metrics::{compute, Metrics, ACTUATOR_SATURATED_MAX, IMPACT_SPEED_MARGIN};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use hil_sim::sweep::table::failures;

/// fig2d with the approach to 5 cm at a mean `speed` m/s and symmetric
/// one-way delays of `delay_ms`.
fn scenario(speed: f64, delay_ms: f64) -> Scenario {
    let mut s = fig2d::fig2d();
    (s.controller.delay_ms_up, s.controller.delay_ms_down) = (delay_ms, delay_ms);
    fig2d::set_approach_speed(&mut s, speed);
    s.validate().expect("a valid scenario");
    s
}

fn run_all(points: &[(f64, f64)]) -> Vec<(Scenario, Metrics)> {
    thread::scope(|sc| {
        let handles: Vec<_> = points
            .iter()
            .map(|&(v, d)| {
                sc.spawn(move || {
                    let s = scenario(v, d);
                    let m = compute(&run_lockstep(&s).expect("lockstep run"));
                    (s, m)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("worker"))
            .collect()
    })
}

#[test]
fn fast_approaches_stay_within_the_arm_limits_and_contained() {
    let mut points = Vec::new();
    for speed in [0.25, 0.5] {
        for delay_ms in [0.0, 75.0, 500.0] {
            points.push((speed, delay_ms));
        }
    }
    for ((speed, delay_ms), (s, m)) in points.iter().zip(run_all(&points)) {
        let at = format!("{speed} m/s, {} ms round trip", 2.0 * delay_ms);
        println!(
            "{at}: stable {}, impact {:?} m/s, saturated {} s, free-space force {:?} N",
            m.stable, m.impact_speed, m.actuator_saturated_time, m.free_space_force_rms
        );
        let missed = failures(&m, &s);
        assert!(missed.is_empty(), "{missed:?} missed at {at}: {m:?}");
        assert_eq!(m.detections, 1, "one detection at {at}");
        assert_eq!(m.removals, 1, "one removal at {at}");
        let free = m.free_space_force_rms.expect("free-space samples");
        assert!(free < 0.3, "free-space force {free} N at {at}");
        let impact = m.impact_speed.expect("a detection");
        let bound = s.controller.max_speed * (1.0 + IMPACT_SPEED_MARGIN);
        assert!(impact <= bound, "impact {impact} m/s > {bound} at {at}");
        assert!(
            m.actuator_saturated_time <= ACTUATOR_SATURATED_MAX,
            "saturated {} s at {at}",
            m.actuator_saturated_time
        );
    }
}
