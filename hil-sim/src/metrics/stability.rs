//! Whether a run is stable: no divergence, no long actuator saturation,
//! no sustained oscillation (see
//! [`stability_rule`](super::rules::stability_rule)).

use super::limits::at_limit;
use super::rules::{
    DIVERGED_POSITION, SATURATION_TIME, STAB_BAND_HZ, STAB_MASTER_RMS, STAB_SLAVE_RMS, STAB_WINDOW,
    STAB_WINDOWS,
};
use super::signal::{finite, finite_or_zero, highpass_zero_phase, lowpass_zero_phase, rms};
use crate::trace::{Sample, Trace};

/// The stability figures of a run.
pub(super) struct Stability {
    pub stable: bool,
    pub diverged: bool,
    pub saturation_max: f64,
    pub master_rms_max: Option<f64>,
    pub slave_rms_max: Option<f64>,
}

/// The stability figures of `trace`, sampled every `dt` s.
pub(super) fn stability(trace: &Trace, dt: f64) -> Stability {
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
