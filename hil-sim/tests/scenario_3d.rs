//! The scenario keys of surfaces in 3-D (`normal`, `point`, `mu`, 4-element
//! waypoints), the shipped 3-D scenarios and a sweep over a normal.

use std::path::Path;

use hil_sim::plant::{SurfaceKind, Vec3};
use hil_sim::scenario::{Scenario, ScenarioError};
use hil_sim::sweep::Sweep;
use slave_core::config::ModelChoice;

const MIN: &str = "id = \"t\"\nduration = 1.0\n";

fn with_env(entry: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(&format!("{MIN}[[environment]]\n{entry}"))
}

fn refusal(entry: &str) -> (String, String) {
    match with_env(entry) {
        Err(ScenarioError::Invalid { key, reason }) => (key, reason),
        other => panic!("expected an invalid value, got {other:?}"),
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() < 1e-12
}

#[test]
fn a_normal_of_any_length_is_normalised_and_defaults_to_minus_x() {
    let s = with_env("kind = \"wall\"\nnormal = [-2.0, 0.0, 2.0]\npoint = [0.03, 0.01, -0.02]\n")
        .expect("valid");
    let [surface] = s.surfaces()[..] else {
        panic!("one surface")
    };
    let h = 0.5f64.sqrt();
    assert!(close(surface.normal(), Vec3::new(-h, 0.0, h)));
    assert_eq!(surface.point_m, Vec3::new(0.03, 0.01, -0.02));
    assert_eq!(surface.mu, 0.0, "mu defaults to 0");
    assert_eq!(surface.kind, SurfaceKind::Wall);

    let s = with_env("kind = \"spring\"\nx = 0.03\nmu = 0.3\n").expect("valid");
    let surface = s.surfaces()[0];
    assert_eq!(surface.normal(), Vec3::new(-1.0, 0.0, 0.0));
    assert_eq!((surface.mu, surface.kind), (0.3, SurfaceKind::Spring));
}

#[test]
fn x_is_shorthand_for_a_point_on_the_x_axis() {
    let short = with_env("kind = \"wall\"\nx = 0.03\nremoved_at = 2.0\n").expect("valid");
    let long =
        with_env("kind = \"wall\"\npoint = [0.03, 0.0, 0.0]\nremoved_at = 2.0\n").expect("valid");
    assert_eq!(short.surfaces(), long.surfaces());
    assert_eq!(short.surfaces()[0].removed_at_s, Some(2.0));
}

#[test]
fn bad_surface_keys_are_refused_by_name() {
    let (key, reason) = refusal("kind = \"wall\"\nx = 0.03\npoint = [0.03, 0.0, 0.0]\n");
    assert_eq!(key, "environment[0].point");
    assert!(reason.contains("not both"), "{reason}");
    let (key, reason) = refusal("kind = \"wall\"\nnormal = [0.0, 0.0, 0.0]\nx = 0.03\n");
    assert_eq!(key, "environment[0].normal");
    assert!(reason.contains("zero"), "{reason}");
    let (key, _) = refusal("kind = \"wall\"\nnormal = [0.0, 0.0, 1.0]\n");
    assert_eq!(key, "environment[0].x", "a surface needs a place");
    let (key, _) = refusal("kind = \"sliding\"\nx = 0.03\nmu = -0.1\n");
    assert_eq!(key, "environment[0].mu");
    let (key, _) = refusal("kind = \"wall\"\npoint = [0.0, 2.0, 0.0]\n");
    assert_eq!(key, "environment[0].point");
}

#[test]
fn waypoints_have_two_or_four_elements() {
    let s = Scenario::from_toml_str(&format!(
        "{MIN}[operator]\nsmooth = false\ntrajectory = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.02, -0.01, 0.03], [2.0, 0.04]]\n"
    ))
    .expect("valid");
    let hand = s.operator.hand();
    assert!(close(hand.target(0.5), Vec3::new(0.01, -0.005, 0.015)));
    assert_eq!(
        hand.target(2.5),
        Vec3::along_x(0.04),
        "[t, x] holds y = z = 0"
    );
    let e = Scenario::from_toml_str(&format!(
        "{MIN}[operator]\ntrajectory = [[0.0, 0.0], [1.0, 0.01, 0.02]]\n"
    ));
    assert!(
        matches!(&e, Err(ScenarioError::Invalid { key, reason })
            if key == "operator.trajectory[1]" && reason.contains("[t, x, y, z]")),
        "{e:?}"
    );
    let e = Scenario::from_toml_str(&format!(
        "{MIN}[operator]\nforce = [[0.0, 0.0, 0.0, 2000.0]]\n"
    ));
    assert!(
        matches!(&e, Err(ScenarioError::Invalid { key, .. }) if key == "operator.force[0]"),
        "{e:?}"
    );
}

fn scenarios_3d() -> Vec<(String, Scenario)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/3d");
    let mut out: Vec<_> = std::fs::read_dir(&dir)
        .expect("scenarios/3d")
        .map(|e| e.expect("entry").path())
        .map(|p| {
            let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
            (p.file_stem().unwrap().to_string_lossy().into_owned(), s)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn shipped_3d_scenarios_parse_begin_out_of_contact_and_cover_each_delay() {
    let all = scenarios_3d();
    for (stem, s) in &all {
        assert_eq!(&s.id, stem);
        let start = s.operator.hand().target(0.0);
        for surface in s.surfaces() {
            assert!(surface.depth_m(start) < 0.0, "{stem} starts in contact");
        }
    }
    let delays = |base: &str| {
        let mut d: Vec<f64> = all
            .iter()
            .filter(|(id, _)| {
                id == base || id.strip_prefix(base).is_some_and(|r| r.ends_with("ms"))
            })
            .map(|(_, s)| s.round_trip_delay() * 1e3)
            .collect();
        d.sort_by(f64::total_cmp);
        d
    };
    for base in [
        "wall30",
        "wall60",
        "table-stroke",
        "box-top-removed",
        "soft-tilted-spring",
    ] {
        assert_eq!(delays(base), [0.0, 150.0], "{base}");
    }
    assert_eq!(delays("corner"), [0.0, 150.0, 500.0]);
}

#[test]
fn shipped_3d_scenarios_are_what_their_names_say() {
    let all = scenarios_3d();
    let get = |id: &str| &all.iter().find(|(i, _)| i == id).expect(id).1;
    let angle_from_x = |id: &str| {
        let n = get(id).surfaces()[0].normal();
        (-n.x).acos().to_degrees()
    };
    assert!((angle_from_x("wall30") - 30.0).abs() < 1e-4);
    assert!((angle_from_x("wall60") - 60.0).abs() < 1e-4);
    let table = get("table-stroke").surfaces()[0];
    assert_eq!((table.normal(), table.mu), (Vec3::new(0.0, 0.0, 1.0), 0.3));
    let hand = get("table-stroke").operator.hand();
    let stroke = (hand.target(4.5) - hand.target(2.5)).norm();
    assert!((stroke - 0.10).abs() < 1e-12, "a 10 cm stroke: {stroke}");
    assert_eq!(get("corner").surfaces().len(), 2);
    assert!(get("box-top-removed").surfaces()[0].removed_at_s.is_some());
    let soft = get("soft-tilted-spring");
    assert_eq!(soft.surfaces()[0].kind, SurfaceKind::Spring);
    assert_eq!(soft.controller.model, ModelChoice::Spring);
}

#[test]
fn a_sweep_sets_a_normal_and_the_orientation_sweep_spans_0_to_75_deg() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/sweeps");
    let text = "base = \"../fig2d.toml\"\n[[axis]]\nkey = \"environment.0.normal\"\nvalues = [[-1.0, 0.0, 1.0]]\n";
    let sweep = Sweep::from_toml_str("t", text, &dir).expect("a normal is a sweep value");
    let n = sweep.points[0].scenario.surfaces()[0].normal();
    let h = 0.5f64.sqrt();
    assert!(close(n, Vec3::new(-h, 0.0, h)), "{n:?}");

    let sweep = Sweep::load(&dir.join("envelope-orientation-delay.toml")).expect("loads");
    let angles: Vec<f64> = sweep
        .points
        .iter()
        .filter(|p| p.index[1] == 0)
        .map(|p| (-p.scenario.surfaces()[0].normal().x).acos().to_degrees())
        .collect();
    assert_eq!(angles.len(), 6);
    assert!(
        angles[0].abs() < 1e-6 && (angles[5] - 75.0).abs() < 1e-4,
        "{angles:?}"
    );
    let delays: Vec<f64> = sweep
        .points
        .iter()
        .filter(|p| p.index[0] == 0)
        .map(|p| p.scenario.round_trip_delay() * 1e3)
        .collect();
    assert_eq!(delays.first(), Some(&0.0));
    assert_eq!(delays.last(), Some(&1000.0));
}

#[test]
fn the_paper_scenarios_are_on_the_x_axis_and_the_3d_ones_are_not() {
    let shipped = Scenario::builtin()
        .into_iter()
        .chain(Scenario::beyond().into_iter().map(|(i, t, _)| (i, t)));
    for (id, text) in shipped {
        let s = Scenario::from_toml_str(text).expect(id);
        assert!(s.on_x_axis(), "{id}");
    }
    for (id, s) in scenarios_3d() {
        assert!(!s.on_x_axis(), "{id}");
    }
}
