//! Kinematics claims: forward kinematics agrees with the f64 formulas of
//! `firmware::kinematics::Phantom`, `J^T` with a finite-difference Jacobian, and the
//! default encoder resolution gives better than 1 um at the tip.

use firmware::config::DEFAULT_COUNTS_PER_REV;
use firmware::{Axis, BoardConfig, Kinematics, Linear1Dof, Phantom};
use std::f64::consts::TAU;

const CPR: f64 = DEFAULT_COUNTS_PER_REV as f64;

fn fk_f64(q: [f64; 3], l1: f64, l2: f64) -> [f64; 3] {
    let r = l1 * q[1].cos() + l2 * q[2].sin();
    [
        q[0].cos() * r,
        q[0].sin() * r,
        l1 * q[1].sin() - l2 * q[2].cos(),
    ]
}

/// Deterministic pseudo-random configurations over the workspace.
fn configs() -> impl Iterator<Item = [i32; 3]> {
    let mut s = 0x1234_5678_9abc_def0u64;
    (0..300).map(move |_| {
        let mut c = [0i32; 3];
        for ci in &mut c {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            // Joint angles within +-0.8 rad of home.
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            *ci = ((u * 1.6 - 0.8) / TAU * CPR) as i32;
        }
        c
    })
}

fn cfg() -> BoardConfig {
    BoardConfig {
        l1: 0.14,
        l2: 0.17,
        home_q: [0.1, -0.2, 0.3],
        ..BoardConfig::default()
    }
}

#[test]
fn forward_kinematics_matches_f64_within_20_nm() {
    let cfg = cfg();
    let mut k = Phantom::new(&cfg);
    let mut worst = 0.0f64;
    for c in configs() {
        let q: Vec<f64> = (0..3)
            .map(|j| cfg.home_q[j] as f64 + c[j] as f64 * TAU / CPR)
            .collect();
        let p = fk_f64([q[0], q[1], q[2]], cfg.l1 as f64, cfg.l2 as f64);
        let got = k.forward(c);
        for i in 0..3 {
            worst = worst.max((got[i] as f64 * 1e-9 - p[i]).abs());
        }
    }
    println!("forward kinematics: worst error {:.1} nm", worst * 1e9);
    // f32 link lengths and home angles carry ~1e-8 relative error.
    assert!(worst < 20e-9, "{worst} m");
}

#[test]
fn jt_agrees_with_a_finite_difference_jacobian() {
    let cfg = cfg();
    let mut k = Phantom::new(&cfg);
    let f = [3_000_000, -5_000_000, 4_000_000]; // uN
    let h = 2000; // counts, central difference step
    let mut worst = 0.0f64;
    for c in configs() {
        let mut tau_fd = [0.0f64; 3];
        for j in 0..3 {
            let mut cp = c;
            let mut cm = c;
            cp[j] += h;
            cm[j] -= h;
            let pp = k.forward(cp);
            let pm = k.forward(cm);
            let dq = 2.0 * h as f64 * TAU / CPR;
            for i in 0..3 {
                let dpdq = (pp[i] - pm[i]) as f64 * 1e-9 / dq;
                tau_fd[j] += dpdq * f[i] as f64 * 1e-6;
            }
        }
        k.forward(c);
        let tau = k.jt(f);
        for j in 0..3 {
            worst = worst.max((tau[j] as f64 * 1e-6 - tau_fd[j]).abs());
        }
    }
    println!("J^T vs finite differences: worst {:.2} uNm", worst * 1e6);
    // Central-difference truncation (h^2 q''' / 6 ~ 1e-6 relative) plus
    // 1 nm position rounding over 2*h counts: well under 50 uNm.
    assert!(worst < 50e-6, "{worst} Nm");
}

#[test]
fn default_resolution_is_better_than_1_um_at_the_tip() {
    let cfg = BoardConfig::default();
    let mut k = Phantom::new(&cfg);
    let mut worst = 0.0f64;
    for c in configs() {
        let p0 = k.forward(c);
        for j in 0..3 {
            let mut c1 = c;
            c1[j] += 1;
            let p1 = k.forward(c1);
            let d: f64 = (0..3)
                .map(|i| ((p1[i] - p0[i]) as f64).powi(2))
                .sum::<f64>()
                .sqrt();
            worst = worst.max(d);
        }
    }
    println!("largest tip motion per count: {worst:.0} nm");
    assert!(worst < 1000.0);
}

#[test]
fn home_is_the_workspace_centre_with_a_diagonal_jacobian() {
    let cfg = BoardConfig::default();
    let mut k = Phantom::new(&cfg);
    let near = |a: [i32; 3], b: [i32; 3]| (0..3).all(|i| (a[i] - b[i]).abs() <= 1);
    // 0.14 as f32 is 0.1400000006 m: 1 nm of rounding.
    assert!(near(k.forward([0; 3]), [140_000_000, 0, -140_000_000]));
    // Joint 1 moves y, joint 2 moves z, joint 3 moves x, 0.14 m levers.
    assert!(near(k.jt([0, 1_000_000, 0]), [140_000, 0, 0]));
    assert!(near(k.jt([0, 0, 1_000_000]), [0, 140_000, 0]));
    assert!(near(k.jt([1_000_000, 0, 0]), [0, 0, 140_000]));
}

#[test]
fn linear_joint_maps_counts_and_forces_on_its_axis() {
    let mut k = Linear1Dof::new(Axis::Z, 250);
    assert_eq!(k.forward([4, 9, 9]), [0, 0, 1000]);
    assert_eq!(k.jt([7, 8, -9]), [-9, 0, 0]);
    assert_eq!(k.forward([i32::MAX, 0, 0])[2], i32::MAX);
}
