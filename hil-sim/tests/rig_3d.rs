//! The rig in 3-D: a scenario's surfaces and 3-D script drive the plants,
//! and the trace's y and z columns record them; the paper's one-axis runs
//! keep to the x axis.

use std::path::Path;

use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use hil_sim::trace::Sample;

fn shipped_3d(id: &str, seconds: f64) -> Vec<Sample> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/3d/{id}.toml"));
    let mut s = Scenario::load(path).expect("ships");
    s.cut_to(Some(seconds)).unwrap();
    run_lockstep(&s).expect("runs").samples
}

fn at(samples: &[Sample], t: f64) -> &Sample {
    samples
        .iter()
        .find(|p| p.t >= t)
        .expect("sampled until then")
}

#[test]
fn a_3d_script_moves_the_master_device_off_the_x_axis() {
    // wall30: the hand's target goes along the wall's inward normal, to
    // (43.3, 0, -25) mm at 0.9 s.
    let s = shipped_3d("wall30", 1.0);
    let p = at(&s, 0.9);
    assert!((p.x_hand_ref - 0.0433).abs() < 1e-4 && (p.x_hand_ref_z + 0.025).abs() < 1e-4);
    assert!(
        p.x_m_z < -0.01,
        "the device follows the hand down: {} m",
        p.x_m_z
    );
    assert!(p.x_m > 0.02, "and toward the wall: {} m", p.x_m);
    assert!(
        s.iter().all(|p| p.x_m_y.abs() < 1e-3),
        "nothing pulls it in y"
    );
    // The x axis enters the wall 30 mm / cos 30 deg from the start.
    let x_env = p.x_env.expect("the wall faces the approach along x");
    assert!(
        (x_env - 0.03 / 30f64.to_radians().cos()).abs() < 1e-4,
        "{x_env}"
    );
}

#[test]
fn a_surface_parallel_to_the_x_axis_has_no_x_env() {
    let s = shipped_3d("table-stroke", 0.2);
    assert!(s.iter().all(|p| p.x_env.is_none()));
}

#[test]
fn the_paper_runs_keep_to_the_x_axis() {
    let mut s = Scenario::builtin_by_id("fig2d")
        .expect("ships")
        .expect("parses");
    s.cut_to(Some(1.5)).unwrap();
    let samples = run_lockstep(&s).expect("runs").samples;
    assert!(samples.iter().any(|p| p.f_e > 1.0), "the wall is pressed");
    for p in &samples {
        // The master runs on its rail and the hand's script is on x.
        let master = [p.x_m_y, p.x_m_z, p.v_m_y, p.v_m_z, p.f_m_y, p.f_m_z];
        let hand = [p.x_hand_ref_y, p.x_hand_ref_z];
        assert!(master.iter().chain(&hand).all(|&c| c == 0.0), "t = {}", p.t);
        // The arm is free in 3-D; nothing pushes it off the axis.
        let arm = [p.x_s_y, p.x_s_z];
        assert!(arm.iter().all(|c| c.abs() < 1e-3), "t = {}: {arm:?}", p.t);
        assert_eq!(p.x_env, Some(0.03));
    }
}
