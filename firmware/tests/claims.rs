//! Physical claims of the master core, each measured: the paper's
//! rendering (eq. 4, sections 2.4 and 4.2) and the board's safety
//! behaviour (watchdog, safe state, force and torque limits).

use firmware::master::{MasterCore, TickInput, TickOutput};
use firmware::{Axis, BoardConfig, Linear1Dof};
use protocol::defaults::MASTER_PARAMS;
use protocol::frame::FrameError;
use protocol::{
    Architecture, Damping, Force, Hello, HostToMaster, MasterParams, Model, Packet, Pos, Scale,
    StatusCode, Stiffness, Vel, PROTOCOL_VERSION,
};
use protocol::{Feedback, Structure, Surface, Vec3};

const KP: f64 = 4000.0;

/// A 1-DOF core (1 count = 1 nm) and a clock.
struct Bench {
    core: MasterCore<Linear1Dof>,
    now: u32,
    seq: u16,
    x_nm: i32,
}

impl Bench {
    fn new() -> Self {
        Self::with(Architecture::ModelMediated, MASTER_PARAMS)
    }

    fn with(arch: Architecture, params: MasterParams) -> Self {
        let cfg = BoardConfig::default();
        let mut b = Self {
            core: MasterCore::new(&cfg, Linear1Dof::new(Axis::Y, 1)),
            now: 0,
            seq: 0,
            x_nm: 0,
        };
        b.hello(arch, params);
        b
    }

    fn hello(&mut self, arch: Architecture, params: MasterParams) -> TickOutput {
        self.tick_rx(Some(Ok(Packet::Hello(Hello {
            version: PROTOCOL_VERSION,
            architecture: arch,
            params,
        }))))
    }

    fn tick_rx(&mut self, rx: Option<Result<Packet, FrameError>>) -> TickOutput {
        self.now = self.now.wrapping_add(1000);
        self.core.tick(&TickInput {
            now_us: self.now,
            encoders: [self.x_nm, 0, 0],
            rx,
        })
    }

    /// One tick with a host packet carrying `model` (m) and `epoch`.
    fn tick(&mut self, model: Option<f64>, epoch: u8) -> TickOutput {
        self.seq = self.seq.wrapping_add(1);
        let p = Packet::HostToMaster(HostToMaster {
            seq: self.seq,
            t_echo_us: self.now,
            feedback: Feedback::Model(Model::single(
                model.map(|x| Surface::along_x(Pos::from_si(x), Structure::Wall)),
                epoch,
            )),
        });
        self.tick_rx(Some(Ok(p)))
    }

    /// 400 ticks of `model`: past the session's fade-in (t_fade = 300 ms
    /// from the first host packet) and any transition.
    fn settle(&mut self, model: Option<f64>, epoch: u8) {
        for _ in 0..600 {
            self.tick(model, epoch);
        }
    }

    fn set_x(&mut self, x_m: f64) {
        self.x_nm = (x_m * 1e9).round() as i32;
    }

    fn f(&self) -> f64 {
        self.core.telemetry().f_m_un as f64 * 1e-6
    }
}

#[test]
fn no_force_in_free_space() {
    let mut b = Bench::new();
    let mut worst = 0i32;
    for k in 0..2000 {
        b.set_x(0.05 * (k as f64 * 0.003).sin());
        let out = b.tick(None, 0);
        worst = worst
            .max(out.torques[0].abs())
            .max(b.core.telemetry().f_m_un.abs());
    }
    // And in front of an object: the proxy is the hand.
    for k in 0..1000 {
        b.set_x(0.009 * (k as f64 * 0.003).sin());
        let out = b.tick(Some(0.010), 1);
        worst = worst.max(out.torques[0].abs());
    }
    assert_eq!(worst, 0, "free-space force, uN");
}

#[test]
fn force_is_kp_times_penetration_at_a_fixed_object() {
    let mut b = Bench::new();
    b.settle(Some(0.010), 1);
    let mut worst = 0.0f64;
    for k in 0..=40 {
        let pen = k as f64 * 0.000_1; // 0 .. 4 mm
        b.set_x(0.010 + pen);
        b.tick(Some(0.010), 1);
        let expect = -(KP * pen).min(20.0);
        worst = worst.max((b.f() - expect).abs());
        let t = b.core.telemetry();
        assert_eq!(t.x_proxy_nm, 10_000_000);
    }
    assert!(worst < 1e-3, "force error {worst} N");
}

#[test]
fn detection_while_beyond_moves_the_object_in_over_t_move() {
    let mut b = Bench::new();
    b.set_x(0.012);
    b.settle(None, 0);
    assert_eq!(b.f(), 0.0);
    // Detection at 10 mm while the hand is at 12 mm (paper 4.2).
    let mut prev = b.f();
    let mut max_step = 0.0f64;
    let mut ticks = 0;
    loop {
        b.tick(Some(0.010), 1);
        ticks += 1;
        let f = b.f();
        max_step = max_step.max((f - prev).abs());
        assert!(f <= prev + 1e-9, "force grows monotonically in magnitude");
        prev = f;
        if !b.core.telemetry().transition {
            break;
        }
        assert!(ticks < 1000);
    }
    // Ends where the paper says: the object at the received 10 mm. The
    // jump tick renders progress 0, the tick 500 ms later progress 1.
    assert_eq!(ticks, 501, "t_move = 500 ms");
    assert!((b.f() + KP * 0.002).abs() < 1e-3, "final force {}", b.f());
    // Constant-rate introduction: 8 N over 500 ticks = 16 mN per tick.
    println!(
        "detection: largest per-tick force change {:.3} mN",
        max_step * 1e3
    );
    assert!(max_step <= 0.016 + 1e-4, "step {max_step} N");
}

#[test]
fn removal_while_pressing_fades_to_the_hand_over_t_fade() {
    let mut b = Bench::new();
    b.tick(Some(0.010), 1);
    b.set_x(0.013);
    b.settle(Some(0.010), 1);
    let f0 = b.f();
    assert!((f0 + 12.0).abs() < 1e-3);
    let mut prev = f0;
    let mut max_step = 0.0f64;
    // The jump tick renders progress 0, the tick 300 ms later progress 1.
    for k in 1..=301 {
        b.tick(None, 2);
        let f = b.f();
        max_step = max_step.max((f - prev).abs());
        prev = f;
        let t = b.core.telemetry();
        if k < 301 {
            assert!(t.x_obj().is_some() && f < 0.0, "still fading at {k} ms");
        }
    }
    let t = b.core.telemetry();
    assert_eq!(t.x_obj(), None, "object removed after t_fade");
    assert_eq!(b.f(), 0.0);
    println!(
        "removal: largest per-tick force change {:.3} mN",
        max_step * 1e3
    );
    // 12 N over 300 ticks = 40 mN per tick.
    assert!(max_step <= 0.040 + 1e-4, "step {max_step} N");
}

#[test]
fn removal_out_of_contact_is_immediate_and_placement_in_front_is_immediate() {
    let mut b = Bench::new();
    b.set_x(0.005);
    b.tick(Some(0.010), 1);
    assert_eq!(b.core.telemetry().x_obj(), Some(Pos::from_raw(10_000)));
    assert!(!b.core.telemetry().transition);
    b.tick(None, 2);
    assert_eq!(b.core.telemetry().x_obj(), None);
    assert!(!b.core.telemetry().transition);
}

#[test]
fn a_jump_mid_transition_does_not_step_the_force() {
    let mut b = Bench::new();
    b.set_x(0.014);
    b.tick(None, 0);
    let mut prev = b.f();
    let mut max_step = 0.0f64;
    for k in 0..1500 {
        // Detection, second detection mid-move, removal mid-move,
        // detection mid-fade: each at a tick inside the previous transition.
        let (model, epoch) = match k {
            0..=199 => (Some(0.010), 1),
            200..=449 => (Some(0.011), 2),
            450..=549 => (None, 3),
            _ => (Some(0.0125), 4),
        };
        b.tick(model, epoch);
        let f = b.f();
        max_step = max_step.max((f - prev).abs());
        prev = f;
    }
    println!(
        "chained jumps: largest per-tick force change {:.3} mN",
        max_step * 1e3
    );
    // Faster than any single transition here: (4 mm * 4000 N/m) / 300 ticks.
    assert!(max_step < 0.054, "step {max_step} N");
    assert!(
        (b.f() + KP * 0.0015).abs() < 1e-3,
        "ends at the last object"
    );
}

#[test]
fn a_moving_target_is_followed_during_the_move() {
    let mut b = Bench::new();
    b.set_x(0.015);
    b.tick(None, 0);
    for k in 0..500 {
        let target = 0.010 + 0.002 * (k as f64 / 500.0);
        b.tick(Some(target), 1);
    }
    b.tick(Some(0.012), 1);
    let t = b.core.telemetry();
    assert!(!t.transition);
    assert_eq!(t.x_obj_nm, Some(12_000_000), "object at the moved target");
}

#[test]
fn task_is_consistent_with_the_model() {
    let mut b = Bench::new();
    for k in 0..3000 {
        b.set_x(0.012 + 0.004 * (k as f64 * 0.004).sin());
        let (model, epoch) = match k / 400 {
            0 | 2 | 4 | 6 => (
                Some(0.011 + 0.001 * (k as f64 * 0.01).sin()),
                (k / 400) as u8,
            ),
            _ => (None, (k / 400) as u8),
        };
        let out = b.tick(model, epoch);
        let t = b.core.telemetry();
        assert!(t.f_task_un >= 0);
        if let Some(o) = t.x_obj_nm {
            assert!(t.x_proxy_nm <= o);
        }
        assert!(t.x_proxy_nm <= t.x_m_nm);
        let expect = (KP * (t.x_m_nm - t.x_proxy_nm) as f64 * 1e-9 * 1e6).round() as i32;
        // Once the session's fade-in is over, F_task = Kp_m (x_m - x_proxy);
        // during it, F_task is what the operator is shown, -F_m.
        if k >= 300 && expect < 19_990_000 {
            assert!(
                (t.f_task_un - expect).abs() <= 1,
                "F_task = Kp_m (x_m - x_proxy)"
            );
        }
        assert!(
            (t.f_task_un + t.f_m_un).abs() <= 2,
            "F_task is the displayed push: {} vs {}",
            t.f_task_un,
            -t.f_m_un
        );
        if let Some(Packet::MasterToHost(m)) = out.tx {
            assert_eq!(m.x_task.x, t.x_proxy());
            assert_eq!(m.f_task.x, t.f_task());
        }
    }
}

#[test]
fn watchdog_fades_out_and_back_in_without_a_step() {
    let mut b = Bench::new();
    b.tick(Some(0.010), 1);
    b.set_x(0.0125);
    for _ in 0..400 {
        b.tick(Some(0.010), 1);
    }
    let f_full = b.f();
    assert!((f_full + 10.0).abs() < 1e-3);
    let mut prev = f_full;
    let mut max_step = 0.0f64;
    let mut timeout_seen = false;
    for k in 1..=200 {
        let out = b.tick_rx(None);
        if let Some(Packet::Status(s)) = out.tx {
            assert_eq!(s.code, StatusCode::WatchdogTimeout);
            timeout_seen = true;
            assert_eq!(k, 51, "trips after 50 ms of silence");
        }
        let f = b.f();
        max_step = max_step.max((f - prev).abs());
        prev = f;
    }
    assert!(timeout_seen && b.core.telemetry().watchdog);
    // 50 ms + 300 ms fade would be 350; after 200 ms of silence 150 ms of
    // fade: half the force is left.
    assert!((b.f() - f_full * 0.5).abs() < 0.05, "{}", b.f());
    // Recovery: the object comes back where it gives the force shown now,
    // at full gain, and moves to 10 mm over t_move (paper 4.2).
    let mut first = None;
    for _ in 0..600 {
        b.tick(Some(0.010), 1);
        let f = b.f();
        first.get_or_insert(f);
        max_step = max_step.max((f - prev).abs());
        prev = f;
    }
    assert!(!b.core.telemetry().watchdog);
    assert!((b.f() - f_full).abs() < 1e-3, "renders fully again");
    // The recovery starts from the force shown when the link came back.
    let first = first.unwrap();
    assert!((first - f_full * 0.5).abs() < 0.05, "first force {first}");
    println!(
        "watchdog: largest per-tick force change {:.3} mN",
        max_step * 1e3
    );
    // 10 N over 300 ms = 33 mN per tick.
    assert!(max_step <= 0.0334, "step {max_step} N");
}

#[test]
fn a_new_session_removes_the_old_rendering_smoothly() {
    let mut b = Bench::new();
    b.tick(Some(0.010), 1);
    b.set_x(0.013);
    b.settle(Some(0.010), 1);
    let mut prev = b.f();
    let mut max_step = 0.0f64;
    let out = b.hello(Architecture::ModelMediated, MASTER_PARAMS);
    assert!(matches!(out.tx, Some(Packet::HelloAck(a)) if a.accepted));
    for k in 0..700 {
        if k < 100 {
            b.tick_rx(None);
        } else {
            b.tick(Some(0.010), 0);
        }
        let f = b.f();
        max_step = max_step.max((f - prev).abs());
        prev = f;
    }
    println!(
        "new session: largest per-tick force change {:.3} mN",
        max_step * 1e3
    );
    // The old 12 N fade out over 300 ms (40 mN/tick) and, from the first
    // packet, the new wall: a 500 ms move (hand beyond it) times the 300 ms
    // fade-in, together at most 12 N / 300 + 12 N / 500 per tick.
    assert!(max_step <= 0.064, "step {max_step} N");
    assert!(
        (b.f() + 12.0).abs() < 1e-3,
        "the new session's wall renders"
    );
}

#[test]
fn before_a_hello_the_master_is_silent_and_limp() {
    let cfg = BoardConfig::default();
    let mut core = MasterCore::new(&cfg, Linear1Dof::new(Axis::Y, 1));
    for k in 0..100u32 {
        let out = core.tick(&TickInput {
            now_us: k * 1000,
            encoders: [k as i32 * 1000, 0, 0],
            rx: Some(Ok(Packet::HostToMaster(HostToMaster {
                seq: k as u16,
                t_echo_us: 0,
                feedback: Feedback::Model(Model::single(
                    Some(Surface::along_x(Pos::from_raw(0), Structure::Wall)),
                    1,
                )),
            }))),
        });
        assert_eq!(out.torques, [0; 3]);
        assert_eq!(out.tx, None);
    }
}

#[test]
fn version_mismatch_is_a_safe_state() {
    for rx in [
        Err(FrameError::VersionMismatch { got: 7 }),
        Ok(Packet::Hello(Hello {
            version: PROTOCOL_VERSION + 6,
            architecture: Architecture::ModelMediated,
            params: MASTER_PARAMS,
        })),
    ] {
        let mut b = Bench::new();
        b.tick(Some(0.010), 1);
        b.set_x(0.012);
        b.settle(Some(0.010), 1);
        assert!(b.f() < -7.0);
        let out = b.tick_rx(Some(rx));
        assert_eq!(out.torques, [0; 3], "motors off at once");
        assert!(matches!(out.tx, Some(Packet::HelloAck(a)) if !a.accepted));
        let out = b.tick(Some(0.010), 1);
        assert!(matches!(out.tx, Some(Packet::Status(s)) if s.code == StatusCode::VersionMismatch));
        let mut safe_status = 0;
        for _ in 0..2500 {
            let out = b.tick(Some(0.010), 1);
            assert_eq!(out.torques, [0; 3]);
            match out.tx {
                None => {}
                Some(Packet::Status(s)) if s.code == StatusCode::SafeState => safe_status += 1,
                other => panic!("unexpected packet in safe state: {other:?}"),
            }
        }
        assert_eq!(safe_status, 2, "one SafeState status per second");
        assert!(b.core.telemetry().safe);
        // A Hello with our version leaves the safe state.
        let out = b.hello(Architecture::ModelMediated, MASTER_PARAMS);
        assert!(matches!(out.tx, Some(Packet::HelloAck(a)) if a.accepted));
        assert!(!b.core.telemetry().safe);
    }
}

#[test]
fn force_and_torque_limits_hold() {
    let mut p = MASTER_PARAMS;
    p.f_max = Force::from_si(5.0);
    let mut b = Bench::with(Architecture::ModelMediated, p);
    b.tick(Some(0.010), 1);
    b.set_x(0.0105);
    b.settle(Some(0.010), 1);
    b.set_x(0.030);
    let mut limit_status = false;
    for _ in 0..10 {
        let out = b.tick(Some(0.010), 1);
        limit_status |=
            matches!(out.tx, Some(Packet::Status(s)) if s.code == StatusCode::ForceLimit);
        assert_eq!(b.core.telemetry().f_m_un, -5_000_000);
        // The linear joint's default limit (3, here N) clips the motor.
        assert_eq!(out.torques[0], -3_000_000);
    }
    assert!(limit_status);
    // The board's own limits cap whatever the host asks for.
    let cfg = BoardConfig {
        torque_limit: [0.5, 0.5, 0.5],
        ..BoardConfig::default()
    };
    let mut core = MasterCore::new(&cfg, Linear1Dof::new(Axis::Y, 1));
    let mut p = MASTER_PARAMS;
    p.f_max = Force::MAX;
    let hello = Packet::Hello(Hello {
        version: PROTOCOL_VERSION,
        architecture: Architecture::ModelMediated,
        params: p,
    });
    core.receive(0, Ok(hello));
    for k in 1..900u32 {
        core.receive(
            k * 1000,
            Ok(Packet::HostToMaster(HostToMaster {
                seq: k as u16,
                t_echo_us: 0,
                feedback: Feedback::Model(Model::single(
                    Some(Surface::along_x(Pos::ZERO, Structure::Wall)),
                    0,
                )),
            })),
        );
        let out = core.tick(&TickInput {
            now_us: k * 1000,
            encoders: [1_000_000_000, 0, 0],
            rx: None,
        });
        let t = core.telemetry();
        assert!(t.f_m_un.abs() <= 20_000_000, "board force limit 20 N");
        assert!(out.torques[0].abs() <= 500_000, "torque limit 0.5");
    }
    assert_eq!(core.telemetry().f_m_un, -20_000_000);
    assert_eq!(core.telemetry().torques_unm[0], -500_000);
}

#[test]
fn baselines_render_their_couplings() {
    let mut p = MASTER_PARAMS;
    p.kp_pp = Stiffness::from_si(1000.0);
    p.kv_pp = Damping::from_si(5.0);
    p.alpha = Scale::from_si(0.1);
    let mut b = Bench::with(Architecture::PositionPosition, p);
    b.set_x(0.004);
    for k in 0..400u16 {
        b.seq = b.seq.wrapping_add(1);
        b.tick_rx(Some(Ok(Packet::HostToMaster(HostToMaster {
            seq: b.seq,
            t_echo_us: 0,
            feedback: Feedback::Slave {
                x_s: Vec3::along_x(Pos::from_si(0.001)),
                v_s: Vec3::along_x(Vel::from_si(0.1)),
                f_e: Vec3::along_x(Force::ZERO),
            },
        }))));
        let _ = k;
    }
    // 1000 N/m * -3 mm + 5 Ns/m * 0.1 m/s (hand at rest).
    assert!((b.f() - (-3.0 + 0.5)).abs() < 1e-3, "{}", b.f());

    let mut b = Bench::with(Architecture::PositionForce, p);
    for _ in 0..400 {
        b.seq = b.seq.wrapping_add(1);
        b.tick_rx(Some(Ok(Packet::HostToMaster(HostToMaster {
            seq: b.seq,
            t_echo_us: 0,
            feedback: Feedback::Slave {
                x_s: Vec3::along_x(Pos::ZERO),
                v_s: Vec3::along_x(Vel::ZERO),
                f_e: Vec3::along_x(Force::from_si(8.0)),
            },
        }))));
    }
    assert!((b.f() + 0.8).abs() < 1e-3, "-alpha f_e: {}", b.f());
}

#[test]
fn master_sends_its_state_every_tick_in_a_session() {
    let mut b = Bench::new();
    b.set_x(0.003);
    let mut seqs = vec![];
    for _ in 0..20 {
        if let Some(Packet::MasterToHost(m)) = b.tick(None, 0).tx {
            assert_eq!(m.x_m.x, Pos::from_raw(3000));
            assert_eq!(m.t_master_us, b.now);
            seqs.push(m.seq);
        }
    }
    assert_eq!(seqs, (0..20).collect::<Vec<u16>>());
    assert_eq!(b.core.telemetry().rtt_us, Some(1000));
}

#[test]
fn after_a_restart_backing_off_the_old_wall_releases_the_hand() {
    let mut b = Bench::new();
    b.tick(Some(0.010), 1);
    b.set_x(0.013);
    b.settle(Some(0.010), 1);
    b.hello(Architecture::ModelMediated, MASTER_PARAMS);
    // No packets of the new session yet: only the old force, fading.
    for k in 1..=100 {
        b.set_x(0.013 - 0.00004 * k as f64); // back off 4 mm in 100 ms
        b.tick_rx(None);
        let f = b.f();
        let old_wall = -KP * (b.core.telemetry().x_m_nm as f64 * 1e-9 - 0.010).max(0.0);
        assert!(f >= old_wall - 1e-3, "never more push than the old wall");
        if k >= 75 {
            assert_eq!(f, 0.0, "hand off the old contact point at {k} ms");
        }
    }
}
