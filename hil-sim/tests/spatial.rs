//! The three-axis targets as physics: each test runs shipped 3-D scenarios
//! in lockstep (real firmware, real host, simulated plants) and asserts the
//! targets of `hil_sim::spatial_report`, the objects `hil-sim paper` prints
//! in its "Three axes" section.

use std::sync::OnceLock;

use hil_sim::metrics::spatial::{along_normal, angle_deg, normal_error_deg};
use hil_sim::metrics::{compute, Metrics};
use hil_sim::runner::run_lockstep;
use hil_sim::scenario::Scenario;
use hil_sim::spatial_report::targets;
use hil_sim::trace::{Sample, Trace, TrueSurface};

/// Metrics of a shipped scenario (3-D or the paper's), run once per id.
fn metrics(id: &str) -> &'static Metrics {
    static RUNS: OnceLock<std::sync::Mutex<Vec<(String, &'static Metrics)>>> = OnceLock::new();
    let runs = RUNS.get_or_init(Default::default);
    if let Some((_, m)) = runs.lock().unwrap().iter().find(|(i, _)| i == id) {
        return m;
    }
    let s = Scenario::builtin_by_id(id)
        .unwrap_or_else(|| panic!("no shipped scenario {id}"))
        .expect("shipped scenario parses");
    let m: &'static Metrics = Box::leak(Box::new(compute(&run_lockstep(&s).expect("lockstep"))));
    runs.lock().unwrap().push((id.to_string(), m));
    m
}

/// Target `key` judged on the runs of `ids`; it must hold.
fn holds(key: &str, ids: &[&str]) {
    let results: Vec<(&str, Metrics)> = ids.iter().map(|id| (*id, metrics(id).clone())).collect();
    let all = targets(&results);
    let c = all
        .iter()
        .find(|c| c.key == key)
        .unwrap_or_else(|| panic!("no target {key}"));
    println!("{key}: {} -- {}", c.text, c.measured);
    assert!(c.held, "{key} not held: {} -- {}", c.text, c.measured);
}

/// Tilted walls at 30 and 60 deg, a box top removed while pressed and a
/// soft tilted spring: one surface each, felt as the paper's wall is along
/// `x` (or as the spring's `k`), its normal within 5 deg.
#[test]
fn tilted_surfaces_feel_like_the_paper_wall_along_their_normal() {
    let ids = [
        "wall30",
        "wall60",
        "box-top-removed",
        "soft-tilted-spring",
        "fig2c",
    ];
    for key in [
        "3d-stable",
        "3d-one-detection-per-surface",
        "3d-normal-error",
        "3d-felt-stiffness",
        "3d-force-scale",
        "3d-free-space",
        "3d-energy-jumps",
    ] {
        holds(key, &ids);
    }
}

fn sample(t: f64, x: [f64; 3], f: [f64; 3]) -> Sample {
    Sample {
        t,
        x_m: x[0],
        x_m_y: x[1],
        x_m_z: x[2],
        f_m: f[0],
        f_m_y: f[1],
        f_m_z: f[2],
        ..Sample::default()
    }
}

/// Seen along `-x`, a trace is itself: the paper's axis is that normal.
#[test]
fn along_minus_x_the_trace_is_the_one_axis_trace() {
    let t = Trace {
        samples: vec![sample(0.0, [0.01, 0.02, -0.03], [-1.5, 0.2, 0.3])],
        ..Trace::default()
    };
    let a = along_normal(&t, [-1.0, 0.0, 0.0]);
    assert_eq!(a.samples[0].x_m, 0.01);
    assert_eq!(a.samples[0].f_m, -1.5);
}

/// A point 2 mm inside a surface tilted 30 deg from `-x` is 2 mm deep
/// along its normal, and the push of its wall is along that normal.
#[test]
fn along_a_tilted_normal_depth_and_force_are_the_components_into_it() {
    let n = [-(30f64.to_radians().cos()), 0.0, 30f64.to_radians().sin()];
    let x = [-n[0] * 0.002, 0.0, -n[2] * 0.002];
    let f = [n[0] * 5.0, 0.0, n[2] * 5.0];
    let t = Trace {
        samples: vec![sample(0.0, x, f)],
        ..Trace::default()
    };
    let a = along_normal(&t, n);
    assert!((a.samples[0].x_m - 0.002).abs() < 1e-12);
    assert!(
        (a.samples[0].f_m + 5.0).abs() < 1e-12,
        "pushes out: {}",
        a.samples[0].f_m
    );
}

/// The normal error counts from 0.5 s after the slot took its surface and
/// against the nearest true surface.
#[test]
fn normal_error_is_judged_after_the_estimate_settles() {
    let truth = TrueSurface {
        normal: [0.0, 0.0, 1.0],
        point: [0.0, 0.0, -0.03],
        removed_at: None,
        stiffness: None,
    };
    let tilt = |deg: f64| [deg.to_radians().sin(), 0.0, deg.to_radians().cos()];
    let mut samples = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        let mut p = Sample {
            t,
            ..Sample::default()
        };
        // 20 deg off at first, 3 deg once settled.
        let n = if t < 0.4 { tilt(20.0) } else { tilt(3.0) };
        p.set_estimated_surfaces([Some((n, -0.03)), None, None]);
        samples.push(p);
    }
    let mut trace = Trace {
        samples,
        ..Trace::default()
    };
    trace.info.surfaces = vec![truth];
    let e = normal_error_deg(&trace).expect("judged");
    assert!((e - 3.0).abs() < 1e-9, "{e}");
    assert!((angle_deg(tilt(3.0), truth.normal) - 3.0).abs() < 1e-9);
}
