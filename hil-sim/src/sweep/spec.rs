//! Sweep files (the operating envelope of `scenarios/sweeps/`): a base scenario and one to three
//! axes, each setting one or more scenario keys to each of its values.
//!
//! ```toml
//! description = "arm damping against wrist-sensor noise"
//! base = "../fig2d.toml"        # relative to this file
//! metrics = ["detections_per_contact", "stable"]   # the ones to map
//! [set]                         # fixed overrides of every point
//! "controller.delay_ms_up" = 75
//! [[axis]]
//! key = "slave.damping"         # a dotted path into the scenario TOML
//! values = [5, 10, 30, 60]
//! [[axis]]
//! name = "hand"                 # several keys set together, one value each
//! keys = ["operator.stiffness", "operator.trajectory.2.1"]
//! values = [[200, 0.08], [500, 0.05]]
//! labels = ["200 N/m", "500 N/m"]   # optional tick labels
//! [[axis]]
//! key = "environment.0.normal"  # a value may be a list: a surface's normal
//! values = [[-1.0, 0.0, 0.0], [-0.866, 0.0, 0.5]]
//! labels = ["0 deg", "30 deg"]
//! ```
//!
//! Keys: list elements are indexed by number (`operator.trajectory.2.0` is
//! the time of the third waypoint) and must exist in the base scenario;
//! table keys may be absent from it (`slave.damping` when the base has no
//! `[slave]` table), but must then be keys of the scenario schema, which the
//! scenario parser decides. Every point is built by the scenario's own
//! parser and validation, so a bad value gets the scenario's error, with the
//! point named.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Value;

use super::columns::{mappable, metric_columns};
use crate::scenario::{Scenario, ScenarioError};

/// Most axes of one sweep.
pub const MAX_AXES: usize = 3;
/// Largest grid of one sweep, points.
pub const MAX_POINTS: usize = 100_000;

/// Why a sweep file was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum SweepError {
    /// TOML syntax, unknown key or wrong type in the sweep file.
    Parse(String),
    /// A sweep key with a bad value: dotted key and reason.
    Invalid {
        key: String,
        reason: String,
    },
    Io {
        path: PathBuf,
        reason: String,
    },
    /// The base scenario does not parse or validate.
    Base {
        path: PathBuf,
        error: ScenarioError,
    },
    /// One grid point is not a valid scenario.
    Point {
        point: String,
        error: ScenarioError,
    },
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Parse(m) => write!(f, "sweep: {m}"),
            SweepError::Invalid { key, reason } => write!(f, "sweep key `{key}`: {reason}"),
            SweepError::Io { path, reason } => write!(f, "sweep file {}: {reason}", path.display()),
            SweepError::Base { path, error } => {
                write!(f, "base scenario {}: {error}", path.display())
            }
            SweepError::Point { point, error } => write!(f, "grid point {point}: {error}"),
        }
    }
}

impl std::error::Error for SweepError {}

fn invalid(key: impl Into<String>, reason: impl Into<String>) -> SweepError {
    SweepError::Invalid {
        key: key.into(),
        reason: reason.into(),
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    #[serde(default)]
    description: String,
    base: PathBuf,
    #[serde(default)]
    metrics: Vec<String>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    axis: Vec<AxisFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisFile {
    name: Option<String>,
    key: Option<String>,
    keys: Option<Vec<String>>,
    values: Vec<Value>,
    labels: Option<Vec<String>>,
}

/// One axis: its keys and, per value, one TOML value per key.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub name: String,
    pub keys: Vec<String>,
    pub values: Vec<Vec<Value>>,
    /// Tick label of each value.
    pub labels: Vec<String>,
}

/// One grid point: its value index on each axis and its scenario.
#[derive(Debug, Clone)]
pub struct Point {
    pub index: Vec<usize>,
    pub scenario: Scenario,
}

/// Refuse map names that are not numeric or boolean columns.
fn check_metrics(names: &[String]) -> Result<Vec<String>, SweepError> {
    let known = metric_columns();
    for (i, n) in names.iter().enumerate() {
        if !mappable(n, &known) {
            return Err(invalid(
                format!("metrics[{i}]"),
                format!(
                    "`{n}` is not a numeric or true/false metric; known: {}, envelope_ok",
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(names.to_vec())
}

/// A parsed sweep with every grid point built and validated.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// File stem of the sweep file.
    pub id: String,
    pub description: String,
    pub base: PathBuf,
    pub axes: Vec<Axis>,
    /// Columns to map (see [`mappable`]).
    pub metrics: Vec<String>,
    /// Row-major over the axes, the last axis fastest.
    pub points: Vec<Point>,
}

impl Sweep {
    /// Read a sweep file and build every grid point.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let id = path
            .file_stem()
            .map_or("sweep".into(), |s| s.to_string_lossy().into_owned());
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&id, &text, dir).map_err(|e| match e {
            SweepError::Parse(m) => SweepError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Parse a sweep text; `dir` is where its `base` path is relative to.
    pub fn from_toml_str(id: &str, text: &str, dir: &Path) -> Result<Sweep, SweepError> {
        let file: SweepFile = toml::from_str(text).map_err(|e| SweepError::Parse(e.to_string()))?;
        let base_path = dir.join(&file.base);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| SweepError::Io {
            path: base_path.clone(),
            reason: format!("reading the base scenario: {e}"),
        })?;
        let base_err = |error| SweepError::Base {
            path: base_path.clone(),
            error,
        };
        let base_dir = base_path.parent().unwrap_or(Path::new(""));
        Scenario::from_toml_str_in(&base_text, base_dir).map_err(base_err)?;
        let mut base: Value = toml::from_str(&base_text)
            .map_err(|e| base_err(ScenarioError::Parse(e.to_string())))?;
        anchor_mujoco_model(&mut base, base_dir);

        for (key, v) in &file.set {
            check_key(&base, &format!("set.\"{key}\""), key, v)?;
            set_path(&mut base, key, v.clone()).map_err(|r| invalid(format!("set.{key}"), r))?;
        }
        Scenario::from_toml_str(&to_text(&base)?).map_err(|error| SweepError::Point {
            point: "base with [set]".into(),
            error,
        })?;

        let axes = axes(&file.axis, &base)?;
        let metrics = check_metrics(&file.metrics)?;
        let points = build_points(&base, &axes)?;
        Ok(Sweep {
            id: id.to_string(),
            description: file.description,
            base: base_path,
            axes,
            metrics,
            points,
        })
    }

    /// A point's position on the axes as text: `slave.damping = 10, ...`.
    pub fn describe(&self, index: &[usize]) -> String {
        describe(&self.axes, index)
    }
}

/// A MuJoCo base's `slave.mujoco.model` is relative to the base file; the
/// grid points are parsed from text, so it is made relative to `dir` here.
fn anchor_mujoco_model(base: &mut Value, dir: &Path) {
    let model = base
        .get_mut("slave")
        .and_then(|s| s.get_mut("mujoco"))
        .and_then(|m| m.get_mut("model"));
    if let Some(Value::String(path)) = model {
        if Path::new(path.as_str()).is_relative() {
            *path = dir.join(path.as_str()).to_string_lossy().into_owned();
        }
    }
}

fn describe(axes: &[Axis], index: &[usize]) -> String {
    axes.iter()
        .zip(index)
        .map(|(a, &i)| format!("{} = {}", a.name, a.labels[i]))
        .collect::<Vec<_>>()
        .join(", ")
}

fn to_text(v: &Value) -> Result<String, SweepError> {
    toml::to_string(v).map_err(|e| SweepError::Parse(format!("re-writing a grid point: {e}")))
}

fn axes(files: &[AxisFile], base: &Value) -> Result<Vec<Axis>, SweepError> {
    if files.is_empty() {
        return Err(invalid("axis", "a sweep needs at least one [[axis]]"));
    }
    if files.len() > MAX_AXES {
        return Err(invalid(
            "axis",
            format!("at most {MAX_AXES} axes (got {})", files.len()),
        ));
    }
    let mut out: Vec<Axis> = Vec::new();
    let mut total: usize = 1;
    for (n, f) in files.iter().enumerate() {
        let a = axis(n, f, base)?;
        for k in &a.keys {
            if out.iter().any(|o| o.keys.contains(k)) {
                return Err(invalid(
                    format!("axis[{n}]"),
                    format!("key `{k}` is already set by another axis"),
                ));
            }
        }
        total = total.saturating_mul(a.values.len());
        out.push(a);
    }
    if total > MAX_POINTS {
        let sizes: Vec<String> = out.iter().map(|a| a.values.len().to_string()).collect();
        return Err(invalid(
            "axis",
            format!(
                "the grid has {} = {total} points, more than {MAX_POINTS}",
                sizes.join(" x ")
            ),
        ));
    }
    Ok(out)
}

fn axis(n: usize, f: &AxisFile, base: &Value) -> Result<Axis, SweepError> {
    let at = |field: &str| format!("axis[{n}].{field}");
    let keys = match (&f.key, &f.keys) {
        (Some(k), None) => vec![k.clone()],
        (None, Some(ks)) if !ks.is_empty() => ks.clone(),
        (None, Some(_)) => return Err(invalid(at("keys"), "must not be empty")),
        (Some(_), Some(_)) => return Err(invalid(at("key"), "give `key` or `keys`, not both")),
        (None, None) => return Err(invalid(at("key"), "missing: the scenario key to set")),
    };
    if f.values.is_empty() {
        return Err(invalid(at("values"), "must not be empty"));
    }
    let mut values = Vec::with_capacity(f.values.len());
    for (i, v) in f.values.iter().enumerate() {
        let row = if keys.len() == 1 {
            vec![v.clone()]
        } else {
            match v {
                Value::Array(a) if a.len() == keys.len() => a.clone(),
                _ => {
                    return Err(invalid(
                        format!("axis[{n}].values[{i}]"),
                        format!(
                            "with {} keys each value is a list of {} values, one per key",
                            keys.len(),
                            keys.len()
                        ),
                    ))
                }
            }
        };
        values.push(row);
    }
    for (j, k) in keys.iter().enumerate() {
        check_key(base, &format!("axis[{n}].keys[{j}]"), k, &values[0][j])?;
    }
    let labels = match &f.labels {
        Some(l) if l.len() == values.len() => l.clone(),
        Some(l) => {
            return Err(invalid(
                at("labels"),
                format!("{} labels for {} values", l.len(), values.len()),
            ))
        }
        None => values.iter().map(|v| label(&v[0])).collect(),
    };
    Ok(Axis {
        name: f.name.clone().unwrap_or_else(|| keys[0].clone()),
        keys,
        values,
        labels,
    })
}

/// A value as a short tick label.
fn label(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Refuse a key that names nothing: a path through a missing list element
/// or through a scalar, or a table key the scenario schema does not have
/// (the scenario parser's unknown-field message lists the known ones).
fn check_key(base: &Value, at: &str, key: &str, sample: &Value) -> Result<(), SweepError> {
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(invalid(at, format!("`{key}` is not a dotted key path")));
    }
    let mut probe = base.clone();
    set_path(&mut probe, key, sample.clone()).map_err(|r| invalid(at, r))?;
    if get_path(base, key).is_none() {
        if let Err(ScenarioError::Parse(m)) = Scenario::from_toml_str(&to_text(&probe)?) {
            if m.contains("unknown field") || m.contains("unknown variant") {
                return Err(invalid(
                    at,
                    format!("`{key}` is not a key of the scenario schema: {m}"),
                ));
            }
        }
    }
    Ok(())
}

fn get_path<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(v, |cur, seg| match cur {
        Value::Table(t) => t.get(seg),
        Value::Array(a) => seg.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    })
}

/// Set `key` (dotted, list indices by number) in `root`, creating missing
/// tables; list elements must exist.
fn set_path(root: &mut Value, key: &str, value: Value) -> Result<(), String> {
    let segs: Vec<&str> = key.split('.').collect();
    let mut cur = root;
    for (d, seg) in segs.iter().enumerate() {
        let last = d + 1 == segs.len();
        let here = segs[..d].join(".");
        cur = match cur {
            Value::Table(t) => {
                if last {
                    t.insert(seg.to_string(), value);
                    return Ok(());
                }
                t.entry(seg.to_string())
                    .or_insert_with(|| Value::Table(toml::Table::new()))
            }
            Value::Array(a) => {
                let i: usize = seg.parse().map_err(|_| {
                    format!("`{here}` is a list: `{seg}` must be an element number")
                })?;
                let len = a.len();
                let el = a.get_mut(i).ok_or_else(|| {
                    format!("`{here}` has {len} elements in the base scenario, no element {i}")
                })?;
                if last {
                    *el = value;
                    return Ok(());
                }
                el
            }
            _ => return Err(format!("`{here}` is a value, not a table or list")),
        };
    }
    Ok(())
}

fn build_points(base: &Value, axes: &[Axis]) -> Result<Vec<Point>, SweepError> {
    let sizes: Vec<usize> = axes.iter().map(|a| a.values.len()).collect();
    let total: usize = sizes.iter().product();
    let mut points = Vec::with_capacity(total);
    for flat in 0..total {
        let mut index = vec![0; sizes.len()];
        let mut rest = flat;
        for (d, &n) in sizes.iter().enumerate().rev() {
            index[d] = rest % n;
            rest /= n;
        }
        let mut v = base.clone();
        for (a, &i) in axes.iter().zip(&index) {
            for (k, val) in a.keys.iter().zip(&a.values[i]) {
                set_path(&mut v, k, val.clone()).map_err(|r| invalid(k.clone(), r))?;
            }
        }
        let scenario =
            Scenario::from_toml_str(&to_text(&v)?).map_err(|error| SweepError::Point {
                point: format!("{flat} ({})", describe(axes, &index)),
                error,
            })?;
        points.push(Point { index, scenario });
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mujoco_base_keeps_finding_its_model_from_the_grid_points() {
        let mut v: Value = toml::from_str(
            "id = \"m\"\nduration = 1.0\n[slave.mujoco]\nmodel = \"wall.xml\"\ntool_site = \"t\"\n",
        )
        .expect("parses");
        anchor_mujoco_model(&mut v, Path::new("/scenes/mujoco"));
        assert_eq!(
            v["slave"]["mujoco"]["model"].as_str(),
            Some("/scenes/mujoco/wall.xml")
        );
        // An absolute path and a base without MuJoCo are left alone.
        anchor_mujoco_model(&mut v, Path::new("/elsewhere"));
        assert_eq!(
            v["slave"]["mujoco"]["model"].as_str(),
            Some("/scenes/mujoco/wall.xml")
        );
        let mut plain: Value = toml::from_str("id = \"p\"\nduration = 1.0\n").expect("parses");
        let before = plain.clone();
        anchor_mujoco_model(&mut plain, Path::new("/scenes"));
        assert_eq!(plain, before);
    }
}
