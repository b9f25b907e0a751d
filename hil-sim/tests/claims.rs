//! The paper's claims (DESIGN.md section 4, issue 5 item 7) as physics:
//! each test runs shipped scenarios in lockstep (real firmware, real host,
//! simulated plants) and checks the metrics of `hil_sim::metrics`, the same
//! numbers `hil-sim paper` reports.

use std::sync::OnceLock;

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

fn get(v: Option<f64>, what: &str) -> f64 {
    v.unwrap_or_else(|| panic!("{what} has no samples"))
}

#[test]
fn position_position_is_stable_but_the_operator_feels_the_arm_in_free_space() {
    let pp = metrics("fig2a");
    let mmt = metrics("fig2c");
    assert!(pp.stable, "position-position unstable: {pp:?}");
    let f_pp = get(pp.free_space_force_rms, "fig2a free_space_force_rms");
    let f_mmt = get(mmt.free_space_force_rms, "fig2c free_space_force_rms");
    // The 7 kg, 3 N-friction arm is felt: several newtons, against nothing
    // measurable under model mediation.
    assert!(
        f_pp > 1.0,
        "position-position free-space force only {f_pp} N"
    );
    assert!(
        f_pp > f_mmt + 1.0 && f_pp > 10.0 * f_mmt,
        "position-position {f_pp} N vs model-mediated {f_mmt} N"
    );
    let fs = get(pp.force_scale, "fig2a force_scale");
    assert!((fs - 1.0).abs() < 0.2, "position-position force scale {fs}");
}

#[test]
fn position_force_is_unstable_at_alpha_one_on_the_hard_object() {
    let m = metrics("fig2b-unstable");
    assert!(!m.stable, "alpha 1.0 stayed stable: {m:?}");
}

#[test]
fn position_force_is_stable_at_alpha_tenth_with_a_tenth_force_scale() {
    let m = metrics("fig2b");
    assert!(m.stable, "alpha 0.1 unstable: {m:?}");
    let fs = get(m.force_scale, "fig2b force_scale");
    assert!((fs - 0.1).abs() < 0.02, "force scale {fs}, want near 0.1");
}

#[test]
fn model_mediation_on_the_hard_object_is_stable_and_one_to_one_at_0_ms() {
    let m = metrics("fig2c");
    assert!(m.stable, "{m:?}");
    let fs = get(m.force_scale, "fig2c force_scale");
    assert!((fs - 1.0).abs() <= 0.10, "force scale {fs} at 0 ms");
    let f = get(m.free_space_force_rms, "fig2c free_space_force_rms");
    assert!(f < 0.3, "free-space force {f} N rms at 0 ms");
}

#[test]
fn model_mediation_on_the_hard_object_is_stable_and_one_to_one_at_150_ms() {
    let m = metrics("fig2d");
    assert!(m.stable, "{m:?}");
    assert!((m.round_trip_delay - 0.150).abs() < 1e-9);
    let fs = get(m.force_scale, "fig2d force_scale");
    assert!((fs - 1.0).abs() <= 0.15, "force scale {fs} at 150 ms");
    let f = get(m.free_space_force_rms, "fig2d free_space_force_rms");
    assert!(f < 0.3, "free-space force {f} N rms at 150 ms");
}

#[test]
fn every_contact_gives_exactly_one_detection_and_every_removal_one_jump() {
    for id in ["fig2c", "fig2d", "fig3a", "fig3b", "fig3c", "fig3d"] {
        let m = metrics(id);
        assert_eq!(m.contacts, 1, "{id}: scripted for one contact");
        assert_eq!(m.detections, m.contacts, "{id}: detections vs contacts");
        assert_eq!(
            m.removals, m.objects_removed,
            "{id}: removals vs objects removed"
        );
    }
    assert_eq!(metrics("fig2c").objects_removed, 1);
    assert_eq!(metrics("fig2d").objects_removed, 1);
}

#[test]
fn master_leads_slave_at_detection_and_more_with_delay() {
    let lead0 = metrics("fig2c").detection_lag[0];
    let lead150 = metrics("fig2d").detection_lag[0];
    assert!(lead0 > 0.0, "master lead at 0 ms: {lead0} m");
    assert!(
        lead150 > lead0 + 0.003,
        "lead at 150 ms {lead150} m vs 0 ms {lead0} m"
    );
}

#[test]
fn soft_object_is_clearly_worse_at_150_ms() {
    let m0 = metrics("fig3b");
    let m150 = metrics("fig3d");
    assert!(m0.stable && m150.stable);
    let o0 = get(m0.contact_force_oscillation, "fig3b oscillation");
    let o150 = get(m150.contact_force_oscillation, "fig3d oscillation");
    assert!(o150 >= 1.5 * o0, "oscillation {o150} N at 150 ms vs {o0} N");
    let k = get(m0.true_stiffness, "fig3b true stiffness");
    let k0 = get(m0.felt_stiffness, "fig3b felt stiffness");
    let k150 = get(m150.felt_stiffness, "fig3d felt stiffness");
    assert!(
        (k150 - k).abs() > (k0 - k).abs(),
        "felt {k150} N/m at 150 ms vs {k0} N/m at 0 ms (true {k})"
    );
}

#[test]
fn sliding_object_is_worse_at_150_ms() {
    let m0 = metrics("fig3a");
    let m150 = metrics("fig3c");
    assert!(m0.stable && m150.stable);
    let e0 = get(m0.contact_force_error_rms, "fig3a error");
    let e150 = get(m150.contact_force_error_rms, "fig3c error");
    let o0 = get(m0.contact_force_oscillation, "fig3a oscillation");
    let o150 = get(m150.contact_force_oscillation, "fig3c oscillation");
    assert!(
        e150 > e0 || o150 > o0,
        "error {e150} vs {e0} N, oscillation {o150} vs {o0} N"
    );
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
    // DESIGN.md section 3: with 0.2 N rms sensor noise and a light tool the
    // raw force chatters across the 1 N threshold and the jumps escalate
    // (measured: 2-3 detections over seeds 1-4); the 50 Hz low-pass keeps
    // them to one (checked above). That is the paper's plain threshold
    // detector (eq. 1); the default one also holds on the raw force, by its
    // hysteresis, noise margin and confirmation times.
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
