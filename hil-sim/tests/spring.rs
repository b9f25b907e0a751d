//! Beyond the paper (DESIGN.md section 11): the spring model estimated
//! online, chosen per contact and rendered by the real firmware, judged on
//! lockstep runs of the shipped scenarios with the metrics `hil-sim paper`
//! reports (`hil_sim::beyond` holds the bounds).

use std::sync::{Mutex, OnceLock};

use hil_sim::beyond::{
    AUTO_TOL, ENERGY_UPDATES_MAX, ESTIMATE_TOL, FELT_TOL_FIG3D, FELT_TOL_SOFT, FORCE_SCALE_TOL,
    OSC_RATIO_MAX, SOFT_IDS, SPRING_IDS,
};
use hil_sim::metrics::{compute, Metrics};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;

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

fn get(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("{what} has no samples"))
}

fn rel(v: f64, want: f64) -> f64 {
    (v / want - 1.0).abs()
}

#[test]
fn soft_object_at_150_ms_feels_its_own_stiffness_with_the_spring_model() {
    let m = metrics("fig3d-spring");
    let wall = metrics("fig3d");
    let k = get(m.true_stiffness, "true stiffness");
    let felt = get(m.felt_stiffness, "fig3d-spring felt_stiffness");
    let felt_wall = get(wall.felt_stiffness, "fig3d felt_stiffness");
    println!(
        "fig3d: felt {felt:.0} N/m with the spring, {felt_wall:.0} N/m with the wall, true {k:.0}"
    );
    assert!(rel(felt, k) <= FELT_TOL_FIG3D, "felt {felt} against {k}");
    // The wall model's staircase is what the spring removes.
    assert!(rel(felt, k) < rel(felt_wall, k));
}

#[test]
fn the_spring_model_does_not_ring_with_delay() {
    let at0 = get(
        metrics("fig3b-spring").contact_force_oscillation,
        "fig3b-spring oscillation",
    );
    let at150 = get(
        metrics("fig3d-spring").contact_force_oscillation,
        "fig3d-spring oscillation",
    );
    let wall150 = get(
        metrics("fig3d").contact_force_oscillation,
        "fig3d oscillation",
    );
    println!("oscillation: spring {at0:.3} N at 0 ms, {at150:.3} N at 150 ms; wall {wall150:.3} N at 150 ms");
    assert!(at150 <= OSC_RATIO_MAX * at0, "{at150} against {at0}");
}

#[test]
fn the_spring_model_at_150_ms_is_stable_with_one_to_one_forces_and_one_detection() {
    let m = metrics("fig3d-spring");
    let fs = get(m.force_scale, "fig3d-spring force_scale");
    assert!(m.stable, "{m:?}");
    assert!(rel(fs, 1.0) <= FORCE_SCALE_TOL, "force_scale {fs}");
    assert_eq!(m.detections, 1);
    assert_eq!(
        m.structure_changes, 1,
        "one change of structure, wall to spring"
    );
}

#[test]
fn soft_objects_are_estimated_within_half_a_second_and_felt_true() {
    for id in SOFT_IDS {
        let m = metrics(id);
        let k = get(m.true_stiffness, "true stiffness");
        let est = get(m.stiffness_estimate, "stiffness_estimate");
        let felt = get(m.felt_stiffness, "felt_stiffness");
        println!("{id}: true {k:.0}, estimate at 0.5 s {est:.0}, felt {felt:.0} N/m");
        assert!(
            rel(est, k) <= ESTIMATE_TOL,
            "{id}: estimate {est} against {k}"
        );
        assert!(
            rel(felt, k) <= FELT_TOL_SOFT,
            "{id}: felt {felt} against {k}"
        );
        assert!(m.stable, "{id} unstable");
    }
}

#[test]
fn auto_keeps_the_wall_on_a_hard_object_and_changes_nothing() {
    let auto = metrics("fig2d-auto");
    let wall = metrics("fig2d");
    assert_eq!(auto.structure_changes, 0);
    assert_eq!(auto.spring_rendered_time, 0.0);
    let pairs = hil_sim::beyond::paper_metric_values(&auto)
        .into_iter()
        .zip(hil_sim::beyond::paper_metric_values(&wall));
    for ((name, a), (_, w)) in pairs {
        let (a, w) = (get(a, name), get(w, name));
        let d = if w == 0.0 { a.abs() } else { rel(a, w) };
        assert!(d <= AUTO_TOL, "{name}: auto {a}, wall {w}");
    }
}

#[test]
fn continuous_spring_updates_do_little_work_on_the_hand() {
    for id in SPRING_IDS {
        let m = metrics(id);
        println!(
            "{id}: model_energy_updates {:.4} J, model_energy_jumps {:.4} J",
            m.model_energy_updates, m.model_energy_jumps
        );
        assert!(m.model_energy_updates <= ENERGY_UPDATES_MAX, "{id}: {m:?}");
    }
    // The wall model's continuous adjustment (eq. 2) on the soft object
    // does more: the staircase is work done by the model.
    let wall = metrics("fig3d").model_energy_updates;
    println!("fig3d (wall): model_energy_updates {wall:.4} J");
    assert!(wall > metrics("fig3d-spring").model_energy_updates);
}
