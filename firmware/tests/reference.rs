//! The fixed-point core against the f64 reference (tests/common) on
//! contact, jump, watchdog and session input sequences, with walls and
//! with springs: force within 5 mN and proxy within 2 um at every tick. Run with `--nocapture` to see the worst deviations.

mod common;

use common::space;
use common::{hello, Rig, Worst};
use firmware::master::MasterCore;
use firmware::master::TickInput;
use firmware::Kinematics;
use firmware::{Axis, BoardConfig, Linear1Dof, Phantom};
use protocol::defaults::MASTER_PARAMS;
use protocol::{
    Architecture, Force, HostToMaster, MasterParams, Model, Packet, Pos, SpringStiffness, Vel,
};
use protocol::{Feedback, Structure, Surface, UnitNormal, Vec3};

/// Linear rig resolution: 50 nm per count.
const NM_PER_COUNT: i32 = 50;

fn linear_counts(x_m: f64) -> [i32; 3] {
    [(x_m * 1e9 / NM_PER_COUNT as f64).round() as i32, 0, 0]
}

fn linear_x(c: [i32; 3]) -> f64 {
    c[0] as f64 * NM_PER_COUNT as f64 * 1e-9
}

fn linear_rig(arch: Architecture, params: MasterParams) -> Rig<Linear1Dof> {
    let cfg = BoardConfig::default();
    let core = MasterCore::new(&cfg, Linear1Dof::new(Axis::Y, NM_PER_COUNT));
    let mut rig = Rig::new(core, cfg.force_limit as f64, linear_x);
    rig.step(0, [0; 3], &[hello(arch, params)]);
    rig
}

/// A host packet: a wall at `model` (m) or no object, epoch and slave
/// state in SI.
fn h2m(seq: u16, model: Option<f64>, epoch: u8) -> Packet {
    h2m_spring(seq, model, None, epoch)
}

/// As [`h2m`], a spring of stiffness `k` (N/m) when `k` is given.
fn h2m_spring(seq: u16, model: Option<f64>, k: Option<f64>, epoch: u8) -> Packet {
    let structure = match k {
        Some(k) => Structure::Spring {
            k: SpringStiffness::from_si(k),
        },
        None => Structure::Wall,
    };
    let surface = model.map(|x| Surface::along_x(Pos::from_si(x), structure));
    Packet::HostToMaster(HostToMaster {
        seq,
        t_echo_us: 0,
        feedback: Feedback::Model(Model::single(surface, epoch)),
    })
}

/// A baseline's feedback: the slave's state along the rendered axis.
fn h2m_slave(seq: u16, x_s: f64, v_s: f64, f_e: f64) -> Packet {
    Packet::HostToMaster(HostToMaster {
        seq,
        t_echo_us: 0,
        feedback: Feedback::Slave {
            x_s: Vec3::along_x(Pos::from_si(x_s)),
            v_s: Vec3::along_x(Vel::from_si(v_s)),
            f_e: Vec3::along_x(Force::from_si(f_e)),
        },
    })
}

/// Smooth 0 -> 1 over `[a, b]` seconds.
fn smooth(t: f64, a: f64, b: f64) -> f64 {
    let u = ((t - a) / (b - a)).clamp(0.0, 1.0);
    u * u * (3.0 - 2.0 * u)
}

struct Script {
    /// Hand position (m) at time t (s).
    hand: fn(f64) -> f64,
    /// Model and epoch the host sends at time t; `None` = no packet.
    host: fn(f64) -> Option<(Option<f64>, u8)>,
    /// Stiffness of the model at time t: `Some(k)` (N/m) makes it a spring.
    spring: fn(f64) -> Option<f64>,
    duration: f64,
    /// Tick period jitter pattern (us added to 1000).
    jitter: bool,
}

fn run_linear(name: &str, s: &Script) -> Worst {
    let mut rig = linear_rig(Architecture::ModelMediated, MASTER_PARAMS);
    let mut now = 0u32;
    let mut seq = 0u16;
    let mut k = 0u32;
    while (now as f64) * 1e-6 < s.duration {
        k += 1;
        now += if s.jitter {
            1000 + (k * 37 % 101) - 50
        } else {
            1000
        };
        let t = now as f64 * 1e-6;
        let x = (s.hand)(t);
        let pk: Vec<Packet> = match (s.host)(t) {
            Some((model, epoch)) => {
                seq = seq.wrapping_add(1);
                vec![h2m_spring(seq, model, (s.spring)(t), epoch)]
            }
            None => vec![],
        };
        rig.step(now, linear_counts(x), &pk);
    }
    report(name, rig.worst)
}

fn report(name: &str, w: Worst) -> Worst {
    println!(
        "{name:28} ticks {:5}  worst |dF| {:.4} mN  |dx_proxy| {:.4} um  |dF_task| {:.4} mN  \
         (max |F| {:.2} N, {} transition ticks, {} watchdog ticks)",
        w.ticks,
        w.force_n * 1e3,
        w.proxy_m * 1e6,
        w.f_task_n * 1e3,
        w.max_force_n,
        w.transition_ticks,
        w.watchdog_ticks
    );
    w
}

#[test]
fn approach_and_contact() {
    let w = run_linear(
        "approach_and_contact",
        &Script {
            hand: |t| 0.014 * smooth(t, 0.1, 1.0) - 0.002 * smooth(t, 1.2, 1.4),
            host: |_| Some((Some(0.010), 1)),
            spring: |_| None,
            duration: 1.6,
            jitter: false,
        },
    );
    assert!(w.max_force_n > 15.0, "the hand pressed 4 mm in");
}

#[test]
fn detection_while_beyond_the_object() {
    let w = run_linear(
        "detection_beyond",
        &Script {
            hand: |t| 0.012 + 0.001 * smooth(t, 0.2, 0.9),
            // Detection at 10 mm, then the slave's 10 Hz filter moves it.
            host: |t| {
                if t < 0.3 {
                    Some((None, 0))
                } else {
                    let a = 2.0 * std::f64::consts::PI * 10.0 * (t - 0.3);
                    Some((Some(0.0105 - 0.0005 * (-a).exp()), 1))
                }
            },
            spring: |_| None,
            duration: 1.2,
            jitter: false,
        },
    );
    assert!(w.transition_ticks >= 499 && w.max_force_n > 8.0);
}

#[test]
fn removal_while_pressing() {
    let w = run_linear(
        "removal_while_pressing",
        &Script {
            hand: |t| 0.013 * smooth(t, 0.0, 0.4) + 0.002 * smooth(t, 0.5, 0.8),
            host: |t| {
                if t < 0.5 {
                    Some((Some(0.010), 1))
                } else {
                    Some((None, 2))
                }
            },
            spring: |_| None,
            duration: 1.0,
            jitter: false,
        },
    );
    assert!(w.transition_ticks >= 299 && w.max_force_n > 11.0);
}

#[test]
fn watchdog_timeout_and_recovery() {
    let w = run_linear(
        "watchdog_timeout_recovery",
        &Script {
            hand: |t| 0.012 + 0.001 * (t * 3.0).sin(),
            host: |t| {
                if (0.4..0.7).contains(&t) || (0.9..0.93).contains(&t) {
                    None
                } else {
                    Some((Some(0.010), 1))
                }
            },
            spring: |_| None,
            duration: 1.5,
            jitter: true,
        },
    );
    assert!(w.watchdog_ticks >= 240 && w.max_force_n > 4.0);
}

#[test]
fn updates_and_jumps_during_transitions() {
    let w = run_linear(
        "updates_during_transitions",
        &Script {
            hand: |t| 0.014 + 0.002 * (t * 5.0).sin(),
            host: |t| {
                let wobble = 0.0003 * (t * 20.0).sin();
                if t < 0.2 {
                    Some((None, 0))
                } else if t < 0.45 {
                    Some((Some(0.010 + wobble), 1))
                } else if t < 0.8 {
                    // Second detection mid-transition.
                    Some((Some(0.012 + wobble), 2))
                } else if t < 0.9 {
                    // Removal mid-transition, then a new detection mid-fade.
                    Some((None, 3))
                } else {
                    Some((Some(0.011 + wobble), 4))
                }
            },
            spring: |_| None,
            duration: 1.8,
            jitter: true,
        },
    );
    assert!(w.transition_ticks > 1000 && w.max_force_n > 10.0);
}

/// The watchdog's outage and recovery (paper 4.2 re-introduction) on a
/// spring whose stiffness creeps up and down.
#[test]
fn watchdog_on_a_spring() {
    let w = run_linear(
        "watchdog_on_a_spring",
        &Script {
            hand: |t| 0.013 + 0.002 * (t * 3.0).sin(),
            host: |t| {
                if (0.4..0.7).contains(&t) || (0.9..0.93).contains(&t) {
                    None
                } else {
                    Some((Some(0.010), 1))
                }
            },
            spring: |t| Some(700.0 + 200.0 * (t * 2.0).sin()),
            duration: 1.5,
            jitter: true,
        },
    );
    assert!(w.watchdog_ticks >= 240 && w.spring_ticks > 1000 && w.max_force_n > 2.0);
}

/// Jumps during transitions between springs of different stiffness,
/// walls and no object, with the surface and stiffness wobbling.
#[test]
fn spring_jumps_during_transitions() {
    let w = run_linear(
        "spring_jumps_in_transitions",
        &Script {
            hand: |t| 0.014 + 0.002 * (t * 5.0).sin(),
            host: |t| {
                let wobble = 0.0003 * (t * 20.0).sin();
                match t {
                    t if t < 0.2 => Some((None, 0)),
                    t if t < 0.45 => Some((Some(0.010 + wobble), 1)),
                    t if t < 0.8 => Some((Some(0.012 + wobble), 2)),
                    t if t < 0.9 => Some((None, 3)),
                    t if t < 1.2 => Some((Some(0.011 + wobble), 4)),
                    _ => Some((Some(0.011), 5)),
                }
            },
            spring: |t| match t {
                t if t < 0.45 => Some(1200.0 + 300.0 * (t * 9.0).sin()),
                t if t < 0.9 => None,
                t if t < 1.2 => Some(500.0),
                _ => Some(5000.0),
            },
            duration: 1.8,
            jitter: true,
        },
    );
    assert!(w.transition_ticks > 1000 && w.spring_ticks > 500 && w.max_force_n > 5.0);
}

/// A spring through its life: detection beyond it, stiffness raised and
/// lowered within the epoch while the hand presses and the surface is
/// adjusted, a change to a wall and back while pressing, then removal.
#[test]
fn spring_updates_and_structure_changes() {
    let w = run_linear(
        "spring_updates_structure",
        &Script {
            hand: |t| 0.013 + 0.003 * (t * 4.0).sin() * smooth(t, 0.0, 0.3),
            host: |t| {
                let wobble = 0.0002 * (t * 15.0).sin();
                match t {
                    t if t < 0.2 => Some((None, 0)),
                    t if t < 1.6 => Some((Some(0.010 + wobble), 1)),
                    t if t < 2.0 => Some((Some(0.0105), 2)),
                    t if t < 2.6 => Some((Some(0.010 + wobble), 3)),
                    _ => Some((None, 4)),
                }
            },
            spring: |t| match t {
                t if t < 0.8 => Some(600.0),
                // Raised, then lowered in steps, within one epoch.
                t if t < 0.95 => Some(900.0),
                t if t < 1.3 => Some(500.0),
                t if t < 1.6 => Some(300.0 + 2000.0 * (t - 1.3)),
                t if t < 2.0 => None,
                _ => Some(450.0),
            },
            duration: 3.2,
            jitter: true,
        },
    );
    assert!(w.transition_ticks > 1000 && w.spring_ticks > 2000 && w.max_force_n > 3.0);
}

#[test]
fn new_session_while_pressing() {
    let mut rig = linear_rig(Architecture::ModelMediated, MASTER_PARAMS);
    let mut seq = 0u16;
    for k in 1..=1800u32 {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        // Presses 2.5 mm into the wall, backs off 2 mm after the restart.
        let x = 0.0125 * smooth(t, 0.0, 0.3) - 0.002 * smooth(t, 0.62, 0.72)
            + 0.003 * smooth(t, 0.9, 1.0);
        let mut pk = vec![];
        if k == 600 {
            // Host restarted: new session, new sequence numbers, epoch 0.
            let mut p = MASTER_PARAMS;
            p.t_fade = protocol::Millis::from_raw(200);
            pk.push(hello(Architecture::ModelMediated, p));
            seq = 100;
        }
        if k == 1200 {
            // And again, into the position-position baseline.
            pk.push(hello(Architecture::PositionPosition, MASTER_PARAMS));
            seq = 7;
        }
        if !(600..700).contains(&k) {
            seq = seq.wrapping_add(1);
            let epoch = if k < 600 { 3 } else { 0 };
            pk.push(h2m(seq, Some(0.010), epoch));
        }
        rig.step(now, linear_counts(x), &pk);
    }
    let w = report("new_session_while_pressing", rig.worst);
    assert!(w.max_force_n > 9.0);
}

#[test]
fn position_position_baseline() {
    let mut rig = linear_rig(Architecture::PositionPosition, MASTER_PARAMS);
    for k in 1..=1200u32 {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        let x = 0.02 * smooth(t, 0.1, 0.8);
        // Slave lags by 30 ms and stops at a wall at 15 mm.
        let xs = (0.02 * smooth(t - 0.03, 0.1, 0.8)).min(0.015);
        let vs = if xs < 0.015 {
            0.02 * 1.5 / 0.7 * 0.5
        } else {
            0.0
        };
        let pk = [h2m_slave(k as u16, xs, vs, 0.0)];
        rig.step(now, linear_counts(x), &pk);
    }
    let w = report("position_position", rig.worst);
    assert!(w.max_force_n > 5.0);
}

#[test]
fn position_force_baseline() {
    let mut rig = linear_rig(Architecture::PositionForce, MASTER_PARAMS);
    for k in 1..=1000u32 {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        let x = 0.012 * smooth(t, 0.0, 0.5);
        let fe = (4000.0 * (x - 0.010)).max(0.0);
        let pk = [h2m_slave(k as u16, x, 0.0, fe)];
        rig.step(now, linear_counts(x), &pk);
    }
    let w = report("position_force", rig.worst);
    assert!(w.max_force_n > 0.7);
}

/// The PHANToM kinematics in the loop: the reference computes `x_m` with
/// f64 trigonometry from the same counts.
#[test]
fn phantom_kinematics_in_the_loop() {
    const CPR: f64 = (1u32 << 21) as f64;
    let cfg = BoardConfig::default();
    let core = MasterCore::new(&cfg, Phantom::new(&cfg));
    fn y_of_counts(c: [i32; 3]) -> f64 {
        let q: Vec<f64> = c
            .iter()
            .map(|&n| n as f64 * std::f64::consts::TAU / CPR)
            .collect();
        q[0].sin() * (0.14 * q[1].cos() + 0.14 * q[2].sin())
    }
    let mut rig = Rig::new(core, cfg.force_limit as f64, y_of_counts);
    rig.step(
        0,
        [0; 3],
        &[hello(Architecture::ModelMediated, MASTER_PARAMS)],
    );
    for k in 1..=1500u32 {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        let y = 0.013 * smooth(t, 0.0, 0.6);
        // Off-axis wander of the shoulder and elbow.
        let q2 = 0.01 * (t * 4.0).sin();
        let q3 = -0.02 * (t * 3.0).sin();
        let r = 0.14 * q2.cos() + 0.14 * q3.sin();
        let q1 = (y / r).asin();
        let counts = [q1, q2, q3].map(|q| (q / std::f64::consts::TAU * CPR).round() as i32);
        let model = if t < 0.9 { Some(0.010) } else { None };
        let pk = [h2m(k as u16, model, if t < 0.9 { 1 } else { 2 })];
        rig.step(now, counts, &pk);
    }
    let w = report("phantom_in_the_loop", rig.worst);
    assert!(w.max_force_n > 11.0 && w.transition_ticks >= 299);
}

/// A lossy, reordering link: 15% of host packets lost, some duplicated,
/// some delivered a tick late (after their successor), through a
/// detection and a removal; stale and duplicate packets must be ignored
/// alike.
#[test]
fn lossy_reordering_link() {
    let mut rig = linear_rig(Architecture::ModelMediated, MASTER_PARAMS);
    let mut held: Option<Packet> = None;
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    for k in 1..=2000u32 {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        let x = 0.011 + 0.003 * (t * 4.0).sin();
        let (model, epoch) = match k {
            0..=299 => (None, 0),
            300..=1199 => (Some(0.010 + 0.0005 * (t * 7.0).sin()), 1),
            _ => (None, 2),
        };
        let p = h2m(k as u16, model, epoch);
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let r = rng % 100;
        let mut pk = vec![];
        match r {
            0..=14 => {}
            15..=19 => pk.extend([p, p]),
            20..=27 => {
                // Hold this one back; it arrives after the next.
                if let Some(h) = held.replace(p) {
                    pk.push(h);
                }
            }
            _ => pk.push(p),
        }
        if r > 27 {
            if let Some(h) = held.take() {
                pk.push(h);
            }
        }
        rig.step(now, linear_counts(x), &pk);
    }
    let w = report("lossy_reordering_link", rig.worst);
    let tel = rig.core.telemetry();
    assert!(tel.rx_dropped > 50 && tel.rx_lost > 100, "{tel:?}");
    assert!(w.max_force_n > 5.0 && w.transition_ticks > 300);
}

// ---- Three axes: the core's 3-D rendering against `common::space` ----

/// Cartesian rig: 50 nm per count on each axis, `J^T` the identity.
#[derive(Debug, Clone)]
struct Cartesian;

impl Kinematics for Cartesian {
    fn forward(&mut self, counts: [i32; 3]) -> [i32; 3] {
        counts.map(|c| c * NM_PER_COUNT)
    }
    fn jt(&self, f_un: [i32; 3]) -> [i32; 3] {
        f_un
    }
}

/// A surface of normal `n` (any length) through `point` (m).
fn surface(n: [f64; 3], point: [f64; 3], k: Option<f64>) -> Surface {
    let normal = UnitNormal::from_si(n).unwrap();
    let u = normal.to_si();
    let len = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
    let offset: f64 = (0..3).map(|i| u[i] / len * point[i]).sum();
    Surface {
        normal,
        offset: Pos::from_si(offset),
        structure: match k {
            Some(k) => Structure::Spring {
                k: SpringStiffness::from_si(k),
            },
            None => Structure::Wall,
        },
    }
}

/// Runs `ms` ticks of the core (task frame = device frame, no centering)
/// and the 3-D reference with the hand at `x_m(t)` (m) and the model
/// `model(t)` sent every tick; asserts agreement within 5 mN and 2 um on
/// every axis. Returns the largest force and the ticks in transition.
fn run_3d(
    name: &str,
    ms: u32,
    x_m: impl Fn(f64) -> [f64; 3],
    model: impl Fn(f64) -> Model,
) -> (f64, u32) {
    let cfg = BoardConfig {
        axis: Axis::X,
        centering: false,
        ..BoardConfig::default()
    };
    let mut core = MasterCore::new(&cfg, Cartesian);
    let mut reference = space::Ref3::new(&MASTER_PARAMS, cfg.force_limit as f64);
    core.receive(0, Ok(hello(Architecture::ModelMediated, MASTER_PARAMS)));
    let (mut worst_f, mut worst_p, mut max_f, mut trans) = (0.0f64, 0.0f64, 0.0f64, 0);
    for k in 1..=ms {
        let now = k * 1000;
        let t = now as f64 * 1e-6;
        let counts = x_m(t).map(|c| (c * 1e9 / NM_PER_COUNT as f64).round() as i32);
        let x = counts.map(|c| c as f64 * NM_PER_COUNT as f64 * 1e-9);
        let h = HostToMaster {
            seq: k as u16,
            t_echo_us: 0,
            feedback: Feedback::Model(model(t)),
        };
        core.receive(now, Ok(Packet::HostToMaster(h)));
        core.tick(&TickInput {
            now_us: now,
            encoders: counts,
            rx: None,
        });
        reference.receive(t, x, &h);
        reference.tick(t, x);
        let s = core.telemetry().space;
        for i in 0..3 {
            let df = (s.f_m_un[i] as f64 * 1e-6 - reference.f_m[i]).abs();
            let dt = (s.f_task_un[i] as f64 * 1e-6 - reference.f_task[i]).abs();
            let dp = (s.x_proxy_nm[i] as f64 * 1e-9 - reference.proxy[i]).abs();
            assert!(
                df <= 5e-3 && dt <= 5e-3 && dp <= 2e-6,
                "{name} t={t:.3}s axis {i}: force {:?} uN vs {:?} N, proxy {:?} nm vs {:?} m",
                s.f_m_un,
                reference.f_m,
                s.x_proxy_nm,
                reference.proxy
            );
            worst_f = worst_f.max(df);
            worst_p = worst_p.max(dp);
        }
        let f = reference.f_m;
        max_f = max_f.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt());
        trans += reference.transition as u32;
    }
    println!(
        "{name}: worst force {:.3} mN, proxy {:.3} um",
        worst_f * 1e3,
        worst_p * 1e6
    );
    (max_f, trans)
}

const TABLE: [f64; 3] = [0.0, 0.0, 1.0];

#[test]
fn three_axes_tilted_wall_agrees_with_the_reference() {
    // A wall tilted 30 deg from -x toward +z through x = 10 mm; the hand
    // presses 8 mm past it along x, slides along y and backs out.
    let r = 30f64.to_radians();
    let wall = Model::single(
        Some(surface([-r.cos(), 0.0, r.sin()], [0.010, 0.0, 0.0], None)),
        1,
    );
    let x = |t: f64| {
        let push = (0.018 * (t * 1.5).sin()).max(0.0);
        [push, 0.02 * (t * 2.0).sin(), 0.003 * (t * 3.0).cos()]
    };
    let (max_f, _) = run_3d("tilted wall", 3000, x, |_| wall);
    assert!(max_f > 10.0, "the wall was pressed: {max_f} N");
}

#[test]
fn three_axes_corner_of_three_surfaces_agrees_with_the_reference() {
    // Table, a wall facing -x at 20 mm and one facing -y at 20 mm (an
    // oblique one, 20 deg off -y toward -x), pressed into their vertex.
    let r = 20f64.to_radians();
    let mut m = Model::EMPTY;
    m.slots[0].surface = Some(surface(TABLE, [0.0; 3], None));
    m.slots[1].surface = Some(surface([-1.0, 0.0, 0.0], [0.020, 0.0, 0.0], None));
    m.slots[2].surface = Some(surface(
        [-r.sin(), -r.cos(), 0.0],
        [0.0, 0.020, 0.0],
        Some(1500.0),
    ));
    let x = |t: f64| {
        let a = (t * 1.2).sin().max(0.0);
        [0.026 * a, 0.026 * a, 0.004 - 0.009 * a]
    };
    let (max_f, _) = run_3d("corner", 3000, x, |_| m);
    assert!(max_f > 20.0, "the corner was pressed: {max_f} N");
}

#[test]
fn three_axes_jumps_while_another_surface_is_pressed_agree_with_the_reference() {
    // Pressing the table 4 mm deep while sliding along x: a wall is
    // detected beyond the hand (an overhang, facing -x and down), moves,
    // turns by 10 deg (a jump) and is removed under the hand; a second
    // wall appears out of contact and jumps by 5 mm.
    let x = |t: f64| [(0.02 * t).min(0.024), 0.002 * (t * 5.0).sin(), -0.004];
    let model = |t: f64| {
        let mut m = Model::EMPTY;
        m.slots[0] = protocol::SurfaceSlot {
            epoch: 1,
            surface: Some(surface(TABLE, [0.0; 3], None)),
        };
        let (ep, overhang) = match t {
            t if t < 0.4 => (0, None),
            t if t < 1.2 => (1, Some(([-1.0, 0.0, -1.0], 0.010 + 0.001 * t))),
            t if t < 2.0 => (2, Some(([-1.0, 0.0, -0.8], 0.012))),
            _ => (3, None),
        };
        m.slots[1] = protocol::SurfaceSlot {
            epoch: ep,
            surface: overhang.map(|(n, x0)| surface(n, [x0, 0.0, 0.0], None)),
        };
        let (ep2, x2) = if t < 1.6 { (1, 0.040) } else { (2, 0.035) };
        m.slots[2] = protocol::SurfaceSlot {
            epoch: ep2,
            surface: Some(surface([-1.0, 0.0, 0.0], [x2, 0.0, 0.0], None)),
        };
        m
    };
    let (max_f, trans) = run_3d("jumps while pressed", 3000, x, model);
    assert!(
        max_f > 16.0 && trans > 1000,
        "{max_f} N, {trans} transition ticks"
    );
}
