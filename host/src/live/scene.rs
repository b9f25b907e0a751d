//! The 3-D scene of the live view, a `foxglove.SceneUpdate` (JSON) built
//! from a host log row: the model's surface as a thin plate (grey for a
//! wall, orange for a spring), the hand (master device), the proxy (the
//! task position the master sends, paper section 4.1) and the tool (slave)
//! as spheres, and the task and sensor forces as arrows. Positions are
//! read by column name (`x_m`, or `x_m_x`/`x_m_y`/`x_m_z` per axis), in the
//! device frame (x toward the object, z up).

use serde_json::{json, Map, Value};

/// The schema name Foxglove's 3-D panel takes.
pub const SCHEMA_NAME: &str = "foxglove.SceneUpdate";

/// The topic of the scene.
pub const TOPIC: &str = "/scene";

/// Arrow length per newton, m.
const ARROW_M_PER_N: f64 = 0.01;

/// The scene's `jsonschema`: the fields this server fills.
pub fn schema() -> Vec<u8> {
    let num = json!({"type": "number"});
    let vec3 = json!({"type": "object", "properties": {"x": num, "y": num, "z": num}});
    let prim = json!({"type": "array", "items": {"type": "object"}});
    json!({
        "title": SCHEMA_NAME,
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "items": {"type": "object"}},
            "entities": {"type": "array", "items": {"type": "object", "properties": {
                "timestamp": {"type": "object"},
                "frame_id": {"type": "string"},
                "id": {"type": "string"},
                "lifetime": {"type": "object"},
                "frame_locked": {"type": "boolean"},
                "metadata": {"type": "array"},
                "arrows": prim, "cubes": prim, "spheres": prim,
                "cylinders": prim, "lines": prim, "triangles": prim,
                "texts": prim, "models": prim,
                "origin": vec3,
            }}},
        },
    })
    .to_string()
    .into_bytes()
}

/// Column `name` of `row` as a vector: `name` alone is the x axis, or
/// `name_x`, `name_y`, `name_z`; `None` when the row has no number there.
fn vec3(row: &Map<String, Value>, name: &str) -> Option<[f64; 3]> {
    let axis = |a: &str| row.get(&format!("{name}_{a}")).and_then(Value::as_f64);
    let x = row
        .get(name)
        .and_then(Value::as_f64)
        .or_else(|| axis("x"))?;
    Some([x, axis("y").unwrap_or(0.0), axis("z").unwrap_or(0.0)])
}

fn point(p: [f64; 3]) -> Value {
    json!({"x": p[0], "y": p[1], "z": p[2]})
}

fn pose(p: [f64; 3], q: [f64; 4]) -> Value {
    json!({"position": point(p), "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}})
}

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn sphere(p: [f64; 3], d: f64, c: Value) -> Value {
    json!({"pose": pose(p, IDENTITY), "size": point([d, d, d]), "color": c})
}

/// The rotation taking +x to the unit vector `u` (shortest arc).
fn rotation_from_x(u: [f64; 3]) -> [f64; 4] {
    // q = (x cross u, 1 + x . u), normalised; u = -x turns about z.
    let (w, y, z) = (1.0 + u[0], -u[2], u[1]);
    let n = (w * w + y * y + z * z).sqrt();
    if n < 1e-9 {
        return [0.0, 0.0, 1.0, 0.0];
    }
    [0.0, y / n, z / n, w / n]
}

/// An arrow of force `f` N starting at `at`, or `None` for a small force.
fn arrow(at: [f64; 3], f: [f64; 3], c: Value) -> Option<Value> {
    let n = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    if !(n.is_finite() && n > 0.05) {
        return None;
    }
    let len = (n * ARROW_M_PER_N).min(0.2);
    let u = [f[0] / n, f[1] / n, f[2] / n];
    Some(json!({
        "pose": pose(at, rotation_from_x(u)),
        "shaft_length": len * 0.8, "shaft_diameter": 0.003,
        "head_length": len * 0.2, "head_diameter": 0.008,
        "color": c,
    }))
}

/// A surface as a thin plate just inside the object: across its outward
/// normal `n`, through the point `n * offset` (m) nearest the origin;
/// orange for a spring, grey for a wall.
fn plate(n: [f64; 3], offset: f64, spring: bool) -> Value {
    let c = if spring {
        color(1.0, 0.6, 0.1, 0.5)
    } else {
        color(0.6, 0.6, 0.6, 0.5)
    };
    let at = n.map(|c| c * (offset - 0.001));
    json!({
        "pose": pose(at, rotation_from_x(n)),
        "size": point([0.002, 0.15, 0.15]),
        "color": c,
    })
}

/// The model's surfaces, slot by slot (`s0_` to `s2_` columns); a log
/// without them gives its one-axis object at `x_obj`, facing `-x`.
fn surfaces(row: &Map<String, Value>) -> Vec<Value> {
    let num = |k: String| row.get(&k).and_then(Value::as_f64);
    let slots: Vec<Value> = (0..3)
        .filter_map(|i| {
            let n = [
                num(format!("s{i}_nx"))?,
                num(format!("s{i}_ny"))?,
                num(format!("s{i}_nz"))?,
            ];
            let offset = num(format!("s{i}_offset"))?;
            Some(plate(n, offset, num(format!("s{i}_k")).is_some()))
        })
        .collect();
    if !slots.is_empty() {
        return slots;
    }
    let spring = num("k_obj".into()).is_some();
    num("x_obj".into())
        .map(|x| plate([-1.0, 0.0, 0.0], -x, spring))
        .into_iter()
        .collect()
}

/// The scene of host row `row` at `t_ns` on the run's clock.
pub fn scene(row: &Map<String, Value>, t_ns: u64) -> Vec<u8> {
    let mut spheres = Vec::new();
    let mut arrows = Vec::new();
    let parts = [
        ("x_m", 0.012, color(0.9, 0.2, 0.2, 1.0), None),
        ("x_task", 0.008, color(0.2, 0.4, 1.0, 1.0), Some("f_task")),
        ("x_s", 0.010, color(0.2, 0.8, 0.3, 1.0), Some("f_sensor")),
    ];
    for (name, d, c, force) in parts {
        let Some(p) = vec3(row, name) else { continue };
        spheres.push(sphere(p, d, c.clone()));
        if let Some(a) = force
            .and_then(|f| vec3(row, f))
            .and_then(|f| arrow(p, f, c))
        {
            arrows.push(a);
        }
    }
    let stamp = json!({"sec": t_ns / 1_000_000_000, "nsec": t_ns % 1_000_000_000});
    json!({
        "deletions": [],
        "entities": [{
            "timestamp": stamp,
            "frame_id": "device",
            "id": "mmt",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": false,
            "metadata": [],
            "arrows": arrows,
            "cubes": surfaces(row),
            "spheres": spheres,
            "cylinders": [], "lines": [], "triangles": [], "texts": [], "models": [],
        }],
    })
    .to_string()
    .into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_gives_its_spheres_surface_and_force_arrows() {
        let row = json!({"x_m": 0.03, "x_task": 0.021, "x_s": 0.02, "f_task": 2.0,
                         "f_sensor": -3.0, "x_obj": 0.02, "k_obj": null});
        let s: Value =
            serde_json::from_slice(&scene(row.as_object().unwrap(), 1_500_000_000)).unwrap();
        let e = &s["entities"][0];
        assert_eq!(e["spheres"].as_array().unwrap().len(), 3);
        assert_eq!(e["cubes"][0]["color"]["r"], 0.6);
        assert_eq!(e["arrows"].as_array().unwrap().len(), 2);
        // The sensor force points along -x: a half turn about z.
        assert_eq!(e["arrows"][1]["pose"]["orientation"]["z"], 1.0);
        assert_eq!(e["timestamp"]["sec"], 1);
    }

    /// A 3-D log row: its slots as plates across their normals, and the
    /// hand where its three components put it.
    #[test]
    fn a_row_with_surfaces_gives_a_plate_per_slot_across_its_normal() {
        let h = 0.5f64.sqrt();
        let row = json!({"x_m": 0.01, "x_m_y": 0.02, "x_m_z": -0.03,
                         "s0_nx": 0.0, "s0_ny": 0.0, "s0_nz": 1.0, "s0_offset": -0.03, "s0_k": null,
                         "s1_nx": -h, "s1_ny": 0.0, "s1_nz": h, "s1_offset": -0.02, "s1_k": 600.0,
                         "s2_nx": null, "x_obj": 0.5});
        let s: Value = serde_json::from_slice(&scene(row.as_object().unwrap(), 0)).unwrap();
        let e = &s["entities"][0];
        let cubes = e["cubes"].as_array().unwrap();
        assert_eq!(cubes.len(), 2, "two slots, not the one-axis object");
        // The table: 1 mm below z = -3 cm, its thin side turned to z.
        let p = &cubes[0]["pose"]["position"];
        assert!((p["z"].as_f64().unwrap() + 0.031).abs() < 1e-12);
        assert!(p["x"].as_f64().unwrap().abs() < 1e-12);
        assert_eq!(cubes[1]["color"]["g"], 0.6, "the spring is orange");
        let hand = &e["spheres"][0]["pose"]["position"];
        assert_eq!(
            (hand["y"].as_f64(), hand["z"].as_f64()),
            (Some(0.02), Some(-0.03))
        );
    }

    #[test]
    fn the_rotation_takes_x_to_the_direction() {
        let q = rotation_from_x([0.0, 1.0, 0.0]);
        // +x to +y: a quarter turn about z.
        assert!((q[2] - 0.5f64.sqrt()).abs() < 1e-12 && (q[3] - 0.5f64.sqrt()).abs() < 1e-12);
    }
}
