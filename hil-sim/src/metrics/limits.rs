//! The slave within its actuator limits: how fast the arm reaches what it
//! detects, and how long its actuator sits at the force limit (see
//! [`definitions`](super::rules::definitions)).

use super::rules::SATURATION_FRACTION;
use super::signal::finite;
use crate::trace::Sample;

/// `|f|` at or above [`SATURATION_FRACTION`] of a finite positive `limit`.
pub(super) fn at_limit(f: f64, limit: f64) -> bool {
    limit.is_finite() && limit > 0.0 && f.abs() >= SATURATION_FRACTION * limit
}

/// Largest arm speed `|v_s|` on reaching the contact behind each slave
/// detection, m/s: the last sample before that contact began (`contact`
/// per sample), or the detection's own sample if it came out of contact.
/// `None` without a detection.
pub(super) fn impact_speed(s: &[Sample], contact: &[bool]) -> Option<f64> {
    (1..s.len())
        .filter(|&i| s[i].detections > s[i - 1].detections)
        .map(|i| {
            let mut j = i;
            while j > 0 && contact[j] {
                j -= 1;
            }
            s[j].v_s.abs()
        })
        .filter_map(finite)
        .reduce(f64::max)
}

/// Total time the slave command `|f_cmd|` is at its limit, s (samples of
/// `dt` s).
pub(super) fn actuator_saturated_time(s: &[Sample], limit: f64, dt: f64) -> f64 {
    s.iter().filter(|p| at_limit(p.f_cmd, limit)).count() as f64 * dt
}
