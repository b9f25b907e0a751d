//! No input makes the core panic or break its limits: arbitrary encoder
//! counts, clocks, packets, refused frames and raw bytes (proptest).

use firmware::master::{MasterCore, TickInput};
use firmware::{Axis, BoardConfig, Kinematics, Linear1Dof, Phantom};
use proptest::prelude::*;
use protocol::frame::{Decoder, FrameError};
use protocol::{
    Architecture, Damping, Force, Hello, HostToMaster, MasterParams, Millis, Model, Packet, Pos,
    Scale, Stiffness, Vel, PROTOCOL_VERSION,
};
use protocol::{Feedback, SpringStiffness, Structure, Surface, UnitNormal, Vec3};

#[derive(Debug, Clone)]
enum Op {
    Tick { dt: u32, counts: [i32; 3] },
    Rx(Result<Packet, FrameError>),
    Bytes(Vec<u8>),
}

fn arch() -> impl Strategy<Value = Architecture> {
    prop_oneof![
        Just(Architecture::ModelMediated),
        Just(Architecture::PositionPosition),
        Just(Architecture::PositionForce),
    ]
}

fn hello() -> impl Strategy<Value = Packet> {
    (
        prop_oneof![3 => Just(PROTOCOL_VERSION), 1 => any::<u16>()],
        arch(),
        any::<(u32, u16, u16, u16, u16, u32, u32, i32)>(),
    )
        .prop_map(|(version, architecture, p)| {
            Packet::Hello(Hello {
                version,
                architecture,
                params: MasterParams {
                    // Saturated to each type's wire range, as decoding
                    // guarantees.
                    kp_m: Stiffness::from_raw(p.0),
                    t_move: Millis::from_raw(p.1),
                    t_fade: Millis::from_raw(p.2),
                    watchdog: Millis::from_raw(p.3),
                    alpha: Scale::from_raw(p.4),
                    kp_pp: Stiffness::from_raw(p.5),
                    kv_pp: Damping::from_raw(p.6),
                    f_max: Force::from_raw(p.7),
                },
            })
        })
}

fn host() -> impl Strategy<Value = Packet> {
    (
        any::<(u16, u32, bool, i32, u8)>(),
        any::<(i32, i32, i32, bool)>(),
    )
        .prop_map(|((seq, t_echo_us, wall, x, epoch), (xs, vs, fe, slave))| {
            let feedback = if slave {
                Feedback::Slave {
                    x_s: Vec3::new(Pos::from_raw(xs), Pos::from_raw(vs), Pos::from_raw(fe)),
                    v_s: Vec3::along_x(Vel::from_raw(vs)),
                    f_e: Vec3::new(Force::from_raw(fe), Force::from_raw(xs), Force::ZERO),
                }
            } else {
                let surface = wall.then(|| Surface::along_x(Pos::from_raw(x), Structure::Wall));
                Feedback::Model(Model::single(surface, epoch))
            };
            Packet::HostToMaster(HostToMaster {
                seq,
                t_echo_us,
                feedback,
            })
        })
}

/// A model of up to three surfaces of any orientation, offset, structure
/// and epoch (the normals as decoding admits them: unit length within 2%).
fn model3() -> impl Strategy<Value = Model> {
    let slot = (
        any::<(bool, [i16; 3], i32, u8)>(),
        prop::option::of(any::<u16>()),
    )
        .prop_map(|((present, raw, offset, epoch), k)| {
            let normal = UnitNormal::from_si(raw.map(|c| c as f64)).filter(|_| present);
            protocol::SurfaceSlot {
                epoch,
                surface: normal.map(|normal| Surface {
                    normal,
                    offset: Pos::from_raw(offset >> (offset as u32 % 16)),
                    structure: match k {
                        Some(k) => Structure::Spring {
                            k: SpringStiffness::from_raw(k),
                        },
                        None => Structure::Wall,
                    },
                }),
            }
        });
    [slot.clone(), slot.clone(), slot].prop_map(|slots| Model { slots })
}

fn op3() -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => (prop_oneof![4 => 900u32..1100, 1 => any::<u32>()], any::<[i32; 3]>())
            .prop_map(|(dt, counts)| Op::Tick { dt, counts }),
        1 => hello().prop_map(|p| Op::Rx(Ok(p))),
        4 => (any::<(u16, u32)>(), model3()).prop_map(|((seq, t_echo_us), m)| {
            Op::Rx(Ok(Packet::HostToMaster(HostToMaster {
                seq,
                t_echo_us,
                feedback: Feedback::Model(m),
            })))
        }),
    ]
}

fn frame_error() -> impl Strategy<Value = FrameError> {
    prop_oneof![
        Just(FrameError::Crc),
        Just(FrameError::Cobs),
        Just(FrameError::Oversized),
        any::<u16>().prop_map(|got| FrameError::VersionMismatch { got }),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        6 => (prop_oneof![4 => 900u32..1100, 1 => any::<u32>()], any::<[i32; 3]>())
            .prop_map(|(dt, counts)| Op::Tick { dt, counts }),
        1 => hello().prop_map(|p| Op::Rx(Ok(p))),
        4 => host().prop_map(|p| Op::Rx(Ok(p))),
        1 => frame_error().prop_map(|e| Op::Rx(Err(e))),
        1 => proptest::collection::vec(any::<u8>(), 0..80).prop_map(Op::Bytes),
    ]
}

fn run<K: Kinematics>(mut core: MasterCore<K>, cfg: &BoardConfig, ops: &[Op]) {
    let mut now = 0u32;
    let mut dec = Decoder::new();
    let limits: Vec<i32> = cfg
        .torque_limit
        .iter()
        .map(|t| (*t as f64 * 1e6).round() as i32)
        .collect();
    for op in ops {
        match op {
            Op::Tick { dt, counts } => {
                now = now.wrapping_add(*dt);
                let out = core.tick(&TickInput {
                    now_us: now,
                    encoders: *counts,
                    rx: None,
                });
                let t = core.telemetry();
                for (t, l) in out.torques.iter().zip(&limits) {
                    assert!(t.abs() <= *l, "torque limit");
                }
                assert!(t.f_m_un.abs() <= 20_000_000, "board force limit");
                assert!(t.f_task_un >= 0, "F_task >= 0");
                assert!(t.x_proxy_nm <= t.x_m_nm);
                if let Some(o) = t.x_obj_nm {
                    assert!(t.x_proxy_nm <= o);
                }
                if !t.session {
                    assert_eq!(out.torques, [0; 3]);
                }
            }
            Op::Rx(r) => core.receive(now, *r),
            Op::Bytes(b) => dec.feed(b, |r| core.receive(now, r)),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn phantom_core_survives_anything(ops in proptest::collection::vec(op(), 1..300)) {
        let cfg = BoardConfig::default();
        run(MasterCore::new(&cfg, Phantom::new(&cfg)), &cfg, &ops);
    }

    #[test]
    fn linear_core_survives_anything(
        ops in proptest::collection::vec(op(), 1..300),
        nm_per_count in any::<i32>(),
    ) {
        let cfg = BoardConfig::default();
        run(MasterCore::new(&cfg, Linear1Dof::new(Axis::X, nm_per_count)), &cfg, &ops);
    }

    #[test]
    fn three_axis_models_keep_the_limits(ops in proptest::collection::vec(op3(), 1..300)) {
        let cfg = BoardConfig { axis: Axis::X, centering: false, ..BoardConfig::default() };
        let mut core = MasterCore::new(&cfg, Phantom::new(&cfg));
        let limits = cfg.torque_limits_unm();
        let mut now = 0u32;
        for op in &ops {
            match op {
                Op::Tick { dt, counts } => {
                    now = now.wrapping_add(*dt);
                    let out = core.tick(&TickInput { now_us: now, encoders: *counts, rx: None });
                    for (t, l) in out.torques.iter().zip(limits) {
                        prop_assert!(t.unsigned_abs() <= l, "torque limit");
                    }
                    let s = core.telemetry().space;
                    for i in 0..3 {
                        prop_assert!(s.f_m_un[i].abs() <= 20_000_000, "force limit {:?}", s);
                        prop_assert!(s.f_task_un[i].abs() <= 20_000_000, "task limit {:?}", s);
                    }
                }
                Op::Rx(r) => core.receive(now, *r),
                Op::Bytes(_) => {}
            }
        }
    }

    #[test]
    fn any_board_config_is_safe(
        l in any::<(f32, f32)>(),
        cpr in any::<[u32; 3]>(),
        home in any::<[f32; 3]>(),
        gains in any::<(f32, f32, f32)>(),
        ops in proptest::collection::vec(op(), 1..100),
    ) {
        let cfg = BoardConfig {
            l1: l.0,
            l2: l.1,
            encoder_counts_per_rev: cpr,
            home_q: home,
            k_center: gains.0,
            b_center: gains.1,
            force_limit: gains.2,
            ..BoardConfig::default()
        };
        let mut core = MasterCore::new(&cfg, Phantom::new(&cfg));
        let mut now = 0u32;
        for op in &ops {
            match op {
                Op::Tick { dt, counts } => {
                    now = now.wrapping_add(*dt);
                    core.tick(&TickInput { now_us: now, encoders: *counts, rx: None });
                }
                Op::Rx(r) => core.receive(now, *r),
                Op::Bytes(_) => {}
            }
        }
    }
}
