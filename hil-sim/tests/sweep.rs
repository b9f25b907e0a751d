//! `hil-sim sweep`: a sweep's rows are the runs of its points, bad sweep
//! files are refused with the problem named, and the removal count is
//! right with several objects.

use std::path::{Path, PathBuf};

use hil_sim::metrics;
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use hil_sim::sweep::{Sweep, SweepError};
use hil_sim::trace::{Sample, Trace};
use serde_json::Value as Json;

mod cli_common;
use cli_common::{hil_sim, text};

fn tmp(name: &str) -> PathBuf {
    cli_common::tmp_in("sweep-tests", name)
}

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn shipped(id: &str) -> &'static str {
    Scenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == id)
        .map(|(_, t)| t)
        .expect("scenario is shipped")
}

/// The sweep over fig2c, or the reason it was refused.
fn sweep(axes: &str) -> Result<Sweep, SweepError> {
    let text = format!("base = \"fig2c.toml\"\nmetrics = [\"stable\"]\n{axes}");
    Sweep::from_toml_str("t", &text, &scenarios_dir())
}

fn refusal(axes: &str) -> String {
    match sweep(axes) {
        Ok(s) => panic!("accepted a sweep of {} points: {axes}", s.points.len()),
        Err(e) => e.to_string(),
    }
}

/// A CSV cell holds the same value as the JSON of `hil-sim run`.
fn same(cell: &str, v: &Json) -> bool {
    match v {
        Json::Null => cell.is_empty(),
        Json::Bool(b) => cell == b.to_string(),
        Json::Number(n) => cell.parse::<f64>().ok() == n.as_f64(),
        Json::String(s) => cell == s,
        Json::Array(a) => {
            let parts: Vec<&str> = cell.split(';').filter(|p| !p.is_empty()).collect();
            parts.len() == a.len() && parts.iter().zip(a).all(|(c, v)| same(c, v))
        }
        Json::Object(_) => false,
    }
}

#[test]
fn a_sweep_row_is_the_run_of_its_point() {
    // A short fig2c (contact at 0.7 s) at two arm dampings.
    let base = tmp("base.toml");
    std::fs::write(
        &base,
        shipped("fig2c").replace("duration = 9.5", "duration = 2.5"),
    )
    .unwrap();
    let file = tmp("damping.toml");
    std::fs::write(
        &file,
        "base = \"base.toml\"\nmetrics = [\"detections\", \"stable\"]\n\
         [[axis]]\nkey = \"slave.damping\"\nvalues = [20.0, 40.0]\n",
    )
    .unwrap();
    let out = tmp("damping-out");
    let o = hil_sim(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("points/s"), "{}", text(&o.stdout));
    for f in ["sweep.csv", "sweep.json", "report.md"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(out.join("map-stable-slave-damping.png").is_file());

    // The same point written by hand and run on its own.
    let point = tmp("point.toml");
    let base_text = std::fs::read_to_string(&base).unwrap();
    assert!(!base_text.lines().any(|l| l.trim() == "[slave]"));
    std::fs::write(&point, format!("{base_text}\n[slave]\ndamping = 40.0\n")).unwrap();
    let o = hil_sim(&["run", point.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let run: Json = serde_json::from_slice(&o.stdout).unwrap();
    let run = run.as_object().unwrap();
    assert!(
        run["contacts"].as_u64() >= Some(1),
        "the point touches the wall"
    );

    let mut rd = csv::Reader::from_path(out.join("sweep.csv")).unwrap();
    let header = rd.headers().unwrap().clone();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let row = &rows[1];
    assert_eq!(&row[col("slave.damping")], "40.0");
    let mut compared = 0;
    for (k, v) in run {
        if matches!(k.as_str(), "wall_time" | "sim_speed") {
            continue;
        }
        let cell = &row[col(k)];
        assert!(same(cell, v), "{k}: sweep {cell:?}, run {v}");
        compared += 1;
    }
    assert!(compared >= 30, "only {compared} metrics compared");
    assert_ne!(rows[0][col("slave.damping")], rows[1][col("slave.damping")]);
}

#[test]
fn a_key_that_names_nothing_is_refused_with_its_name() {
    let e = refusal("[[axis]]\nkey = \"slave.dampin\"\nvalues = [10.0]\n");
    assert!(
        e.contains("axis[0].keys[0]") && e.contains("slave.dampin") && e.contains("schema"),
        "{e}"
    );
    let e = refusal("[[axis]]\nkey = \"operator.trajectory.40.0\"\nvalues = [1.0]\n");
    assert!(
        e.contains("operator.trajectory") && e.contains("no element 40"),
        "{e}"
    );
    let e = refusal("[[axis]]\nkey = \"duration.x\"\nvalues = [1.0]\n");
    assert!(e.contains("duration") && e.contains("not a table"), "{e}");
    // Through the command line too, before anything runs.
    let file = tmp("bad-key.toml");
    let base = scenarios_dir().join("fig2c.toml");
    std::fs::write(
        &file,
        format!(
            "base = {:?}\n[[axis]]\nkey = \"slave.dampin\"\nvalues = [10.0]\n",
            base.display().to_string()
        ),
    )
    .unwrap();
    let o = hil_sim(&["sweep", file.to_str().unwrap(), "--out", "unused"]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("slave.dampin"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn empty_and_oversized_grids_are_refused() {
    let e = refusal("[[axis]]\nkey = \"slave.damping\"\nvalues = []\n");
    assert!(
        e.contains("axis[0].values") && e.contains("must not be empty"),
        "{e}"
    );
    let e = refusal("");
    assert!(e.contains("at least one"), "{e}");
    let axis = |k: &str| {
        let v: Vec<String> = (1..=50).map(|i| format!("{i}.0")).collect();
        format!("[[axis]]\nkey = \"{k}\"\nvalues = [{}]\n", v.join(", "))
    };
    let big = axis("slave.damping") + &axis("slave.mass") + &axis("operator.stiffness");
    let e = refusal(&big);
    assert!(e.contains("125000") && e.contains("100000"), "{e}");
    let four = axis("slave.damping")
        + "[[axis]]\nkey = \"slave.mass\"\nvalues = [7.0]\n"
        + "[[axis]]\nkey = \"operator.stiffness\"\nvalues = [500.0]\n"
        + "[[axis]]\nkey = \"operator.damping\"\nvalues = [10.0]\n";
    assert!(refusal(&four).contains("at most 3 axes"));
}

#[test]
fn a_bad_value_gets_the_scenario_error_and_names_the_point() {
    let e = refusal("[[axis]]\nkey = \"slave.damping\"\nvalues = [10.0, -1.0]\n");
    assert!(
        e.contains("grid point 1") && e.contains("slave.damping = -1.0"),
        "{e}"
    );
    assert!(e.contains("scenario key `slave.damping`"), "{e}");
    let e = refusal("[[axis]]\nkeys = [\"slave.damping\", \"slave.mass\"]\nvalues = [10.0]\n");
    assert!(
        e.contains("axis[0].values[0]") && e.contains("2 values"),
        "{e}"
    );
    let e = refusal("metrics = [\"stabel\"]\n[[axis]]\nkey = \"slave.damping\"\nvalues = [1.0]\n");
    assert!(e.contains("stabel"), "{e}");
}

#[test]
fn keys_set_the_scenario_they_name() {
    let s = sweep(
        "[[axis]]\nkeys = [\"controller.delay_ms_up\", \"controller.delay_ms_down\"]\n\
         values = [[0.0, 100.0], [250.0, 250.0]]\n\
         [[axis]]\nkey = \"operator.trajectory.2.0\"\nvalues = [0.4, 1.2]\n",
    )
    .unwrap();
    assert_eq!(s.points.len(), 4);
    let p = &s.points[1];
    assert_eq!(p.index, [0, 1]);
    assert_eq!(p.scenario.controller.delay_ms_up, 0.0);
    assert_eq!(p.scenario.controller.delay_ms_down, 100.0);
    assert_eq!(p.scenario.operator.trajectory[2], [1.2, 0.05]);
    assert!((s.points[2].scenario.round_trip_delay() - 0.5).abs() < 1e-12);
}

/// Two walls 11 mm apart, the first removed while pressed: one real
/// removal, after which the tool falls onto the second wall, a new contact.
fn two_walls() -> Scenario {
    let text = shipped("fig2c").replace("duration = 9.5", "duration = 6.8");
    let text = format!("{text}\n[[environment]]\nkind = \"wall\"\nx = 0.041\n");
    let s = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(s.environment.len(), 2);
    s
}

#[test]
fn a_removal_with_a_second_object_behind_is_one_real_removal() {
    let m = metrics::compute(&run_lockstep(&two_walls()).unwrap());
    assert_eq!(m.objects_removed, 1, "{m:?}");
    assert_eq!(m.contacts, 2, "first wall, then the one behind it");
    assert_eq!(m.removals, m.objects_removed, "slave removals");
    assert_eq!(m.real_contacts, 2);
    assert_eq!(m.detections, m.real_contacts, "slave detections");
    assert_eq!(m.removals_per_removal, Some(1.0));
    let e = m.detection_surface_error.unwrap();
    assert!(e < 0.004, "detection {:.1} mm from the surface", e * 1e3);
}

#[test]
fn a_surface_that_recedes_by_more_than_a_millimetre_at_once_is_a_removal() {
    // Synthetic trace: pressed on a wall at 30 mm, removed at 2 s, the tool
    // lands on the wall at 41 mm 0.1 s later, leaves it at 3 s and touches
    // it again at 3.5 s while it creeps away at 0.1 m/s (0.1 mm per tick: a
    // sliding object, no removal).
    let samples = (0..4000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let x_env = if t < 2.0 {
                0.03
            } else if t < 3.0 {
                0.041
            } else {
                0.041 + 0.1 * (t - 3.0)
            };
            Sample {
                t,
                x_env: Some(x_env),
                f_e: if (0.5..2.0).contains(&t) || (2.1..3.0).contains(&t) || t >= 3.5 {
                    5.0
                } else {
                    0.0
                },
                ..Sample::default()
            }
        })
        .collect();
    let m = metrics::compute(&Trace {
        samples,
        ..Trace::default()
    });
    assert_eq!(m.objects_removed, 1);
    assert_eq!(
        m.contacts, 3,
        "a 0.1 s gap after a removal is a new contact"
    );
    // The re-touch at 3.5 s needs no new model: two real contacts.
    assert_eq!(m.real_contacts, 2);
}
