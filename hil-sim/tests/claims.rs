//! The paper's claims as physics: each test runs the shipped scenarios a
//! claim needs in lockstep (real firmware, real host, simulated plants) and
//! asserts the claim of `hil_sim::claims`, the very objects (bounds and
//! all) that `hil-sim paper` prints in `report.md`.

use std::sync::OnceLock;

use hil_sim::claims::{claims, Claim, MMT_IDS};
use hil_sim::metrics::{compute, Metrics};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;

/// Metrics of a shipped scenario, run once per test binary.
fn metrics(id: &str) -> &'static Metrics {
    static RUNS: [OnceLock<Metrics>; 9] = [const { OnceLock::new() }; 9];
    let builtin = Scenario::builtin();
    let i = builtin
        .iter()
        .position(|(b, _)| *b == id)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"));
    RUNS[i].get_or_init(|| {
        let s = Scenario::from_toml_str(builtin[i].1).expect("shipped scenario parses");
        let trace = run_lockstep(&s).expect("lockstep run");
        compute(&trace)
    })
}

/// Claim `key` judged on the runs of `ids` (the scenarios it needs; the
/// claims on other scenarios go unjudged); it must hold.
fn holds(key: &str, ids: &[&str]) {
    let results: Vec<(&str, Metrics)> = ids.iter().map(|id| (*id, metrics(id).clone())).collect();
    let all = claims(&results);
    let c: &Claim = all
        .iter()
        .find(|c| c.key == key)
        .unwrap_or_else(|| panic!("no claim {key}"));
    println!("{key}: {} -- {}", c.text, c.measured);
    assert!(c.held, "{key} not held: {} -- {}", c.text, c.measured);
}

#[test]
fn position_position_is_stable_but_the_operator_feels_the_arm_in_free_space() {
    holds("pp-stable", &["fig2a"]);
    holds("pp-feels-arm", &["fig2a", "fig2c"]);
}

#[test]
fn position_force_is_unstable_at_alpha_one_on_the_hard_object() {
    holds("pf-unstable-alpha1", &["fig2b-unstable"]);
}

#[test]
fn position_force_is_stable_at_alpha_tenth_with_a_tenth_force_scale() {
    holds("pf-stable-alpha0.1", &["fig2b"]);
}

#[test]
fn model_mediation_on_the_hard_object_is_stable_and_one_to_one() {
    holds("mmt-hard-stable", &["fig2c", "fig2d"]);
    holds("mmt-force-scale-0ms", &["fig2c"]);
    holds("mmt-force-scale-150ms", &["fig2d"]);
    holds("mmt-free-space", &["fig2c", "fig2d"]);
}

#[test]
fn every_contact_gives_exactly_one_detection_and_every_removal_one_jump() {
    holds("one-detection-per-contact", &MMT_IDS);
    holds("one-removal-per-removed-object", &MMT_IDS);
    // The scripts behind the claim: one contact each, and an object
    // removed in the hard-object runs.
    for id in MMT_IDS {
        assert_eq!(metrics(id).contacts, 1, "{id}: scripted for one contact");
    }
    assert_eq!(metrics("fig2c").objects_removed, 1);
    assert_eq!(metrics("fig2d").objects_removed, 1);
}

#[test]
fn master_leads_slave_at_detection_and_more_with_delay() {
    holds("master-leads-at-detection", &["fig2c", "fig2d"]);
}

#[test]
fn soft_object_is_clearly_worse_at_150_ms() {
    holds("soft-oscillation", &["fig3b", "fig3d"]);
    holds("soft-stiffness", &["fig3b", "fig3d"]);
}

#[test]
fn sliding_object_is_worse_at_150_ms() {
    holds("sliding-worse", &["fig3a", "fig3c"]);
}

#[test]
fn frames_fit_the_wire_budget_and_none_are_lost_on_a_clean_link() {
    for (id, _) in Scenario::builtin() {
        let m = metrics(id);
        assert!(m.frame_bytes_max_up <= protocol::MAX_PERIODIC_FRAME, "{id}");
        assert!(
            m.frame_bytes_max_down <= protocol::MAX_PERIODIC_FRAME,
            "{id}"
        );
        assert_eq!(m.frames_lost, 0, "{id}");
        assert_eq!(m.frames_bad, 0, "{id}");
        assert!(m.frames_up > 0 && m.frames_down > 0, "{id}");
    }
}

#[test]
fn without_the_force_low_pass_the_noisy_detector_escalates_at_150_ms() {
    // With 0.2 N rms sensor noise and a light tool the raw force chatters
    // across the 1 N threshold and the plain threshold detector of the
    // paper (eq. 1) jumps more than once per contact; the 50 Hz low-pass
    // keeps it to one (the claims above). The default detector also holds
    // on the raw force, by its hysteresis, noise margin and confirmation
    // times.
    let mut s = Scenario::builtin_by_id("fig2d")
        .expect("shipped")
        .expect("parses");
    s.controller.force_lpf = false;
    let robust = compute(&run_lockstep(&s).expect("run"));
    let c = &mut s.controller;
    (c.contact_release, c.contact_noise_sigmas, c.tool_mass) = (1.0, 0.0, 0.0);
    (c.removal_confirm_ms, c.redetect_confirm_ms) = (0.0, 0.0);
    let plain = compute(&run_lockstep(&s).expect("run"));
    assert_eq!(plain.contacts, 1);
    assert!(
        plain.detections >= 2,
        "raw-force plain detector gave {} detections for one contact",
        plain.detections
    );
    assert_eq!(
        (robust.detections, robust.removals),
        (1, 1),
        "raw force, default detector"
    );
}
