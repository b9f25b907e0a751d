//! The simulated plants behave as the physics they stand for.

use firmware::{BoardConfig, Kinematics, Phantom};
use hil_sim::plant::{
    friction_step, symplectic_euler_spectral_radius, Environment3, Gaussian, MasterDevice,
    MasterDeviceParams, Rail, SlaveArm3, SlaveArmParams, SlidingObject, Surface, SurfaceKind, Vec3,
    Waypoints,
};

const DT: f64 = 1e-4;

#[test]
fn integrator_is_stable_for_the_stiffest_contact_at_10_khz() {
    // Tool (0.3 kg) between its mount (10 kN/m) and a 50 kN/m wall, the
    // stiffest environment used, with no damping at all: semi-implicit
    // Euler is stable iff omega * dt < 2; at 10 kHz omega * dt = 0.045.
    let p = SlaveArmParams::default();
    let k = p.tool_stiffness + 50_000.0;
    assert!(symplectic_euler_spectral_radius(p.tool_mass, 0.0, k, DT) <= 1.0 + 1e-12);
    assert!(symplectic_euler_spectral_radius(p.tool_mass, 60.0, k, DT) < 1.0);
    // The same formula flags a step that is too long (omega * dt > 2).
    let dt_bad = 2.5 / (k / p.tool_mass).sqrt();
    assert!(symplectic_euler_spectral_radius(p.tool_mass, 0.0, k, dt_bad) > 1.0);
}

#[test]
fn arm_pressing_a_stiff_wall_settles_to_the_pushing_force() {
    let mut env = Environment3::new(&[wall_at(0.002, 50_000.0, 30.0)]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    arm.command(Vec3::along_x(10.0));
    let mut peak = 0.0f64;
    for _ in 0..30_000 {
        arm.step(DT, &mut env);
        peak = peak.max(-arm.f_contact_n.x);
    }
    // After 3 s the 10 N push is carried by the wall, minus at most the
    // stiction the arm can hold (3.5 N).
    let f_contact = -arm.f_contact_n.x;
    assert!(
        (f_contact - 10.0).abs() <= 3.5 + 1e-9,
        "contact {f_contact} N"
    );
    assert!(arm.v_m_s.norm() < 1e-3 && arm.v_tool_m_s.norm() < 1e-3);
    // Bounded impact: no numerical energy gain.
    assert!(peak < 60.0, "peak contact force {peak} N");
    // The wrist sensor reads the coupling force, which equals the contact
    // force at rest.
    assert!((arm.f_mount_n.x - f_contact).abs() < 0.05);
}

/// A surface facing `-x` at `x` (the paper's objects), N/m and Ns/m.
fn wall_at(x: f64, stiffness: f64, damping: f64) -> Surface {
    let minus_x = Vec3::new(-1.0, 0.0, 0.0);
    Surface::new(
        SurfaceKind::Wall,
        minus_x,
        Vec3::along_x(x),
        stiffness,
        damping,
    )
    .unwrap()
}

#[test]
fn coulomb_friction_holds_below_stiction_and_drags_above() {
    // 0.4 kg master, 1 N friction.
    let mut v = 0.0;
    for _ in 0..1000 {
        v = friction_step(v, 0.9, 0.4, DT, 1.0, 1.0);
    }
    assert_eq!(v, 0.0, "0.9 N must not move a body held by 1 N friction");
    let mut v = 0.0;
    for _ in 0..1000 {
        v = friction_step(v, 1.5, 0.4, DT, 1.0, 1.0);
    }
    // a = (1.5 - 1) / 0.4 = 1.25 m/s^2 for 0.1 s.
    assert!((v - 0.125).abs() < 1e-3, "v = {v}");
    // A moving body with no force stops and stays stopped.
    let mut v = 0.05;
    for _ in 0..10_000 {
        v = friction_step(v, 0.0, 0.4, DT, 1.0, 1.0);
    }
    assert_eq!(v, 0.0);
}

#[test]
fn sliding_object_waits_for_static_friction_then_slides() {
    let obj = SlidingObject {
        mass_kg: 0.5,
        friction_n: 6.0,
        friction_static_n: 6.5,
    };
    let mut env = Environment3::new(&[wall_at(0.0, 30_000.0, 30.0).sliding(obj).unwrap()]);
    let surface_x = |env: &Environment3| env.present().next().unwrap().point_m.x;
    // Tool pressed 0.2 mm in: 6 N, under the 6.5 N static friction.
    for _ in 0..5000 {
        env.step(DT, Vec3::along_x(0.0002), Vec3::ZERO);
    }
    assert_eq!(surface_x(&env), 0.0, "object moved under static friction");
    // 1 mm in: 30 N, it slides away from the tool.
    for _ in 0..100 {
        env.step(DT, Vec3::along_x(0.001), Vec3::ZERO);
    }
    assert!(surface_x(&env) > 0.0);
}

#[test]
fn soft_object_is_a_spring_and_a_removed_wall_is_gone() {
    let force = |env: &Environment3, x| -env.force_at(Vec3::along_x(x), Vec3::ZERO).x;
    let env = Environment3::new(&[wall_at(0.03, 600.0, 0.0)]);
    assert!((force(&env, 0.04) - 6.0).abs() < 1e-9);
    assert_eq!(force(&env, 0.029), 0.0);

    let wall = wall_at(0.03, 30_000.0, 30.0).removed_at(6.0).unwrap();
    let mut env = Environment3::new(&[wall]);
    env.update_presence(5.999);
    assert!((force(&env, 0.031) - 30.0).abs() < 1e-9);
    env.update_presence(6.0);
    assert_eq!(force(&env, 0.031), 0.0);
    assert_eq!(env.present().count(), 0);
}

#[test]
fn plant_geometry_matches_the_firmware_kinematics() {
    let cfg = BoardConfig::default();
    let geom = Rail::from_board(&cfg);
    let mut kin = Phantom::new(&cfg);
    let home = kin.forward([0; 3]);
    for i in -10..=10 {
        let x = i as f64 * 0.01;
        let pose = geom.pose_at(x).expect("reachable");
        let counts = geom.counts(&pose);
        let p = kin.forward(counts);
        // Firmware position along the axis, relative to home, nm.
        let ax = cfg.axis.index();
        let x_fw = (p[ax] - home[ax]) as f64 * 1e-9;
        assert!((x_fw - x).abs() < 2e-6, "x = {x}: firmware sees {x_fw}");
        for (j, &pj) in p.iter().enumerate() {
            if j != ax {
                assert!(
                    ((pj - home[j]) as f64 * 1e-9).abs() < 2e-6,
                    "off-axis drift"
                );
            }
        }
    }
}

#[test]
fn joint_torques_from_the_firmware_jt_become_the_axis_force() {
    let cfg = BoardConfig::default();
    let geom = Rail::from_board(&cfg);
    let mut kin = Phantom::new(&cfg);
    let mut dev = MasterDevice::new(
        MasterDeviceParams {
            x0: 0.05,
            ..MasterDeviceParams::default()
        },
        geom,
        0.0,
    )
    .expect("reachable");
    kin.forward(dev.encoder_counts());
    // 5 N along +y (uN) through the firmware's J^T, back through J^-T.
    let tau = kin.jt([0, 5_000_000, 0]);
    dev.set_torques([
        tau[0] as f64 * 1e-6,
        tau[1] as f64 * 1e-6,
        tau[2] as f64 * 1e-6,
    ]);
    assert!(
        (dev.f_motor - 5.0).abs() < 0.01,
        "axis force {} N",
        dev.f_motor
    );
}

#[test]
fn master_device_moves_under_the_hand_against_its_friction() {
    let geom = Rail::from_board(&BoardConfig::default());
    let mut dev = MasterDevice::new(MasterDeviceParams::default(), geom, 0.0).expect("home");
    for _ in 0..1000 {
        dev.step(DT, 2.0);
    }
    // (2 - 1) N / 0.4 kg for 0.1 s.
    assert!((dev.v - 0.25).abs() < 2e-3, "v = {}", dev.v);
    assert!((dev.x - 0.0125).abs() < 2e-4, "x = {}", dev.x);
}

#[test]
fn sensor_noise_has_the_configured_rms_and_is_seeded() {
    let mut a = SlaveArm3::new(SlaveArmParams::default(), 7);
    let mut b = SlaveArm3::new(SlaveArmParams::default(), 7);
    let mut c = SlaveArm3::new(SlaveArmParams::default(), 8);
    let n = 20_000;
    let (mut ss, mut differ) = (0.0, false);
    for _ in 0..n {
        let (x, y, z) = (a.sensor().x, b.sensor().x, c.sensor().x);
        assert_eq!(x, y, "same seed, same noise");
        differ |= x != z;
        ss += x * x;
    }
    let rms = (ss / n as f64).sqrt();
    assert!((rms - 0.2).abs() < 0.01, "sensor noise {rms} N rms");
    assert!(differ, "another seed gives another stream");
    let mut g = Gaussian::new(1);
    let mean: f64 = (0..n).map(|_| g.sample()).sum::<f64>() / n as f64;
    assert!(mean.abs() < 0.03);
}

#[test]
fn waypoints_interpolate_smoothly_through_their_points() {
    let w = Waypoints::new(vec![(0.0, 0.0), (1.0, 0.1), (2.0, 0.1)], true);
    assert_eq!(w.eval(-1.0), (0.0, 0.0));
    assert!((w.eval(0.5).0 - 0.05).abs() < 1e-12);
    // Quintic smoothstep: peak speed 1.875 * 0.1 / 1 s at the midpoint.
    assert!((w.eval(0.5).1 - 0.1875).abs() < 1e-12);
    assert_eq!(w.eval(1.0).0, 0.1);
    assert!(w.eval(1.0).1.abs() < 1e-12);
    assert_eq!(w.eval(5.0), (0.1, 0.0));
    let lin = Waypoints::new(vec![(0.0, 0.0), (2.0, 1.0)], false);
    assert_eq!(lin.eval(1.0), (0.5, 0.5));
}

#[test]
fn waypoints_pass_through_each_point_of_a_long_script_with_a_step() {
    // Forty segments, a step at t = 10 s (two waypoints at one time):
    // every waypoint is reached, each segment is linear between its two,
    // and the step takes its later value from its time on.
    let mut pts: Vec<(f64, f64)> = (0..=40)
        .map(|k| (0.5 * k as f64, (k * k) as f64 * 1e-3))
        .collect();
    pts.insert(21, (10.0, -1.0));
    let w = Waypoints::new(pts.clone(), false);
    for (i, &(t, x)) in pts.iter().enumerate() {
        if i != 20 {
            assert_eq!(w.eval(t).0, x, "waypoint {i} at {t} s");
        }
    }
    for pair in pts.windows(2).filter(|p| p[1].0 > p[0].0) {
        let ((ta, a), (tb, b)) = (pair[0], pair[1]);
        let (x, v) = w.eval(0.5 * (ta + tb));
        assert!((x - 0.5 * (a + b)).abs() < 1e-12, "{ta}..{tb}: {x}");
        assert!((v - (b - a) / (tb - ta)).abs() < 1e-9);
    }
    assert!(w.eval(10.0 - 1e-9).0 > 0.3, "the step is not taken early");
    assert_eq!(w.eval(25.0), (1.6, 0.0));
}
