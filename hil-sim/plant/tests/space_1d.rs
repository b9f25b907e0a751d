//! The paper's 1-D case study is the special case of the 3-D plants: one
//! surface with normal -x and no friction, waypoints `[t, x]`.

mod common;

use common::DT;
use plant::{
    waypoints_3d, EnvElement, Environment, Environment3, Hand, Hand3, SlaveArm, SlaveArm3,
    SlaveArmParams, SlidingObject, Surface, SurfaceKind, Vec3, Waypoints,
};

/// The fig2d hand script, [t s, x m].
const FIG2D: [[f64; 2]; 13] = [
    [0.0, 0.0],
    [0.2, 0.0],
    [0.9, 0.05],
    [2.0, 0.045],
    [3.0, 0.06],
    [4.0, 0.04],
    [5.0, 0.06],
    [6.0, 0.05],
    [7.0, 0.05],
    [7.6, 0.0],
    [8.2, 0.03],
    [8.8, -0.01],
    [9.4, 0.0],
];

#[test]
fn one_surface_along_minus_x_reproduces_the_1d_plant_over_a_fig2d_press() {
    // The fig2d wall (3 cm, 30 kN/m, 30 Ns/m, removed at 7 s); each arm
    // driven by the same PD law toward the fig2d script from its own
    // state, into the force limit while pressed.
    let wall_1d = EnvElement::Wall {
        x: 0.03,
        stiffness: 30_000.0,
        damping: 30.0,
        removed_at: Some(7.0),
    };
    let wall_3d = Surface::new(
        SurfaceKind::Wall,
        Vec3::new(-3.0, 0.0, 0.0),
        Vec3::along_x(0.03),
        30_000.0,
        30.0,
    )
    .unwrap()
    .removed_at(7.0)
    .unwrap();
    let (mut env1, mut env3) = (Environment::new(&[wall_1d]), Environment3::new(&[wall_3d]));
    let p = SlaveArmParams::default();
    let (mut arm1, mut arm3) = (SlaveArm::new(p, 7), SlaveArm3::new(p, 7));
    let script = Waypoints::new(FIG2D.iter().map(|r| (r[0], r[1])).collect(), true);
    let (kp, kd) = (2500.0, 80.0);
    let (mut dx, mut dx_tool, mut df, mut off_axis) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut f_peak = 0.0f64;
    for k in 0..9_500 {
        let t = k as f64 * 1e-3;
        let (xr, vr) = script.eval(t);
        arm1.command(kp * (xr - arm1.x) + kd * (vr - arm1.v));
        let e3 = Vec3::along_x(xr) - arm3.x_m;
        arm3.command(e3 * kp + (Vec3::along_x(vr) - arm3.v_m_s) * kd);
        for i in 0..10 {
            let ts = t + i as f64 * DT;
            env1.update_presence(ts);
            env3.update_presence(ts);
            arm1.step(DT, &mut env1);
            arm3.step(DT, &mut env3);
            dx = dx.max((arm3.x_m.x - arm1.x).abs());
            dx_tool = dx_tool.max((arm3.x_tool_m.x - arm1.x_tool).abs());
            off_axis = off_axis.max(arm3.x_tool_m.y.abs().max(arm3.x_tool_m.z.abs()));
            f_peak = f_peak.max(arm1.f_contact);
        }
        let f1 = env1.force(arm1.x_tool, arm1.v_tool);
        df = df.max((env3.force_at(arm3.x_tool_m, arm3.v_tool_m_s).x + f1).abs());
        df = df.max((arm3.sensor().x - arm1.sensor()).abs());
    }
    assert!(f_peak > 50.0, "the script presses: {f_peak} N");
    assert!(dx <= 1e-9 && dx_tool <= 1e-9, "{dx} {dx_tool}");
    assert_eq!(off_axis, 0.0);
    assert!(
        df <= 1e-9,
        "contact and sensor (its 1-D noise stream): {df}"
    );
}

#[test]
fn a_sliding_object_along_minus_x_moves_as_the_1d_one() {
    let box_1d = EnvElement::Sliding {
        x: 0.01,
        mass: 0.5,
        friction: 6.0,
        friction_static: 6.5,
        stiffness: 30_000.0,
        damping: 30.0,
    };
    let object = SlidingObject {
        mass_kg: 0.5,
        friction_n: 6.0,
        friction_static_n: 6.5,
    };
    let box_3d = Surface::new(
        SurfaceKind::Wall,
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::along_x(0.01),
        30_000.0,
        30.0,
    )
    .unwrap()
    .sliding(object)
    .unwrap();
    let (mut env1, mut env3) = (Environment::new(&[box_1d]), Environment3::new(&[box_3d]));
    let p = SlaveArmParams::default();
    let (mut arm1, mut arm3) = (SlaveArm::new(p, 1), SlaveArm3::new(p, 1));
    // 12 N: past the box's stiction plus the arm's, then 2 N: it stops.
    let mut dx = 0.0f64;
    for k in 0..20_000 {
        let f = if k < 10_000 { 12.0 } else { 2.0 };
        arm1.command(f);
        arm3.command(Vec3::along_x(f));
        arm1.step(DT, &mut env1);
        arm3.step(DT, &mut env3);
        dx = dx.max((arm3.x_tool_m.x - arm1.x_tool).abs());
    }
    let moved = env3.present().next().unwrap().point_m.x - 0.01;
    assert!(moved > 0.02, "the box was pushed: {moved} m");
    assert_eq!(Some(moved + 0.01), env1.surface());
    assert!(dx <= 1e-9, "{dx}");
}

#[test]
fn a_1d_hand_and_its_3d_hand_pull_alike_and_hold_y_and_z() {
    let rows: Vec<&[f64]> = FIG2D.iter().map(|r| &r[..]).collect();
    let [x, y, z] = waypoints_3d(&rows, true).unwrap();
    let hand = Hand {
        stiffness: 500.0,
        damping: 10.0,
        mass: 0.2,
        trajectory: x.clone(),
        push: Waypoints::default(),
    };
    assert_eq!(y.eval(3.3), (0.0, 0.0));
    assert_eq!(z.eval(3.3), (0.0, 0.0));
    let h3 = Hand3::new(500.0, 10.0, 0.2, [x, y, z], h3_none());
    let along = Hand3::along_x(hand.clone());
    let (p, v) = (Vec3::new(0.02, 0.003, -0.001), Vec3::new(0.1, -0.02, 0.05));
    for t in [0.0, 0.5, 1.7, 7.3, 9.9] {
        let f1 = hand.force(t, p.x, v.x);
        for f3 in [h3.force(t, p, v), along.force(t, p, v)] {
            assert_eq!(f3.x, f1);
            assert_eq!(f3.y, 500.0 * -p.y + 10.0 * -v.y);
            assert_eq!(f3.z, 500.0 * -p.z + 10.0 * -v.z);
        }
        assert_eq!(h3.target(t), Vec3::along_x(hand.target(t)));
    }
    assert_eq!(h3.mass(), 0.2);
    // A push given as [t, fx, fy, fz] acts on every axis.
    let push: [&[f64]; 2] = [&[0.0, 1.0, 2.0, -3.0], &[1.0, 1.0, 2.0, -3.0]];
    let pushing = Hand3::new(
        0.0,
        0.0,
        0.2,
        h3_none(),
        waypoints_3d(&push, false).unwrap(),
    );
    assert_eq!(pushing.force(0.5, p, Vec3::ZERO), Vec3::new(1.0, 2.0, -3.0));
}

fn h3_none() -> [Waypoints; 3] {
    [
        Waypoints::default(),
        Waypoints::default(),
        Waypoints::default(),
    ]
}

#[test]
fn four_element_waypoints_drive_every_axis_and_other_lengths_are_refused() {
    let rows: [&[f64]; 3] = [&[0.0, 0.0, 0.0, 0.0], &[1.0, 0.1, -0.05, 0.02], &[2.0, 0.1]];
    let [x, y, z] = waypoints_3d(&rows, false).unwrap();
    assert_eq!(x.eval(0.5).0, 0.05);
    assert_eq!(y.eval(0.5), (-0.025, -0.05));
    assert!((z.eval(0.5).0 - 0.01).abs() < 1e-15);
    // `[t, x]` means y = z = 0.
    assert_eq!((y.eval(2.5).0, z.eval(2.5).0), (0.0, 0.0));
    let bad: [&[f64]; 2] = [&[0.0, 0.0], &[1.0, 0.1, 0.2]];
    let err = waypoints_3d(&bad, false).unwrap_err();
    assert_eq!((err.index, err.len), (1, 3));
}
