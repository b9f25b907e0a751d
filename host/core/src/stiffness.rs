//! Online estimate of a spring model `f = k (x - x_obj)` from contact data
//! (beyond the paper, after its section 5 discussion of soft objects).
//!
//! Recursive least squares with exponential forgetting (Ljung and
//! Soderstrom, *Theory and Practice of Recursive Identification*, 1983;
//! Astrom and Wittenmark, *Adaptive Control*, section 2.2) on the
//! Kelvin-Voigt regressor `[x - x_ref, 1, v]`: `f = k (x - x_ref) + c + b v`,
//! so `x_obj = x_ref - c / k`. The damping term keeps an object's viscous
//! force at a fast first touch from biasing the stiffness.
//! Centring on `x_ref` (the surface found at the detection) keeps the two
//! columns of the regressor of the same size, so the covariance stays well
//! conditioned in metres and newtons.
//!
//! Guards, as usual for RLS in closed loop:
//! - update only in contact and only on a sample that moved the regressor
//!   by at least `min_step` since the last update (excitation);
//! - the covariance trace is bounded, so forgetting cannot wind it up while
//!   nothing excites it;
//! - [`StiffnessEstimator::reset`] at each detection.
//!
//! The arm's position includes the deflection of the tool mount, in series
//! with the object; the regressor uses `x - f / k_mount`, the tool's own
//! position, so the estimate is the object's stiffness, not the series.

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessSettings {
    /// Forgetting factor per update, in (0, 1].
    pub forgetting: f64,
    /// Smallest change of the regressor position between updates, m.
    pub min_step: f64,
    /// Stiffness of the tool mount in series with the object, N/m
    /// (infinite: rigid mount).
    pub mount_stiffness: f64,
    /// Prior stiffness at a reset, N/m, and its standard deviation.
    pub k_prior: f64,
    pub k_prior_sigma: f64,
    /// Prior standard deviation of the force offset `c` at a reset, N.
    pub c_prior_sigma: f64,
    /// Prior standard deviation of the damping `b` (prior 0), Ns/m.
    pub b_prior_sigma: f64,
    /// Largest covariance trace (in the units of `k_prior_sigma^2`).
    pub max_trace: f64,
}

impl Default for StiffnessSettings {
    fn default() -> Self {
        Self {
            // About 0.2 s of memory at 1 kHz when every sample updates.
            forgetting: 0.995,
            min_step: 20e-6,
            mount_stiffness: f64::INFINITY,
            k_prior: 1000.0,
            k_prior_sigma: 5000.0,
            c_prior_sigma: 5.0,
            b_prior_sigma: 20.0,
            max_trace: 2.0 * 5000.0 * 5000.0,
        }
    }
}

/// What the estimator believes now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpringEstimate {
    /// Stiffness, N/m.
    pub k: f64,
    /// Surface where the force starts, m.
    pub x_obj: f64,
    /// Updates since the last reset.
    pub updates: u32,
}

/// Number of parameters `[k, c, b]`.
const N: usize = 3;

/// Recursive least squares on `f = k (x - x_ref) + c + b v`.
#[derive(Debug, Clone)]
pub struct StiffnessEstimator {
    s: StiffnessSettings,
    x_ref: f64,
    /// Parameters `[k, c, b]`.
    theta: [f64; N],
    /// Covariance, symmetric.
    p: [[f64; N]; N],
    last_x: Option<f64>,
    updates: u32,
    /// Forgetting-weighted mean square of the a-priori errors, N^2, and its
    /// weight (the force noise the covariance is scaled by).
    err2: f64,
    err2_weight: f64,
}

impl StiffnessEstimator {
    pub fn new(s: StiffnessSettings) -> Self {
        let mut e = StiffnessEstimator {
            s,
            x_ref: 0.0,
            theta: [s.k_prior, 0.0, 0.0],
            p: [[0.0; N]; N],
            last_x: None,
            updates: 0,
            err2: 0.0,
            err2_weight: 0.0,
        };
        e.reset(0.0);
        e
    }

    /// Forget everything: a new contact with its surface at `x_obj`.
    pub fn reset(&mut self, x_obj: f64) {
        self.x_ref = x_obj;
        self.theta = [self.s.k_prior, 0.0, 0.0];
        self.p = [[0.0; N]; N];
        let sigmas = [
            self.s.k_prior_sigma,
            self.s.c_prior_sigma,
            self.s.b_prior_sigma,
        ];
        for (i, sd) in sigmas.iter().enumerate() {
            self.p[i][i] = sd * sd;
        }
        self.last_x = None;
        self.updates = 0;
        self.err2 = 0.0;
        self.err2_weight = 0.0;
    }

    /// One sample in contact: arm position (m) and velocity (m/s), and the
    /// filtered contact force (N). Returns whether it updated the estimate.
    pub fn update(&mut self, x_arm: f64, v: f64, f: f64) -> bool {
        if !(x_arm.is_finite() && v.is_finite() && f.is_finite()) {
            return false;
        }
        let x = x_arm - f / self.s.mount_stiffness;
        if self
            .last_x
            .is_some_and(|last| (x - last).abs() < self.s.min_step)
        {
            return false;
        }
        self.last_x = Some(x);
        let phi = [x - self.x_ref, 1.0, v];
        let lam = self.s.forgetting;
        let p = self.p;
        let dot = |a: &[f64; N], b: &[f64; N]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let p_phi: [f64; N] = std::array::from_fn(|i| dot(&p[i], &phi));
        let denom = lam + dot(&phi, &p_phi);
        if !(denom.is_finite() && denom > 0.0) {
            return false;
        }
        let gain: [f64; N] = std::array::from_fn(|i| p_phi[i] / denom);
        let err = f - dot(&self.theta, &phi);
        // The a-priori error has variance sigma^2 (1 + phi' P phi / lambda)
        // for unit-scaled P; its running mean gives the noise scale.
        self.err2_weight = lam * self.err2_weight + 1.0;
        self.err2 += (err * err * lam / denom - self.err2) / self.err2_weight;
        for (t, g) in self.theta.iter_mut().zip(gain) {
            *t += g * err;
        }
        // P := (P - K phi^T P) / lambda, kept symmetric.
        // Symmetrised: the mean of the update and its transpose.
        let next: [[f64; N]; N] = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let a = p[i][j] - gain[i] * p_phi[j];
                let b = p[j][i] - gain[j] * p_phi[i];
                0.5 * (a + b) / lam
            })
        });
        let mut next = next;
        let trace: f64 = (0..N).map(|i| next[i][i]).sum();
        if trace > self.s.max_trace {
            let scale = self.s.max_trace / trace;
            next.iter_mut().flatten().for_each(|v| *v *= scale);
        }
        self.p = next;
        self.updates = self.updates.saturating_add(1);
        true
    }

    /// Standard deviation of the stiffness estimate, N/m: the covariance
    /// scaled by the mean square of the a-priori errors (a poor fit or a
    /// prior still far off reads as a large uncertainty).
    pub fn k_sigma(&self) -> f64 {
        (self.p[0][0].max(0.0) * self.err2.max(0.0)).sqrt()
    }

    /// The estimate; `None` until the stiffness is positive.
    pub fn estimate(&self) -> Option<SpringEstimate> {
        let [k, c, _] = self.theta;
        (k.is_finite() && k > 0.0).then(|| SpringEstimate {
            k,
            x_obj: self.x_ref - c / k,
            updates: self.updates,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand pressing 2-12 mm into a spring at 1 Hz, sampled at 1 kHz
    /// (force low-passed only by its own smoothness), with noise.
    fn press(k: f64, x_obj: f64, noise: f64, seed: u64, secs: f64) -> StiffnessEstimator {
        let mut e = StiffnessEstimator::new(StiffnessSettings::default());
        e.reset(x_obj + 0.001);
        let mut gauss = plant::Gaussian::new(seed);
        for n in 0..(secs * 1000.0) as usize {
            let t = n as f64 * 1e-3;
            let depth = 0.007 + 0.005 * (std::f64::consts::TAU * t).sin();
            let f = k * depth + noise * gauss.sample();
            let v = 0.005 * std::f64::consts::TAU * (std::f64::consts::TAU * t).cos();
            e.update(x_obj + depth, v, f);
        }
        e
    }

    #[test]
    fn noise_free_spring_is_recovered_exactly() {
        for &k in &[200.0, 600.0, 1500.0, 20_000.0] {
            let est = press(k, 0.03, 0.0, 1, 1.0).estimate().unwrap();
            // Only the prior, forgotten at 0.5% per update, is left.
            assert!((est.k / k - 1.0).abs() < 1e-4, "{k}: {}", est.k);
            assert!((est.x_obj - 0.03).abs() < 1e-6, "{k}: {}", est.x_obj);
        }
    }

    #[test]
    fn bias_under_noise_is_below_three_percent_over_seeds() {
        // 0.2 N rms on the force; mean over seeds of the final estimate.
        for &k in &[200.0, 600.0, 1500.0] {
            let seeds = 20;
            let mean: f64 = (0..seeds)
                .map(|s| press(k, 0.03, 0.2, 100 + s, 2.0).estimate().unwrap().k)
                .sum::<f64>()
                / seeds as f64;
            assert!((mean / k - 1.0).abs() < 0.03, "{k}: mean {mean}");
        }
    }

    #[test]
    fn a_resting_hand_does_not_wind_up_the_covariance() {
        let mut e = StiffnessEstimator::new(StiffnessSettings::default());
        e.reset(0.03);
        for _ in 0..10_000 {
            e.update(0.035, 0.0, 3.0);
        }
        assert!(e.updates <= 1, "{} updates without motion", e.updates);
        let trace = e.p[0][0] + e.p[1][1] + e.p[2][2];
        assert!(trace <= StiffnessSettings::default().max_trace);
    }

    #[test]
    fn the_mount_in_series_is_taken_out() {
        // Object 1500 N/m behind a 10 kN/m mount: the arm moves
        // f/1500 + f/10000, the tool f/1500.
        let (k_obj, k_mount) = (1500.0, 10_000.0);
        let mut e = StiffnessEstimator::new(StiffnessSettings {
            mount_stiffness: k_mount,
            ..StiffnessSettings::default()
        });
        e.reset(0.03);
        for n in 0..2000 {
            let f = 10.0 + 8.0 * (n as f64 * 1e-3 * std::f64::consts::TAU).sin();
            e.update(0.03 + f / k_obj + f / k_mount, 0.0, f);
        }
        let k = e.estimate().unwrap().k;
        assert!((k / k_obj - 1.0).abs() < 1e-6, "{k}");
    }
}
