//! A sweep's results as rows: point number, axis values, every metric of
//! `hil-sim run` (the `Metrics` serde serialization, so the columns follow
//! the type), then the envelope verdict. Written as `sweep.csv` and
//! `sweep.json`.

use std::path::Path;

use serde_json::{Map, Value as Json};

use super::columns::metric_columns;
use super::spec::Sweep;
use crate::claims::MMT_FREE_FORCE;
use crate::metrics::Metrics;
use crate::scenario::Scenario;

/// Columns after the metrics.
pub const VERDICT_COLUMNS: [&str; 3] = ["envelope_ok", "envelope_failures", "error"];

/// How the verdict is decided, as Markdown.
pub fn verdict_rule() -> String {
    format!(
        "\
A point passes the envelope (`envelope_ok`) when it ran and:
- `stable` (every architecture);
- model-mediated only: `detections == real_contacts` (one detection per real contact: the first contact and the \
first after each real removal; a re-touch of an object the model still holds needs no jump), `removals == objects_removed` \
(one removal per real removal), `free_space_force_rms` < {MMT_FREE_FORCE} N (or no free-motion samples), and \
`detection_surface_error` <= the point's `controller.dx0` (every detection within dx0 of the true surface).

`envelope_failures` lists the requirements missed: `stable`, `detections`, `removals`, `free_space_force`, \
`detection_place`, or `run` (the run stopped with an error, in `error`). The baselines have no model, so only \
stability is required of them; their free-space force is mapped, not judged (position-position feels the arm by design). \
Caveat on `free_space_force_rms` with long delays: free motion starts 0.5 s after a contact transition, but the master \
cannot know of a removal before one one-way delay and then fades over `t_fade` (0.3 s), so above about 400 ms round \
trip the fade itself can fall inside the free-motion window.
"
    )
}

/// Requirements `m` misses at a point with scenario `s`.
pub fn failures(m: &Metrics, s: &Scenario) -> Vec<&'static str> {
    let mut out = Vec::new();
    if !m.stable {
        out.push("stable");
    }
    if m.architecture == "model-mediated" {
        if m.detections != m.real_contacts {
            out.push("detections");
        }
        if m.removals != m.objects_removed {
            out.push("removals");
        }
        if m.free_space_force_rms.is_some_and(|f| f >= MMT_FREE_FORCE) {
            out.push("free_space_force");
        }
        if m.detection_surface_error
            .is_some_and(|e| e > s.controller.dx0)
        {
            out.push("detection_place");
        }
    }
    out
}

/// One row: every column by name, in column order.
pub type Row = Map<String, Json>;

/// The row of point `i`, from its metrics or the error that stopped it.
pub fn row(sweep: &Sweep, i: usize, result: &Result<Metrics, String>) -> Row {
    let p = &sweep.points[i];
    let mut r = Row::new();
    r.insert("point".into(), i.into());
    for (a, &vi) in sweep.axes.iter().zip(&p.index) {
        for (k, v) in a.keys.iter().zip(&a.values[vi]) {
            r.insert(k.clone(), toml_to_json(v));
        }
    }
    let (fails, error) = match result {
        Ok(m) => {
            if let Ok(Json::Object(mj)) = serde_json::to_value(m) {
                r.extend(mj);
            }
            (failures(m, &p.scenario), Json::Null)
        }
        Err(e) => {
            for c in metric_columns() {
                r.insert(c, Json::Null);
            }
            (vec!["run"], Json::String(e.clone()))
        }
    };
    r.insert("envelope_ok".into(), fails.is_empty().into());
    r.insert("envelope_failures".into(), fails.join(";").into());
    r.insert("error".into(), error);
    r
}

fn toml_to_json(v: &toml::Value) -> Json {
    serde_json::to_value(v).unwrap_or(Json::Null)
}

/// A cell as CSV text: empty for null, lists of numbers joined by `;`,
/// tables and nested lists as JSON.
pub fn cell(v: &Json) -> String {
    match v {
        Json::Null => String::new(),
        Json::String(s) => s.clone(),
        Json::Array(a) if a.iter().all(|v| !v.is_array() && !v.is_object()) => {
            a.iter().map(cell).collect::<Vec<_>>().join(";")
        }
        Json::Array(_) | Json::Object(_) => v.to_string(),
        other => other.to_string(),
    }
}

/// A cell as a number for the maps: booleans are 1/0, else None.
pub fn number(v: Option<&Json>) -> Option<f64> {
    match v? {
        Json::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        Json::Number(n) => n.as_f64(),
        _ => None,
    }
}

fn io(path: &Path, e: impl std::fmt::Display) -> String {
    format!("writing {}: {e}", path.display())
}

/// Write `sweep.csv`: a header, then one record per row.
pub fn write_csv(path: &Path, rows: &[Row]) -> Result<(), String> {
    let mut w = csv::Writer::from_path(path).map_err(|e| io(path, e))?;
    let Some(first) = rows.first() else {
        return w.flush().map_err(|e| io(path, e));
    };
    w.write_record(first.keys()).map_err(|e| io(path, e))?;
    for r in rows {
        w.write_record(r.values().map(cell))
            .map_err(|e| io(path, e))?;
    }
    w.flush().map_err(|e| io(path, e))
}

/// Write `sweep.json`: the sweep's axes, its speed and every row.
pub fn write_json(path: &Path, sweep: &Sweep, rows: &[Row], speed: &Json) -> Result<(), String> {
    let axes: Vec<Json> = sweep
        .axes
        .iter()
        .map(|a| {
            serde_json::json!({
                "name": a.name,
                "keys": a.keys,
                "values": a.values.iter().map(|v| v.iter().map(toml_to_json).collect::<Vec<_>>()).collect::<Vec<_>>(),
                "labels": a.labels,
            })
        })
        .collect();
    let doc = serde_json::json!({
        "sweep": sweep.id,
        "description": sweep.description,
        "base": sweep.base.display().to_string(),
        "axes": axes,
        "metrics_mapped": sweep.metrics,
        "speed": speed,
        "points": rows,
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| io(path, e))?;
    std::fs::write(path, text + "\n").map_err(|e| io(path, e))
}
