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

/// One sample's share of the model's work: the hand touches the rendered
/// model, the work of this sample's model change (J), rendered as a jump.
struct ModelWork {
    t: f64,
    touching: bool,
    work: f64,
    jump: bool,
}

/// The largest `|sum|` of the work per master contact, into jump rendering
/// and the rest (contacts apart by less than [`ENERGY_MERGE_GAP`] merged).
fn largest_per_contact(steps: impl Iterator<Item = ModelWork>) -> ModelEnergy {
    let mut best = ModelEnergy::default();
    let mut cur = ModelEnergy::default();
    let mut last_touch: Option<f64> = None;
    for w in steps {
        if w.touching && last_touch.is_some_and(|t| w.t - t >= ENERGY_MERGE_GAP) {
            cur = ModelEnergy::default();
        }
        if w.touching {
            last_touch = Some(w.t);
        }
        if !w.work.is_finite() {
            continue;
        }
        if w.jump {
            cur.jumps += w.work;
        } else {
            cur.updates += w.work;
        }
        best.jumps = best.jumps.max(cur.jumps.abs());
        best.updates = best.updates.max(cur.updates.abs());
    }
    best
}

/// Work of model changes on the rendered model along one axis (see
/// [`definitions`](super::rules::definitions)): per
/// sample `V(x_m[k], model[k]) - V(x_m[k], model[k-1])`, summed per master
/// contact into jump rendering and the rest; the largest `|sum|` of each.
/// Ryu and Hannaford's passivity observer (2002) integrates the same port
/// power; here the model's share of it is isolated.
pub fn model_energy(s: &[Sample], kp_m: f64) -> ModelEnergy {
    let v = |p: &Sample, q: &Sample| rendered_energy(p.x_m, q.x_obj_master, q.k_master, kp_m);
    largest_per_contact(s.windows(2).map(|w| {
        let (prev, now) = (&w[0], &w[1]);
        let (before, after) = (v(now, prev), v(now, now));
        ModelWork {
            t: now.t,
            touching: before > 0.0 || after > 0.0,
            work: after - before,
            jump: now.jump_rendering,
        }
    }))
}

/// Energy stored in the model rendered at the master in three axes, J,
/// and the force it puts on the hand, N: the proxy spring
/// `Kp_m |x_proxy - x_m|^2 / 2` (walls: the proxy is the closest point of
/// free space, paper eq. 4 on every surface at once), or for a rendered
/// spring `|F|^2 / (2 k)` (its proxy is placed so that
/// `F = Kp_m (x_proxy - x_m) = -k depth`).
fn rendered_energy_3d(p: &Sample, kp_m: f64) -> (f64, [f64; 3]) {
    let d = [
        p.x_proxy - p.x_m,
        p.x_task_y - p.x_m_y,
        p.x_task_z - p.x_m_z,
    ];
    let f = d.map(|c| kp_m * c);
    let f2: f64 = f.iter().map(|c| c * c).sum();
    let k = p.k_master.filter(|k| *k > 0.0).unwrap_or(kp_m);
    (f2 / (2.0 * k), f)
}

/// [`model_energy`] in three axes, for surfaces of any orientation and
/// several at once, where the model's surfaces are not one offset along
/// one axis: per sample the model's work is what the stored energy gained
/// beyond the hand's work on it, `V[k] - V[k-1] + F_avg . (x_m[k] -
/// x_m[k-1])` (the passivity observer's balance, trapezoidal: exact for
/// the quadratic `V` while the model and the proxy's active surfaces stay
/// as they are; along one axis it agrees with the exact split to about
/// 1%).
pub fn model_energy_3d(s: &[Sample], kp_m: f64) -> ModelEnergy {
    largest_per_contact(s.windows(2).map(|w| {
        let (prev, now) = (&w[0], &w[1]);
        let ((v0, f0), (v1, f1)) = (
            rendered_energy_3d(prev, kp_m),
            rendered_energy_3d(now, kp_m),
        );
        let dx = [
            now.x_m - prev.x_m,
            now.x_m_y - prev.x_m_y,
            now.x_m_z - prev.x_m_z,
        ];
        let hand: f64 = (0..3).map(|i| 0.5 * (f0[i] + f1[i]) * dx[i]).sum();
        ModelWork {
            t: now.t,
            touching: v0 > 0.0 || v1 > 0.0,
            work: v1 - v0 + hand,
            jump: now.jump_rendering,
        }
    }))
}
