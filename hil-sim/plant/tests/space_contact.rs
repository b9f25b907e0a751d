//! The 3-D slave plant against tilted and rough surfaces behaves as the
//! contact mechanics it stands for.

mod common;

use common::{angle_deg, total_energy_j, wall, DT};
use plant::{
    friction_step_3d, symplectic_euler_spectral_radius, Environment3, SlaveArm3, SlaveArmParams,
    SlidingObject, Surface, SurfaceKind, Vec3,
};

fn run(arm: &mut SlaveArm3, env: &mut Environment3, seconds: f64) {
    for _ in 0..(seconds / DT).round() as usize {
        arm.step(DT, env);
    }
}

#[test]
fn normals_of_any_length_are_normalised_and_a_zero_normal_is_refused() {
    let s = wall([-2.0, 0.0, 2.0], [0.01, 0.0, 0.0]);
    let h = 0.5f64.sqrt();
    assert!((s.normal() - Vec3::new(-h, 0.0, h)).norm() < 1e-15);
    assert!((s.depth_m(Vec3::new(0.02, 0.0, 0.0)) - 0.01 * h).abs() < 1e-15);
    let zero = Surface::new(SurfaceKind::Wall, Vec3::ZERO, Vec3::ZERO, 1e4, 10.0);
    assert_eq!(zero.unwrap_err().key, "normal");
    assert_eq!(s.with_mu(-0.1).unwrap_err().key, "mu");
}

#[test]
fn tool_pressed_on_a_tilted_frictionless_plane_settles_with_the_wrist_force_along_its_normal() {
    // 30 deg from x; the command leans 2 N sideways, which the arm's own
    // stiction (3.5 N) carries: the frictionless plane cannot.
    let s = wall([-1.0, 0.0, 0.577_350_269_189_626], [0.01, 0.0, 0.0]);
    let n = s.normal();
    let mut env = Environment3::new(&[s]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 3);
    arm.command(n * -10.0 + Vec3::new(0.0, 2.0, 0.0));
    run(&mut arm, &mut env, 3.0);
    let (mut sum, k) = (Vec3::ZERO, 5000);
    for _ in 0..k {
        arm.step(DT, &mut env);
        sum += arm.sensor();
    }
    let mean = sum / k as f64;
    assert!(angle_deg(-arm.f_mount_n, n) < 0.01, "{:?}", arm.f_mount_n);
    // The arm's stiction also carries part of the command along the normal.
    let stiction = SlaveArmParams::default().friction_static;
    assert!((arm.f_mount_n.norm() - 10.0).abs() <= stiction);
    // The noisy sensor (0.2 N rms per axis) averaged over 0.5 s.
    assert!(angle_deg(-mean, n) < 0.5, "{mean:?}");
    assert_eq!(arm.v_m_s, Vec3::ZERO, "the arm sticks");
    let f_t = env.forces().next().unwrap().tangent_n;
    assert_eq!(f_t, Vec3::ZERO);
}

/// An arm without joint friction, 5 mm above a `mu` 0.3 table (normal +z),
/// pressed down with 8 N until settled.
fn pressed_on_a_table() -> (SlaveArm3, Environment3) {
    let table = wall([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]).with_mu(0.3).unwrap();
    let p = SlaveArmParams {
        friction: 0.0,
        friction_static: 0.0,
        ..SlaveArmParams::default()
    };
    let mut arm = SlaveArm3::at(p, Vec3::new(0.0, 0.0, 0.005), 1);
    let mut env = Environment3::new(&[table]);
    arm.command(Vec3::new(0.0, 0.0, -8.0));
    run(&mut arm, &mut env, 1.0);
    (arm, env)
}

#[test]
fn stroke_on_a_rough_table_drags_mu_times_the_normal_force_and_sticks_below_it() {
    let (mut arm, mut env) = pressed_on_a_table();
    // Below the cone (1.5 N < 0.3 x 8 N): sticks within the stick
    // spring's stretch (mu F_n / k = 80 um).
    let x0 = arm.x_tool_m;
    arm.command(Vec3::new(1.5, 0.0, -8.0));
    run(&mut arm, &mut env, 1.0);
    assert!((arm.x_tool_m - x0).norm() < 80e-6);
    assert!(arm.v_tool_m_s.norm() < 1e-4);
    let f = env.forces().next().unwrap();
    assert!((f.tangent_n.x + 1.5).abs() < 0.01 && (f.normal_n - 8.0).abs() < 0.01);

    // Above it (4 N along x, 2 N along y): slides with friction of exactly
    // mu F_n against the motion once past the stick spring's stretch.
    arm.command(Vec3::new(4.0, 2.0, -8.0));
    let mut sliding = 0;
    for _ in 0..20_000 {
        arm.step(DT, &mut env);
        let v_t = arm.v_tool_m_s.tangent_to(Vec3::new(0.0, 0.0, 1.0));
        let f = env.forces().next().unwrap();
        if v_t.norm() > 5e-3 {
            sliding += 1;
            assert!((f.tangent_n.norm() - 0.3 * f.normal_n).abs() < 1e-9);
            // The stick spring remembers the direction it was stretched
            // in; within 0.2 s of sliding it has turned to the motion.
            if sliding > 2_000 {
                assert!(angle_deg(-f.tangent_n, v_t) < 1.0);
            }
            assert!((f.normal_n - 8.0).abs() < 0.2);
        }
    }
    assert!(sliding > 15_000, "{sliding}");
    assert!(arm.x_tool_m.x - x0.x > 0.05, "{:?}", arm.x_tool_m);
}

#[test]
fn energy_never_grows_in_a_passive_contact() {
    // Arm and tool thrown into a corner of a rough tilted wall and a soft
    // spring floor, nothing commanded: contact, friction and the mount can
    // only take the kinetic energy away.
    let tilted = wall([-1.0, 0.3, 0.5], [0.01, 0.0, 0.0])
        .with_mu(0.5)
        .unwrap();
    let floor = Surface::new(
        SurfaceKind::Spring,
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 0.0, -0.005),
        600.0,
        2.0,
    )
    .unwrap()
    .with_mu(0.3)
    .unwrap();
    let mut env = Environment3::new(&[tilted, floor]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    let v0 = Vec3::new(0.3, 0.1, -0.2);
    (arm.v_m_s, arm.v_tool_m_s) = (v0, v0);
    let e0 = total_energy_j(&arm, &env);
    let (mut e_prev, mut rise, mut f_peak) = (e0, 0.0f64, 0.0f64);
    for _ in 0..20_000 {
        arm.step(DT, &mut env);
        let e = total_energy_j(&arm, &env);
        rise = rise.max(e - e_prev);
        e_prev = e;
        f_peak = f_peak.max(arm.f_contact_n.norm());
    }
    assert!(f_peak > 20.0, "the tool hits: {f_peak} N");
    assert!(rise <= 1e-9 * e0, "energy rose by {rise} J in a substep");
    assert!(e_prev < 0.2 * e0, "{e_prev} of {e0}");
}

#[test]
fn semi_implicit_euler_is_stable_at_the_default_substep_with_the_stiffest_shipped_wall() {
    // The sweeps' stiffest wall, 300 kN/m, in series with nothing but the
    // 0.3 kg tool on its 10 kN/m mount; the stick spring has the wall's
    // stiffness, so every direction has the same bound.
    let p = SlaveArmParams::default();
    let k = p.tool_stiffness + 300_000.0;
    assert!(symplectic_euler_spectral_radius(p.tool_mass, 0.0, k, DT) <= 1.0 + 1e-12);
    assert!(symplectic_euler_spectral_radius(p.tool_mass, p.tool_damping, k, DT) < 1.0);

    let s = Surface::new(
        SurfaceKind::Wall,
        Vec3::new(-1.0, 0.0, 1.732),
        Vec3::new(0.005, 0.0, 0.0),
        300_000.0,
        30.0,
    )
    .unwrap()
    .with_mu(0.3)
    .unwrap();
    let n = s.normal();
    let mut env = Environment3::new(&[s]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    // 20 N into the wall, 5 N along it: inside the cone (6 N), so it sticks.
    let t = Vec3::new(0.0, 1.0, 0.0);
    let cmd = n * -20.0 + t * 5.0;
    arm.command(cmd);
    let mut v_late = 0.0f64;
    for i in 0..30_000 {
        arm.step(DT, &mut env);
        assert!(arm.x_tool_m.is_finite() && arm.x_tool_m.norm() < 0.1);
        if i >= 20_000 {
            v_late = v_late.max(arm.v_tool_m_s.norm());
        }
    }
    assert!(v_late < 1e-4, "{v_late}");
    // The arm's stiction (3.5 N) carries the rest of the command.
    assert!(
        (arm.f_mount_n - cmd).norm() <= p.friction_static,
        "{:?}",
        arm.f_mount_n
    );
    let f = env.forces().next().unwrap();
    assert!(f.tangent_n.norm() <= 0.3 * f.normal_n);
}

#[test]
fn a_tilted_sliding_object_is_pushed_along_its_normal_against_its_support_friction() {
    let object = SlidingObject {
        mass_kg: 0.5,
        friction_n: 6.0,
        friction_static_n: 6.5,
    };
    let s = wall([-1.0, 0.0, 1.0], [0.005, 0.0, 0.0])
        .sliding(object)
        .unwrap();
    let (n, point0) = (s.normal(), s.point_m);
    let mut env = Environment3::new(&[s]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    arm.command(n * -15.0);
    run(&mut arm, &mut env, 2.0);
    let moved = env.present().next().unwrap().point_m - point0;
    assert!(moved.norm() > 0.02, "{moved:?}");
    assert!(angle_deg(moved, -n) < 1e-6);
    // Steady sliding: the tool pushes as hard as the support holds.
    let f_n = env.forces().next().unwrap().normal_n;
    assert!((f_n - 6.0).abs() < 0.1, "{f_n}");
}

#[test]
fn a_tilted_soft_spring_gives_along_its_normal_by_its_stiffness() {
    // 600 N/m, 60 deg from x, pressed with 6 N along its normal: 1 cm deep.
    let s = Surface::new(
        SurfaceKind::Spring,
        Vec3::new(-0.5, 0.0, 0.866_025_403_784_438_6),
        Vec3::along_x(0.002),
        600.0,
        2.0,
    )
    .unwrap();
    let n = s.normal();
    let mut env = Environment3::new(&[s]);
    let p = SlaveArmParams {
        friction: 0.0,
        friction_static: 0.0,
        ..SlaveArmParams::default()
    };
    let mut arm = SlaveArm3::new(p, 1);
    arm.command(n * -6.0);
    run(&mut arm, &mut env, 4.0);
    let depth = env.present().next().unwrap().depth_m(arm.x_tool_m);
    assert!((depth - 0.01).abs() < 1e-5, "{depth}");
    assert!(angle_deg(arm.f_contact_n, n) < 1e-6);
}

#[test]
fn a_tool_pressed_into_a_corner_is_held_by_both_surfaces() {
    // A wall (normal -x) on a table (normal +z): each takes its share.
    let surfaces = [
        wall([-1.0, 0.0, 0.0], [0.005, 0.0, 0.0]),
        wall([0.0, 0.0, 1.0], [0.0, 0.0, -0.005]),
    ];
    let mut env = Environment3::new(&surfaces);
    let p = SlaveArmParams {
        friction: 0.0,
        friction_static: 0.0,
        ..SlaveArmParams::default()
    };
    let mut arm = SlaveArm3::new(p, 1);
    arm.command(Vec3::new(8.0, 0.0, -5.0));
    // The arm rings on the two contacts in series with the mount (lightly
    // damped by its 30 Ns/m) for a few seconds.
    run(&mut arm, &mut env, 6.0);
    let f: Vec<f64> = env.forces().map(|f| f.normal_n).collect();
    assert!(
        (f[0] - 8.0).abs() < 1e-3 && (f[1] - 5.0).abs() < 1e-3,
        "{f:?}"
    );
    assert!((arm.f_mount_n - Vec3::new(8.0, 0.0, -5.0)).norm() < 1e-3);
}

#[test]
fn a_removed_surface_is_gone() {
    let s = wall([-1.0, 0.0, 0.0], [0.002, 0.0, 0.0])
        .removed_at(0.5)
        .unwrap();
    let mut env = Environment3::new(&[s]);
    let mut arm = SlaveArm3::new(SlaveArmParams::default(), 1);
    arm.command(Vec3::along_x(10.0));
    for i in 0..10_000 {
        env.update_presence(i as f64 * DT);
        arm.step(DT, &mut env);
        if i == 4_999 {
            assert!((arm.f_contact_n.x + 10.0).abs() < 0.5);
        }
    }
    assert_eq!(env.present().count(), 0);
    assert_eq!(arm.f_contact_n, Vec3::ZERO);
    assert!(arm.x_tool_m.x > 0.01);
}

#[test]
fn vector_coulomb_friction_never_overshoots_zero_velocity() {
    let (m, fk, fs) = (7.0, 3.0, 3.5);
    let v0 = Vec3::new(0.01, -0.02, 0.005);
    let mut v = v0;
    for _ in 0..10_000 {
        let next = friction_step_3d(v, Vec3::ZERO, m, DT, fk, fs);
        assert!(next.dot(v) >= 0.0, "reversed: {v:?} -> {next:?}");
        v = next;
    }
    assert_eq!(v, Vec3::ZERO);
    // At rest: held below stiction in any direction, dragged above it.
    let below = Vec3::new(2.0, 2.0, 1.0);
    assert_eq!(
        friction_step_3d(Vec3::ZERO, below, m, DT, fk, fs),
        Vec3::ZERO
    );
    let above = Vec3::new(0.0, 3.0, 4.0);
    let v = friction_step_3d(Vec3::ZERO, above, m, DT, fk, fs);
    assert!((v - above * (DT * (5.0 - fk) / (5.0 * m))).norm() < 1e-15);
}

#[test]
fn the_wrist_sensor_reads_the_mount_force_with_seeded_noise_on_each_axis() {
    let p = SlaveArmParams::default();
    let (mut a, mut b) = (SlaveArm3::new(p, 5), SlaveArm3::new(p, 5));
    let n = 20_000;
    let (mut sq, mut xy) = (Vec3::ZERO, 0.0);
    for _ in 0..n {
        let r = a.sensor();
        assert_eq!(r, b.sensor(), "seeded");
        sq += Vec3::new(r.x * r.x, r.y * r.y, r.z * r.z);
        xy += r.x * r.y;
    }
    let ms = sq / n as f64;
    for rms in [ms.x.sqrt(), ms.y.sqrt(), ms.z.sqrt()] {
        assert!((rms - p.sensor_noise).abs() < 0.01, "{rms}");
    }
    // The axes' streams are independent.
    assert!((xy / n as f64).abs() < 0.002);
}
