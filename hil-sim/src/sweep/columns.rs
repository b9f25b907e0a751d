//! The columns a sweep can map: every metric of the `Metrics` type in its
//! serde order, numeric or true/false, and the envelope verdict.

use serde_json::Value as Json;

use crate::metrics;
use crate::trace::Trace;

/// The metric columns, in the order of the `Metrics` type.
pub fn metric_columns() -> Vec<String> {
    match serde_json::to_value(metrics::compute(&Trace::default())) {
        Ok(Json::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Whether column `name` of `known` (see [`metric_columns`]) can be drawn
/// as a map: a numeric or true/false metric, or `envelope_ok`.
pub fn mappable(name: &str, known: &[String]) -> bool {
    name == "envelope_ok"
        || (known.iter().any(|k| k == name)
            && !matches!(name, "id" | "architecture" | "detection_lag"))
}
