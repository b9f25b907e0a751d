//! The `[slave.mujoco]` table: the slave arm and its scene as a MuJoCo
//! model (an MJCF file) instead of the built-in plants.
//!
//! ```toml
//! [slave.mujoco]
//! model = "wall.xml"            # MJCF, relative to the scenario file
//! tool_site = "tool_site"       # the tool's position and velocity
//! force_sensor = "wrist_force"  # optional: a MuJoCo force sensor (else the tool's contacts)
//! joints = ["j1", "j2"]         # optional: the driven joints (default: the hinges from the base to the tool)
//! remove = [[6.0, "wall"]]      # optional: [t s, "body"], the body leaves the scene at t
//! ```
//! The table is read here in every build; running it needs hil-sim built
//! with the cargo feature `mujoco` (the `mujoco` module).

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{invalid, ScenarioError};

/// The key of the table, as the errors name it.
pub const TABLE: &str = "slave.mujoco";

/// How to enable the feature, for the error of a build without it.
pub const HOW_TO_ENABLE: &str = "this hil-sim was built without MuJoCo: install the library \
     with `eval \"$(scripts/mujoco-env.sh)\"` and build with `cargo run --release -p hil-sim \
     --features mujoco -- ...`";

/// A MuJoCo slave: model file, the names the board reads, removals.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MujocoSpec {
    /// The MJCF file; a relative path is resolved against the scenario
    /// file's folder when the scenario is loaded from a file.
    pub model: PathBuf,
    /// The site whose position and velocity are the slave's `x_s`, `v_s`.
    pub tool_site: String,
    /// A `force` sensor at the wrist; without it the wrist force is the sum
    /// of the contact forces on the tool's geoms.
    #[serde(default)]
    pub force_sensor: Option<String>,
    /// The joints `J^T F` drives; default: every hinge joint on the chain
    /// from the world to the tool site's body.
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// `[t, "body"]`: the body (its geoms and its children's) leaves the
    /// scene at `t` s (the paper's secret removal).
    #[serde(default)]
    pub remove: Vec<(f64, String)>,
}

impl MujocoSpec {
    /// Refuse what can be checked without loading the model.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let key = |k: &str| format!("{TABLE}.{k}");
        if self.model.as_os_str().is_empty() {
            return Err(invalid(key("model"), "must name an MJCF file"));
        }
        if self.tool_site.trim().is_empty() {
            return Err(invalid(key("tool_site"), "must name a site of the model"));
        }
        if self
            .force_sensor
            .as_deref()
            .is_some_and(|s| s.trim().is_empty())
        {
            return Err(invalid(
                key("force_sensor"),
                "must name a force sensor (or leave the key out to sum the tool's contacts)",
            ));
        }
        if let Some(j) = &self.joints {
            if j.is_empty() {
                return Err(invalid(key("joints"), "must name at least one joint"));
            }
        }
        for (i, (t, body)) in self.remove.iter().enumerate() {
            if !(t.is_finite() && *t >= 0.0) {
                return Err(invalid(
                    format!("{}[{i}]", key("remove")),
                    format!("time must be a finite number of seconds >= 0 (got {t})"),
                ));
            }
            if body.trim().is_empty() {
                return Err(invalid(
                    format!("{}[{i}]", key("remove")),
                    "must name a body",
                ));
            }
        }
        Ok(())
    }

    /// The model path resolved against `dir` (the scenario file's folder).
    pub fn resolved_in(mut self, dir: &Path) -> Self {
        if self.model.is_relative() {
            self.model = dir.join(&self.model);
        }
        self
    }
}

/// Take the `[slave.mujoco]` table out of a scenario's TOML text: the
/// text without it (None when there is none: parse the text as it is,
/// keeping the parser's line numbers) and the table.
pub fn split_off(text: &str) -> Result<Option<(String, MujocoSpec)>, ScenarioError> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Parse(e.to_string()))?;
    let Some(slave) = table.get_mut("slave").and_then(toml::Value::as_table_mut) else {
        return Ok(None);
    };
    let Some(mj) = slave.remove("mujoco") else {
        return Ok(None);
    };
    let spec: MujocoSpec = mj
        .try_into()
        .map_err(|e: toml::de::Error| ScenarioError::Parse(format!("[{TABLE}]: {e}")))?;
    let rest = toml::to_string(&table).map_err(|e| ScenarioError::Parse(e.to_string()))?;
    Ok(Some((rest, spec)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "id = \"m\"\nduration = 1.0\n[slave]\nsensor_noise = 0.1\n";

    #[test]
    fn the_table_comes_off_and_the_rest_stays() {
        let text = format!(
            "{BASE}[slave.mujoco]\nmodel = \"s.xml\"\ntool_site = \"tip\"\n\
             remove = [[6.0, \"wall\"]]\n"
        );
        let (rest, spec) = split_off(&text).expect("parses").expect("has the table");
        assert!(
            rest.contains("sensor_noise") && !rest.contains("mujoco"),
            "{rest}"
        );
        assert_eq!(spec.tool_site, "tip");
        assert_eq!(spec.remove, vec![(6.0, "wall".to_string())]);
        assert_eq!(spec.force_sensor, None);
        let spec = spec.resolved_in(Path::new("/scenes"));
        assert_eq!(spec.model, PathBuf::from("/scenes/s.xml"));
        assert!(split_off(BASE).expect("parses").is_none());
    }

    #[test]
    fn bad_tables_are_refused_by_key() {
        let parse = |extra: &str| {
            split_off(&format!("{BASE}[slave.mujoco]\n{extra}")).map(|o| o.map(|(_, s)| s))
        };
        assert!(matches!(
            parse("model = \"a.xml\"\ntool_site = \"t\"\nbogus = 1\n"),
            Err(ScenarioError::Parse(m)) if m.contains("bogus")
        ));
        assert!(
            matches!(parse("model = \"a.xml\"\n"), Err(ScenarioError::Parse(m)) if m.contains("tool_site"))
        );
        let spec = |extra: &str| {
            parse(&format!("model = \"a.xml\"\ntool_site = \"t\"\n{extra}"))
                .expect("parses")
                .expect("table")
        };
        let key = |s: MujocoSpec| match s.validate() {
            Err(ScenarioError::Invalid { key, .. }) => key,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            key(spec("remove = [[-1.0, \"w\"]]\n")),
            "slave.mujoco.remove[0]"
        );
        assert_eq!(key(spec("joints = []\n")), "slave.mujoco.joints");
        assert_eq!(
            key(spec("force_sensor = \"\"\n")),
            "slave.mujoco.force_sensor"
        );
        assert!(spec("").validate().is_ok());
    }
}
