//! Figures of merit of one run (DESIGN.md section 8), computed from a
//! [`Trace`] alone, so lockstep and real-time runs are judged the same way.
//!
//! Definitions (also written into `report.md` by [`DEFINITIONS`]):
//! - *contact*: the true tool/environment force `f_e` exceeds
//!   [`CONTACT_FORCE`]; a *contact transition* is a change of that state.
//! - *free motion*: out of contact, at least [`SETTLE_TIME`] from any contact
//!   transition, master speed above [`FREE_SPEED`].
//! - *settled contact*: in contact for at least [`SETTLE_TIME`] since the
//!   contact began.
//! - *windows*: settled-contact samples cut into consecutive
//!   [`WINDOW`]-long pieces (a partial last piece is dropped) and averaged.

use serde::{Deserialize, Serialize};

use crate::trace::{Sample, Trace};
pub use slave_core::filter::Biquad;

/// Tool is in contact when the true contact force exceeds this, N.
pub const CONTACT_FORCE: f64 = 0.2;
/// Distance from a contact transition before samples count, s.
pub const SETTLE_TIME: f64 = 0.5;
/// Free motion needs the master faster than this, m/s.
pub const FREE_SPEED: f64 = 0.02;
/// Averaging window for the force-scale fit, s.
pub const WINDOW: f64 = 0.05;
/// Contact gaps shorter than this merge into one contact when counting
/// contacts (impact bounces), s.
pub const CONTACT_MERGE_GAP: f64 = 0.3;
/// A real removal: the nearest surface present vanishes, or moves away by
/// more than this within one sample (1 m/s at 1 kHz, far faster than any
/// sliding object moves), m.
pub const REMOVAL_JUMP: f64 = 1e-3;
/// High-pass corner of the contact oscillation metric, Hz.
pub const OSC_HIGHPASS_HZ: f64 = 2.0;
/// Samples this close to the end of a contact are left out of the
/// oscillation metric (the zero-phase filter rings ahead of the release), s.
pub const OSC_END_GUARD: f64 = 0.25;
/// Stability: band of the oscillation detector, Hz.
pub const STAB_BAND_HZ: (f64, f64) = (2.0, 20.0);
/// Stability: rms over a window of this length, s.
pub const STAB_WINDOW: f64 = 0.5;
/// Stability: rms bound of the band-passed master force, N.
pub const STAB_MASTER_RMS: f64 = 2.5;
/// Stability: rms bound of the band-passed true contact force, N.
pub const STAB_SLAVE_RMS: f64 = 10.0;
/// Stability: this many consecutive windows above the bound make a
/// sustained oscillation.
pub const STAB_WINDOWS: usize = 3;
/// Stability: actuator saturation longer than this is unstable, s.
pub const SATURATION_TIME: f64 = 0.05;
/// Saturation: an actuator counts as saturated at this fraction of its limit.
pub const SATURATION_FRACTION: f64 = 0.98;
/// The stiffness estimate is read this long after the first contact, s.
pub const STIFFNESS_AT: f64 = 0.5;
/// Master contacts closer than this merge into one for the model energy, s.
pub const ENERGY_MERGE_GAP: f64 = CONTACT_MERGE_GAP;
/// Divergence: positions beyond this are a runaway, m.
pub const DIVERGED_POSITION: f64 = 1.0;

/// The metrics of one run. Field names are the JSON keys of DESIGN.md
/// section 8; `None` (JSON `null`) where a metric had no samples.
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
    /// model keeps the object between contacts, DESIGN.md section 3).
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
}

/// The definitions above as Markdown, for the report.
pub const DEFINITIONS: &str = "\
- **contact**: the true tool/environment force `f_e` > 0.2 N; a *contact transition* is a change of that state. \
`contacts` counts contacts with gaps under 0.3 s merged (impact bounces), unless an object was removed in the gap.
- **real removal** (`objects_removed`): the nearest surface present vanishes, or moves away from the tool by more than 1 mm from one sample to the next (an object taken away, possibly with another behind it).
- **free motion**: out of contact, at least 0.5 s before and after any contact transition and, after one, at least the host-to-master delay plus the longer of `t_fade` and `t_move` (the master cannot know of a jump before one one-way delay, then renders a removal over `t_fade` and a detection over `t_move`, paper 4.2; a tool bouncing off a known object is rendered as in contact until then), master speed `|v_m|` > 2 cm/s.
- **settled contact**: in contact for at least 0.5 s since that contact began.
- **windows**: settled-contact samples cut into consecutive 50 ms pieces (a partial last piece is dropped), each averaged.
- `free_space_force_rms`: rms of the master force `F_m` over free motion, N.
- `force_scale`: least-squares slope through the origin, sum(F*f)/sum(f^2), of the window means of the displayed force `F = -F_m` against the environment force `f = f_e`.
- `force_scale_hand`: the same fit with the simulated hand force `f_hand` in place of `-F_m`.
- `contact_force_error_rms`: rms over the same windows of `-F_m - f_e`, N.
- `contact_force_oscillation`: `F_m` high-passed at 2 Hz (2nd-order Butterworth run forward and backward, so no phase lag; -3 dB at 2 Hz), rms over settled contact except the last 0.25 s of each contact, N.
- `felt_stiffness`: least-squares slope (with intercept) of `|F_m|` against `x_m` over settled contact with the hand inside the rendered model (`x_m > x_obj` at the master, where the trace has the master's model), leaving out the samples where the master renders a model jump (paper 4.2), N/m.
- `position_error_rms`: rms of `x_m - x_s` over free motion, m.
- `detections`, `removals`: the slave's model-jump counters at the end of the run. `real_contacts`: the contacts that need a new model, the first one and the first after each real removal (a re-touch \
of an object still there needs none: the model keeps it between contacts). \
`detections_per_contact` = `detections / real_contacts`, `removals_per_removal` = `removals / objects_removed` (1 is right).
- `detection_surface_error`: largest `|x_obj - x_env|` over the slave's detections, the model surface just after the jump against the nearest true surface, m.
- `max_master_force`: largest `|F_m|`, N. `max_force_rate`: largest `|F_m[k] - F_m[k-1]| / dt` over the 1 kHz samples, N/s.
- `detection_lag`: `x_m - x_s` at each slave detection, m (positive: the master leads).
- `frame_bytes_max_up` / `_down`: largest framed packet master-to-host / host-to-master, bytes (COBS, CRC, delimiter included). `frames_lost`: sequence gaps seen.
- `sim_speed`: simulated time / wall-clock time of the run.
- `model_energy_jumps`, `model_energy_updates` (J): the hand's input at the rendering port splits as `-F_m v_m = dV/dt - P_model`, `V` the energy stored in the rendered model (a wall: the proxy spring, `Kp_m (x_m - x_obj)^2 / 2` beyond the surface; a spring: `k (x_m - x_obj)^2 / 2`), `P_model` the rate at which model changes (surface motion, stiffness change) alter it. Per 1 kHz sample `P_model dt = V(x_m, model[k]) - V(x_m, model[k-1])` at the new hand position (the exact discrete split). Summed while the master renders a jump (detection, removal, change of structure: `_jumps`) and otherwise (`_updates`), over each master contact (hand beyond the rendered surface, gaps under 0.3 s merged); each metric is the largest `|sum|` over one contact. Positive work raises the stored energy (active), negative lowers it.
- `stiffness_estimate`: the slave's online stiffness estimate 0.5 s after the first contact began, N/m. `structure_changes`: the slave's wall-to-spring model changes. `spring_rendered_time`: time the master rendered a spring, s.
";

/// How `stable` is decided, as Markdown, for the report.
pub const STABILITY_RULE: &str = "\
A run is `stable` when all of these hold:
1. no state diverged: `x_m`, `x_s`, `F_m`, `f_e` stay finite and positions within 1 m;
2. no actuator saturation longer than 50 ms: `|F_m|` and the slave command `|f_cmd|` stay below 98% of their limits, \
or get there for at most 50 ms at a time (`saturation_max`);
3. no sustained oscillation or growth: `F_m` and `f_e` are band-passed 2-20 Hz (2nd-order Butterworth high- and low-pass, \
zero-phase) and their rms taken over consecutive 0.5 s windows; three windows in a row (1.5 s) above 2.5 N for the master \
force, or above 10 N for the contact force, is a sustained oscillation. A growing oscillation crosses the bound and stays \
above it, so it is caught by the same rule; one impact or one model jump is too short to be.
`oscillation_rms_max` and `slave_oscillation_rms_max` give the largest window rms of each.
";

/// A signal some metrics need that a simulated run has and the logs of a
/// real run (`hil-sim analyze`) do not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    /// The operator's hand force `f_hand`.
    HandForce,
    /// The true surface `x_env` of the environment.
    TrueSurface,
    /// The environment's true stiffness.
    TrueStiffness,
    /// The model rendered at the master (surface, stiffness, jump
    /// rendering), the board's internal state.
    RenderedModel,
    /// The master force `F_m` (the board sends it only as `-F_task`, which
    /// it equals in the model-mediated architecture, paper 2.4).
    MasterForce,
    /// The slave's count of model structure changes.
    StructureCount,
    /// The framed size of each packet.
    FrameBytes,
    /// Simulated time apart from the wall clock.
    SimulatedTime,
}

impl Input {
    /// Why a real run's logs lack it.
    pub fn why(self) -> &'static str {
        match self {
            Input::HandForce => "the operator's hand force is known only in simulation",
            Input::TrueSurface => "the true surface x_env is known only in simulation",
            Input::TrueStiffness => "the environment's stiffness is known only in simulation",
            Input::RenderedModel => {
                "the model rendered at the master (surface, stiffness, jump rendering) \
                 is the board's internal state; no log carries it"
            }
            Input::MasterForce => {
                "the board does not send F_m; only in the model-mediated architecture \
                 does it equal -F_task (paper 2.4), which the logs carry"
            }
            Input::StructureCount => "the slave's model structure changes are not logged",
            Input::FrameBytes => "the logs count packets, not their framed sizes",
            Input::SimulatedTime => "a real run has no simulated time apart from the wall clock",
        }
    }
}

/// The metrics (JSON keys) each [`Input`] is needed for; every other
/// metric comes from signals that every log has.
pub const NEEDS: &[(Input, &[&str])] = &[
    (Input::HandForce, &["force_scale_hand"]),
    (
        Input::TrueSurface,
        &[
            "objects_removed",
            "real_contacts",
            "detections_per_contact",
            "removals_per_removal",
            "detection_surface_error",
        ],
    ),
    (Input::TrueStiffness, &["true_stiffness"]),
    (
        Input::RenderedModel,
        &[
            "model_energy_jumps",
            "model_energy_updates",
            "spring_rendered_time",
        ],
    ),
    (
        Input::MasterForce,
        &[
            "stable",
            "free_space_force_rms",
            "force_scale",
            "contact_force_error_rms",
            "contact_force_oscillation",
            "felt_stiffness",
            "max_master_force",
            "max_force_rate",
            "saturation_max",
            "oscillation_rms_max",
        ],
    ),
    (Input::StructureCount, &["structure_changes"]),
    (
        Input::FrameBytes,
        &["frame_bytes_max_up", "frame_bytes_max_down"],
    ),
    (Input::SimulatedTime, &["sim_speed"]),
];

/// The metrics a run without the signals `missing` cannot give, each with
/// the reason (in key order of [`NEEDS`]).
pub fn not_available(missing: &[Input]) -> Vec<(&'static str, &'static str)> {
    NEEDS
        .iter()
        .filter(|(i, _)| missing.contains(i))
        .flat_map(|(i, keys)| keys.iter().map(move |k| (*k, i.why())))
        .collect()
}

/// Compute every metric of a run.
pub fn compute(trace: &Trace) -> Metrics {
    let s = &trace.samples;
    let info = &trace.info;
    let dt = sample_period(s);
    let n = s.len();

    let contact: Vec<bool> = s.iter().map(|p| p.f_e > CONTACT_FORCE).collect();
    let since = time_since_transition(s, &contact, false);
    let until = time_since_transition(s, &contact, true);
    // The master learns of a jump one one-way delay late and renders it over
    // t_fade (removal) or t_move (detection, paper 4.2); free motion starts
    // no earlier than that.
    let free_guard = SETTLE_TIME.max(info.transition_render_time);
    let rendered = |i: usize| since[i].is_none_or(|d| d >= free_guard);
    let near_end = |i: usize, lim: f64| until[i].is_some_and(|d| d < lim);

    // Free motion.
    let free: Vec<usize> = (0..n)
        .filter(|&i| {
            !contact[i] && rendered(i) && !near_end(i, SETTLE_TIME) && s[i].v_m.abs() > FREE_SPEED
        })
        .collect();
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
        model_energy_jumps: energy.jumps,
        model_energy_updates: energy.updates,
        stiffness_estimate: stiffness_after(s, &contact, STIFFNESS_AT),
        structure_changes: last.map_or(0, |p| p.structure_changes),
        spring_rendered_time: s.iter().filter(|p| p.k_master.is_some()).count() as f64 * dt,
        free_space_samples: free.len(),
        contact_windows: cf.windows,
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

/// Energy stored in the model rendered at the master with the hand at
/// `x_m`, J: the proxy spring of a wall (`Kp_m`, paper eq. 4) or the spring
/// (DESIGN.md section 11), zero in front of the surface or without object.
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

/// Work of model changes on the rendered model (see [`DEFINITIONS`]): per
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

/// Median of the finite values (the upper one of an even count); None
/// without any.
pub fn median(v: impl Iterator<Item = f64>) -> Option<f64> {
    let mut v: Vec<f64> = v.filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(v[mid])
}

/// Per sample, the time from the latest contact transition at or before it
/// (`forward = false`) or to the next one after it (`forward = true`);
/// None when there is no such transition.
fn time_since_transition(s: &[Sample], contact: &[bool], forward: bool) -> Vec<Option<f64>> {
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

struct Stability {
    stable: bool,
    diverged: bool,
    saturation_max: f64,
    master_rms_max: Option<f64>,
    slave_rms_max: Option<f64>,
}

fn stability(trace: &Trace, dt: f64) -> Stability {
    let s = &trace.samples;
    let diverged = s.iter().any(|p| {
        let vals = [p.x_m, p.x_s, p.f_m, p.f_e];
        vals.iter().any(|v| !v.is_finite())
            || p.x_m.abs() > DIVERGED_POSITION
            || p.x_s.abs() > DIVERGED_POSITION
    });

    let sat_m = longest_run(s, dt, |p| at_limit(p.f_m, trace.info.master_force_limit));
    let sat_s = longest_run(s, dt, |p| at_limit(p.f_cmd, trace.info.slave_force_limit));
    let saturation_max = sat_m.max(sat_s);

    let fs = 1.0 / dt;
    let band = |x: Vec<f64>| {
        let hp = highpass_zero_phase(&x, STAB_BAND_HZ.0, fs);
        lowpass_zero_phase(&hp, STAB_BAND_HZ.1, fs)
    };
    let win = ((STAB_WINDOW / dt).round() as usize).max(1);
    let (master_rms_max, master_osc) = sustained(
        &band(s.iter().map(|p| p.f_m).collect()),
        win,
        STAB_MASTER_RMS,
    );
    let (slave_rms_max, slave_osc) = sustained(
        &band(s.iter().map(|p| p.f_e).collect()),
        win,
        STAB_SLAVE_RMS,
    );

    Stability {
        stable: !diverged && saturation_max <= SATURATION_TIME && !master_osc && !slave_osc,
        diverged,
        saturation_max: finite_or_zero(saturation_max),
        master_rms_max,
        slave_rms_max,
    }
}

fn at_limit(f: f64, limit: f64) -> bool {
    limit.is_finite() && limit > 0.0 && f.abs() >= SATURATION_FRACTION * limit
}

/// Longest time the predicate holds without a break, s.
fn longest_run(s: &[Sample], dt: f64, pred: impl Fn(&Sample) -> bool) -> f64 {
    let (mut best, mut cur) = (0usize, 0usize);
    for p in s {
        cur = if pred(p) { cur + 1 } else { 0 };
        best = best.max(cur);
    }
    best as f64 * dt
}

/// Window rms of a signal over consecutive windows: the largest one, and
/// whether `STAB_WINDOWS` windows in a row exceed `bound`.
fn sustained(x: &[f64], win: usize, bound: f64) -> (Option<f64>, bool) {
    let mut max: Option<f64> = None;
    let mut streak = 0;
    let mut hit = false;
    for w in x.chunks_exact(win) {
        // A non-finite window (a run that blew up) counts as above the bound.
        let r = rms(w.iter().copied()).unwrap_or(f64::INFINITY);
        max = Some(max.map_or(r, |m: f64| m.max(r)));
        streak = if r > bound { streak + 1 } else { 0 };
        hit |= streak >= STAB_WINDOWS;
    }
    (max.and_then(finite), hit)
}

/// Root mean square; None for no samples or a non-finite result.
pub fn rms(x: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut k) = (0.0, 0usize);
    for v in x {
        sum += v * v;
        k += 1;
    }
    if k == 0 {
        return None;
    }
    finite((sum / k as f64).sqrt())
}

/// Least-squares slope of `y = a x` over `(x, y)` points.
pub fn slope_through_origin(p: &[(f64, f64)]) -> Option<f64> {
    if p.len() < 2 {
        return None;
    }
    let sxx: f64 = p.iter().map(|(x, _)| x * x).sum();
    let sxy: f64 = p.iter().map(|(x, y)| x * y).sum();
    if sxx <= 0.0 {
        return None;
    }
    finite(sxy / sxx)
}

/// Least-squares slope of `y = a x + b` over `(x, y)` points; None when x
/// barely varies (spread under 10 um) or there are too few points.
pub fn slope_with_intercept(p: &[(f64, f64)]) -> Option<f64> {
    if p.len() < 10 {
        return None;
    }
    let k = p.len() as f64;
    let mx = p.iter().map(|(x, _)| x).sum::<f64>() / k;
    let my = p.iter().map(|(_, y)| y).sum::<f64>() / k;
    let sxx: f64 = p.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = p.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    if (sxx / k).sqrt() < 1e-5 {
        return None;
    }
    finite(sxy / sxx)
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn finite_or_zero(v: f64) -> f64 {
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Forward-backward filtering squares a Butterworth magnitude; moving each
/// pass's corner by this factor puts the -3 dB point of the pair at the
/// nominal corner ((sqrt(2) - 1)^(-1/4)).
const ZERO_PHASE_CORNER: f64 = 1.246_505_5;

/// High-pass with no phase lag, -3 dB at `fc` Hz (2nd-order Butterworth run
/// forward and backward).
pub fn highpass_zero_phase(x: &[f64], fc: f64, fs: f64) -> Vec<f64> {
    filtfilt(
        &Biquad::butterworth_highpass(fc / ZERO_PHASE_CORNER, 1.0 / fs),
        x,
    )
}

/// Low-pass with no phase lag, -3 dB at `fc` Hz.
pub fn lowpass_zero_phase(x: &[f64], fc: f64, fs: f64) -> Vec<f64> {
    filtfilt(
        &Biquad::butterworth_lowpass(fc * ZERO_PHASE_CORNER, 1.0 / fs),
        x,
    )
}

/// Zero-phase filtering: forward, then backward over the result.
pub fn filtfilt(f: &Biquad, x: &[f64]) -> Vec<f64> {
    let mut y = f.run(x);
    y.reverse();
    let mut z = f.run(&y);
    z.reverse();
    z
}
