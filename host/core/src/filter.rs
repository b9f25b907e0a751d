//! Second-order Butterworth filters: the low-pass of the contact
//! detector's force and acceleration, and the filters of the run metrics.

/// Response of a [`Biquad`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Low,
    High,
}

/// Second-order Butterworth IIR section (bilinear transform, direct
/// form II transposed, `a0 = 1`), streaming ([`Biquad::filter`]) or
/// over a whole record ([`Biquad::run`]).
#[derive(Debug, Clone, Copy)]
pub struct Biquad {
    pass: Pass,
    cutoff_hz: f64,
    dt: f64,
    b: [f64; 3],
    a: [f64; 2],
    z1: f64,
    z2: f64,
    primed: bool,
}

impl Biquad {
    /// Low-pass at `cutoff_hz` for sample period `dt`; the cut-off is
    /// kept below 0.45 of the sample rate.
    pub fn butterworth_lowpass(cutoff_hz: f64, dt: f64) -> Biquad {
        Self::new(Pass::Low, cutoff_hz, dt)
    }

    /// High-pass at `cutoff_hz` for sample period `dt`.
    pub fn butterworth_highpass(cutoff_hz: f64, dt: f64) -> Biquad {
        Self::new(Pass::High, cutoff_hz, dt)
    }

    fn new(pass: Pass, cutoff_hz: f64, dt: f64) -> Biquad {
        let mut b = Biquad {
            pass,
            cutoff_hz,
            dt,
            b: [1.0, 0.0, 0.0],
            a: [0.0, 0.0],
            z1: 0.0,
            z2: 0.0,
            primed: false,
        };
        b.design(dt);
        b
    }

    fn design(&mut self, dt: f64) {
        self.dt = dt;
        let fc = self.cutoff_hz.clamp(1e-6, 0.45 / dt);
        let k = (std::f64::consts::PI * fc * dt).tan();
        let sq2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + sq2 * k + k * k);
        self.b = match self.pass {
            Pass::Low => {
                let b0 = k * k * norm;
                [b0, 2.0 * b0, b0]
            }
            Pass::High => [norm, -2.0 * norm, norm],
        };
        self.a = [2.0 * (k * k - 1.0) * norm, (1.0 - sq2 * k + k * k) * norm];
    }

    /// Steady state of a constant input `x0`, so the first samples
    /// carry no start-up transient.
    fn prime(&mut self, x0: f64) {
        let ([b0, b1, b2], [a1, a2]) = (self.b, self.a);
        let y0 = (b0 + b1 + b2) / (1.0 + a1 + a2) * x0;
        self.z2 = b2 * x0 - a2 * y0;
        self.z1 = b1 * x0 - a1 * y0 + self.z2;
        self.primed = true;
    }

    /// Forget the past: the next sample primes the filter again.
    pub fn reset(&mut self) {
        self.primed = false;
        self.z1 = 0.0;
        self.z2 = 0.0;
    }

    /// Filter one sample taken `dt` after the previous one. The first
    /// sample sets the filter to steady state at that value.
    pub fn filter(&mut self, x: f64, dt: f64) -> f64 {
        if (dt - self.dt).abs() > 1e-3 * self.dt {
            self.design(dt);
        }
        self.step(x)
    }

    /// One sample at the period of the design; the first primes.
    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        if !self.primed {
            self.prime(x);
        }
        let ([b0, b1, b2], [a1, a2]) = (self.b, self.a);
        let y = b0 * x + self.z1;
        self.z1 = b1 * x - a1 * y + self.z2;
        self.z2 = b2 * x - a2 * y;
        y
    }

    /// Filter a whole record sampled every `dt` of the design, from a
    /// fresh state primed at its first sample (no period check per
    /// sample: the record's period is the design's).
    pub fn run(&self, x: &[f64]) -> Vec<f64> {
        let mut f = *self;
        f.primed = false;
        x.iter().map(|&v| f.step(v)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_has_unit_dc_gain_and_minus_3_db_at_cutoff() {
        let dt = 1e-3;
        for (f, want) in [(0.0, 1.0), (50.0, std::f64::consts::FRAC_1_SQRT_2)] {
            let mut lp = Biquad::butterworth_lowpass(50.0, dt);
            let w = 2.0 * std::f64::consts::PI * f;
            let mut peak: f64 = 0.0;
            for i in 0..4000 {
                let t = i as f64 * dt;
                let y = lp.filter((w * t).cos(), dt);
                if i > 2000 {
                    peak = peak.max(y.abs());
                }
            }
            assert!((peak - want).abs() < 0.01, "{f} Hz: {peak}");
        }
    }
}
