//! Helpers shared by the test binaries that run on the wall clock (every
//! real-time run against `mmt-host`). Their runs are `#[ignore]`d in the
//! default suite and run as their own step:
//! `cargo test --release -p hil-sim --test realtime --test two_site --test analyze -- --ignored`.

use std::path::PathBuf;
use std::process::Command;

use hil_sim::metrics::Metrics;
use hil_sim::realtime::{compare, find_host_bin, RealtimeScenario};

/// The `mmt-host` binary next to the test binary, built if missing.
pub fn host_bin() -> PathBuf {
    if let Ok(p) = find_host_bin() {
        return p;
    }
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.args(["build", "-p", "host", "--bin", "mmt-host"])
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if !cfg!(debug_assertions) {
        cmd.arg("--release");
    }
    let st = cmd.status().expect("running cargo to build mmt-host");
    assert!(st.success(), "cargo build -p host --bin mmt-host failed");
    find_host_bin().expect("mmt-host after building it")
}

/// A shipped real-time scenario, cut to at most `duration` s.
pub fn scenario(id: &str, duration: f64) -> RealtimeScenario {
    let text = RealtimeScenario::builtin()
        .into_iter()
        .find(|(i, _)| *i == id)
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"));
    let mut rs = RealtimeScenario::from_toml_str(text).expect("shipped scenario parses");
    rs.scenario.duration = rs.scenario.duration.min(duration);
    rs
}

/// Print the rows of the real-time comparison of `a` against `b` that do
/// not hold: how far a wall-clock run strays depends on the machine's
/// load, so the suites that run on the wall clock report it and assert
/// only what load cannot change.
pub fn print_comparison(what: &str, a: &Metrics, b: &Metrics) {
    let rows = compare(a, b);
    let held = rows.iter().filter(|r| r.held).count();
    eprintln!("{what}: {held} of {} metrics agree", rows.len());
    for r in rows.iter().filter(|r| !r.held) {
        eprintln!("{what}: differs: {r:?}");
    }
}
