//! `hil-sim run --mcap`: the recording read back with the `mcap` crate
//! (through the host's reader) has a schema on every channel, one message
//! per tick on each signal topic, one per jump on `/jumps`, and the values
//! of the CSV written beside it.

use std::path::PathBuf;

use hil_sim::scenario::Scenario;
use hil_sim::trace::Sample;

mod cli_common;
use cli_common::{hil_sim, text};

/// The samples as CSV text: equal text is equal values, NaN included.
fn csv_text(samples: &[Sample]) -> String {
    let mut out = Vec::new();
    hil_sim::csv::write(&mut out, samples).unwrap();
    String::from_utf8(out).unwrap()
}

#[test]
fn run_records_every_tick_on_typed_channels_equal_to_its_csv() {
    let dir = cli_common::tmp_in("mcap-tests", "run");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (id, toml) = Scenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == "fig2c")
        .unwrap();
    let scenario = dir.join(format!("{id}.toml"));
    std::fs::write(&scenario, toml).unwrap();
    let mcap: PathBuf = dir.join("run.mcap");
    let o = hil_sim(&[
        "run",
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--mcap",
        mcap.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));

    let csv = std::fs::File::open(dir.join(format!("{id}.csv"))).unwrap();
    let from_csv = hil_sim::csv::read(csv).unwrap();
    let ticks = from_csv.len() as u64;
    assert!(ticks >= 9000, "{ticks} ticks in 9.5 s");
    let from_mcap = hil_sim::recording::read_file(&mcap).unwrap();
    assert_eq!(csv_text(&from_mcap), csv_text(&from_csv));

    let channels = host::mcap::channels(&mcap).unwrap();
    let topics: Vec<&str> = channels.iter().map(|c| c.topic.as_str()).collect();
    for t in ["/master", "/slave", "/task", "/model", "/jumps"] {
        assert!(topics.contains(&t), "{t} missing from {topics:?}");
    }
    let jumps = from_csv
        .windows(2)
        .filter(|w| {
            (w[0].detections, w[0].removals, w[0].structure_changes)
                != (w[1].detections, w[1].removals, w[1].structure_changes)
        })
        .count() as u64;
    assert!(jumps >= 2, "fig2c makes contact and leaves it");
    for c in &channels {
        assert_eq!(c.schema_encoding.as_deref(), Some("jsonschema"), "{c:?}");
        assert!(c.schema_name.is_some(), "{c:?}");
        assert_eq!(c.message_encoding, "json");
        let want = if c.topic == "/jumps" { jumps } else { ticks };
        assert_eq!(c.messages, want, "{}", c.topic);
    }
    let _ = std::fs::remove_dir_all(dir);
}
