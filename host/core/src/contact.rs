//! Contact detector of the slave (paper eq. 1 and section 4.1), made robust
//! to what a real arm does to a wrist sensor:
//!
//! - **Tool inertia.** The sensor sits between the arm and the tool, so it
//!   reads the contact force plus `m_tool * a`: a lightly damped arm that
//!   rings, or a fast approach, reads as contact. The detector subtracts
//!   `m_tool` times the arm's acceleration (the tool follows the arm well
//!   below its mount resonance), both through the same low-pass, so the two
//!   stay aligned in time.
//! - **Sensor noise.** The white noise level is estimated online from what
//!   the low-pass removes, and the entry threshold is at least
//!   `noise_sigmas` standard deviations of the noise that the low-pass lets
//!   through, so a noisy sensor does not make the threshold chatter.
//! - **Hysteresis.** Contact ends only below `release` times the entry
//!   threshold, so one dip of force does not end a contact.
//! - **Where contact began.** The position reported for a new contact is
//!   the arm's position when the contact force last rose through a quarter
//!   of the threshold, not where a rebound (or the filter's lag) has since
//!   taken the arm.
//!
//! The force law keeps using the filtered sensor force itself: the arm feels
//! the mount force, not the contact force.
//!
//! In 3-D the force is a vector ([`crate::force3`]); the noise level is that
//! of its length, and each contact's hysteresis and onset ([`Touch`]) are
//! judged on the push along that contact's direction. The 1-D detector is
//! the special case of forces along `x`, bit for bit.

use crate::filter::Biquad;
use crate::force3::{ContactForce3, ToolMount};
use crate::vec3::Vec3;

/// Fraction of the entry threshold below which the force counts as not
/// yet begun (the onset position is taken there).
const ONSET_FRACTION: f64 = 0.25;
/// Time constant of the noise estimate, s.
const NOISE_TAU_S: f64 = 1.0;
/// A residual sample counts at most this many current sigmas (an impact is
/// not noise).
const NOISE_CLIP_SIGMAS: f64 = 4.0;

/// Settings of the detector (from [`crate::config::Config`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSettings {
    /// Entry threshold `F_threshold`, N (paper eq. 1).
    pub f_threshold: f64,
    /// Low-pass cut-off, Hz; `None` = raw signal.
    pub lpf_hz: Option<f64>,
    /// Tool mass beyond the wrist sensor, kg (0 = no compensation).
    pub tool_mass: f64,
    /// Entry threshold at least this many noise sigmas (after the low-pass).
    pub noise_sigmas: f64,
    /// Contact ends below this fraction of the entry threshold.
    pub release: f64,
    /// Nominal sample period, s.
    pub dt: f64,
    /// The tool's mount, if the tool's acceleration is taken through it
    /// (else the arm's).
    pub mount: Option<ToolMount>,
}

/// The contact force of this tick and the entry threshold it is judged by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Low-passed sensor force, N (what the arm feels through its mount).
    pub f_sensor_filtered: Vec3,
    /// Estimated push of the tool on the environment, N (sensor minus tool
    /// inertia).
    pub f_contact: Vec3,
    /// Entry threshold in force this tick, N.
    pub threshold: f64,
}

/// The contact force as a vector and the noise-aware entry threshold.
#[derive(Debug, Clone)]
pub struct ContactDetector {
    s: ContactSettings,
    force: ContactForce3,
    /// Fraction of white-noise variance the low-pass passes, and the
    /// fraction its complement (raw minus filtered) passes.
    noise_gain_pass: f64,
    noise_gain_reject: f64,
    /// Mean square of raw minus filtered force (its complement, summed
    /// over the axes), N^2.
    residual_ms: f64,
    /// Samples in that mean so far (a plain mean until `NOISE_TAU_S`).
    noise_samples: u32,
}

impl ContactDetector {
    pub fn new(s: ContactSettings) -> Self {
        let lpf = s.lpf_hz.map(|hz| Biquad::butterworth_lowpass(hz, s.dt));
        let (pass, reject) = match &lpf {
            Some(f) => noise_gains(f, s.dt),
            None => (1.0, 0.0),
        };
        ContactDetector {
            s,
            force: ContactForce3::new(s.tool_mass, s.lpf_hz, s.dt, s.mount),
            noise_gain_pass: pass,
            noise_gain_reject: reject,
            residual_ms: 0.0,
            noise_samples: 0,
        }
    }

    /// Standard deviation of the sensor noise left after the low-pass
    /// (of its vector length), N.
    pub fn filtered_noise_sigma(&self) -> f64 {
        if self.noise_gain_reject <= 0.0 {
            return 0.0;
        }
        let raw_var = self.residual_ms / self.noise_gain_reject;
        (raw_var * self.noise_gain_pass).sqrt()
    }

    /// One tick: the arm's velocity (m/s) and the raw sensor force (N).
    pub fn step(&mut self, dt: f64, v_s: Vec3, f_sensor: Vec3) -> ContactForce {
        let f = self.force.step(dt, v_s, f_sensor);
        let r = f_sensor - f.f_sensor_filtered;
        self.track_noise(dt, r.dot(r));
        ContactForce {
            f_sensor_filtered: f.f_sensor_filtered,
            f_contact: f.f_contact,
            threshold: self
                .s
                .f_threshold
                .max(self.s.noise_sigmas * self.filtered_noise_sigma()),
        }
    }

    /// Exponential mean of the squared residual `r2`; a plain mean while it
    /// has fewer samples than its time constant, and clipped only then.
    fn track_noise(&mut self, dt: f64, r2: f64) {
        if !r2.is_finite() {
            return;
        }
        let g_ewma = 1.0 - (-dt / NOISE_TAU_S).exp();
        self.noise_samples = self.noise_samples.saturating_add(1);
        let g_mean = 1.0 / self.noise_samples as f64;
        let r2 = if g_mean > g_ewma {
            r2
        } else {
            let clip = NOISE_CLIP_SIGMAS * self.residual_ms.sqrt();
            r2.min(clip * clip)
        };
        self.residual_ms += g_mean.max(g_ewma) * (r2 - self.residual_ms);
    }
}

/// What one contact's hysteresis concluded this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchSample {
    /// In contact (with hysteresis).
    pub in_contact: bool,
    /// The push at or above the entry threshold (not just inside the
    /// hysteresis band): only a firm contact moves the model.
    pub firm: bool,
    /// Arm position when the push last rose through `ONSET_FRACTION` of
    /// the threshold, m: where the contact began.
    pub x_onset: Vec3,
}

/// Paper eq. (1) for one contact, with hysteresis and its onset: judged on
/// the push along one direction (in 1-D the force along `x`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Touch {
    in_contact: bool,
    x_onset: Option<Vec3>,
}

impl Touch {
    /// One tick: the push `push` N against `threshold` N (contact ends
    /// below `release` of it), the arm at `x_s` m.
    pub fn step(&mut self, push: f64, threshold: f64, release: f64, x_s: Vec3) -> TouchSample {
        self.in_contact = if self.in_contact {
            push >= release * threshold
        } else {
            push >= threshold
        };
        if push < ONSET_FRACTION * threshold || self.x_onset.is_none() {
            self.x_onset = Some(x_s);
        }
        TouchSample {
            in_contact: self.in_contact,
            firm: push >= threshold,
            x_onset: self.x_onset.unwrap_or(x_s),
        }
    }

    pub fn in_contact(&self) -> bool {
        self.in_contact
    }
}

/// White-noise variance gains of the low-pass and of its complement
/// (`1 - H`), from its impulse response.
fn noise_gains(lpf: &Biquad, dt: f64) -> (f64, f64) {
    let mut f = *lpf;
    f.reset();
    // Prime at rest, so the first sample below is a true impulse.
    f.filter(0.0, dt);
    let (mut pass, mut reject) = (0.0, 0.0);
    for n in 0..4096 {
        let x = if n == 0 { 1.0 } else { 0.0 };
        let h = f.filter(x, dt);
        pass += h * h;
        reject += (x - h) * (x - h);
    }
    (pass, reject)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> ContactSettings {
        ContactSettings {
            f_threshold: 1.0,
            lpf_hz: Some(50.0),
            tool_mass: 0.3,
            noise_sigmas: 5.0,
            release: 0.5,
            dt: 1e-3,
            mount: None,
        }
    }

    #[test]
    fn a_2nd_order_butterworth_at_50_hz_passes_about_an_ninth_of_white_noise() {
        // ENBW of a 2nd-order Butterworth is pi/(2 sqrt 2) fc = 55.5 Hz of
        // the 500 Hz Nyquist band.
        let f = Biquad::butterworth_lowpass(50.0, 1e-3);
        let (pass, reject) = noise_gains(&f, 1e-3);
        assert!((pass - 55.5 / 500.0).abs() < 0.01, "{pass}");
        // 1 - H passes the band above 50 Hz plus the in-band overlap:
        // 1 - 2 h[0] + sum h^2, about 1.07.
        assert!(reject > 1.0 && reject < 1.12, "{reject}");
    }

    /// The 1-D detector: the force along `x`, one contact.
    struct Detector1(ContactDetector, Touch);

    impl Detector1 {
        fn new() -> Self {
            Detector1(ContactDetector::new(settings()), Touch::default())
        }

        fn step(&mut self, x: f64, v: f64, f: f64) -> TouchSample {
            let c = self.0.step(1e-3, Vec3::along_x(v), Vec3::along_x(f));
            self.1
                .step(c.f_contact.x(), c.threshold, 0.5, Vec3::along_x(x))
        }
    }

    #[test]
    fn noise_estimate_recovers_the_sensor_noise_level() {
        for &sigma in &[0.2, 0.6, 1.0] {
            let mut d = ContactDetector::new(settings());
            let mut noise = plant::Gaussian::new(7);
            for _ in 0..5000 {
                d.step(1e-3, Vec3::ZERO, Vec3::along_x(sigma * noise.sample()));
            }
            let expected = sigma * (55.5f64 / 500.0).sqrt();
            let got = d.filtered_noise_sigma();
            assert!(
                (got / expected - 1.0).abs() < 0.15,
                "{sigma}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn one_newton_rms_noise_alone_never_reads_as_contact() {
        let mut d = Detector1::new();
        let mut noise = plant::Gaussian::new(11);
        let contacts = (0..60_000)
            .filter(|_| d.step(0.0, 0.0, noise.sample()).in_contact)
            .count();
        assert_eq!(contacts, 0);
    }

    #[test]
    fn the_tools_inertia_on_the_sensor_is_not_contact() {
        // Free arm ringing at 3 Hz with 10 m/s^2 peak acceleration: the
        // sensor reads m_tool * a = 3 N peak, the contact force is zero.
        let mut d = Detector1::new();
        let w = std::f64::consts::TAU * 3.0;
        let amp = 10.0 / (w * w);
        let mut peak_sensor: f64 = 0.0;
        for n in 0..3000 {
            let t = n as f64 * 1e-3;
            let (x, v, a) = (
                amp * (w * t).sin(),
                amp * w * (w * t).cos(),
                -10.0 * (w * t).sin(),
            );
            let f_sensor = 0.3 * a;
            peak_sensor = peak_sensor.max(f_sensor);
            let s = d.step(x, v, f_sensor);
            assert!(!s.in_contact, "t {t}: {s:?}");
        }
        assert!(peak_sensor > 2.9);
    }

    #[test]
    fn hysteresis_keeps_a_contact_through_a_dip_and_ends_it_on_release() {
        let mut d = Detector1::new();
        let mut run = |f: f64, n: usize| (0..n).map(|_| d.step(0.0, 0.0, f)).last();
        assert!(run(2.0, 100).unwrap().in_contact);
        assert!(run(0.7, 100).unwrap().in_contact, "0.7 N is above release");
        assert!(!run(0.3, 100).unwrap().in_contact, "0.3 N is below release");
        assert!(!run(0.9, 100).unwrap().in_contact, "0.9 N is below entry");
    }

    #[test]
    fn onset_position_is_where_the_force_began_not_where_the_tool_went() {
        // The tool reaches a wall at x = 0.03 and is thrown back at 0.2 m/s
        // while the filtered force crosses the threshold.
        let mut d = Detector1::new();
        let mut first = None;
        for n in 0..40 {
            let (x, f) = if n < 20 {
                (0.03 - 0.0002 * (20 - n) as f64, 0.0)
            } else {
                (0.03 - 0.0002 * (n - 20) as f64, 20.0)
            };
            let s = d.step(x, 0.0, f);
            if s.in_contact && first.is_none() {
                first = Some((x, s.x_onset.x()));
            }
        }
        let (x_now, x_onset) = first.expect("contact detected");
        assert!(
            (x_onset - 0.03).abs() < (x_now - 0.03).abs(),
            "{x_onset} vs {x_now}"
        );
        assert!((x_onset - 0.03).abs() < 0.0005, "{x_onset}");
    }
}
