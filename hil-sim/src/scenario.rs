//! Scenario files: one TOML file per experiment (the paper's section 5 and
//! the runs beyond it under `scenarios/`).
//!
//! ```toml
//! id = "fig2c"
//! duration = 9.0          # s
//! seed = 1                # sensor noise stream
//! [controller]            # slave_core::config::Config (architecture, delays, gains)
//! architecture = "model-mediated"
//! [board]                 # firmware::BoardConfig keys (l1, l2, encoder_counts_per_rev, ...)
//! [master]                # master device plant (plant::MasterDeviceParams)
//! [operator]              # hand impedance and script
//! stiffness = 500.0
//! damping = 10.0
//! trajectory = [[0.0, 0.0], [1.0, 0.06]]   # [t s, x m] or [t, x, y, z]: hand target
//! force = [[0.0, 0.0]]                     # [t s, F N] or [t, Fx, Fy, Fz]: push, added
//! [slave]                 # slave arm plant (plant::SlaveArmParams)
//! [[environment]]         # any number of surfaces, summed (see `EnvElement`)
//! kind = "wall"           # wall | spring | sliding
//! x = 0.04                # or point = [x, y, z]; normal = [nx, ny, nz]; mu
//! removed_at = 6.0
//! [faults.up]             # optional link faults (crate::faults::FaultConfig)
//! loss = 0.01
//! ```
//! Unknown keys are refused; every value is validated and an error names
//! its key and the reason.

use std::fmt;
use std::path::{Path, PathBuf};

use firmware::config::OutOfRange;
use firmware::BoardConfig;
use serde::Deserialize;
use slave_core::config::{Config, ConfigError};

use crate::faults::{FaultConfig, FaultError};
use crate::plant::{
    waypoints_3d, Hand3, MasterDeviceParams, Rail, SlaveArmParams, Surface, SurfaceKind, Vec3,
};
use crate::trace::{RunInfo, TrueSurface};

mod environment;
pub mod mujoco;

pub use environment::{BadElement, EnvElement, Placement, DEFAULT_NORMAL};
pub use mujoco::MujocoSpec;

/// The operator: hand impedance and its script.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperatorSpec {
    /// Hand stiffness toward the scripted target, N/m.
    pub stiffness: f64,
    /// Hand damping, Ns/m.
    pub damping: f64,
    /// Hand mass, kg, added to the device mass.
    pub mass: f64,
    /// Quintic smoothstep between waypoints (else linear).
    pub smooth: bool,
    /// Hand target waypoints `[t, x]` or `[t, x, y, z]` (s, m; `[t, x]`
    /// holds y = z = 0); empty = no position target.
    pub trajectory: Vec<Vec<f64>>,
    /// Scripted push waypoints `[t, F]` or `[t, Fx, Fy, Fz]` (s, N), added
    /// to the impedance.
    pub force: Vec<Vec<f64>>,
}

impl Default for OperatorSpec {
    fn default() -> Self {
        Self {
            stiffness: 500.0,
            damping: 10.0,
            mass: 0.0,
            smooth: true,
            trajectory: Vec::new(),
            force: Vec::new(),
        }
    }
}

impl OperatorSpec {
    /// Refuse a hand or script the simulation cannot run with.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        check("operator.stiffness", self.stiffness, 0.0, 1e5)?;
        check("operator.damping", self.damping, 0.0, 1e4)?;
        check("operator.mass", self.mass, 0.0, 100.0)?;
        check_waypoints("operator.trajectory", &self.trajectory, -0.5, 0.5)?;
        check_waypoints("operator.force", &self.force, -1e3, 1e3)
    }

    /// The hand of a validated operator.
    pub fn hand(&self) -> Hand3 {
        let axes = |v: &[Vec<f64>]| {
            let rows: Vec<&[f64]> = v.iter().map(Vec::as_slice).collect();
            // validate() has refused rows of other lengths.
            waypoints_3d(&rows, self.smooth).unwrap_or_default()
        };
        Hand3::new(
            self.stiffness,
            self.damping,
            self.mass,
            axes(&self.trajectory),
            axes(&self.force),
        )
    }
}

/// One experiment.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub id: String,
    #[serde(default)]
    pub description: String,
    /// Simulated duration, s.
    pub duration: f64,
    /// Seed of every random stream of the run.
    #[serde(default)]
    pub seed: u64,
    /// Physics substeps per 1 ms control tick.
    #[serde(default = "default_substeps")]
    pub substeps: u32,
    #[serde(default)]
    pub controller: Config,
    /// The master board's device configuration: `firmware::BoardConfig`'s
    /// own keys, each optional (absent keys keep the firmware's documented
    /// PHANToM-style default).
    #[serde(default)]
    pub board: BoardConfig,
    #[serde(default)]
    pub master: MasterDeviceParams,
    #[serde(default)]
    pub operator: OperatorSpec,
    #[serde(default)]
    pub slave: SlaveArmParams,
    #[serde(default)]
    pub environment: Vec<EnvElement>,
    /// Link faults (the same `[faults]` table as real-time runs; in
    /// lockstep `kill_host_at` stops the host engine and
    /// `restart_host_after` starts a fresh one).
    #[serde(default)]
    pub faults: FaultConfig,
    /// `[slave.mujoco]`: the slave arm and its scene are a MuJoCo model
    /// (the `[[environment]]` and the arm's plant keys then do not apply,
    /// but `[slave]`'s `force_limit`, `sensor_noise` and `command_timeout`).
    #[serde(skip)]
    pub mujoco: Option<MujocoSpec>,
}

fn default_substeps() -> u32 {
    10
}

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum ScenarioError {
    /// TOML syntax, unknown key or wrong type (the parser's message shows
    /// the line and key).
    Parse(String),
    /// A value out of range: dotted key and reason.
    Invalid {
        key: String,
        reason: String,
    },
    Io {
        path: PathBuf,
        reason: String,
    },
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ScenarioError::Parse(m) => write!(f, "scenario: {m}"),
            ScenarioError::Invalid { key, reason } => write!(f, "scenario key `{key}`: {reason}"),
            ScenarioError::Io { path, reason } => {
                write!(f, "scenario file {}: {reason}", path.display())
            }
        }
    }
}

impl std::error::Error for ScenarioError {}

fn invalid(key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        key: key.into(),
        reason: reason.into(),
    }
}

/// A value a plant or the board refused, under its table `table`.
fn out_of_range(table: &str, e: OutOfRange) -> ScenarioError {
    let key = match e.index {
        Some(i) => format!("{table}.{}[{i}]", e.key),
        None => format!("{table}.{}", e.key),
    };
    invalid(key, e.to_string())
}

fn check(key: &str, v: f64, lo: f64, hi: f64) -> Result<(), ScenarioError> {
    if !v.is_finite() {
        return Err(invalid(key, format!("must be a finite number (got {v})")));
    }
    if v < lo || v > hi {
        return Err(invalid(
            key,
            format!("must be between {lo} and {hi} (got {v})"),
        ));
    }
    Ok(())
}

fn check_waypoints(key: &str, pts: &[Vec<f64>], lo: f64, hi: f64) -> Result<(), ScenarioError> {
    let mut prev = f64::NEG_INFINITY;
    for (i, p) in pts.iter().enumerate() {
        let k = format!("{key}[{i}]");
        if !matches!(p.len(), 2 | 4) {
            return Err(invalid(
                k,
                format!("must be [t, x] or [t, x, y, z] (got {} elements)", p.len()),
            ));
        }
        check(&k, p[0], 0.0, 1e4)?;
        for &c in &p[1..] {
            check(&k, c, lo, hi)?;
        }
        if p[0] < prev {
            return Err(invalid(
                k,
                format!("times must not decrease ({} after {prev})", p[0]),
            ));
        }
        prev = p[0];
    }
    Ok(())
}

impl Scenario {
    /// Parse and validate a TOML text (a MuJoCo model path is relative to
    /// the working directory).
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        Self::from_toml_str_in(text, Path::new(""))
    }

    /// Parse and validate a TOML text read from a file in `dir`.
    pub fn from_toml_str_in(text: &str, dir: &Path) -> Result<Scenario, ScenarioError> {
        let parse = |t: &str| -> Result<Scenario, ScenarioError> {
            toml::from_str(t).map_err(|e| ScenarioError::Parse(e.to_string()))
        };
        let s = match mujoco::split_off(text)? {
            None => parse(text)?,
            Some((rest, spec)) => Scenario {
                mujoco: Some(spec.resolved_in(dir)),
                ..parse(&rest)?
            },
        };
        s.validate()?;
        Ok(s)
    }

    /// Read, parse and validate a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Scenario::from_toml_str_in(&text, dir).map_err(|e| match e {
            ScenarioError::Parse(m) => ScenarioError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// The paper's experiments (section 5, figs. 2 and 3) shipped with the
    /// crate.
    pub fn builtin() -> Vec<(&'static str, &'static str)> {
        vec![
            ("fig2a", include_str!("../scenarios/fig2a.toml")),
            ("fig2b", include_str!("../scenarios/fig2b.toml")),
            (
                "fig2b-unstable",
                include_str!("../scenarios/fig2b-unstable.toml"),
            ),
            ("fig2c", include_str!("../scenarios/fig2c.toml")),
            ("fig2d", include_str!("../scenarios/fig2d.toml")),
            ("fig3a", include_str!("../scenarios/fig3a.toml")),
            ("fig3b", include_str!("../scenarios/fig3b.toml")),
            ("fig3c", include_str!("../scenarios/fig3c.toml")),
            ("fig3d", include_str!("../scenarios/fig3d.toml")),
        ]
    }

    /// The scenarios beyond the paper (the spring model and the model choice
    /// its section 5 leaves open): each spring or
    /// auto run with the id of its wall-only twin, which is a paper scenario
    /// or, for the extra soft objects, listed here too (twin `None`).
    pub fn beyond() -> Vec<(&'static str, &'static str, Option<&'static str>)> {
        vec![
            (
                "fig3b-spring",
                include_str!("../scenarios/fig3b-spring.toml"),
                Some("fig3b"),
            ),
            (
                "fig3d-spring",
                include_str!("../scenarios/fig3d-spring.toml"),
                Some("fig3d"),
            ),
            (
                "fig2d-auto",
                include_str!("../scenarios/fig2d-auto.toml"),
                Some("fig2d"),
            ),
            (
                "soft200-spring",
                include_str!("../scenarios/soft200-spring.toml"),
                Some("soft200-wall"),
            ),
            (
                "soft200-spring-150ms",
                include_str!("../scenarios/soft200-spring-150ms.toml"),
                Some("soft200-wall-150ms"),
            ),
            (
                "soft1500-spring",
                include_str!("../scenarios/soft1500-spring.toml"),
                Some("soft1500-wall"),
            ),
            (
                "soft1500-spring-150ms",
                include_str!("../scenarios/soft1500-spring-150ms.toml"),
                Some("soft1500-wall-150ms"),
            ),
            (
                "soft200-wall",
                include_str!("../scenarios/soft200-wall.toml"),
                None,
            ),
            (
                "soft200-wall-150ms",
                include_str!("../scenarios/soft200-wall-150ms.toml"),
                None,
            ),
            (
                "soft1500-wall",
                include_str!("../scenarios/soft1500-wall.toml"),
                None,
            ),
            (
                "soft1500-wall-150ms",
                include_str!("../scenarios/soft1500-wall-150ms.toml"),
                None,
            ),
        ]
    }

    /// A shipped scenario (paper or beyond) by id, parsed.
    /// The three-axis scenarios (beyond the paper's one-axis study):
    /// surfaces of any orientation, a table, a corner, a removal, a spring.
    pub fn spatial() -> Vec<(&'static str, &'static str)> {
        vec![
            ("wall30", include_str!("../scenarios/3d/wall30.toml")),
            (
                "wall30-150ms",
                include_str!("../scenarios/3d/wall30-150ms.toml"),
            ),
            ("wall60", include_str!("../scenarios/3d/wall60.toml")),
            (
                "wall60-150ms",
                include_str!("../scenarios/3d/wall60-150ms.toml"),
            ),
            (
                "table-stroke",
                include_str!("../scenarios/3d/table-stroke.toml"),
            ),
            (
                "table-stroke-150ms",
                include_str!("../scenarios/3d/table-stroke-150ms.toml"),
            ),
            ("corner", include_str!("../scenarios/3d/corner.toml")),
            (
                "corner-150ms",
                include_str!("../scenarios/3d/corner-150ms.toml"),
            ),
            (
                "corner-500ms",
                include_str!("../scenarios/3d/corner-500ms.toml"),
            ),
            (
                "box-top-removed",
                include_str!("../scenarios/3d/box-top-removed.toml"),
            ),
            (
                "box-top-removed-150ms",
                include_str!("../scenarios/3d/box-top-removed-150ms.toml"),
            ),
            (
                "soft-tilted-spring",
                include_str!("../scenarios/3d/soft-tilted-spring.toml"),
            ),
            (
                "soft-tilted-spring-150ms",
                include_str!("../scenarios/3d/soft-tilted-spring-150ms.toml"),
            ),
        ]
    }

    pub fn builtin_by_id(id: &str) -> Option<Result<Scenario, ScenarioError>> {
        Self::builtin()
            .into_iter()
            .chain(Self::beyond().into_iter().map(|(i, t, _)| (i, t)))
            .chain(Self::spatial())
            .find(|(i, _)| *i == id)
            .map(|(_, text)| Scenario::from_toml_str(text))
    }

    /// Cut the run to at most `duration` s (a `--duration` option), which
    /// must be a positive number of seconds.
    pub fn cut_to(&mut self, duration: Option<f64>) -> Result<(), String> {
        if let Some(d) = duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(format!(
                    "--duration must be a positive number of seconds (got {d})"
                ));
            }
            self.duration = self.duration.min(d);
        }
        Ok(())
    }

    /// The environment's surfaces (of a validated scenario).
    pub fn surfaces(&self) -> Vec<Surface> {
        self.environment
            .iter()
            .filter_map(|e| e.surface().ok())
            .collect()
    }

    /// The paper's one-axis case: the hand's script and push on `x` alone
    /// and every surface facing `-x` (its master device runs on a rail).
    pub fn on_x_axis(&self) -> bool {
        let on_x = |rows: &[Vec<f64>]| rows.iter().all(|r| r[2..].iter().all(|&c| c == 0.0));
        let minus_x = Vec3::new(-1.0, 0.0, 0.0);
        on_x(&self.operator.trajectory)
            && on_x(&self.operator.force)
            && self.surfaces().iter().all(|s| s.normal() == minus_x)
    }

    /// Round-trip delay of the controller, s.
    pub fn round_trip_delay(&self) -> f64 {
        (self.controller.delay_ms_up + self.controller.delay_ms_down) * 1e-3
    }

    /// The facts of a run that come from its scenario (id, architecture,
    /// delay, force limits) with the master board of `bcfg` and the
    /// environment's surfaces `truth` (the rig's: the scenario's or a
    /// MuJoCo scene's); the runners add the link figures.
    pub fn run_info(&self, bcfg: &BoardConfig, truth: &[Surface]) -> RunInfo {
        let cfg = &self.controller;
        RunInfo {
            id: self.id.clone(),
            architecture: cfg.architecture.name().to_string(),
            round_trip_delay: self.round_trip_delay(),
            transition_render_time: cfg.delay_ms_down * 1e-3 + cfg.t_fade.max(cfg.t_move),
            true_stiffness: truth
                .iter()
                .find(|s| s.kind == SurfaceKind::Spring)
                .map(|s| s.stiffness_n_per_m),
            kp_m: cfg.kp_m,
            master_force_limit: cfg.master_force_limit.min(bcfg.force_limit as f64),
            slave_force_limit: cfg.slave_force_limit.min(self.slave.force_limit),
            surfaces: truth.iter().map(true_surface).collect(),
            ..RunInfo::default()
        }
    }

    /// The master board's configuration, or the key that is wrong.
    pub fn board_config(&self) -> Result<BoardConfig, ScenarioError> {
        self.board
            .validate()
            .map_err(|e| out_of_range("board", e))?;
        Ok(self.board)
    }

    /// Refuse values the simulation cannot run with: each table by its
    /// own type's rules, then what depends on several tables.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.id.trim().is_empty() {
            return Err(invalid("id", "must not be empty"));
        }
        check("duration", self.duration, 0.001, 3600.0)?;
        if !(1..=1000).contains(&self.substeps) {
            return Err(invalid(
                "substeps",
                format!("must be between 1 and 1000 (got {})", self.substeps),
            ));
        }
        self.controller.validate().map_err(|e| match e {
            ConfigError::Invalid { key, reason } => invalid(format!("controller.{key}"), reason),
            other => invalid("controller", other.to_string()),
        })?;
        let board = self.board_config()?;
        self.master
            .validate()
            .map_err(|e| out_of_range("master", e))?;
        self.check_travel(&board)?;
        self.operator.validate()?;
        self.slave
            .validate()
            .map_err(|e| out_of_range("slave", e))?;
        for (i, el) in self.environment.iter().enumerate() {
            el.surface()
                .map_err(|e| invalid(format!("environment[{i}].{}", e.key), e.reason))?;
        }
        self.check_integration()?;
        self.check_mujoco()?;
        self.faults
            .validate()
            .map_err(|FaultError { key, reason }| invalid(key, reason))?;
        Ok(())
    }

    /// The whole travel must be reachable by the board's geometry.
    fn check_travel(&self, board: &BoardConfig) -> Result<(), ScenarioError> {
        let m = &self.master;
        let geom = Rail::<f64>::from_board(board);
        for i in 0..=40 {
            let x = -m.travel + 2.0 * m.travel * i as f64 / 40.0;
            if geom.pose_at(x).is_err() {
                return Err(invalid(
                    "master.travel",
                    format!("the board geometry cannot reach x = {x:.3} m on its axis"),
                ));
            }
        }
        Ok(())
    }

    /// A MuJoCo slave brings its scene: no `[[environment]]` beside it, and
    /// a build without the feature refuses it, saying how to enable it.
    fn check_mujoco(&self) -> Result<(), ScenarioError> {
        let Some(m) = &self.mujoco else {
            return Ok(());
        };
        m.validate()?;
        if !self.environment.is_empty() {
            return Err(invalid(
                "environment",
                "a [slave.mujoco] scenario's objects are in its MJCF scene; \
                 remove the [[environment]] entries",
            ));
        }
        if cfg!(feature = "mujoco") {
            Ok(())
        } else {
            Err(invalid(mujoco::TABLE, mujoco::HOW_TO_ENABLE))
        }
    }

    /// The stiffest contact must be integrable at the chosen rate.
    fn check_integration(&self) -> Result<(), ScenarioError> {
        let s = &self.slave;
        let dt = 1e-3 / self.substeps as f64;
        let k_max = self
            .environment
            .iter()
            .map(EnvElement::stiffness)
            .fold(0.0, f64::max);
        let omega = ((s.tool_stiffness + k_max) / s.tool_mass).sqrt();
        if omega * dt > 0.5 {
            return Err(invalid(
                "substeps",
                format!(
                    "too few for the stiffest contact: omega*dt = {:.2} (keep it under 0.5)",
                    omega * dt
                ),
            ));
        }

        Ok(())
    }
}

/// A plant surface as the run's facts record it.
fn true_surface(s: &Surface) -> TrueSurface {
    let (n, p) = (s.normal(), s.point_m);
    TrueSurface {
        normal: [n.x, n.y, n.z],
        point: [p.x, p.y, p.z],
        removed_at: s.removed_at_s,
        stiffness: (s.kind == SurfaceKind::Spring).then_some(s.stiffness_n_per_m),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::Axis;

    fn key_of(text: &str) -> String {
        match Scenario::from_toml_str(text) {
            Err(ScenarioError::Invalid { key, .. }) => key,
            other => panic!("expected an invalid value, got {other:?}"),
        }
    }

    fn parse_message(text: &str) -> String {
        match Scenario::from_toml_str(text) {
            Err(ScenarioError::Parse(m)) => m,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    const MIN: &str = "id = \"t\"\nduration = 1.0\n";

    #[test]
    fn shipped_scenarios_parse_and_begin_out_of_contact() {
        let ids: Vec<_> = Scenario::builtin().into_iter().map(|(i, _)| i).collect();
        assert_eq!(
            ids,
            [
                "fig2a",
                "fig2b",
                "fig2b-unstable",
                "fig2c",
                "fig2d",
                "fig3a",
                "fig3b",
                "fig3c",
                "fig3d"
            ]
        );
        for (id, text) in Scenario::builtin() {
            let s = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{id}: {e}"));
            assert_eq!(s.id, id);
            assert!((8.0..=10.0).contains(&s.duration), "{id}: {} s", s.duration);
            assert!(!s.environment.is_empty(), "{id}");
            for surface in s.surfaces() {
                for x0 in [s.master.x0, s.slave.x0] {
                    let depth = surface.depth_m(Vec3::along_x(x0));
                    assert!(depth < 0.0, "{id} starts in contact");
                }
            }
        }
    }

    #[test]
    fn unknown_keys_are_named() {
        let m = parse_message(&format!("{MIN}[operator]\nstifness = 3.0\n"));
        assert!(m.contains("stifness"), "{m}");
        let m = parse_message(&format!("{MIN}[controller]\nkp = 3.0\n"));
        assert!(m.contains("kp"), "{m}");
        let m = parse_message(&format!("{MIN}[[environment]]\nkind = \"wal\"\nx = 0.1\n"));
        assert!(m.contains("wal"), "{m}");
        let m = parse_message(&format!(
            "{MIN}[[environment]]\nkind = \"wall\"\nx = 0.1\nmass = 1.0\n"
        ));
        assert!(m.contains("mass"), "{m}");
    }

    #[test]
    fn wrong_types_and_missing_keys_are_named() {
        let m = parse_message(&format!("{MIN}[slave]\nmass = \"heavy\"\n"));
        assert!(m.contains("mass"), "{m}");
        let m = parse_message("id = \"t\"\n");
        assert!(m.contains("duration"), "{m}");
    }

    #[test]
    fn board_table_is_the_firmware_board_config() {
        let s = Scenario::from_toml_str(&format!(
            "{MIN}[board]\nl1 = 0.15\naxis = \"x\"\nencoder_counts_per_rev = [4096, 4096, 4096]\n[master]\ntravel = 0.02\n"
        ))
        .expect("valid board");
        let c = s.board_config().expect("valid");
        assert_eq!(
            (c.l1, c.axis, c.encoder_counts_per_rev[0]),
            (0.15, Axis::X, 4096)
        );
        assert_eq!(
            c.l2,
            BoardConfig::default().l2,
            "absent keys keep the default"
        );
        let e = Scenario::from_toml_str(&format!("{MIN}[board]\ncounts_per_rev = [1, 1, 1]\n"));
        assert!(
            matches!(e, Err(ScenarioError::Parse(_))),
            "unknown key refused"
        );
        let e = Scenario::from_toml_str(&format!("{MIN}[board]\ntorque_limit = [3.0, 0.0, 3.0]\n"));
        assert!(
            matches!(&e, Err(ScenarioError::Invalid { key, .. }) if key == "board.torque_limit[1]"),
            "{e:?}"
        );
    }

    #[test]
    fn out_of_range_values_are_named_with_their_table() {
        assert_eq!(
            key_of(&format!("{MIN}[operator]\nstiffness = -1.0\n")),
            "operator.stiffness"
        );
        assert_eq!(
            key_of(&format!("{MIN}[controller]\nkp_s = -5.0\n")),
            "controller.kp_s"
        );
        assert_eq!(
            key_of(&format!(
                "{MIN}[[environment]]\nkind = \"spring\"\nx = 5.0\n"
            )),
            "environment[0].x"
        );
        assert_eq!(
            key_of(&format!(
                "{MIN}[operator]\ntrajectory = [[1.0, 0.0], [0.5, 0.01]]\n"
            )),
            "operator.trajectory[1]"
        );
        assert_eq!(key_of("id = \"t\"\nduration = -1.0\n"), "duration");
        assert_eq!(
            key_of(&format!("{MIN}[slave]\ntool_mass = 0.0\n")),
            "slave.tool_mass"
        );
    }

    #[test]
    fn too_few_substeps_for_a_stiff_wall_are_refused() {
        let text = format!(
            "{MIN}substeps = 1\n[[environment]]\nkind = \"wall\"\nx = 0.03\nstiffness = 100000.0\n"
        );
        assert_eq!(key_of(&text), "substeps");
    }
}
