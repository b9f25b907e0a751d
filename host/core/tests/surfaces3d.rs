//! The slave's estimator and executor in 3-D, on a kinematic arm touching
//! stiff frictionless half-spaces: a tilted wall, a corner of a table and a
//! wall, a fourth surface in place of the oldest, and hybrid execution on
//! a table.

use slave_core::config::{Config, NormalSource};
use slave_core::estimator::{Jump, ModelEstimator};
use slave_core::model::Model3;
use slave_core::slave::{MasterSample3, Mode, SlaveCore, SlaveInput3, NOMINAL_DT};
use slave_core::vec3::Vec3;

/// Stiffness of the surfaces, N/m.
const K_SURFACE: f64 = 20_000.0;

/// A half-space: outward unit normal and a point on it.
struct Plane(Vec3, Vec3);

/// The tool's push on the environment at `x`: each plane it is inside of
/// pushes back along its normal.
fn push(planes: &[Plane], x: Vec3) -> Vec3 {
    planes.iter().fold(Vec3::ZERO, |f, Plane(n, p)| {
        let depth = -n.dot(x - *p);
        if depth > 0.0 {
            f - *n * (K_SURFACE * depth)
        } else {
            f
        }
    })
}

fn estimated() -> Config {
    Config {
        surface_normals: NormalSource::Estimated,
        tool_mass: 0.0,
        ..Config::default()
    }
}

/// Runs the estimator along `path(t)` (s -> m) for `t_end` s; every jump.
fn run(
    est: &mut ModelEstimator,
    planes: &[Plane],
    path: impl Fn(f64) -> Vec3,
    t_end: f64,
) -> Vec<(usize, Jump)> {
    let mut jumps = Vec::new();
    let n = (t_end / NOMINAL_DT) as usize;
    for k in 0..n {
        let t = k as f64 * NOMINAL_DT;
        let x = path(t);
        let v = (path(t + NOMINAL_DT) - x) / NOMINAL_DT;
        let e = est.step(t, NOMINAL_DT, (x, v), push(planes, x));
        for (slot, j) in e.jumps.iter().enumerate() {
            if let Some(j) = j {
                jumps.push((slot, *j));
            }
        }
    }
    jumps
}

fn lerp(a: Vec3, b: Vec3, u: f64) -> Vec3 {
    a + (b - a) * u.clamp(0.0, 1.0)
}

fn normal_error_deg(model: &Model3, slot: usize, truth: Vec3) -> f64 {
    let s = model.slots[slot].surface.expect("a surface");
    s.normal.angle_to(truth).to_degrees()
}

#[test]
fn a_wall_tilted_30_degrees_is_one_surface_with_its_normal_and_offset() {
    let a = 30f64.to_radians();
    let n = Vec3::new(-a.cos(), 0.0, a.sin());
    let p = Vec3::new(0.05, 0.0, 0.0);
    let planes = [Plane(n, p)];
    let mut est = ModelEstimator::new(&estimated());
    // Straight in along -n from 2 cm in front to 2 mm deep, then held.
    let start = p + n * 0.02;
    let jumps = run(
        &mut est,
        &planes,
        |t| lerp(start, p - n * 0.002, t / 0.5),
        1.0,
    );
    assert_eq!(jumps, vec![(0, Jump::Detection)]);
    let model = est.model();
    assert!(normal_error_deg(&model, 0, n) < 1.0);
    let s = model.slots[0].surface.unwrap();
    // Eq. 2 along the normal: the boundary follows the arm 2 mm deep.
    assert!((s.offset_m - n.dot(p - n * 0.002)).abs() < 1e-4, "{s:?}");
    assert_eq!(model.slots[0].epoch, 1);
}

#[test]
fn a_corner_is_two_surfaces_each_in_its_slot_and_leaving_removes_neither_early() {
    let table = Plane(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO);
    let wall = Plane(Vec3::MINUS_X, Vec3::new(0.05, 0.0, 0.0));
    let planes = [table, wall];
    let mut est = ModelEstimator::new(&estimated());
    // Down onto the table, along it into the wall, pressed into the corner.
    let (a, b, c) = (
        Vec3::new(0.0, 0.0, 0.01),
        Vec3::new(0.0, 0.0, -0.0005),
        Vec3::new(0.0505, 0.0, -0.0005),
    );
    let path = |t: f64| {
        if t < 0.5 {
            lerp(a, b, t / 0.5)
        } else {
            lerp(b, c, (t - 0.5) / 1.0)
        }
    };
    let jumps = run(&mut est, &planes, path, 2.0);
    assert_eq!(jumps, vec![(0, Jump::Detection), (1, Jump::Detection)]);
    let model = est.model();
    assert!(normal_error_deg(&model, 0, Vec3::new(0.0, 0.0, 1.0)) < 1.0);
    assert!(normal_error_deg(&model, 1, Vec3::MINUS_X) < 1.0);
}

#[test]
fn a_fourth_surface_takes_the_slot_of_the_oldest_one_not_in_contact() {
    // Four walls in turn, facing -x, +y, -y and +z, each touched and left
    // (moved back, not beyond it, so none is removed).
    let normals = [
        Vec3::MINUS_X,
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let mut est = ModelEstimator::new(&estimated());
    let mut all = Vec::new();
    for n in normals {
        let p = -n * 0.05;
        let planes = [Plane(n, p)];
        let (front, deep) = (p + n * 0.01, p - n * 0.001);
        let path = |t: f64| {
            if t < 0.3 {
                lerp(front, deep, t / 0.3)
            } else {
                lerp(deep, front, (t - 0.3) / 0.3)
            }
        };
        all.extend(run(&mut est, &planes, path, 0.7));
    }
    let detections: Vec<usize> = all
        .iter()
        .filter(|(_, j)| *j == Jump::Detection)
        .map(|(slot, _)| *slot)
        .collect();
    assert_eq!(detections, vec![0, 1, 2, 0]);
    let model = est.model();
    assert!(normal_error_deg(&model, 0, normals[3]) < 1.0);
    assert_eq!(model.slots.map(|s| s.epoch), [2, 1, 1]);
}

#[test]
fn on_a_table_the_normal_is_under_force_control_and_the_tangents_under_position() {
    let mut core = SlaveCore::new(&estimated());
    let table = [Plane(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO)];
    let mut last = None;
    for k in 0..1500 {
        let t = k as f64 * NOMINAL_DT;
        // The arm pressed 0.4 mm into the table; the task 2 cm along x, its
        // force 5 N into the table once the model has it.
        let x = Vec3::new(0.0, 0.0, -0.0004);
        let master = MasterSample3 {
            x_task: Vec3::new(0.02, 0.0, 0.0),
            f_task: Vec3::new(0.0, 0.0, if t > 0.2 { -5.0 } else { 0.0 }),
            ..MasterSample3::default()
        };
        last = Some(core.step3(&SlaveInput3 {
            t,
            dt: NOMINAL_DT,
            master: Some(master),
            x_s: x,
            v_s: Vec3::ZERO,
            f_sensor: push(&table, x),
        }));
    }
    let out = last.unwrap();
    assert_eq!(out.mode, Mode::Force);
    assert_eq!(out.force_slots, [true, false, false]);
    // Along x the position law: Kp_s 2000 N/m times 2 cm.
    assert!((out.f_cmd3.x() - 40.0).abs() < 1e-6, "{:?}", out.f_cmd3);
    // Along the normal the natural admittance toward 5 N from the 8 N the
    // sensor reads, M_s = m_d, at rest: F_task - 3 N of friction
    // compensation, 3 tanh((5 - 8) / 0.5).
    let expected = 5.0 + 3.0 * (-6f64).tanh();
    assert!(
        (-out.f_cmd3.0[2] - expected).abs() < 1e-6,
        "{:?}",
        out.f_cmd3
    );
    assert_eq!(out.f_cmd3.0[1], 0.0);
}

/// Largest per-tick change of the command vector while a corner's wall
/// comes under force control (the task reaching it while the table is
/// under force control already), with the hand-over over `t_switch` s.
fn corner_switch_step(t_switch: f64) -> (f64, usize) {
    let cfg = Config {
        t_switch,
        ..estimated()
    };
    let mut core = SlaveCore::new(&cfg);
    let planes = [
        Plane(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO),
        Plane(Vec3::MINUS_X, Vec3::new(0.05, 0.0, 0.0)),
    ];
    let (mut prev, mut worst, mut switches, mut was) = (None, 0.0f64, 0, [false; 3]);
    for k in 0..3000 {
        let t = k as f64 * NOMINAL_DT;
        // On the table from the start, slid into the wall by 0.6 s.
        let x = Vec3::new(lerp_1(0.04, 0.0504, (t - 0.3) / 0.3), 0.0, -0.0004);
        // The task presses 5 N on the table and approaches the wall from
        // 2 cm, reaching it at 2.5 s.
        let master = MasterSample3 {
            x_task: Vec3::new(lerp_1(0.03, 0.05, (t - 0.5) / 2.0), 0.0, 0.0),
            f_task: Vec3::new(0.0, 0.0, -5.0),
            ..MasterSample3::default()
        };
        let out = core.step3(&SlaveInput3 {
            t,
            dt: NOMINAL_DT,
            master: Some(master),
            x_s: x,
            v_s: Vec3::ZERO,
            f_sensor: push(&planes, x),
        });
        if t > 1.0 {
            if let Some(p) = prev {
                worst = worst.max((out.f_cmd3 - p).norm());
            }
            switches += usize::from(out.force_slots != was);
        }
        (prev, was) = (Some(out.f_cmd3), out.force_slots);
    }
    (worst, switches)
}

fn lerp_1(a: f64, b: f64, u: f64) -> f64 {
    a + (b - a) * u.clamp(0.0, 1.0)
}

#[test]
fn a_second_surface_coming_under_force_control_does_not_step_the_command() {
    let (smooth, switches) = corner_switch_step(Config::default().t_switch);
    let (hard, _) = corner_switch_step(1e-6);
    println!("largest step {smooth:.3} N bumpless, {hard:.3} N switched hard");
    assert_eq!(
        switches, 1,
        "the wall joins the table under force control once"
    );
    assert!(smooth < 1.0, "{smooth} N");
    assert!(hard > 3.0 * smooth, "{hard} N");
}

#[test]
fn a_stroke_on_a_table_that_sank_keeps_the_normal() {
    // A stroke along a table, the tool lifted, the table 2.5 mm lower (within
    // `dx0`: the same surface, followed by eq. 2), then a stroke back 12 mm
    // beside the first. The points of both strokes would span a plane
    // tilted 12 deg across the step.
    let up = Vec3::new(0.0, 0.0, 1.0);
    let first = |t: f64| {
        let (a, b) = (Vec3::new(0.0, 0.0, 0.01), Vec3::new(0.0, 0.0, -0.0005));
        let c = Vec3::new(0.04, 0.0, -0.0005);
        match t {
            t if t < 0.3 => lerp(a, b, t / 0.3),
            t if t < 0.7 => lerp(b, c, (t - 0.3) / 0.4),
            t => lerp(c, c + up * 0.0105, (t - 0.7) / 0.2),
        }
    };
    let second = |t: f64| {
        let a = Vec3::new(0.04, 0.012, 0.01);
        let b = Vec3::new(0.04, 0.012, -0.003);
        let c = Vec3::new(0.0, 0.012, -0.003);
        match t {
            t if t < 0.3 => lerp(a, b, t / 0.3),
            t => lerp(b, c, (t - 0.3) / 0.4),
        }
    };
    let mut est = ModelEstimator::new(&estimated());
    let (mut jumps, mut worst) = (Vec::new(), 0.0f64);
    for k in 0..1800 {
        let t = k as f64 * NOMINAL_DT;
        let (x, x_next, table) = if t < 1.0 {
            (first(t), first(t + NOMINAL_DT), Plane(up, Vec3::ZERO))
        } else {
            let u = t - 1.0;
            let sunk = Plane(up, Vec3::new(0.0, 0.0, -0.0025));
            (second(u), second(u + NOMINAL_DT), sunk)
        };
        let v = (x_next - x) / NOMINAL_DT;
        let e = est.step(t, NOMINAL_DT, (x, v), push(&[table], x));
        jumps.extend(
            e.jumps
                .iter()
                .enumerate()
                .filter_map(|(s, j)| j.map(|j| (s, j))),
        );
        if let Some(s) = e.model.slots[0].surface {
            worst = worst.max(s.normal.angle_to(up).to_degrees());
        }
    }
    assert_eq!(jumps, vec![(0, Jump::Detection)], "one table, followed");
    assert!(worst < 1.0, "the normal {worst} deg off");
}
