//! Host configuration: every parameter of the paper's Table 1 and section
//! 5.1, the baselines' gains, limits, delays and filters, in SI units.
//!
//! One flat TOML table (see `host/examples/mmt-host.toml`); unknown keys are
//! refused. [`Config::from_toml_str`] and [`Config::load`] validate, and a
//! refusal names the key and the reason.

use std::fmt;
use std::path::{Path, PathBuf};

use protocol::{defaults, Architecture, Damping, Force, MasterParams, Millis, Scale, Stiffness};
use serde::{Deserialize, Serialize};

/// Nominal control period, s (1 kHz).
pub const NOMINAL_DT: f64 = 1e-3;
/// Largest one-way delay accepted, ms.
pub const MAX_DELAY_MS: f64 = 10_000.0;
/// Largest time constant (fade, move, switch) accepted, s.
pub const MAX_TIME_S: f64 = 10.0;
/// Default `max_speed`, m/s.
pub const MAX_SPEED_DEFAULT: f64 = 0.3;
/// Default `max_accel`, m/s^2.
pub const MAX_ACCEL_DEFAULT: f64 = 5.0;

/// Everything the host (and, through [`Config::master_params`], the master)
/// needs. Defaults are the paper's values (Table 1, section 5.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Bilateral architecture: `model-mediated`, `position-position` or
    /// `position-force`.
    #[serde(with = "architecture_serde")]
    pub architecture: Architecture,
    /// Artificial one-way delay master -> host, ms (paper: 0 or 75).
    pub delay_ms_up: f64,
    /// Artificial one-way delay host -> master, ms.
    pub delay_ms_down: f64,

    // Model estimation (paper 2.2, 4.1).
    /// Contact detector threshold `F_threshold`, N (paper eq. 1, 5.1).
    pub f_threshold: f64,
    /// Low-pass the sensor force before the detector (2nd-order
    /// Butterworth); off only to demonstrate the chatter it prevents.
    pub force_lpf: bool,
    /// Cut-off of that low-pass, Hz.
    pub force_lpf_hz: f64,
    /// Model adjustment bandwidth, Hz: `lambda = 2 pi lambda_hz` (eq. 2).
    pub lambda_hz: f64,
    /// Tool (gripper) mass beyond the wrist sensor, kg: its inertial force
    /// is taken off the sensor force before contact is judged (0 = off).
    pub tool_mass: f64,
    /// The contact threshold is at least this many standard deviations of
    /// the (online-estimated) sensor noise left after the low-pass.
    pub contact_noise_sigmas: f64,
    /// Contact ends below this fraction of the entry threshold (hysteresis).
    pub contact_release: f64,
    /// A removal needs free space beyond the object for this long, ms.
    pub removal_confirm_ms: f64,
    /// With a model in place, a new contact must last this long before it
    /// is a detection, ms (the tool rings on its mount after an impact).
    pub redetect_confirm_ms: f64,
    /// Position uncertainty `dx0` of the jumps and the grey zone, m.
    pub dx0: f64,
    /// Surface normals: `x` (the paper's 1-DOF rig: every surface faces
    /// `-x`, one contact at a time) or `estimated` (up to three surfaces of
    /// any orientation, each normal estimated from the contact).
    pub surface_normals: NormalSource,

    // Model structure (beyond the paper, see the `selection` module).
    /// `wall` (the paper's rigid wall), `spring` (a spring estimated online)
    /// or `auto` (per contact: wall above the threshold, spring below).
    pub model: ModelChoice,
    /// Forgetting factor of the stiffness estimator per update, (0.9, 1].
    pub spring_forgetting: f64,
    /// Smallest tool motion between two estimator updates (excitation), m.
    pub spring_min_step: f64,
    /// Stiffness of the tool mount in series with the object, N/m (the
    /// estimate is the object's own stiffness); 0 = rigid mount.
    pub tool_mount_stiffness: f64,
    /// Damping of that mount, Ns/m. With `surface_normals = "estimated"`
    /// the tool's own acceleration is taken through the mount (stiffness
    /// and damping) off the wrist force: the arm's acceleration leaves the
    /// tool's ringing after a removal, which reads as a push the other way.
    pub tool_mount_damping: f64,
    /// The estimate is trusted (and the model structure chosen) when its
    /// standard deviation is below this fraction of the estimate.
    pub spring_confidence: f64,
    /// The spring sent to the master is renewed only when the estimate's
    /// stiffness, or its force at the present depth, is off by more than
    /// this fraction (four times that under a push above twice
    /// `f_threshold`: renewals under force cost the hand energy).
    pub spring_update_band: f64,
    /// Fraction of `kp_m` above which `auto` takes the object for a wall.
    pub auto_threshold: f64,
    /// Hysteresis of that choice between contacts, as a fraction of the
    /// threshold: from a wall, a spring needs `k < (1 - h) threshold`;
    /// from a spring, a wall needs `k > (1 + h) threshold`.
    pub auto_hysteresis: f64,

    // Task execution (paper 2.5, 4.3).
    /// Grey-zone slope `K_task`, N/m.
    pub k_task: f64,
    /// Position mode stiffness `Kp_s`, N/m.
    pub kp_s: f64,
    /// Position mode damping `Kv_s`, Ns/m.
    pub kv_s: f64,
    /// Natural admittance desired mass `m_d`, kg.
    pub m_d: f64,
    /// Natural admittance damping `G_v`, Ns/m.
    pub g_v: f64,
    /// The slave arm's own mass `M_s`, kg.
    pub arm_mass: f64,
    /// Compensate the arm's Coulomb friction in force mode.
    pub friction_comp: bool,
    /// Amplitude of that compensation, N (the arm's friction).
    pub friction_comp_force: f64,
    /// Force error over which the compensation goes from 0 to 76%, N
    /// (`tanh` width).
    pub friction_comp_width: f64,
    /// Removal fade time `t_fade`, s (slave offset and master rendering).
    pub t_fade: f64,
    /// Detection rendering time `t_move`, s (master side).
    pub t_move: f64,
    /// Fade in a force offset at a detection (paper 4.3, optional).
    pub detection_force_offset: bool,
    /// Time over which a mode switch hands the command from one law to the
    /// other (bumpless transfer), s.
    pub t_switch: f64,
    /// After a master link outage the position command glides from where
    /// the arm was held back to the task over at least `t_fade`, at most
    /// this fast on average, m/s (a fast glide would shake the tool and its
    /// inertia would read as contact).
    pub link_recovery_speed: f64,

    // Master side (sent in the handshake).
    /// Haptic proxy stiffness `Kp_m`, N/m (eq. 4).
    pub kp_m: f64,
    /// Master link watchdog, ms.
    pub watchdog_ms: f64,
    /// Position-force feedback scale `alpha`.
    pub alpha: f64,
    /// Position-position coupling stiffness, N/m (both sides).
    pub kp_pp: f64,
    /// Position-position coupling damping, Ns/m (both sides).
    pub kv_pp: f64,

    // Limits.
    /// Master motor force limit along the axis, N.
    pub master_force_limit: f64,
    /// Slave actuator force limit, N.
    pub slave_force_limit: f64,
    /// Speed limit of the slave's position command, m/s: the arm reaches
    /// an object no faster than this.
    pub max_speed: f64,
    /// Acceleration limit of the slave's position command, m/s^2: with
    /// the arm's mass it must leave part of `slave_force_limit` to the
    /// position law's corrections (the default, 35 N of the 7 kg arm's
    /// 50 N, leaves 15 N for friction, the arm's damping and tracking
    /// errors).
    pub max_accel: f64,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            architecture: Architecture::ModelMediated,
            delay_ms_up: 0.0,
            delay_ms_down: 0.0,
            f_threshold: 1.0,
            force_lpf: true,
            force_lpf_hz: 50.0,
            lambda_hz: 10.0,
            // A gripper of a few hundred grams beyond the wrist sensor.
            tool_mass: 0.3,
            // 5 sigma: a false contact from noise alone about once a day.
            contact_noise_sigmas: 5.0,
            contact_release: 0.5,
            // Longer than an impact rebound off a hard object (a few ms).
            removal_confirm_ms: 20.0,
            // Longer than half a period of the tool ringing on its mount.
            redetect_confirm_ms: 20.0,
            dx0: 0.004,
            surface_normals: NormalSource::X,
            model: ModelChoice::Wall,
            // About 0.2 s of memory when every tick updates.
            spring_forgetting: 0.995,
            spring_min_step: 20e-6,
            // A tool on a 10 kN/m compliant mount.
            tool_mount_stiffness: 10_000.0,
            // Lossy pads: the mount's ringing decays within a few periods.
            tool_mount_damping: 60.0,
            spring_confidence: 0.03,
            spring_update_band: 0.05,
            // What the master can render: the proxy stiffness Kp_m.
            auto_threshold: 1.0,
            auto_hysteresis: 0.2,
            k_task: 250.0,
            kp_s: 2000.0,
            kv_s: 10.0,
            m_d: 7.0,
            g_v: 20.0,
            arm_mass: 7.0,
            friction_comp: true,
            friction_comp_force: 3.0,
            friction_comp_width: 0.5,
            t_fade: defaults::T_FADE.to_si(),
            t_move: defaults::T_MOVE.to_si(),
            detection_force_offset: false,
            t_switch: 0.02,
            link_recovery_speed: 0.05,
            // The master's parameters come from the one table the
            // firmware also uses.
            kp_m: defaults::KP_M.to_si(),
            watchdog_ms: f64::from(defaults::WATCHDOG.raw()),
            alpha: defaults::ALPHA.to_si(),
            kp_pp: defaults::KP_PP.to_si(),
            kv_pp: defaults::KV_PP.to_si(),
            master_force_limit: defaults::MASTER_F_MAX.to_si(),
            slave_force_limit: 50.0,
            // Above the hand's free-space speeds in the paper's runs (at
            // most 0.25 m/s), a tool-safe impact speed.
            max_speed: MAX_SPEED_DEFAULT,
            max_accel: MAX_ACCEL_DEFAULT,
        }
    }
}

/// Why a configuration was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum ConfigError {
    /// The TOML text does not parse or has an unknown key or a wrong type
    /// (the message from the parser names the key).
    Parse(String),
    /// A value is out of its range.
    Invalid { key: &'static str, reason: String },
    /// The file cannot be read.
    Io { path: PathBuf, reason: String },
}

impl ConfigError {
    /// The offending key, when the error is about one value.
    pub fn key(&self) -> Option<&'static str> {
        match self {
            ConfigError::Invalid { key, .. } => Some(key),
            _ => None,
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConfigError::Parse(m) => write!(f, "configuration: {m}"),
            ConfigError::Invalid { key, reason } => {
                write!(f, "configuration key `{key}`: {reason}")
            }
            ConfigError::Io { path, reason } => {
                write!(f, "configuration file {}: {reason}", path.display())
            }
        }
    }
}

impl std::error::Error for ConfigError {}

fn invalid(key: &'static str, reason: String) -> ConfigError {
    ConfigError::Invalid { key, reason }
}

/// Finite and `>= 0`.
fn non_negative(key: &'static str, v: f64) -> Result<(), ConfigError> {
    if !v.is_finite() {
        return Err(invalid(key, format!("must be a finite number (got {v})")));
    }
    if v < 0.0 {
        return Err(invalid(key, format!("must not be negative (got {v})")));
    }
    Ok(())
}

/// Finite and `> 0`.
fn positive(key: &'static str, v: f64) -> Result<(), ConfigError> {
    non_negative(key, v)?;
    if v == 0.0 {
        return Err(invalid(key, "must be greater than zero (got 0)".into()));
    }
    Ok(())
}

/// Finite and in `[lo, hi]`.
fn within(key: &'static str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ConfigError> {
    if !v.is_finite() {
        return Err(invalid(key, format!("must be a finite number (got {v})")));
    }
    if v < lo || v > hi {
        return Err(invalid(
            key,
            format!("must be between {lo} and {hi} {unit} (got {v})"),
        ));
    }
    Ok(())
}

impl Config {
    /// Parse and validate a TOML text; absent keys take their defaults.
    pub fn from_toml_str(text: &str) -> Result<Config, ConfigError> {
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Read, parse and validate a TOML file.
    pub fn load(path: impl AsRef<Path>) -> Result<Config, ConfigError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        Config::from_toml_str(&text).map_err(|e| match e {
            ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Refuse values that cannot work: negative or non-finite gains, zero
    /// times or masses, delays over 10 s, a filter above the 1 kHz Nyquist
    /// limit, values that do not fit the handshake's integers.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_estimation()?;

        non_negative("k_task", self.k_task)?;
        non_negative("kp_s", self.kp_s)?;
        non_negative("kv_s", self.kv_s)?;
        positive("m_d", self.m_d)?;
        non_negative("g_v", self.g_v)?;
        positive("arm_mass", self.arm_mass)?;
        non_negative("friction_comp_force", self.friction_comp_force)?;
        positive("friction_comp_width", self.friction_comp_width)?;
        positive("t_fade", self.t_fade)?;
        within("t_fade", self.t_fade, 0.001, MAX_TIME_S, "s")?;
        positive("t_move", self.t_move)?;
        within("t_move", self.t_move, 0.001, MAX_TIME_S, "s")?;
        positive("t_switch", self.t_switch)?;
        within("t_switch", self.t_switch, 0.001, MAX_TIME_S, "s")?;
        positive("link_recovery_speed", self.link_recovery_speed)?;

        // Inside the handshake's wire ranges (protocol::units: 4.29e6 N/m,
        // 65.5 s, 65.5), so the conversion never saturates.
        within("kp_m", self.kp_m, 0.0, 4.0e6, "N/m")?;
        within("watchdog_ms", self.watchdog_ms, 1.0, 60_000.0, "ms")?;
        within("alpha", self.alpha, 0.0, 10.0, "")?;
        within("kp_pp", self.kp_pp, 0.0, 4.0e6, "N/m")?;
        within("kv_pp", self.kv_pp, 0.0, 4.0e6, "Ns/m")?;

        positive("master_force_limit", self.master_force_limit)?;
        within(
            "master_force_limit",
            self.master_force_limit,
            0.0,
            100_000.0,
            "N",
        )?;
        positive("slave_force_limit", self.slave_force_limit)?;
        within(
            "slave_force_limit",
            self.slave_force_limit,
            0.0,
            100_000.0,
            "N",
        )?;
        positive("max_speed", self.max_speed)?;
        within("max_speed", self.max_speed, 0.0, 10.0, "m/s")?;
        positive("max_accel", self.max_accel)?;
        within("max_accel", self.max_accel, 0.0, 1000.0, "m/s^2")?;
        // Accelerating the arm at the limit must leave the actuator force.
        if self.arm_mass * self.max_accel >= self.slave_force_limit {
            return Err(invalid(
                "max_accel",
                format!(
                    "arm_mass * max_accel ({} N) must be below slave_force_limit ({} N)",
                    self.arm_mass * self.max_accel,
                    self.slave_force_limit
                ),
            ));
        }
        Ok(())
    }

    /// The link delays and the estimator's keys: contact detection, the
    /// spring estimate, the tool mount and the model choice.
    fn validate_estimation(&self) -> Result<(), ConfigError> {
        within("delay_ms_up", self.delay_ms_up, 0.0, MAX_DELAY_MS, "ms")?;
        within("delay_ms_down", self.delay_ms_down, 0.0, MAX_DELAY_MS, "ms")?;

        positive("f_threshold", self.f_threshold)?;
        // 1 kHz control rate: a cut-off at or over 500 Hz is no filter.
        within("force_lpf_hz", self.force_lpf_hz, 0.1, 450.0, "Hz")?;
        within("lambda_hz", self.lambda_hz, 0.01, 150.0, "Hz")?;
        within("dx0", self.dx0, 0.0, 0.1, "m")?;
        within("tool_mass", self.tool_mass, 0.0, 100.0, "kg")?;
        within(
            "contact_noise_sigmas",
            self.contact_noise_sigmas,
            0.0,
            20.0,
            "",
        )?;
        within("contact_release", self.contact_release, 0.05, 1.0, "")?;
        within(
            "removal_confirm_ms",
            self.removal_confirm_ms,
            0.0,
            1000.0,
            "ms",
        )?;

        within("spring_forgetting", self.spring_forgetting, 0.9, 1.0, "")?;
        within("spring_min_step", self.spring_min_step, 0.0, 0.01, "m")?;
        within(
            "tool_mount_stiffness",
            self.tool_mount_stiffness,
            0.0,
            1.0e9,
            "N/m",
        )?;
        within(
            "tool_mount_damping",
            self.tool_mount_damping,
            0.0,
            1.0e6,
            "Ns/m",
        )?;
        within("spring_confidence", self.spring_confidence, 0.001, 1.0, "")?;
        within("spring_update_band", self.spring_update_band, 0.0, 1.0, "")?;
        within("auto_threshold", self.auto_threshold, 0.01, 100.0, "")?;
        within("auto_hysteresis", self.auto_hysteresis, 0.0, 0.9, "")?;
        Ok(())
    }

    /// Model adjustment rate `lambda`, rad/s (paper eq. 2).
    pub fn lambda(&self) -> f64 {
        2.0 * std::f64::consts::PI * self.lambda_hz
    }

    /// Stiffness above which `auto` takes an object for a wall, N/m.
    pub fn auto_threshold_n_per_m(&self) -> f64 {
        self.auto_threshold * self.kp_m
    }

    /// One-way delay master -> host, us.
    pub fn delay_up_us(&self) -> u64 {
        ms_to_us(self.delay_ms_up)
    }

    /// One-way delay host -> master, us.
    pub fn delay_down_us(&self) -> u64 {
        ms_to_us(self.delay_ms_down)
    }

    /// The master's gains and times in the handshake's wire units
    /// (rounded to nearest, saturated; [`Config::validate`] keeps them in
    /// range).
    pub fn master_params(&self) -> MasterParams {
        MasterParams {
            kp_m: Stiffness::from_si(self.kp_m),
            t_move: Millis::from_si(self.t_move),
            t_fade: Millis::from_si(self.t_fade),
            watchdog: Millis::from_si(self.watchdog_ms * 1e-3),
            alpha: Scale::from_si(self.alpha),
            kp_pp: Stiffness::from_si(self.kp_pp),
            kv_pp: Damping::from_si(self.kv_pp),
            f_max: Force::from_si(self.master_force_limit),
        }
    }
}

fn ms_to_us(ms: f64) -> u64 {
    if ms.is_finite() && ms > 0.0 {
        (ms * 1e3).round() as u64
    } else {
        0
    }
}

/// The environment model the slave estimates (see the `selection` module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelChoice {
    /// A rigid wall at `x_obj` (the paper's model).
    #[default]
    Wall,
    /// A spring `k (x - x_obj)`, stiffness and surface estimated online.
    Spring,
    /// Per contact: a wall when the stiffness estimate is above
    /// `auto_threshold * kp_m`, a spring below, with hysteresis.
    Auto,
}

/// Where the surfaces' normals come from (`surface_normals`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalSource {
    /// Every surface faces `-x` (the paper's 1-DOF case study).
    #[default]
    X,
    /// Each surface's normal is estimated from its contact.
    Estimated,
}

/// The architecture as its name in TOML (`model-mediated`, ...); the names
/// and their parsing are [`Architecture`]'s own.
pub mod architecture_serde {
    use protocol::Architecture;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(a: &Architecture, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(a.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Architecture, D::Error> {
        let s = String::deserialize(d)?;
        s.parse()
            .map_err(|e| serde::de::Error::custom(format!("`{s}`: {e}")))
    }
}
