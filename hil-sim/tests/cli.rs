//! The `hil-sim` binary as a user runs it.

use std::path::PathBuf;

use hil_sim::scenario::Scenario;

mod cli_common;
use cli_common::{hil_sim, text};

fn tmp(name: &str) -> PathBuf {
    cli_common::tmp_in("cli-tests", name)
}

fn shipped(id: &str) -> &'static str {
    Scenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == id)
        .map(|(_, t)| t)
        .expect("scenario is shipped")
}

#[test]
fn help_explains_the_subcommands() {
    let o = hil_sim(&["--help"]);
    assert!(o.status.success());
    let h = text(&o.stdout);
    assert!(h.contains("paper") && h.contains("run"), "{h}");

    let o = hil_sim(&["paper", "--help"]);
    assert!(o.status.success());
    let h = text(&o.stdout);
    for word in ["--out", "summary.json", "report.md", ".csv", ".png"] {
        assert!(h.contains(word), "paper --help lacks {word}: {h}");
    }
    let o = hil_sim(&["run", "--help"]);
    assert!(o.status.success());
    assert!(text(&o.stdout).contains("--json"));
}

#[test]
fn run_names_the_key_of_a_bad_scenario_file() {
    let unknown = tmp("unknown-key.toml");
    std::fs::write(&unknown, format!("{}\nsuprise_key = 3\n", shipped("fig2c"))).unwrap();
    let o = hil_sim(&["run", unknown.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("suprise_key"), "{e}");

    let bad_value = tmp("bad-duration.toml");
    let src = shipped("fig2c");
    let line = src
        .lines()
        .find(|l| l.starts_with("duration"))
        .expect("fig2c sets its duration");
    std::fs::write(&bad_value, src.replace(line, "duration = -1.0")).unwrap();
    let o = hil_sim(&["run", bad_value.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("duration"), "{e}");

    let o = hil_sim(&["run", tmp("does-not-exist.toml").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("does-not-exist.toml"));
}

#[test]
fn run_json_prints_the_metrics_object() {
    let f = tmp("fig2c.toml");
    std::fs::write(&f, shipped("fig2c")).unwrap();
    let o = hil_sim(&["run", f.to_str().unwrap(), "--json", "--duration", "1.5"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON");
    for key in [
        "id",
        "architecture",
        "round_trip_delay",
        "stable",
        "free_space_force_rms",
        "force_scale",
        "force_scale_hand",
        "contact_force_error_rms",
        "contact_force_oscillation",
        "felt_stiffness",
        "position_error_rms",
        "detections",
        "removals",
        "max_master_force",
        "max_force_rate",
        "detection_lag",
        "frame_bytes_max_up",
        "frame_bytes_max_down",
        "frames_lost",
        "sim_speed",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["id"], "fig2c");
    assert_eq!(v["architecture"], "model-mediated");
    // 1.5 s simulated, in 1 ms ticks.
    assert!((v["sim_time"].as_f64().unwrap() - 1.5).abs() < 0.01, "{v}");

    let o = hil_sim(&["run", f.to_str().unwrap(), "--duration", "0.5"]);
    assert!(o.status.success());
    assert!(text(&o.stdout).contains("free_space_force_rms"));
}

#[test]
fn paper_writes_summary_report_csvs_and_plots() {
    let out = tmp("paper-out");
    let _ = std::fs::remove_dir_all(&out);
    let o = hil_sim(&[
        "paper",
        "--out",
        out.to_str().unwrap(),
        "--only",
        "fig2c,fig3b",
        "--duration",
        "2",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("Claims:"));

    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ids: Vec<&str> = summary
        .as_array()
        .expect("summary.json is an array")
        .iter()
        .map(|m| m["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, ["fig2c", "fig3b"]);

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("![fig2c](fig2c.png)"));
    assert!(
        report.contains("not held"),
        "missing scenarios make claims fail"
    );
    for id in ["fig2c", "fig3b"] {
        let csv = std::fs::read_to_string(out.join(format!("{id}.csv"))).unwrap();
        // Header plus one row per 1 ms tick of 2 s.
        let rows = csv.lines().count() - 1;
        assert!((1990..=2010).contains(&rows), "{id}: {rows} rows");
        let png = std::fs::read(out.join(format!("{id}.png"))).unwrap();
        assert_eq!(&png[..4], b"\x89PNG");
    }

    let o = hil_sim(&["paper", "--out", out.to_str().unwrap(), "--only", "nope"]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("fig2a"), "lists the known ids");
}

/// `hil-sim analyze --out` the folder of the log, whose `<id>.csv` would be
/// the log itself, is refused and the log left as it was; `--help` says
/// what it writes.
#[test]
fn analyze_never_overwrites_the_log_it_reads() {
    let log = tmp("run.csv");
    let bytes = format!(
        "{}\n",
        <slave_core::log::LogRow as slave_core::log::CsvRow>::csv_header()
    );
    std::fs::write(&log, &bytes).unwrap();
    let dir = log.parent().unwrap();
    let o = hil_sim(&[
        "analyze",
        log.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(e.contains("would overwrite the log"), "{e}");
    assert_eq!(std::fs::read_to_string(&log).unwrap(), bytes);

    let o = hil_sim(&["analyze", "--help"]);
    let h = text(&o.stdout);
    for word in ["metrics.json", "not_available", "master-site", "--config"] {
        assert!(h.contains(word), "analyze --help lacks {word}: {h}");
    }
}
