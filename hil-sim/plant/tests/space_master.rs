//! The master device free in 3-D: its tip force is the torques' virtual
//! work, on the rendered axis it is the rail's device, and it moves as the
//! friction law says on every axis.

mod common;

use common::DT;
use firmware::BoardConfig;
use plant::{
    from_cartesian, to_cartesian, MasterDevice, MasterDevice3, MasterDeviceParams, Rail, Vec3,
};

fn rail() -> Rail<f64> {
    Rail::from_board(&BoardConfig::default())
}

#[test]
fn the_tip_force_does_the_torques_virtual_work() {
    let rail = rail();
    let tau = [0.12, -0.05, 0.08];
    for d in [[0.0, 0.0, 0.0], [0.03, -0.02, 0.01], [-0.05, 0.04, -0.03]] {
        let h = rail.home_p;
        let p = [h[0] + d[0], h[1] + d[1], h[2] + d[2]];
        let pose = rail.pose_of(p).expect("reachable");
        let f = rail.tip_force(&pose, tau);
        // tau . dq = F . dp for a small displacement along each axis.
        for k in 0..3 {
            let eps = 1e-7;
            let mut q = p;
            q[k] += eps;
            let moved = rail.pose_of(q).expect("reachable");
            let work_joints: f64 = (0..3).map(|j| tau[j] * (moved.q[j] - pose.q[j])).sum();
            let work_tip = f[k] * eps;
            assert!(
                (work_joints - work_tip).abs() < 1e-6 * eps,
                "axis {k} at {d:?}: {work_joints} J against {work_tip} J"
            );
        }
        let along = rail.axis_force(&pose, tau);
        assert!((f[rail.axis] - along).abs() < 1e-9, "{f:?} against {along}");
    }
}

#[test]
fn on_its_rendered_axis_it_reads_the_encoders_of_the_rail_device() {
    let params = MasterDeviceParams::default();
    let mut rail_dev = MasterDevice::new(params, rail(), 0.0).unwrap();
    let mut free_dev = MasterDevice3::new(params, rail(), 0.0).unwrap();
    for x in [-0.1, -0.03, 0.0, 0.02, 0.11] {
        rail_dev.x = x;
        free_dev.x_m = Vec3::along_x(x);
        rail_dev.update_joints().unwrap();
        free_dev.update_joints().unwrap();
        assert_eq!(free_dev.encoder_counts(), rail_dev.encoder_counts());
        assert_eq!(free_dev.joints(), rail_dev.joints());
    }
}

#[test]
fn a_push_on_any_axis_moves_it_past_its_friction_and_the_end_stops_hold() {
    let params = MasterDeviceParams::default();
    for axis in [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ] {
        let mut dev = MasterDevice3::new(params, rail(), 0.0).unwrap();
        for _ in 0..1000 {
            dev.step(DT, axis * 2.0);
        }
        // (2 - 1) N / 0.4 kg for 0.1 s, along the push only.
        assert!((dev.v_m_s.dot(axis) - 0.25).abs() < 2e-3, "{:?}", dev.v_m_s);
        assert!((dev.x_m.dot(axis) - 0.0125).abs() < 2e-4, "{:?}", dev.x_m);
        assert_eq!(dev.x_m.tangent_to(axis).norm(), 0.0);
        let mut held = MasterDevice3::new(params, rail(), 0.0).unwrap();
        for _ in 0..1000 {
            held.step(DT, axis * 0.9);
        }
        assert_eq!(held.x_m, Vec3::ZERO, "0.9 N does not beat 1 N of friction");
        for _ in 0..20_000 {
            dev.step(DT, axis * 5.0);
        }
        assert_eq!(dev.x_m.dot(axis), params.travel, "stopped at the end stop");
        assert_eq!(dev.v_m_s, Vec3::ZERO);
    }
}

#[test]
fn the_device_frame_is_the_cartesian_frame_turned_to_the_rendered_axis() {
    let v = Vec3::new(1.0, 2.0, 3.0);
    assert_eq!(to_cartesian(0, v), [1.0, 2.0, 3.0]);
    assert_eq!(to_cartesian(1, v), [3.0, 1.0, 2.0]);
    assert_eq!(to_cartesian(2, v), [2.0, 3.0, 1.0]);
    for axis in 0..3 {
        assert_eq!(from_cartesian(axis, to_cartesian(axis, v)), v);
    }
}
