//! Figures of merit of one run, computed from a [`Trace`] alone, so
//! lockstep and real-time runs (and `hil-sim analyze` on a real run's logs)
//! are judged the same way.
//!
//! Definitions (also written into `report.md` by [`definitions`]):
//! - *contact*: the true tool/environment force `f_e` exceeds
//!   [`CONTACT_FORCE`]; a *contact transition* is a change of that state.
//! - *free motion*: out of contact, at least [`SETTLE_TIME`] from any contact
//!   transition, master speed above [`FREE_SPEED`].
//! - *settled contact*: in contact for at least [`SETTLE_TIME`] since the
//!   contact began.
//! - *windows*: settled-contact samples cut into consecutive
//!   [`WINDOW`]-long pieces (a partial last piece is dropped) and averaged.

//!
//! Modules: [`rules`] (the thresholds and their text), [`inputs`] (what a
//! real run's logs lack), [`stability`], [`energy`] (the model's work),
//! [`signal`] (rms, fits, filters), [`limits`] (the slave's actuator
//! limits).

pub mod energy;
pub mod inputs;
pub mod limits;
pub mod rules;
pub mod signal;
pub mod spatial;
pub mod stability;

use serde::{Deserialize, Serialize};

pub use energy::{model_energy, model_energy_3d, rendered_energy, ModelEnergy};
pub use inputs::{not_available, Input, NEEDS};
pub use rules::*;
pub use signal::{
    filtfilt, highpass_zero_phase, lowpass_zero_phase, median, rms, slope_through_origin,
    slope_with_intercept,
};
use signal::{finite, finite_or_zero};
use stability::stability;

use crate::trace::{Sample, Trace};

/// The metrics of one run. Field names are the JSON keys of `hil-sim run
/// --json`, `summary.json` and `sweep.csv`; `None` (JSON `null`) where a
/// metric had no samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub id: String,
    pub architecture: String,
    /// s.
    pub round_trip_delay: f64,
    /// No sustained oscillation, no growth, no saturation (see [`compute`]).
    pub stable: bool,
    /// rms master force in free motion, N.
    pub free_space_force_rms: Option<f64>,
    /// Least-squares slope (through the origin) of window-mean `-F_m`
    /// against window-mean `f_e` in settled contact.
    pub force_scale: Option<f64>,
    /// Same fit with the simulated hand force `f_hand` against `f_e`.
    pub force_scale_hand: Option<f64>,
    /// rms of window-mean `-F_m - f_e` in settled contact, N.
    pub contact_force_error_rms: Option<f64>,
    /// rms of `F_m` high-passed at 2 Hz (zero-phase), settled contact, N.
    pub contact_force_oscillation: Option<f64>,
    /// Least-squares slope of `|F_m|` against `x_m` in settled contact, N/m.
    pub felt_stiffness: Option<f64>,
    /// Environment stiffness where it is a spring, N/m (from the run).
    pub true_stiffness: Option<f64>,
    /// rms of `x_m - x_s` in free motion, m.
    pub position_error_rms: Option<f64>,
    /// Model jumps counted on the slave at the end of the run.
    pub detections: u32,
    pub removals: u32,
    /// Contacts in the run (true contact, gaps under 0.3 s merged unless an
    /// object was removed in the gap).
    pub contacts: u32,
    /// Real removals: times the nearest surface present vanished or jumped
    /// away by more than [`REMOVAL_JUMP`] (an object taken away; with
    /// several objects the next one may be behind it).
    pub objects_removed: u32,
    /// Contacts that need a new model: the first, and the first after each
    /// real removal. A re-touch of an object still there needs no jump (the
    /// model keeps the object between contacts, paper section 4.2).
    pub real_contacts: u32,
    /// `detections / real_contacts` (None without contact); 1 is right.
    pub detections_per_contact: Option<f64>,
    /// `removals / objects_removed` (None without a real removal); 1 is right.
    pub removals_per_removal: Option<f64>,
    /// Largest distance between the slave's model surface just after a
    /// detection and the nearest true surface, m (None without a detection
    /// while an object is present).
    pub detection_surface_error: Option<f64>,
    /// Largest `|F_m|`, N.
    pub max_master_force: f64,
    /// Largest `|dF_m/dt|` between consecutive 1 kHz samples, N/s.
    pub max_force_rate: f64,
    /// `x_m - x_s` at each slave detection, m (positive: master leads).
    pub detection_lag: Vec<f64>,
    pub frame_bytes_max_up: usize,
    pub frame_bytes_max_down: usize,
    pub frames_up: u64,
    pub frames_down: u64,
    pub frames_lost: u64,
    pub frames_bad: u64,
    /// Simulated seconds per wall-clock second.
    pub sim_speed: Option<f64>,
    pub sim_time: f64,
    pub wall_time: f64,
    /// Longest stretch with an actuator at its limit, s.
    pub saturation_max: f64,
    /// Largest windowed rms of the 2-20 Hz band-passed master force, N.
    pub oscillation_rms_max: Option<f64>,
    /// Largest windowed rms of the 2-20 Hz band-passed contact force, N.
    pub slave_oscillation_rms_max: Option<f64>,
    /// A state went non-finite or beyond 1 m.
    pub diverged: bool,
    /// Largest arm speed on reaching the contact behind a detection, m/s
    /// (None without a detection).
    pub impact_speed: Option<f64>,
    /// Total time the slave actuator command is at its limit, s.
    pub actuator_saturated_time: f64,
    /// Work done by model changes on the rendered model during jump
    /// rendering (detection, removal, change of structure), J: the largest
    /// cumulative `|W|` over one master contact (see [`model_energy`]).
    pub model_energy_jumps: f64,
    /// The same outside jump rendering: continuous model updates, J.
    pub model_energy_updates: f64,
    /// Slave stiffness estimate [`STIFFNESS_AT`] after the first contact
    /// began, N/m (model `spring` or `auto`).
    pub stiffness_estimate: Option<f64>,
    /// Changes of model structure (wall to spring) on the slave.
    pub structure_changes: u32,
    /// Time the master rendered a spring model, s.
    pub spring_rendered_time: f64,
    /// Samples behind the free-motion metrics.
    pub free_space_samples: usize,
    /// 50 ms windows behind the contact force metrics.
    pub contact_windows: usize,
    /// Largest angle between a slave surface's normal and the truth, deg,
    /// from 0.5 s after the surface was taken.
    pub normal_error_deg: Option<f64>,
    /// Surfaces the slave's model took on (a slot filled, or its normal
    /// turned by more than 10 deg at once).
    pub surfaces_detected: u32,
    /// Scenario surfaces the slave arm pressed into.
    pub surfaces_touched: u32,
}

/// Compute every metric of a run. A run whose first surface does not face
/// `-x` is measured along that surface's normal (the contact, force and
/// stiffness metrics), with the free-space force taken as the magnitude
/// of the master force in three axes.
pub fn compute(trace: &Trace) -> Metrics {
    let mut m = match spatial::measuring_normal(trace) {
        None => compute_along_axis(trace),
        Some(n) => {
            let along = spatial::along_normal(trace, n);
            let mut m = compute_along_axis(&along);
            let free = spatial::free_motion_3d(trace);
            m.free_space_force_rms = spatial::free_space_force_rms_3d(trace, &free);
            m.free_space_samples = free.len();
            m
        }
    };
    if spatial::in_three_axes(trace) {
        // The model is not one offset along one axis: its work is taken
        // on the 3-D proxy spring.
        let e = model_energy_3d(&trace.samples, trace.info.kp_m);
        (m.model_energy_jumps, m.model_energy_updates) = (e.jumps, e.updates);
    }
    m.normal_error_deg = spatial::normal_error_deg(trace);
    m.surfaces_detected = spatial::surfaces_detected(trace);
    m.surfaces_touched = spatial::surfaces_touched(trace);
    m
}

/// Free motion, as sample indices: out of `contact`, far enough from its
/// transitions (`since` and `until` them, s) and `speed` above
/// [`FREE_SPEED`]. The master learns of a jump one one-way delay late and
/// renders it over `t_fade` (removal) or `t_move` (detection, paper 4.2);
/// free motion starts no earlier than that.
pub(crate) fn free_motion(
    trace: &Trace,
    contact: &[bool],
    (since, until): (&[Option<f64>], &[Option<f64>]),
    speed: impl Fn(&Sample) -> f64,
) -> Vec<usize> {
    let guard = SETTLE_TIME.max(trace.info.transition_render_time);
    (0..trace.samples.len())
        .filter(|&i| {
            !contact[i]
                && since[i].is_none_or(|d| d >= guard)
                && until[i].is_none_or(|d| d >= SETTLE_TIME)
                && speed(&trace.samples[i]) > FREE_SPEED
        })
        .collect()
}

/// Every metric of a run along the paper's axis `x`.
fn compute_along_axis(trace: &Trace) -> Metrics {
    let s = &trace.samples;
    let info = &trace.info;
    let dt = sample_period(s);
    let n = s.len();

    let contact: Vec<bool> = s.iter().map(|p| p.f_e > CONTACT_FORCE).collect();
    let since = time_since_transition(s, &contact, false);
    let until = time_since_transition(s, &contact, true);
    let free = free_motion(trace, &contact, (&since, &until), |p| p.v_m.abs());
    let free_space_force_rms = rms(free.iter().map(|&i| s[i].f_m));
    let position_error_rms = rms(free.iter().map(|&i| s[i].x_m - s[i].x_s));

    // Settled contact: contact has lasted SETTLE_TIME. A contact present from
    // the first sample counts from t[0].
    let settled: Vec<bool> = (0..n)
        .map(|i| contact[i] && since[i].unwrap_or(s[i].t - s[0].t) >= SETTLE_TIME)
        .collect();

    let cf = contact_figures(s, &settled, &until, dt);

    let max_master_force = s.iter().map(|p| p.f_m.abs()).fold(0.0, f64::max);
    let max_force_rate = largest_force_rate(s);

    let stab = stability(trace, dt);

    let removed_at = real_removals(s);
    let (contacts, real_contacts) = count_contacts(s, &contact, &removed_at);
    let objects_removed = removed_at.len() as u32;
    let last = s.last();
    let detections = last.map_or(0, |p| p.detections);
    let removals = last.map_or(0, |p| p.removals);
    let per = |n: u32, d: u32| (d > 0).then(|| n as f64 / d as f64);
    let energy = model_energy(s, info.kp_m);
    Metrics {
        id: info.id.clone(),
        architecture: info.architecture.clone(),
        round_trip_delay: info.round_trip_delay,
        stable: stab.stable,
        free_space_force_rms,
        force_scale: cf.force_scale,
        force_scale_hand: cf.force_scale_hand,
        contact_force_error_rms: cf.error_rms,
        contact_force_oscillation: cf.oscillation,
        felt_stiffness: cf.felt_stiffness,
        true_stiffness: info.true_stiffness.filter(|k| k.is_finite()),
        position_error_rms,
        detections,
        removals,
        contacts,
        objects_removed,
        real_contacts,
        detections_per_contact: per(detections, real_contacts),
        removals_per_removal: per(removals, objects_removed),
        detection_surface_error: detection_surface_error(s),
        max_master_force: finite_or_zero(max_master_force),
        max_force_rate: finite_or_zero(max_force_rate),
        detection_lag: info
            .detection_events
            .iter()
            .map(|e| e.x_m - e.x_s)
            .filter(|v| v.is_finite())
            .collect(),
        frame_bytes_max_up: info.frame_bytes_max_up,
        frame_bytes_max_down: info.frame_bytes_max_down,
        frames_up: info.frames_up,
        frames_down: info.frames_down,
        frames_lost: info.frames_lost,
        frames_bad: info.frames_bad,
        sim_speed: finite(info.sim_time / info.wall_time).filter(|_| info.wall_time > 0.0),
        sim_time: finite_or_zero(info.sim_time),
        wall_time: finite_or_zero(info.wall_time),
        saturation_max: stab.saturation_max,
        oscillation_rms_max: stab.master_rms_max,
        slave_oscillation_rms_max: stab.slave_rms_max,
        diverged: stab.diverged,
        impact_speed: limits::impact_speed(s, &contact),
        actuator_saturated_time: finite_or_zero(limits::actuator_saturated_time(
            s,
            info.slave_force_limit,
            dt,
        )),
        model_energy_jumps: energy.jumps,
        model_energy_updates: energy.updates,
        stiffness_estimate: stiffness_after(s, &contact, STIFFNESS_AT),
        structure_changes: last.map_or(0, |p| p.structure_changes),
        spring_rendered_time: s.iter().filter(|p| p.k_master.is_some()).count() as f64 * dt,
        free_space_samples: free.len(),
        contact_windows: cf.windows,
        normal_error_deg: None,
        surfaces_detected: 0,
        surfaces_touched: 0,
    }
}

/// Largest `|F_m[k] - F_m[k-1]| / dt`, N/s.
fn largest_force_rate(s: &[Sample]) -> f64 {
    s.windows(2)
        .filter(|w| w[1].t > w[0].t)
        .map(|w| ((w[1].f_m - w[0].f_m) / (w[1].t - w[0].t)).abs())
        .fold(0.0, f64::max)
}

/// The settled-contact figures: force scale (displayed and hand), force
/// error, oscillation and felt stiffness.
struct ContactFigures {
    force_scale: Option<f64>,
    force_scale_hand: Option<f64>,
    error_rms: Option<f64>,
    oscillation: Option<f64>,
    felt_stiffness: Option<f64>,
    windows: usize,
}

fn contact_figures(
    s: &[Sample],
    settled: &[bool],
    until: &[Option<f64>],
    dt: f64,
) -> ContactFigures {
    let n = s.len();
    let near_end = |i: usize, lim: f64| until[i].is_some_and(|d| d < lim);
    let windows = contact_windows(s, settled, dt);
    let pairs_m: Vec<(f64, f64)> = windows.iter().map(|w| (w.f_e, w.displayed)).collect();
    let pairs_h: Vec<(f64, f64)> = windows.iter().map(|w| (w.f_e, w.f_hand)).collect();
    let force_scale = slope_through_origin(&pairs_m);
    let force_scale_hand = slope_through_origin(&pairs_h);
    let contact_force_error_rms = rms(windows.iter().map(|w| w.displayed - w.f_e));

    let f_m: Vec<f64> = s.iter().map(|p| p.f_m).collect();
    let fs = 1.0 / dt;
    let hp = highpass_zero_phase(&f_m, OSC_HIGHPASS_HZ, fs);
    let contact_force_oscillation = rms((0..n)
        .filter(|&i| settled[i] && !near_end(i, OSC_END_GUARD))
        .map(|i| hp[i]));

    // What the operator feels of the model: the hand in the rendered model
    // (a lagging slave still pressing while the hand has left it says
    // nothing about stiffness), not during a jump, a deliberate transition
    // (paper 4.2). A trace without the master's model keeps every sample.
    let in_model = |p: &Sample| p.x_obj_master.is_none_or(|x| p.x_m > x);
    let stiff_pts: Vec<(f64, f64)> = (0..n)
        .filter(|&i| settled[i] && !s[i].jump_rendering && in_model(&s[i]))
        .map(|i| (s[i].x_m, s[i].f_m.abs()))
        .collect();
    let felt_stiffness = slope_with_intercept(&stiff_pts);

    ContactFigures {
        force_scale,
        force_scale_hand,
        error_rms: contact_force_error_rms,
        oscillation: contact_force_oscillation,
        felt_stiffness,
        windows: windows.len(),
    }
}

/// The slave's stiffness estimate `after` seconds past the first contact.
fn stiffness_after(s: &[Sample], contact: &[bool], after: f64) -> Option<f64> {
    let onset = s.iter().zip(contact).find(|(_, &c)| c)?.0.t;
    s.iter()
        .find(|p| p.t >= onset + after)
        .and_then(|p| p.k_estimate)
        .filter(|k| k.is_finite())
}

/// Median spacing of the samples, s (1 ms if there are too few).
fn sample_period(s: &[Sample]) -> f64 {
    median(s.windows(2).map(|w| w[1].t - w[0].t).filter(|d| *d > 0.0)).unwrap_or(1e-3)
}

/// Per sample, the time from the latest contact transition at or before it
/// (`forward = false`) or to the next one after it (`forward = true`);
/// None when there is no such transition.
pub(crate) fn time_since_transition(
    s: &[Sample],
    contact: &[bool],
    forward: bool,
) -> Vec<Option<f64>> {
    let n = s.len();
    let mut out = vec![None; n];
    let mut edge: Option<f64> = None;
    let idx: Box<dyn Iterator<Item = usize>> = if forward {
        Box::new((0..n).rev())
    } else {
        Box::new(0..n)
    };
    for i in idx {
        if forward {
            if i + 1 < n && contact[i + 1] != contact[i] {
                edge = Some(s[i + 1].t);
            }
        } else if i > 0 && contact[i] != contact[i - 1] {
            edge = Some(s[i].t);
        }
        out[i] = edge.map(|e| (s[i].t - e).abs());
    }
    out
}

/// Sample indices of the real removals (see [`REMOVAL_JUMP`]).
fn real_removals(s: &[Sample]) -> Vec<usize> {
    (1..s.len())
        .filter(|&i| match (s[i - 1].x_env, s[i].x_env) {
            (Some(_), None) => true,
            (Some(a), Some(b)) => b - a > REMOVAL_JUMP,
            _ => false,
        })
        .collect()
}

/// Contacts with short gaps merged (impact bounces); a contact that begins
/// after a real removal is a new one however short the gap (the tool fell
/// onto the next object). Returns the contacts and the real contacts (the
/// first, and the first after each removal).
fn count_contacts(s: &[Sample], contact: &[bool], removed_at: &[usize]) -> (u32, u32) {
    let mut count = 0;
    let mut real = 0;
    let mut last_end: Option<f64> = None;
    let mut removed = removed_at.iter().peekable();
    let mut removal_in_gap = false;
    for i in 0..s.len() {
        while removed.next_if(|&&r| r <= i).is_some() {
            removal_in_gap = true;
        }
        let rising = contact[i] && (i == 0 || !contact[i - 1]);
        let new_contact =
            last_end.is_none_or(|e| s[i].t - e >= CONTACT_MERGE_GAP) || removal_in_gap;
        if rising && new_contact {
            count += 1;
        }
        if rising && (real == 0 || removal_in_gap) {
            real += 1;
        }
        if rising {
            removal_in_gap = false;
        }
        if !contact[i] && i > 0 && contact[i - 1] {
            last_end = Some(s[i].t);
        }
    }
    (count, real)
}

/// Largest `|x_obj_slave - x_env|` at the samples where the slave's
/// detection counter steps (the model is the new one there).
fn detection_surface_error(s: &[Sample]) -> Option<f64> {
    (1..s.len())
        .filter(|&i| s[i].detections > s[i - 1].detections)
        .filter_map(|i| Some((s[i].x_obj_slave? - s[i].x_env?).abs()))
        .filter(|e| e.is_finite())
        .reduce(f64::max)
}

struct Window {
    f_e: f64,
    displayed: f64,
    f_hand: f64,
}

fn contact_windows(s: &[Sample], settled: &[bool], dt: f64) -> Vec<Window> {
    let len = ((WINDOW / dt).round() as usize).max(1);
    let mut out = Vec::new();
    let mut run: Vec<usize> = Vec::new();
    let mut flush = |run: &mut Vec<usize>| {
        for chunk in run.chunks_exact(len) {
            let k = chunk.len() as f64;
            let mean =
                |f: &dyn Fn(&Sample) -> f64| chunk.iter().map(|&i| f(&s[i])).sum::<f64>() / k;
            out.push(Window {
                f_e: mean(&|p| p.f_e),
                displayed: mean(&|p| -p.f_m),
                f_hand: mean(&|p| p.f_hand),
            });
        }
        run.clear();
    };
    for (i, &ok) in settled.iter().enumerate() {
        if ok {
            run.push(i);
        } else {
            flush(&mut run);
        }
    }
    flush(&mut run);
    out
}
