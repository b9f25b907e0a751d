//! Signal helpers of the metrics: rms, least-squares slopes, the median,
//! zero-phase filters.

use slave_core::filter::Biquad;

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

pub(super) fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

pub(super) fn finite_or_zero(v: f64) -> f64 {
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
