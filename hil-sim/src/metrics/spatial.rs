//! A run in three axes measured along its surfaces' normals: the trace
//! seen along one normal (every metric of the one-axis study then applies
//! unchanged: the paper's axis is the normal `-x`), how far the slave's
//! normals are from the truth, and how many surfaces were touched.

use super::rules::{CONTACT_FORCE, NEW_SURFACE_TURN_DEG, NORMAL_SETTLE_TIME, TOUCH_DEPTH};
use super::{free_motion, time_since_transition};
use crate::trace::{EstimatedSurface, Sample, Trace, TrueSurface};

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Angle between two unit vectors, degrees.
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    dot(a, b).clamp(-1.0, 1.0).acos().to_degrees()
}

/// The slave's surface closest in direction to `n`, if it has any.
fn closest_estimate(s: &Sample, n: [f64; 3]) -> Option<EstimatedSurface> {
    s.estimated_surfaces()
        .into_iter()
        .flatten()
        .min_by(|a, b| angle_deg(a.0, n).total_cmp(&angle_deg(b.0, n)))
}

/// One sample seen along the outward normal `n`: each vector's component
/// into the surface (`-n . v`), the true surface at `-offset` and the
/// slave's nearest surface at minus its offset. The master's rendered
/// object is already along its own normal (slot 0 of the master's model).
fn sample_along(p: &Sample, n: [f64; 3]) -> Sample {
    let into = |x: f64, y: f64, z: f64| -dot(n, [x, y, z]);
    Sample {
        x_hand_ref: into(p.x_hand_ref, p.x_hand_ref_y, p.x_hand_ref_z),
        f_hand: into(p.f_hand, p.f_hand_y, p.f_hand_z),
        x_m: into(p.x_m, p.x_m_y, p.x_m_z),
        v_m: into(p.v_m, p.v_m_y, p.v_m_z),
        f_m: into(p.f_m, p.f_m_y, p.f_m_z),
        x_proxy: into(p.x_proxy, p.x_task_y, p.x_task_z),
        x_s: into(p.x_s, p.x_s_y, p.x_s_z),
        v_s: into(p.v_s, p.v_s_y, p.v_s_z),
        f_e: into(p.f_e, p.f_e_y, p.f_e_z),
        f_sensor: into(p.f_sensor, p.f_sensor_y, p.f_sensor_z),
        x_task: into(p.x_task, p.x_task_y, p.x_task_z),
        f_task: into(p.f_task, p.f_task_y, p.f_task_z),
        f_cmd: into(p.f_cmd, p.f_cmd_y, p.f_cmd_z),
        x_env: p.true_offset.map(|o| -o),
        x_obj_slave: closest_estimate(p, n).map(|e| -e.1),
        ..*p
    }
}

/// The trace seen along the outward normal `n` of one of its surfaces.
pub fn along_normal(trace: &Trace, n: [f64; 3]) -> Trace {
    Trace {
        info: trace.info.clone(),
        samples: trace.samples.iter().map(|p| sample_along(p, n)).collect(),
    }
}

/// The normal a run's metrics are taken along: its first surface's, when
/// that is not the paper's `-x` (then the one-axis trace is already it).
pub fn measuring_normal(trace: &Trace) -> Option<[f64; 3]> {
    let n = trace.info.surfaces.first()?.normal;
    (n != [-1.0, 0.0, 0.0]).then_some(n)
}

/// Whether the run's model is more than one offset along `x`: several
/// surfaces, or one that does not face `-x`.
pub fn in_three_axes(trace: &Trace) -> bool {
    trace.info.surfaces.len() > 1 || measuring_normal(trace).is_some()
}

/// Largest angle between a slave surface and the true surface nearest to
/// it in direction, degrees, from [`NORMAL_SETTLE_TIME`] after the slot
/// took that surface; `None` when no estimate lasted that long.
pub fn normal_error_deg(trace: &Trace) -> Option<f64> {
    let truth: Vec<[f64; 3]> = trace.info.surfaces.iter().map(|s| s.normal).collect();
    if truth.is_empty() {
        return None;
    }
    let mut since: [Option<f64>; 3] = [None; 3];
    let mut worst: Option<f64> = None;
    for p in &trace.samples {
        for (slot, est) in p.estimated_surfaces().into_iter().enumerate() {
            let Some((n, _)) = est else {
                since[slot] = None;
                continue;
            };
            let t0 = *since[slot].get_or_insert(p.t);
            if p.t - t0 < NORMAL_SETTLE_TIME {
                continue;
            }
            let err = truth
                .iter()
                .map(|&t| angle_deg(n, t))
                .fold(f64::INFINITY, f64::min);
            worst = Some(worst.map_or(err, |w: f64| w.max(err)));
        }
    }
    worst
}

/// Whether the slave arm went [`TOUCH_DEPTH`] into `s` while it was there.
fn touched(trace: &Trace, s: &TrueSurface) -> bool {
    trace.samples.iter().any(|p| {
        let present = s.removed_at.is_none_or(|t| p.t < t);
        present && dot(s.normal, [p.x_s, p.x_s_y, p.x_s_z]) < s.offset() - TOUCH_DEPTH
    })
}

/// The scenario surfaces the slave arm pressed into.
pub fn surfaces_touched(trace: &Trace) -> u32 {
    trace
        .info
        .surfaces
        .iter()
        .filter(|s| touched(trace, s))
        .count() as u32
}

/// The rms of the master force's magnitude over the free-motion samples
/// `free` (indices), N: in three axes a force across the normal is felt too.
pub fn free_space_force_rms_3d(trace: &Trace, free: &[usize]) -> Option<f64> {
    let s = &trace.samples;
    let sq: f64 = free
        .iter()
        .map(|&i| {
            let p = &s[i];
            p.f_m * p.f_m + p.f_m_y * p.f_m_y + p.f_m_z * p.f_m_z
        })
        .sum();
    (!free.is_empty()).then(|| (sq / free.len() as f64).sqrt())
}

/// Free motion in three axes: as along the paper's axis, with the
/// contact force's and the master velocity's magnitudes; sample indices.
pub fn free_motion_3d(trace: &Trace) -> Vec<usize> {
    let s = &trace.samples;
    let norm = |x: f64, y: f64, z: f64| (x * x + y * y + z * z).sqrt();
    let contact: Vec<bool> = s
        .iter()
        .map(|p| norm(p.f_e, p.f_e_y, p.f_e_z) > CONTACT_FORCE)
        .collect();
    let since = time_since_transition(s, &contact, false);
    let until = time_since_transition(s, &contact, true);
    free_motion(trace, &contact, (&since, &until), |p| {
        norm(p.v_m, p.v_m_y, p.v_m_z)
    })
}

/// Surfaces the slave's model took on: a slot filled, or its normal
/// turned by more than [`NEW_SURFACE_TURN_DEG`] from one sample to the next.
pub fn surfaces_detected(trace: &Trace) -> u32 {
    let mut prev: [Option<EstimatedSurface>; 3] = [None; 3];
    let mut n = 0;
    for p in &trace.samples {
        let now = p.estimated_surfaces();
        for (a, b) in prev.iter().zip(&now) {
            match (a, b) {
                (None, Some(_)) => n += 1,
                (Some(a), Some(b)) if angle_deg(a.0, b.0) > NEW_SURFACE_TURN_DEG => n += 1,
                _ => {}
            }
        }
        prev = now;
    }
    n
}
