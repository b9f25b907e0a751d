//! The paper's 1-D case study is the special case of the 3-D plants: one
//! surface with normal -x and no friction, waypoints `[t, x]`.

mod common;

use common::DT;
use plant::{
    waypoints_3d, Environment3, Hand, Hand3, SlaveArm3, SlaveArmParams, SlidingObject, Surface,
    SurfaceKind, Vec3, Waypoints,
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

/// FNV-1a over the bits of `values`: one number that changes if any
/// value of a run changes in its last bit.
fn fnv(h: u64, values: &[f64]) -> u64 {
    values
        .iter()
        .fold(h, |h, v| (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3))
}

const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// The 1-D force toward -x of a 3-D one (`0 - f`: a zero force is +0 as
/// the 1-D plant's sum of contacts is).
fn toward_minus_x(f: Vec3) -> f64 {
    0.0 - f.x
}

#[test]
fn one_surface_along_minus_x_reproduces_the_1d_plant_over_a_fig2d_press() {
    // The fig2d wall (3 cm, 30 kN/m, 30 Ns/m, removed at 7 s); the arm
    // driven by a PD law toward the fig2d script, into the force limit
    // while pressed. The fingerprint is that of the 1-D plant (arm, tool,
    // contact, mount, environment force and sensor each substep or tick)
    // before it became this special case: the same run to the last bit.
    let wall = Surface::new(
        SurfaceKind::Wall,
        Vec3::new(-3.0, 0.0, 0.0),
        Vec3::along_x(0.03),
        30_000.0,
        30.0,
    )
    .unwrap()
    .removed_at(7.0)
    .unwrap();
    let mut env = Environment3::new(&[wall]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 7);
    let script = Waypoints::new(FIG2D.iter().map(|r| (r[0], r[1])).collect(), true);
    let (kp, kd) = (2500.0, 80.0);
    let (mut h, mut off_axis, mut f_peak) = (FNV_START, 0.0f64, 0.0f64);
    for k in 0..9_500 {
        let t = k as f64 * 1e-3;
        let (xr, vr) = script.eval(t);
        let e = Vec3::along_x(xr) - arm.x_m;
        arm.command(e * kp + (Vec3::along_x(vr) - arm.v_m_s) * kd);
        for i in 0..10 {
            env.update_presence(t + i as f64 * DT);
            arm.step(DT, &mut env);
            let f_contact = toward_minus_x(arm.f_contact_n);
            let state = [arm.x_m.x, arm.v_m_s.x, arm.x_tool_m.x, arm.v_tool_m_s.x];
            h = fnv(h, &state);
            h = fnv(h, &[f_contact, arm.f_mount_n.x]);
            off_axis = off_axis.max(arm.x_tool_m.y.abs().max(arm.x_tool_m.z.abs()));
            f_peak = f_peak.max(f_contact);
        }
        let f_env = toward_minus_x(env.force_at(arm.x_tool_m, arm.v_tool_m_s));
        h = fnv(h, &[f_env, arm.sensor().x]);
    }
    assert!(f_peak > 50.0, "the script presses: {f_peak} N");
    assert_eq!(off_axis, 0.0);
    assert_eq!(h, 0x557b_2c03_f5b7_5809, "fingerprint {h:#018x}");
}

#[test]
fn a_sliding_object_along_minus_x_moves_as_the_1d_one() {
    let object = SlidingObject {
        mass_kg: 0.5,
        friction_n: 6.0,
        friction_static_n: 6.5,
    };
    let block = Surface::new(
        SurfaceKind::Wall,
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::along_x(0.01),
        30_000.0,
        30.0,
    )
    .unwrap()
    .sliding(object)
    .unwrap();
    let mut env = Environment3::new(&[block]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    // 12 N: past the box's stiction plus the arm's, then 2 N: it stops.
    // The fingerprint and the end position are the 1-D plant's.
    let mut h = FNV_START;
    for k in 0..20_000 {
        let f = if k < 10_000 { 12.0 } else { 2.0 };
        arm.command(Vec3::along_x(f));
        arm.step(DT, &mut env);
        let state = [arm.x_m.x, arm.v_m_s.x, arm.x_tool_m.x, arm.v_tool_m_s.x];
        h = fnv(h, &state);
        h = fnv(h, &[toward_minus_x(arm.f_contact_n)]);
    }
    let x_end = env.present().next().unwrap().point_m.x;
    assert_eq!(x_end, 0.10546128111878077);
    assert_eq!(h, 0x46d7_6aff_1f5e_7114, "fingerprint {h:#018x}");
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
