//! Physical claims of the slave core (paper 2.2, 2.5, 4.1, 4.3), each
//! measured on the simulated plants of the `plant` crate (the ones hil-sim
//! runs): a 7 kg arm with 3 N Coulomb friction and stiction, a 0.3 kg tool
//! on a flexible wrist (5000 N/m: 2 mm at 10 N), a wrist force sensor with
//! seeded Gaussian noise, and a hard wall, a sliding object or an object
//! that vanishes. The task stream comes from the shipped master firmware
//! ([`MasterCore`]) on a 1-DOF device the hand holds, linked to the slave
//! core with no delay unless a test adds one.

use firmware::master::{MasterCore, TickInput};
use firmware::{BoardConfig, Linear1Dof};
use plant::{friction_step, EnvElement, Environment, Gaussian, SlaveArm, SlaveArmParams};
use protocol::{
    Architecture, Force, Hello, HostToMaster, Packet, Pos, Vel, ECHO_MASK, PROTOCOL_VERSION,
};
use slave_core::config::Config;
use slave_core::model::ObjectModel;
use slave_core::slave::{Jump, MasterSample, Mode, SlaveCore, SlaveInput, SlaveOutput};

const DT: f64 = 1e-3;
const SUBSTEPS: usize = 100;

/// The arm of these tests: no joint damping and stiction equal to the
/// kinetic friction, a soft, lightly damped tool mount without play, and
/// an actuator these tests never saturate.
fn arm_params() -> SlaveArmParams {
    SlaveArmParams {
        mass: 7.0,
        friction: 3.0,
        friction_static: 3.0,
        damping: 0.0,
        force_limit: 1e4,
        tool_mass: 0.3,
        tool_stiffness: 5000.0,
        tool_damping: 20.0,
        backlash: 0.0,
        sensor_noise: 0.2,
        ..SlaveArmParams::default()
    }
}

/// A hard wall (1e5 N/m, 100 Ns/m) at `x`, taken away at `removed_at`.
fn wall(x: f64, removed_at: Option<f64>) -> EnvElement {
    EnvElement::Wall {
        x,
        stiffness: 1e5,
        damping: 100.0,
        removed_at,
    }
}

/// Arm, flexible tool, wrist sensor and environment.
struct Slave {
    arm: SlaveArm,
    env: Environment,
}

impl Slave {
    fn new(params: SlaveArmParams, env: &[EnvElement], seed: u64) -> Slave {
        Slave {
            arm: SlaveArm::new(params, seed),
            env: Environment::new(env),
        }
    }

    fn wall(x: f64, removed_at: Option<f64>, seed: u64) -> Slave {
        Slave::new(arm_params(), &[wall(x, removed_at)], seed)
    }

    /// What the controller measures: arm position and velocity (the tool's
    /// flexibility is invisible to the encoders) and the wrist force.
    fn sense(&mut self) -> (f64, f64, f64) {
        (self.arm.x, self.arm.v, self.arm.sensor())
    }

    /// Apply actuator force `u` for the control period starting at `t`.
    fn advance(&mut self, t: f64, u: f64) {
        self.arm.command(u);
        let h = DT / SUBSTEPS as f64;
        for i in 0..SUBSTEPS {
            self.env.update_presence(t + i as f64 * h);
            self.arm.step(h, &mut self.env);
        }
    }

    /// True contact force between tool and environment, N (>= 0).
    fn contact_force(&self) -> f64 {
        self.env.force(self.arm.x_tool, self.arm.v_tool)
    }
}

/// One control tick of a run.
#[derive(Debug, Clone, Copy)]
struct Rec {
    t: f64,
    out: SlaveOutput,
    task: Option<MasterSample>,
    /// Arm state at the end of the tick.
    x_a: f64,
    v_a: f64,
    /// Wrist sensor reading of the tick, N.
    f_sensor: f64,
    f_env: f64,
}

/// Run the core against the slave for `duration`; `task(t, previous
/// tick)` plays the master side and its link.
fn run(
    cfg: &Config,
    slave: &mut Slave,
    duration: f64,
    mut task: impl FnMut(f64, Option<&Rec>) -> Option<MasterSample>,
) -> Vec<Rec> {
    let mut core = SlaveCore::new(cfg);
    let n = (duration / DT).round() as usize;
    let mut recs: Vec<Rec> = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * DT;
        let m = task(t, recs.last());
        let (x_s, v_s, f_sensor) = slave.sense();
        let out = core.step(&SlaveInput {
            t,
            dt: DT,
            master: m,
            x_s,
            v_s,
            f_sensor,
        });
        slave.advance(t, out.f_cmd);
        recs.push(Rec {
            t,
            out,
            task: m,
            x_a: slave.arm.x,
            v_a: slave.arm.v,
            f_sensor,
            f_env: slave.contact_force(),
        });
    }
    recs
}

/// The master board's control core, the shipped firmware, on a 1-DOF
/// device (1 encoder count = 1 nm) at the hand's position `x_m`. The test
/// plays the link in the wire's units: the host's packet from the slave's
/// last tick in, the core's task (paper 2.4) out.
struct Master {
    core: MasterCore<Linear1Dof>,
    now_us: u32,
    seq: u16,
    /// The newest task the core sent; a tick whose packet is an event
    /// (status) leaves it standing, as the host engine does.
    task: Option<MasterSample>,
    t_master_us: u32,
    /// Force the core commands along the axis, N.
    f_m: f64,
}

impl Master {
    fn new(cfg: &Config) -> Master {
        Master::on(cfg, &BoardConfig::default())
    }

    /// A core of board `board` in a session opened with `cfg`'s `Hello`.
    fn on(cfg: &Config, board: &BoardConfig) -> Master {
        let mut core = MasterCore::new(board, Linear1Dof::new(board.axis, 1));
        let hello = Hello {
            version: PROTOCOL_VERSION,
            architecture: cfg.architecture,
            params: cfg.master_params(),
        };
        core.receive(0, Ok(Packet::Hello(hello)));
        let mut m = Master {
            core,
            now_us: 0,
            seq: 0,
            task: None,
            t_master_us: 0,
            f_m: 0.0,
        };
        // Sends the HelloAck.
        m.tick(0.0, None);
        m
    }

    /// The host's packet with the model and the slave state of tick `r`.
    fn host_packet(&mut self, r: &Rec) -> HostToMaster {
        self.seq = self.seq.wrapping_add(1);
        HostToMaster {
            seq: self.seq,
            t_echo_us: self.t_master_us & ECHO_MASK,
            model: r.out.model.to_wire(),
            jump_epoch: r.out.jump_epoch,
            x_s: Pos::from_si(r.x_a),
            v_s: Vel::from_si(r.v_a),
            f_e: Force::from_si(r.f_sensor),
        }
    }

    /// One millisecond with the device at `x_m` and `rx` from the host
    /// (`None`: nothing arrived); returns the newest task.
    fn tick(&mut self, x_m: f64, rx: Option<HostToMaster>) -> Option<MasterSample> {
        self.now_us += 1000;
        let out = self.core.tick(&TickInput {
            now_us: self.now_us,
            encoders: [(x_m * 1e9).round() as i32, 0, 0],
            rx: rx.map(|h| Ok(Packet::HostToMaster(h))),
        });
        // Linear1Dof: joint 0 carries the axis force, uN.
        self.f_m = out.torques[0] as f64 * 1e-6;
        if let Some(Packet::MasterToHost(m)) = out.tx {
            self.t_master_us = m.t_master_us;
            self.task = Some(MasterSample {
                x_task: m.x_task.to_si(),
                f_task: m.f_task.to_si(),
                x_m: m.x_m.to_si(),
                v_m: m.v_m.to_si(),
            });
        }
        self.task
    }

    /// No delay: the slave's previous tick reaches the core, its task the
    /// slave, within the same millisecond.
    fn follow(&mut self, x_m: f64, last: Option<&Rec>) -> Option<MasterSample> {
        let rx = last.map(|r| self.host_packet(r));
        self.tick(x_m, rx)
    }
}

/// Smooth hand motion from `x0` to `x1` starting at `t0`, taking `dur`.
fn move_to(t: f64, t0: f64, dur: f64, x0: f64, x1: f64) -> f64 {
    let u = ((t - t0) / dur).clamp(0.0, 1.0);
    x0 + (x1 - x0) * 0.5 * (1.0 - (std::f64::consts::PI * u).cos())
}

fn with_cfg(f: impl FnOnce(&mut Config)) -> Config {
    let mut c = Config::default();
    f(&mut c);
    c.validate().unwrap();
    c
}

const WALL: f64 = 0.05;

/// The operator moves to a hard wall at 5 cm in 1.5 s and presses (hand
/// 4.5 mm past the wall, about 11 N); the object vanishes at `remove_at`
/// if given.
fn press_wall(cfg: &Config, seed: u64, duration: f64, remove_at: Option<f64>) -> Vec<Rec> {
    let mut slave = Slave::wall(WALL, remove_at, seed);
    let mut master = Master::new(cfg);
    run(cfg, &mut slave, duration, |t, last| {
        master.follow(move_to(t, 0.0, 1.5, 0.0, WALL + 0.0045), last)
    })
}

/// A hand pushing with `f` into the model: it is held `f / Kp_m` beyond
/// the object the master renders (the model as the wire carries it), so
/// the master's `F_task` is `f`. Without a model it stays at `free`.
fn pushing(cfg: &Config, f: f64, last: Option<&Rec>, free: f64) -> f64 {
    last.and_then(|r| r.out.model.x_obj())
        .map_or(free, |x| Pos::from_si(x).to_si() + f / cfg.kp_m)
}

/// Largest per-tick change of the force command within `[t0, t1]`, N.
fn max_step_in(recs: &[Rec], t0: f64, t1: f64) -> f64 {
    recs.windows(2)
        .filter(|w| w[1].t >= t0 && w[1].t <= t1)
        .map(|w| (w[1].out.f_cmd - w[0].out.f_cmd).abs())
        .fold(0.0, f64::max)
}

fn jump_times(recs: &[Rec], kind: Jump) -> Vec<f64> {
    recs.iter()
        .filter(|r| r.out.jump == Some(kind))
        .map(|r| r.t)
        .collect()
}

#[test]
fn detection_happens_exactly_once_on_first_contact() {
    let cfg = Config::default();
    for seed in 1..=3 {
        let recs = press_wall(&cfg, seed, 3.0, None);
        let det = jump_times(&recs, Jump::Detection);
        assert_eq!(det.len(), 1, "seed {seed}: detections at {det:?}");
        assert!(jump_times(&recs, Jump::Removal).is_empty());
        let touch = recs.iter().find(|r| r.f_env > 0.0).unwrap().t;
        let lag = det[0] - touch;
        let at = recs.iter().find(|r| r.t == det[0]).unwrap();
        let end = recs.last().unwrap();
        println!(
            "seed {seed}: touch {touch:.3} s, detected {:.1} ms later at x_s - wall = {:.2} mm; \
             final model - x_s = {:.3} mm, epoch {}",
            lag * 1e3,
            (at.out.model.x_obj().unwrap() - WALL) * 1e3,
            (end.out.model.x_obj().unwrap() - end.x_a) * 1e3,
            end.out.jump_epoch
        );
        // Within the 1 N threshold plus the 50 Hz filter's lag of first contact.
        assert!((0.0..0.02).contains(&lag), "detection {lag} s after touch");
        // The arm is at most dx0 (its flexibility) past the surface.
        let x_det = at.out.model.x_obj().unwrap();
        assert!(x_det >= WALL && x_det < WALL + cfg.dx0, "{x_det}");
        assert_eq!(end.out.jump_epoch, 1);
        // The model has converged onto the arm position at rest.
        assert!((end.out.model.x_obj().unwrap() - end.x_a).abs() < 1e-5);
    }
}

/// A light (0.1 kg) object with 6 N of friction: pressed lightly (3 N, it
/// sticks) until 2 s, then pushed with a force-mode task `F_task` = 8 N.
fn push_sliding(cfg: &Config, seed: u64, duration: f64) -> (Vec<Rec>, f64) {
    let obj = EnvElement::Sliding {
        x: WALL,
        mass: 0.1,
        friction: 6.0,
        friction_static: 6.0,
        stiffness: 1e5,
        damping: 100.0,
    };
    let arm = arm_params();
    let moving_mass = arm.mass + arm.tool_mass + 0.1;
    let mut slave = Slave::new(arm, &[obj], seed);
    let mut master = Master::new(cfg);
    let recs = run(cfg, &mut slave, duration, |t, last| {
        let x = move_to(t, 0.0, 1.5, 0.0, WALL + 0.0015);
        let x = if t < 2.0 {
            x
        } else {
            pushing(cfg, 8.0, last, x)
        };
        master.follow(x, last)
    });
    (recs, moving_mass)
}

#[test]
fn model_follows_a_sliding_object_with_lag_v_over_lambda() {
    let cfg = Config::default();
    let (recs, _) = push_sliding(&cfg, 4, 3.6);
    let w: Vec<&Rec> = recs.iter().filter(|r| r.t > 3.2).collect();
    let n = w.len() as f64;
    let lag = w
        .iter()
        .map(|r| r.x_a - r.out.model.x_obj().unwrap())
        .sum::<f64>()
        / n;
    let v = w.iter().map(|r| r.v_a).sum::<f64>() / n;
    let expected = v / cfg.lambda();
    println!(
        "sliding at {:.1} mm/s: model lag {:.3} mm, v/lambda {:.3} mm",
        v * 1e3,
        lag * 1e3,
        expected * 1e3
    );
    assert!(v > 0.05, "the object slides ({v} m/s)");
    assert!((lag / expected - 1.0).abs() < 0.05, "{lag} vs {expected}");
    let last = recs.last().unwrap().out;
    assert_eq!((last.detections, last.removals), (1, 0));
}

#[test]
fn model_adjustment_is_a_10_hz_low_pass() {
    // Arm in contact (5 N) moving 1 mm peak about 5 cm: x_obj is x_s through
    // a first-order low-pass of 10 Hz (paper eq. 2).
    let cfg = Config::default();
    for (f, gain, phase) in [
        (10.0, std::f64::consts::FRAC_1_SQRT_2, -45.0),
        (1.0, 0.995, -5.71),
    ] {
        let mut core = SlaveCore::new(&cfg);
        let (mut s, mut c, mut n) = (0.0, 0.0, 0.0);
        let w = 2.0 * std::f64::consts::PI * f;
        for i in 0..3000 {
            let t = i as f64 * DT;
            let out = core.step(&SlaveInput {
                t,
                dt: DT,
                master: None,
                x_s: WALL + 1e-3 * (w * t).sin(),
                v_s: 0.0,
                f_sensor: 5.0,
            });
            if t >= 1.0 {
                let y = out.model.x_obj().unwrap() - WALL;
                s += y * (w * t).sin();
                c += y * (w * t).cos();
                n += 1.0;
            }
        }
        let (s, c) = (2.0 * s / n / 1e-3, 2.0 * c / n / 1e-3);
        let g = s.hypot(c);
        let ph = c.atan2(s).to_degrees();
        println!("{f} Hz: gain {g:.4} (ideal {gain}), phase {ph:.2} deg (ideal {phase})");
        assert!((g - gain).abs() < 0.01, "{g}");
        // The 1 kHz sampling adds half a period of delay: 1.8 deg at 10 Hz.
        assert!((ph - phase).abs() < 2.5, "{ph}");
    }
}

#[test]
fn removal_fires_once_when_the_object_goes() {
    let cfg = Config::default();
    let t_rm = 2.5;
    let recs = press_wall(&cfg, 5, 4.5, Some(t_rm));
    let rem = jump_times(&recs, Jump::Removal);
    assert_eq!(rem.len(), 1, "removals at {rem:?}");
    assert_eq!(jump_times(&recs, Jump::Detection).len(), 1);
    let i = recs.iter().position(|r| r.t == rem[0]).unwrap();
    let (before, at) = (&recs[i - 1], &recs[i]);
    let x_obj = before.out.model.x_obj().unwrap();
    let x_s = before.x_a;
    println!(
        "object gone at {t_rm} s, removal {:.1} ms later, arm {:.2} mm past the model",
        (rem[0] - t_rm) * 1e3,
        (x_s - x_obj) * 1e3
    );
    assert!(rem[0] > t_rm);
    // Paper 4.3: the position command starts where the arm is, then fades
    // back to the task over t_fade.
    assert_eq!(at.out.mode, Mode::Position);
    let task = at.task.unwrap();
    assert!(
        (at.out.x_cmd - recs[i - 1].x_a).abs() < 2e-4,
        "{}",
        at.out.x_cmd
    );
    let faded = recs
        .iter()
        .find(|r| r.t >= rem[0] + cfg.t_fade + 0.01)
        .unwrap();
    assert!((faded.out.x_cmd - faded.task.unwrap().x_task).abs() < 1e-12);
    let step = max_step_in(&recs, rem[0] - 0.01, rem[0] + 0.5);
    println!(
        "removal: x_cmd - x_task {:.2} mm at the jump, largest f_cmd change {step:.3} N/tick",
        (at.out.x_cmd - task.x_task) * 1e3
    );
    assert!(step < 1.0, "{step} N in one tick");
    // The arm comes to rest at the hand (the master has faded the model out).
    let end = recs.last().unwrap();
    assert_eq!(end.out.model, ObjectModel::NoObject);
    assert!(
        (end.x_a - end.task.unwrap().x_m).abs() < 2e-3,
        "{}",
        end.x_a
    );
}

#[test]
fn sensor_noise_does_not_escalate_jumps() {
    // 0.2 N rms noise on the wrist sensor, five seeds, contact, press and
    // removal: one detection and one removal each.
    let cfg = Config::default();
    for seed in 10..15 {
        let recs = press_wall(&cfg, seed, 4.0, Some(2.5));
        let last = recs.last().unwrap().out;
        assert_eq!(
            (last.detections, last.removals),
            (1, 1),
            "seed {seed}: epoch {}",
            last.jump_epoch
        );
    }
}

/// The paper's plain threshold detector (eq. 1): no hysteresis, no noise
/// margin, no compensation of the tool's inertia, and jumps without a
/// confirmation time.
fn plain_detector(c: &mut Config) {
    c.contact_release = 1.0;
    c.contact_noise_sigmas = 0.0;
    c.tool_mass = 0.0;
    c.removal_confirm_ms = 0.0;
    c.redetect_confirm_ms = 0.0;
}

fn contact_toggles(cfg: &Config, f_mean: f64, seed: u64) -> usize {
    let mut noise = Gaussian::new(seed);
    let noise_rms = arm_params().sensor_noise;
    let mut core = SlaveCore::new(cfg);
    let mut last = None;
    let mut toggles = 0;
    for i in 0..2000 {
        let out = core.step(&SlaveInput {
            t: i as f64 * DT,
            dt: DT,
            master: None,
            x_s: WALL,
            v_s: 0.0,
            f_sensor: f_mean + noise_rms * noise.sample(),
        });
        if last.is_some_and(|l| l != out.in_contact) {
            toggles += 1;
        }
        last = Some(out.in_contact);
    }
    toggles
}

#[test]
fn the_force_filter_is_what_stops_the_detector_chattering() {
    // Tool resting on the object at 1.3 N, 0.2 N rms noise, for 2 s, with
    // the paper's plain threshold detector (eq. 1: no hysteresis, no noise
    // margin); then the raw signal with the default detector, whose
    // hysteresis alone also holds the contact.
    let plain = plain_detector;
    let filtered = contact_toggles(&with_cfg(plain), 1.3, 7);
    let raw = contact_toggles(
        &with_cfg(|c| {
            plain(c);
            c.force_lpf = false;
        }),
        1.3,
        7,
    );
    let raw_hysteresis = contact_toggles(&with_cfg(|c| c.force_lpf = false), 1.3, 7);
    println!(
        "contact state changes in 2 s at 1.3 N: plain raw {raw}, plain 50 Hz filtered \
         {filtered}, raw with hysteresis {raw_hysteresis}"
    );
    assert!(raw > 100, "{raw}");
    assert!(filtered <= 2, "{filtered}");
    assert!(raw_hysteresis <= 2, "{raw_hysteresis}");
}

#[test]
fn grey_zone_switch_matches_the_inequality() {
    // Paper 2.5: force mode iff F_task > K_task (x_obj - x_task - dx0).
    let cfg = Config::default();
    let mut core = SlaveCore::new(&cfg);
    let contact = |core: &mut SlaveCore, m: Option<MasterSample>| {
        core.step(&SlaveInput {
            t: 0.0,
            dt: DT,
            master: m,
            x_s: WALL,
            v_s: 0.0,
            f_sensor: 5.0,
        })
    };
    // No object: never force mode, whatever the task.
    let m = MasterSample {
        x_task: WALL,
        f_task: 100.0,
        ..Default::default()
    };
    let out = core.step(&SlaveInput {
        t: 0.0,
        dt: DT,
        master: Some(m),
        x_s: 0.0,
        v_s: 0.0,
        f_sensor: 0.0,
    });
    assert!(!out.force_mode && out.model.x_obj().is_none());
    // In contact at x_s = WALL until the filtered force has settled.
    for _ in 0..100 {
        contact(&mut core, Some(m));
    }
    assert_eq!(contact(&mut core, Some(m)).model.x_obj(), Some(WALL));
    let mut checked = 0;
    for i in -40..=40 {
        let x_task = WALL + i as f64 * 0.25e-3;
        let boundary = cfg.k_task * (WALL - x_task - cfg.dx0);
        for df in [-1.0, -1e-9, 1e-9, 1.0, 5.0] {
            let f_task = (boundary + df).max(0.0);
            let out = contact(
                &mut core,
                Some(MasterSample {
                    x_task,
                    f_task,
                    ..Default::default()
                }),
            );
            assert_eq!(out.model.x_obj(), Some(WALL));
            assert_eq!(
                out.force_mode,
                f_task > boundary,
                "x_task {x_task} F_task {f_task} boundary {boundary}"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 405);
}

#[test]
fn force_mode_holds_f_task_on_a_stiff_wall() {
    // Light contact (3 N), then the task force steps to 10 N at 2 s.
    let cfg = Config::default();
    let mut slave = Slave::wall(WALL, None, 6);
    let k_flex = slave.arm.params.tool_stiffness;
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 4.0, |t, last| {
        let x = move_to(t, 0.0, 1.5, 0.0, WALL + 0.0015);
        let x = if t < 2.0 {
            x
        } else {
            pushing(&cfg, 10.0, last, x)
        };
        master.follow(x, last)
    });
    assert!(recs.iter().filter(|r| r.t >= 2.0).all(|r| r.out.force_mode));
    let f0 = recs.iter().find(|r| r.t >= 2.0).unwrap().f_env;
    let rise = recs
        .iter()
        .find(|r| r.t >= 2.0 && r.f_env >= f0 + 0.632 * (10.0 - f0))
        .unwrap()
        .t
        - 2.0;
    let peak = recs.iter().map(|r| r.f_env).fold(0.0, f64::max);
    let w: Vec<f64> = recs.iter().filter(|r| r.t > 3.0).map(|r| r.f_env).collect();
    let mean = w.iter().sum::<f64>() / w.len() as f64;
    let sd = (w.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / w.len() as f64).sqrt();
    // On a stiff wall the admittance mass m_d rides on the wrist's
    // flexibility: a quarter period of that mode, not m_d/G_v, sets the rise.
    let quarter = std::f64::consts::FRAC_PI_2 * (cfg.m_d / k_flex).sqrt();
    println!(
        "force step {f0:.2} -> 10 N: 63% rise {:.1} ms (m_d/G_v = {:.0} ms, quarter period of \
         m_d on the wrist {:.1} ms), peak {peak:.2} N, held {mean:.3} N +- {sd:.3} N",
        rise * 1e3,
        cfg.m_d / cfg.g_v * 1e3,
        quarter * 1e3
    );
    // Friction compensation leaves a dead band where e + 3 tanh(e/0.5) < 3 N
    // (|e| < 0.56 N): the held force is within it, steady.
    assert!((mean - 10.0).abs() < 0.56, "{mean}");
    assert!(sd < 0.05, "{sd}");
    assert!(rise > 0.5 * quarter && rise < 1.2 * quarter, "{rise}");
}

#[test]
fn force_mode_moves_with_the_admittance_time_constant() {
    // Pushing the sliding object: m dv/dt + G_v v = F_task - F_obj with m
    // the moving mass (arm + tool + object) and friction compensated, so v
    // rises to (8 - 6)/G_v with time constant m/G_v.
    let cfg = Config::default();
    let (recs, mass) = push_sliding(&cfg, 3, 4.0);
    let v_end = recs
        .iter()
        .filter(|r| r.t > 3.5)
        .map(|r| r.v_a)
        .sum::<f64>()
        / 500.0;
    let t63 = recs
        .iter()
        .find(|r| r.t >= 2.0 && r.v_a >= 0.632 * v_end)
        .unwrap()
        .t
        - 2.0;
    let tau = mass / cfg.g_v;
    println!(
        "force mode on a 6 N sliding object, F_task 8 N: v -> {:.1} mm/s (ideal {:.1}), \
         63% at {:.0} ms (m/G_v = {:.0} ms)",
        v_end * 1e3,
        2.0 / cfg.g_v * 1e3,
        t63 * 1e3,
        tau * 1e3
    );
    assert!((v_end / (2.0 / cfg.g_v) - 1.0).abs() < 0.15, "{v_end}");
    assert!((t63 / tau - 1.0).abs() < 0.2, "{t63}");
}

fn mode_switches(recs: &[Rec]) -> Vec<f64> {
    recs.windows(2)
        .filter(|w| w[0].out.mode != w[1].out.mode)
        .map(|w| w[1].t)
        .collect()
}

#[test]
fn mode_switches_never_step_the_force_command() {
    let bumpless = press_wall(&Config::default(), 8, 4.0, Some(2.5));
    let abrupt = press_wall(&with_cfg(|c| c.t_switch = 0.001), 8, 4.0, Some(2.5));
    let worst = |recs: &[Rec]| {
        mode_switches(recs)
            .iter()
            .map(|&t| max_step_in(recs, t - 0.002, t + 0.03))
            .fold(0.0, f64::max)
    };
    let (smooth, hard) = (worst(&bumpless), worst(&abrupt));
    let overall = max_step_in(&bumpless, 0.0, 4.0);
    println!(
        "{} mode switches: largest f_cmd change per tick near a switch {smooth:.3} N \
         (without the bumpless hand-over {hard:.3} N), over the whole run {overall:.3} N",
        mode_switches(&bumpless).len()
    );
    assert!(mode_switches(&bumpless).len() >= 2);
    assert!(smooth < 1.0, "{smooth}");
    assert!(hard > 3.0 * smooth, "{hard}");
}

#[test]
fn link_loss_holds_the_arm_without_a_step() {
    let cfg = Config::default();
    let mut slave = Slave::wall(1.0, None, 9);
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 3.0, |t, last| {
        // The link is down both ways from 1.0 s to 1.5 s.
        let up = !(1.0..1.5).contains(&t);
        let rx = last.filter(|_| up).map(|r| master.host_packet(r));
        let task = master.tick(move_to(t, 0.0, 2.0, 0.0, 0.1), rx);
        task.filter(|_| up)
    });
    let down = recs.iter().find(|r| r.t >= 1.0).unwrap();
    let held: Vec<&Rec> = recs.iter().filter(|r| r.t > 1.3 && r.t < 1.5).collect();
    let drift = held
        .iter()
        .map(|r| (r.x_a - down.out.x_cmd).abs())
        .fold(0.0, f64::max);
    let step = max_step_in(&recs, 0.99, 2.0);
    println!(
        "link down at 1.0 s moving at {:.0} mm/s: held within {:.2} mm of {:.1} mm, \
         largest f_cmd change {step:.3} N/tick",
        recs[999].v_a * 1e3,
        drift * 1e3,
        down.out.x_cmd * 1e3
    );
    assert_eq!(down.out.mode, Mode::Hold);
    assert!(held.iter().all(|r| r.out.mode == Mode::Hold));
    assert!(drift < 2e-3, "{drift}");
    assert!(step < 1.0, "{step}");
    assert_eq!(
        recs.last().unwrap().out.jump_epoch,
        0,
        "no jump in free space"
    );
    // Back on the task after the glide.
    let end = recs.last().unwrap();
    assert!((end.out.x_cmd - end.task.unwrap().x_task).abs() < 1e-12);
    assert!((end.x_a - 0.1).abs() < 2e-3, "{}", end.x_a);
}

#[test]
fn position_force_slave_tracks_the_master_position() {
    let cfg = with_cfg(|c| c.architecture = Architecture::PositionForce);
    let mut slave = Slave::wall(1.0, None, 11);
    let mut master = Master::new(&cfg);
    let recs = run(&cfg, &mut slave, 3.0, |t, last| {
        master.follow(move_to(t, 0.0, 1.5, 0.0, 0.08), last)
    });
    let end = recs.last().unwrap();
    // Stiction band of a PD: 3 N / Kp_s = 1.5 mm.
    println!(
        "position-force: error at rest {:.3} mm",
        (end.x_a - 0.08) * 1e3
    );
    assert!((end.x_a - 0.08).abs() <= 3.0 / cfg.kp_s + 1e-4);
    assert!(recs.iter().all(|r| !r.out.force_mode));
}

#[test]
fn position_position_defaults_are_stable_with_a_light_master() {
    // The firmware couples a 0.4 kg device with 1 N friction to the slave
    // under kp_pp, kv_pp (its joint force limit raised to the board's 20 N
    // force limit: this linear joint has no lever); the hand holds the
    // device through a 200 N/m, 5 Ns/m grip and steps 5 cm. The coupled
    // pair must settle together.
    let cfg = with_cfg(|c| c.architecture = Architecture::PositionPosition);
    let board = BoardConfig {
        torque_limit: [20.0; 3],
        ..BoardConfig::default()
    };
    let mut master = Master::on(&cfg, &board);
    let mut slave = Slave::wall(1.0, None, 12);
    let (mut x_m, mut v_m) = (0.0f64, 0.0f64);
    let mut device = Vec::new();
    let recs = run(&cfg, &mut slave, 4.0, |_, last| {
        let task = master.follow(x_m, last);
        // The grip and the core's force move the device over this tick.
        let f_hand = 200.0 * (0.05 - x_m) - 5.0 * v_m;
        v_m = friction_step(v_m, f_hand + master.f_m, 0.4, DT, 1.0, 1.0);
        x_m += DT * v_m;
        device.push((x_m, v_m));
        task
    });
    let peak_late = recs
        .iter()
        .zip(&device)
        .filter(|(r, _)| r.t > 3.0)
        .map(|(r, &(x, v))| (x - r.x_a).abs().max(v.abs() * 0.1))
        .fold(0.0, f64::max);
    let x_end = recs.last().unwrap().x_a;
    println!(
        "position-position: after 3 s |x_m - x_s| and |v_m|/10 stay below {:.3} mm; slave at {:.1} mm",
        peak_late * 1e3,
        x_end * 1e3
    );
    assert!(peak_late < 2e-3, "{peak_late}");
    assert!(x_end > 0.02, "the slave followed ({x_end})");
}

#[test]
fn a_ringing_tool_needs_the_filter_below_its_ringing() {
    // With a lightly damped tool (damping ratio 0.13 at 20 Hz) the sudden
    // release at a removal rings the wrist by +-2.5 N; what passes the
    // filter reads as contact and re-detects. Escalated runs out of 10
    // seeds with the paper's plain detector, for the raw signal, the
    // default 50 Hz and a 20 Hz filter; then the raw signal with the
    // default detector (hysteresis, noise margin, tool inertia taken off,
    // confirmation times), which holds without the filter.
    let escalated = |cfg: Config| {
        (0..10)
            .filter(|&seed| {
                let arm = SlaveArmParams {
                    tool_damping: 10.0,
                    ..arm_params()
                };
                let mut slave = Slave::new(arm, &[wall(WALL, Some(2.5))], seed);
                let mut master = Master::new(&cfg);
                let recs = run(&cfg, &mut slave, 3.0, |t, last| {
                    master.follow(move_to(t, 0.0, 1.5, 0.0, WALL + 0.0045), last)
                });
                let l = recs.last().unwrap().out;
                (l.detections, l.removals) != (1, 1)
            })
            .count()
    };
    let raw = escalated(with_cfg(|c| {
        plain_detector(c);
        c.force_lpf = false;
    }));
    let at_50 = escalated(with_cfg(plain_detector));
    let at_20 = escalated(with_cfg(|c| {
        plain_detector(c);
        c.force_lpf_hz = 20.0;
    }));
    let robust_raw = escalated(with_cfg(|c| c.force_lpf = false));
    println!(
        "ringing tool, runs with extra jumps of 10, plain detector: raw {raw}, 50 Hz {at_50}, \
         20 Hz {at_20}; default detector on the raw signal {robust_raw}"
    );
    assert!(raw > at_50, "{raw} vs {at_50}");
    assert_eq!(at_20, 0);
    assert_eq!(robust_raw, 0);
}

#[test]
fn detection_force_offset_keeps_the_arm_pressing() {
    // Paper 4.3: at a detection F_e is about F_threshold while F_task is
    // still zero, so the force law starts by pulling the arm back; the
    // optional offset (F_e - F_task, faded over t_fade) prevents that.
    let least_push = |on: bool| {
        let cfg = with_cfg(|c| c.detection_force_offset = on);
        let recs = press_wall(&cfg, 1, 2.0, None);
        let td = jump_times(&recs, Jump::Detection)[0];
        let least = recs
            .iter()
            .filter(|r| r.t >= td && r.t < td + 0.1)
            .map(|r| r.out.f_cmd)
            .fold(f64::MAX, f64::min);
        assert_eq!(recs.last().unwrap().out.detections, 1);
        (least, max_step_in(&recs, td - 0.01, td + 0.3))
    };
    let (off, off_step) = least_push(false);
    let (on, on_step) = least_push(true);
    println!(
        "least f_cmd in the 100 ms after detection: {off:.2} N without the offset, {on:.2} N \
         with it (largest change per tick {off_step:.3} / {on_step:.3} N)"
    );
    assert!(off < 0.0, "{off}");
    assert!(on > 0.0, "{on}");
    assert!(on_step < 1.0, "{on_step}");
}

#[test]
fn jumps_stay_isolated_with_a_150_ms_round_trip() {
    // The paper's delayed experiment (75 ms each way): the slave sees the
    // task 75 ms late and the master the model 75 ms late. Touch, press,
    // removal: still exactly one detection and one removal.
    use std::collections::VecDeque;
    const DELAY: usize = 75;
    for seed in 20..23 {
        let cfg = Config::default();
        let mut slave = Slave::wall(WALL, Some(4.5), seed);
        let mut master = Master::new(&cfg);
        let mut up: VecDeque<Option<MasterSample>> = VecDeque::new();
        let mut down: VecDeque<HostToMaster> = VecDeque::new();
        let recs = run(&cfg, &mut slave, 5.5, |t, last| {
            down.extend(last.map(|r| master.host_packet(r)));
            let rx = (down.len() > DELAY).then(|| down.pop_front().unwrap());
            let x_hand = move_to(t, 0.0, 2.0, 0.0, WALL + 0.0045);
            up.push_back(master.tick(x_hand, rx));
            if up.len() > DELAY {
                up.pop_front().flatten()
            } else {
                None
            }
        });
        let det = jump_times(&recs, Jump::Detection);
        let rem = jump_times(&recs, Jump::Removal);
        let at = recs.iter().find(|r| r.t == det[0]).unwrap();
        let lead = move_to(at.t, 0.0, 2.0, 0.0, WALL + 0.0045) - at.x_a;
        println!(
            "seed {seed}, 150 ms round trip: detection at {:.3} s (master {:.1} mm ahead), \
             removal at {:.3} s",
            det[0],
            lead * 1e3,
            rem.first().copied().unwrap_or(f64::NAN)
        );
        assert_eq!((det.len(), rem.len()), (1, 1), "{det:?} {rem:?}");
    }
}
