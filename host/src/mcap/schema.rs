//! A channel's JSON schema (the `jsonschema` encoding of the MCAP
//! registry) from the row type itself: the row's serde form has a field per
//! column, and the types a field takes in the default row and the first
//! row written give its schema type (`number`, `boolean`, `string`, and
//! `null` for a column that can be empty). A column empty in both is
//! nullable, of any type.

use serde_json::{json, Map, Value};

/// The JSON type name of `v`.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

/// The schema of one field from its value in the samples.
fn field(samples: &[&Value]) -> Value {
    let mut types: Vec<&str> = Vec::new();
    for s in samples {
        let t = type_name(s);
        if !types.contains(&t) {
            types.push(t);
        }
    }
    if types == ["null"] {
        types = vec!["number", "boolean", "string", "null"];
    }
    match types.as_slice() {
        [one] => json!({ "type": one }),
        _ => json!({ "type": types }),
    }
}

/// The schema, as JSON text, of a message of `columns` titled `title`,
/// from the sample rows `samples` (serialised row objects).
pub fn object_schema(title: &str, columns: &[String], samples: &[&Map<String, Value>]) -> Vec<u8> {
    let mut props = Map::new();
    for c in columns {
        let values: Vec<&Value> = samples
            .iter()
            .map(|s| s.get(c).unwrap_or(&Value::Null))
            .collect();
        props.insert(c.clone(), field(&values));
    }
    let schema = json!({
        "title": title,
        "type": "object",
        "properties": props,
        "required": columns,
    });
    schema.to_string().into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_come_from_the_samples_and_empty_columns_are_nullable() {
        let default = json!({"t": 0.0, "x": null, "mode": "off", "a": null});
        let first = json!({"t": 0.001, "x": 1.5, "mode": "hold", "a": null});
        let cols: Vec<String> = ["t", "x", "mode", "a"].map(String::from).to_vec();
        let s = object_schema(
            "mmt.host.slave",
            &cols,
            &[default.as_object().unwrap(), first.as_object().unwrap()],
        );
        let v: Value = serde_json::from_slice(&s).unwrap();
        assert_eq!(v["properties"]["t"]["type"], "number");
        assert_eq!(v["properties"]["x"]["type"], json!(["null", "number"]));
        assert_eq!(v["properties"]["mode"]["type"], "string");
        assert_eq!(
            v["properties"]["a"]["type"],
            json!(["number", "boolean", "string", "null"])
        );
        assert_eq!(v["required"], json!(cols));
    }
}
