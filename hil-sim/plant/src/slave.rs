//! The slave arm's parameters (paper section 5.1: PR2 arm with a wrist
//! force sensor and a flexible tool mount) and the sensor's seeded noise;
//! the arm itself is [`crate::SlaveArm3`].

use crate::real::Real;
use firmware::config::{check_range, OutOfRange};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Standard normal samples from a seeded ChaCha stream (Box-Muller), so a
/// run is reproducible for its seed.
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: ChaCha8Rng,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            spare: None,
        }
    }

    pub fn sample(&mut self) -> f64 {
        use rand::Rng;
        if let Some(s) = self.spare.take() {
            return s;
        }
        // u1 in (0, 1] so the log is finite.
        let u1: f64 = 1.0 - self.rng.gen::<f64>();
        let u2: f64 = self.rng.gen::<f64>();
        let r = (-2.0 * u1.ln_r()).sqrt_r();
        let (sin, cos) = (core::f64::consts::TAU * u2).sin_cos_r();
        self.spare = Some(r * sin);
        r * cos
    }
}

/// Slave arm parameters (paper section 5.1: PR2 arm, about 7 kg, 3 N
/// friction, wrist force/torque sensor; flexibility and backlash of a few
/// mm between arm and gripper).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct SlaveArmParams {
    /// Arm mass along the axis, kg.
    pub mass: f64,
    /// Coulomb friction, N.
    pub friction: f64,
    /// Static friction, N (>= friction).
    pub friction_static: f64,
    /// Viscous joint damping, Ns/m.
    pub damping: f64,
    /// Actuator force limit, N.
    pub force_limit: f64,
    /// Tool (gripper) mass beyond the wrist sensor, kg.
    pub tool_mass: f64,
    /// Stiffness of the arm-tool coupling, N/m.
    pub tool_stiffness: f64,
    /// Damping of the arm-tool coupling while engaged, Ns/m.
    pub tool_damping: f64,
    /// Total backlash (play) of the arm-tool coupling, m.
    pub backlash: f64,
    /// Wrist sensor noise, N rms (white, seeded).
    pub sensor_noise: f64,
    /// Actuator force is set to zero after this long without a command, s.
    pub command_timeout: f64,
    /// Start position of the arm, m.
    pub x0: f64,
}

impl Default for SlaveArmParams {
    fn default() -> Self {
        Self {
            mass: 7.0,
            friction: 3.0,
            friction_static: 3.5,
            // Joint damping of the arm; at 15 Ns/m or less the rebound after
            // a 150 ms-delayed impact carries the arm more than dx0 back and
            // the tool's inertial force on the wrist sensor reads as a new
            // contact (measured: 2-4 detections in fig2d).
            damping: 30.0,
            force_limit: 60.0,
            tool_mass: 0.3,
            tool_stiffness: 10_000.0,
            // Lossy gripper mount (pads): damps the impact bounce.
            tool_damping: 60.0,
            backlash: 0.0,
            sensor_noise: 0.2,
            command_timeout: 0.05,
            x0: 0.0,
        }
    }
}

impl SlaveArmParams {
    /// Refuse values the arm model cannot run with.
    pub fn validate(&self) -> Result<(), OutOfRange> {
        check_range("mass", self.mass, 1e-3, 1e3)?;
        check_range("friction", self.friction, 0.0, 1e3)?;
        check_range("friction_static", self.friction_static, 0.0, 1e3)?;
        check_range("damping", self.damping, 0.0, 1e5)?;
        check_range("force_limit", self.force_limit, 0.0, 1e4)?;
        check_range("tool_mass", self.tool_mass, 1e-3, 100.0)?;
        check_range("tool_stiffness", self.tool_stiffness, 1.0, 1e7)?;
        check_range("tool_damping", self.tool_damping, 0.0, 1e5)?;
        check_range("backlash", self.backlash, 0.0, 0.05)?;
        check_range("sensor_noise", self.sensor_noise, 0.0, 100.0)?;
        check_range("command_timeout", self.command_timeout, 0.001, 10.0)?;
        check_range("x0", self.x0, -1.0, 1.0)
    }
}
