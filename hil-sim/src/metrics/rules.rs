//! The thresholds that define the metrics and the stability rule, and the
//! definitions as the reports print them, built from those thresholds.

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
/// Stability: rms bound of the band-passed master force, N, and of the
/// band-passed true contact force (below).
///
/// Each sits between what a stable contact sustains and what an unstable
/// loop does, a geometric mean `sqrt(F_s F_lim / 2)` with the same factor
/// `sqrt(F_lim / F_s)` of margin to either side:
/// - a stable contact holds the device against the hand (master) or the
///   object (arm); what moves its force back and forth without the loop's
///   help is friction breaking away and catching again, a swing of at most
///   the static friction `F_s`, rms `F_s / sqrt(2)` as a sinusoid;
/// - an unstable loop's oscillation grows until the actuator limit `F_lim`
///   holds it (rule 2 of [`stability_rule`] then catches the saturation),
///   rms `F_lim / sqrt(2)`.
///
/// Master device (plant default): `F_s` 1 N, motor limit 20 N
/// (`protocol::defaults::MASTER_F_MAX`): `sqrt(10)` = 3.16 N. Slave arm:
/// `F_s` 3.5 N, actuator limit 60 N: `sqrt(105)` = 10.2 N. Over 1.5 s the
/// stable runs of the paper sustain at most 0.7 N (master) and 0.9 N
/// (contact), the unstable fig2b-unstable 8.2 N and 30 N.
pub const STAB_MASTER_RMS: f64 = 3.162_277_66;
/// Stability: rms bound of the band-passed true contact force, N (see
/// [`STAB_MASTER_RMS`]).
pub const STAB_SLAVE_RMS: f64 = 10.246_950_77;
/// Stability: this many consecutive windows above the bound make a
/// sustained oscillation.
pub const STAB_WINDOWS: usize = 3;
/// Stability: actuator saturation longer than this is unstable, s.
pub const SATURATION_TIME: f64 = 0.05;
/// Saturation: an actuator counts as saturated at this fraction of its limit.
pub const SATURATION_FRACTION: f64 = 0.98;
/// Within the actuator limits: `impact_speed` may exceed the slave's
/// `max_speed` by at most this fraction (the arm's tracking lag behind its
/// shaped command).
pub const IMPACT_SPEED_MARGIN: f64 = 0.1;
/// Within the actuator limits: the slave command may sit at its force
/// limit for at most this long in a whole run, s.
pub const ACTUATOR_SATURATED_MAX: f64 = 0.01;
/// The stiffness estimate is read this long after the first contact, s.
pub const STIFFNESS_AT: f64 = 0.5;
/// Master contacts closer than this merge into one for the model energy, s.
pub const ENERGY_MERGE_GAP: f64 = CONTACT_MERGE_GAP;
/// Divergence: positions beyond this are a runaway, m.
pub const DIVERGED_POSITION: f64 = 1.0;

/// A slave surface's normal is judged from this long after the slot took
/// it (the estimate settles as the contact force is filtered), s.
pub const NORMAL_SETTLE_TIME: f64 = 0.5;
/// The slave arm has touched a surface when it is this far inside, m.
pub const TOUCH_DEPTH: f64 = 1e-4;
/// A slot's normal turning by more than this without the slot emptying is
/// a new surface, deg.
pub const NEW_SURFACE_TURN_DEG: f64 = 10.0;

/// The definitions as Markdown, for the reports.
pub fn definitions() -> String {
    format!(
        "\
- **contact**: the true tool/environment force `f_e` > {CONTACT_FORCE} N; a *contact transition* is a change of that state. \
`contacts` counts contacts with gaps under {CONTACT_MERGE_GAP} s merged (impact bounces), unless an object was removed in the gap.
- **real removal** (`objects_removed`): the nearest surface present vanishes, or moves away from the tool by more than {:.0} mm from one sample to the next (an object taken away, possibly with another behind it).
- **free motion**: out of contact, at least {SETTLE_TIME} s before and after any contact transition and, after one, at least the host-to-master delay plus the longer of `t_fade` and `t_move` (the master cannot know of a jump before one one-way delay, then renders a removal over `t_fade` and a detection over `t_move`, paper 4.2; a tool bouncing off a known object is rendered as in contact until then), master speed `|v_m|` > {:.0} cm/s.
- **settled contact**: in contact for at least {SETTLE_TIME} s since that contact began.
- **windows**: settled-contact samples cut into consecutive {:.0} ms pieces (a partial last piece is dropped), each averaged.
- `free_space_force_rms`: rms of the master force `F_m` over free motion, N.
- `force_scale`: least-squares slope through the origin, sum(F*f)/sum(f^2), of the window means of the displayed force `F = -F_m` against the environment force `f = f_e`.
- `force_scale_hand`: the same fit with the simulated hand force `f_hand` in place of `-F_m`.
- `contact_force_error_rms`: rms over the same windows of `-F_m - f_e`, N.
- `contact_force_oscillation`: `F_m` high-passed at {OSC_HIGHPASS_HZ} Hz (2nd-order Butterworth run forward and backward, so no phase lag; -3 dB at {OSC_HIGHPASS_HZ} Hz), rms over settled contact except the last {OSC_END_GUARD} s of each contact, N.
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
- `model_energy_jumps`, `model_energy_updates` (J): the hand's input at the rendering port splits as `-F_m v_m = dV/dt - P_model`, `V` the energy stored in the rendered model (a wall: the proxy spring, `Kp_m (x_m - x_obj)^2 / 2` beyond the surface; a spring: `k (x_m - x_obj)^2 / 2`), `P_model` the rate at which model changes (surface motion, stiffness change) alter it. Per 1 kHz sample `P_model dt = V(x_m, model[k]) - V(x_m, model[k-1])` at the new hand position (the exact discrete split). Summed while the master renders a jump (detection, removal, change of structure: `_jumps`) and otherwise (`_updates`), over each master contact (hand beyond the rendered surface, gaps under {ENERGY_MERGE_GAP} s merged); each metric is the largest `|sum|` over one contact. Positive work raises the stored energy (active), negative lowers it. In three axes (several surfaces, or one not facing `-x`) `V` is the 3-D proxy spring, `Kp_m |x_proxy - x_m|^2 / 2` (a spring: `|F_m|^2 / (2 k)`), and per sample `P_model dt = V[k] - V[k-1] + F_m,avg . (x_m[k] - x_m[k-1])` (the passivity observer's balance, trapezoidal: exact while the model and the proxy's active surfaces stay; along one axis within about 1% of the exact split).
- `impact_speed`: the largest slave arm speed `|v_s|` on reaching the contact behind each slave detection (the last sample before that contact began), m/s. `actuator_saturated_time`: total time the slave command `|f_cmd|` is at {:.0}% of its limit or more, s. Within the actuator limits a run keeps `impact_speed` <= the slave's `max_speed` x {:.2} and `actuator_saturated_time` <= {:.0} ms.
- `stiffness_estimate`: the slave's online stiffness estimate {STIFFNESS_AT} s after the first contact began, N/m. `structure_changes`: the slave's wall-to-spring model changes. `spring_rendered_time`: time the master rendered a spring, s.
",
        REMOVAL_JUMP * 1e3,
        FREE_SPEED * 1e2,
        WINDOW * 1e3,
        SATURATION_FRACTION * 1e2,
        1.0 + IMPACT_SPEED_MARGIN,
        ACTUATOR_SATURATED_MAX * 1e3,
    )
}

/// How `stable` is decided, as Markdown, for the reports.
pub fn stability_rule() -> String {
    let (lo, hi) = STAB_BAND_HZ;
    let sat_ms = SATURATION_TIME * 1e3;
    format!(
        "\
A run is `stable` when all of these hold:
1. no state diverged: `x_m`, `x_s`, `F_m`, `f_e` stay finite and positions within {DIVERGED_POSITION} m;
2. no actuator saturation longer than {sat_ms:.0} ms: `|F_m|` and the slave command `|f_cmd|` stay below {:.0}% of their limits, \
or get there for at most {sat_ms:.0} ms at a time (`saturation_max`);
3. no sustained oscillation or growth: `F_m` and `f_e` are band-passed {lo}-{hi} Hz (2nd-order Butterworth high- and low-pass, \
zero-phase) and their rms taken over consecutive {STAB_WINDOW} s windows; {STAB_WINDOWS} windows in a row ({:.1} s) above {STAB_MASTER_RMS:.2} N for the master \
force, or above {STAB_SLAVE_RMS:.1} N for the contact force, is a sustained oscillation. A growing oscillation crosses the bound and stays \
above it, so it is caught by the same rule; one impact or one model jump is too short to be.
`oscillation_rms_max` and `slave_oscillation_rms_max` give the largest window rms of each.
",
        SATURATION_FRACTION * 1e2,
        STAB_WINDOWS as f64 * STAB_WINDOW,
    )
}
