//! Beyond the paper: the spring model estimated online, chosen per
//! contact and rendered by the real firmware, judged on lockstep runs of
//! the shipped scenarios. Each test asserts the targets of
//! `hil_sim::spring_report`, the objects `hil-sim paper` prints, and what
//! the wall-only twins show beside them.

use std::sync::{Mutex, OnceLock};

use hil_sim::claims::Claim;
use hil_sim::metrics::{compute, Metrics};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use hil_sim::spring_report::{targets, SOFT_IDS, SPRING_IDS};

/// Metrics of a shipped scenario (paper or beyond), run once per binary.
fn metrics(id: &str) -> Metrics {
    static RUNS: OnceLock<Mutex<Vec<(String, Metrics)>>> = OnceLock::new();
    let runs = RUNS.get_or_init(|| Mutex::new(Vec::new()));
    if let Some((_, m)) = runs.lock().unwrap().iter().find(|(i, _)| i == id) {
        return m.clone();
    }
    let s = Scenario::builtin_by_id(id)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"))
        .expect("shipped scenario parses");
    let m = compute(&run_lockstep(&s).expect("lockstep run"));
    runs.lock().unwrap().push((id.to_string(), m.clone()));
    m
}

/// Target `key` judged on the runs of `ids` (those it needs); it must hold.
fn holds(key: &str, ids: &[&str]) {
    let results: Vec<(&str, Metrics)> = ids.iter().map(|id| (*id, metrics(id))).collect();
    let all = targets(&results);
    let c: &Claim = all
        .iter()
        .find(|c| c.key == key)
        .unwrap_or_else(|| panic!("no target {key}"));
    println!("{key}: {} -- {}", c.text, c.measured);
    assert!(c.held, "{key} not held: {} -- {}", c.text, c.measured);
}

fn get(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("{what} has no samples"))
}

fn rel(v: f64, want: f64) -> f64 {
    (v / want - 1.0).abs()
}

#[test]
fn soft_object_at_150_ms_feels_its_own_stiffness_with_the_spring_model() {
    holds("spring-fig3d-stiffness", &["fig3d-spring"]);
    // The wall model's staircase is what the spring removes.
    let m = metrics("fig3d-spring");
    let k = get(m.true_stiffness, "true stiffness");
    let felt = get(m.felt_stiffness, "fig3d-spring felt_stiffness");
    let felt_wall = get(metrics("fig3d").felt_stiffness, "fig3d felt_stiffness");
    println!(
        "fig3d: felt {felt:.0} N/m with the spring, {felt_wall:.0} N/m with the wall, true {k:.0}"
    );
    assert!(rel(felt, k) < rel(felt_wall, k));
}

#[test]
fn the_spring_model_does_not_ring_with_delay() {
    holds(
        "spring-fig3d-oscillation",
        &["fig3b-spring", "fig3d-spring"],
    );
}

#[test]
fn the_spring_model_at_150_ms_is_stable_with_one_to_one_forces_and_one_detection() {
    holds("spring-fig3d-scale", &["fig3d-spring"]);
    assert_eq!(
        metrics("fig3d-spring").structure_changes,
        1,
        "one change of structure, wall to spring"
    );
}

#[test]
fn soft_objects_are_estimated_within_half_a_second_and_felt_true() {
    holds("spring-soft-estimate", &SOFT_IDS);
    holds("spring-soft-felt", &SOFT_IDS);
    for id in SOFT_IDS {
        assert!(metrics(id).stable, "{id} unstable");
    }
}

#[test]
fn auto_keeps_the_wall_on_a_hard_object_and_changes_nothing() {
    holds("auto-wall-chosen", &["fig2d-auto"]);
    holds("auto-matches-fig2d", &["fig2d-auto", "fig2d"]);
}

#[test]
fn continuous_spring_updates_do_little_work_on_the_hand() {
    holds("spring-energy-updates", &SPRING_IDS);
    // The wall model's continuous adjustment (eq. 2) on the soft object
    // does more: the staircase is work done by the model.
    let wall = metrics("fig3d").model_energy_updates;
    println!("fig3d (wall): model_energy_updates {wall:.4} J");
    assert!(wall > metrics("fig3d-spring").model_energy_updates);
}
