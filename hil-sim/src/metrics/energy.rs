//! The work model changes do on the model rendered at the master, split
//! into jump rendering and continuous updates.

use super::rules::ENERGY_MERGE_GAP;
use crate::trace::Sample;

/// Energy stored in the model rendered at the master with the hand at
/// `x_m`, J: the proxy spring of a wall (`Kp_m`, paper eq. 4) or the spring
/// (the spring model, `model = "spring"`), zero in front of the surface or
/// without object.
pub fn rendered_energy(x_m: f64, x_obj: Option<f64>, k_spring: Option<f64>, kp_m: f64) -> f64 {
    let Some(x_obj) = x_obj else { return 0.0 };
    let depth = (x_m - x_obj).max(0.0);
    0.5 * k_spring.unwrap_or(kp_m) * depth * depth
}

/// The two model-energy metrics, J.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ModelEnergy {
    pub jumps: f64,
    pub updates: f64,
}

/// Work of model changes on the rendered model (see
/// [`definitions`](super::rules::definitions)): per
/// sample `V(x_m[k], model[k]) - V(x_m[k], model[k-1])`, summed per master
/// contact into jump rendering and the rest; the largest `|sum|` of each.
/// Ryu and Hannaford's passivity observer (2002) integrates the same port
/// power; here the model's share of it is isolated.
pub fn model_energy(s: &[Sample], kp_m: f64) -> ModelEnergy {
    let v = |p: &Sample, q: &Sample| rendered_energy(p.x_m, q.x_obj_master, q.k_master, kp_m);
    let mut best = ModelEnergy::default();
    let mut cur = ModelEnergy::default();
    let mut last_touch: Option<f64> = None;
    for w in s.windows(2) {
        let (prev, now) = (&w[0], &w[1]);
        let (before, after) = (v(now, prev), v(now, now));
        let touching = before > 0.0 || after > 0.0;
        if touching && last_touch.is_some_and(|t| now.t - t >= ENERGY_MERGE_GAP) {
            cur = ModelEnergy::default();
        }
        if touching {
            last_touch = Some(now.t);
        }
        let dw = after - before;
        if !dw.is_finite() {
            continue;
        }
        if now.jump_rendering {
            cur.jumps += dw;
        } else {
            cur.updates += dw;
        }
        best.jumps = best.jumps.max(cur.jumps.abs());
        best.updates = best.updates.max(cur.updates.abs());
    }
    best
}
