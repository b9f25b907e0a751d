//! The paper's 1-DOF experiments on the 3-D estimator with its normals
//! estimated (`surface_normals = "estimated"`) instead of given: the same
//! jumps as the 1-D rig (`"x"`), one surface facing `-x`, on the plants
//! and the master firmware of the physics rig.

use slave_core::config::NormalSource;
use slave_core::slave::Jump;

mod physics;
use physics::*;

/// Estimated normals, the tool's mount as the rig's arm has it.
fn estimated() -> slave_core::config::Config {
    let arm = arm_params();
    with_cfg(|c| {
        c.surface_normals = NormalSource::Estimated;
        c.tool_mount_stiffness = arm.tool_stiffness;
        c.tool_mount_damping = arm.tool_damping;
    })
}

/// Jumps of the run as (kind, time s), and the last model's surfaces.
fn jumps(recs: &[Rec]) -> Vec<(Jump, f64)> {
    recs.iter()
        .filter_map(|r| r.out.jump.map(|j| (j, r.t)))
        .collect()
}

#[test]
fn a_pressed_wall_is_one_detection_facing_minus_x_as_in_1d() {
    for seed in 1..=3 {
        let given = press_wall(&with_cfg(|_| {}), seed, 3.0, None);
        let est = press_wall(&estimated(), seed, 3.0, None);
        let (a, b) = (jumps(&given), jumps(&est));
        println!("seed {seed}: given {a:?}, estimated {b:?}");
        assert_eq!(b.len(), 1, "seed {seed}: {b:?}");
        // As in 1-D: within the threshold and the filter's lag of the touch.
        let touch = est.iter().find(|r| r.f_env > 0.0).unwrap().t;
        assert!(
            (0.0..0.02).contains(&(b[0].1 - touch)),
            "seed {seed}: {b:?}, touch {touch}"
        );
        let last = est.last().unwrap().out;
        let s = last.model3.slots[0].surface.expect("a surface");
        assert!(s.normal.angle_to(slave_core::vec3::Vec3::MINUS_X) < 1e-6);
        let x_given = given.last().unwrap().out.model.x_obj().unwrap();
        assert!(
            (s.boundary_depth_m() - x_given).abs() < 1e-4,
            "{s:?} vs {x_given}"
        );
    }
}

#[test]
fn a_wall_that_vanishes_under_the_push_is_one_removal_and_no_phantom() {
    for seed in 1..=3 {
        let est = press_wall(&estimated(), seed, 4.0, Some(2.5));
        let j: Vec<Jump> = jumps(&est).into_iter().map(|(j, _)| j).collect();
        assert_eq!(
            j,
            vec![Jump::Detection, Jump::Removal],
            "seed {seed}: {:?}",
            jumps(&est)
        );
    }
}

#[test]
fn a_sliding_object_is_followed_without_a_second_detection() {
    let (recs, _) = push_sliding(&estimated(), 4, 3.6);
    let last = recs.last().unwrap().out;
    assert_eq!((last.detections, last.removals), (1, 0));
}
