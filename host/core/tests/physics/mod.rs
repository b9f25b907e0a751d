//! The rig of the slave physics tests: the simulated plants of the `plant`
//! crate (the ones hil-sim runs) and the shipped master firmware around a
//! [`SlaveCore`], and helpers to read a run. Each test binary uses a part.
#![allow(dead_code)]

use firmware::master::{MasterCore, TickInput};
use firmware::{BoardConfig, Linear1Dof};
use plant::{Environment3, SlaveArm3, SlaveArmParams, SlidingObject, Surface, SurfaceKind, Vec3};
use protocol::{
    Architecture, Feedback, Force, Hello, HostToMaster, Packet, Pos, Vel, ECHO_MASK,
    PROTOCOL_VERSION,
};
use slave_core::config::Config;
use slave_core::slave::{Jump, MasterSample, SlaveCore, SlaveInput, SlaveOutput};

pub const DT: f64 = 1e-3;
pub const SUBSTEPS: usize = 100;

/// The arm of these tests: no joint damping and stiction equal to the
/// kinetic friction, a soft, lightly damped tool mount without play, and
/// an actuator these tests never saturate.
pub fn arm_params() -> SlaveArmParams {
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
pub fn wall(x: f64, removed_at: Option<f64>) -> Surface {
    let wall = facing_minus_x(x);
    match removed_at {
        Some(t) => wall.removed_at(t).expect("valid removal time"),
        None => wall,
    }
}

/// A hard surface (1e5 N/m, 100 Ns/m) at `x` facing `-x`: the 1-D object.
fn facing_minus_x(x: f64) -> Surface {
    let minus_x = Vec3::new(-1.0, 0.0, 0.0);
    Surface::new(SurfaceKind::Wall, minus_x, Vec3::along_x(x), 1e5, 100.0).expect("valid wall")
}

/// Arm, flexible tool, wrist sensor and environment.
pub struct Slave {
    pub arm: SlaveArm3,
    pub env: Environment3,
}

impl Slave {
    pub fn new(params: SlaveArmParams, env: &[Surface], seed: u64) -> Slave {
        Slave {
            arm: SlaveArm3::new(params, seed),
            env: Environment3::new(env),
        }
    }

    pub fn wall(x: f64, removed_at: Option<f64>, seed: u64) -> Slave {
        Slave::new(arm_params(), &[wall(x, removed_at)], seed)
    }

    /// What the controller measures: arm position and velocity (the tool's
    /// flexibility is invisible to the encoders) and the wrist force.
    pub fn sense(&mut self) -> (f64, f64, f64) {
        (self.arm.x_m.x, self.arm.v_m_s.x, self.arm.sensor().x)
    }

    /// Apply actuator force `u` for the control period starting at `t`.
    pub fn advance(&mut self, t: f64, u: f64) {
        self.arm.command(Vec3::along_x(u));
        let h = DT / SUBSTEPS as f64;
        for i in 0..SUBSTEPS {
            self.env.update_presence(t + i as f64 * h);
            self.arm.step(h, &mut self.env);
        }
    }

    /// True contact force between tool and environment, N (>= 0).
    pub fn contact_force(&self) -> f64 {
        0.0 - self.env.force_at(self.arm.x_tool_m, self.arm.v_tool_m_s).x
    }
}

/// One control tick of a run.
#[derive(Debug, Clone, Copy)]
pub struct Rec {
    pub t: f64,
    pub out: SlaveOutput,
    pub task: Option<MasterSample>,
    /// Arm state at the end of the tick.
    pub x_a: f64,
    pub v_a: f64,
    /// Wrist sensor reading of the tick, N.
    pub f_sensor: f64,
    pub f_env: f64,
}

/// Run the core against the slave for `duration`; `task(t, previous
/// tick)` plays the master side and its link.
pub fn run(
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
            x_a: slave.arm.x_m.x,
            v_a: slave.arm.v_m_s.x,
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
pub struct Master {
    pub core: MasterCore<Linear1Dof>,
    pub now_us: u32,
    pub seq: u16,
    /// The newest task the core sent; a tick whose packet is an event
    /// (status) leaves it standing, as the host engine does.
    pub task: Option<MasterSample>,
    pub t_master_us: u32,
    /// Force the core commands along the axis, N.
    pub f_m: f64,
    pub architecture: Architecture,
}

impl Master {
    pub fn new(cfg: &Config) -> Master {
        Master::on(cfg, &BoardConfig::default())
    }

    /// A core of board `board` in a session opened with `cfg`'s `Hello`.
    pub fn on(cfg: &Config, board: &BoardConfig) -> Master {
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
            architecture: cfg.architecture,
        };
        // Sends the HelloAck.
        m.tick(0.0, None);
        m
    }

    /// The host's packet of tick `r`: its model, or for the baselines the
    /// slave's state.
    pub fn host_packet(&mut self, r: &Rec) -> HostToMaster {
        self.seq = self.seq.wrapping_add(1);
        let feedback = match self.architecture {
            Architecture::ModelMediated => Feedback::Model(r.out.model3.to_wire()),
            Architecture::PositionPosition | Architecture::PositionForce => Feedback::Slave {
                x_s: protocol::Vec3::along_x(Pos::from_si(r.x_a)),
                v_s: protocol::Vec3::along_x(Vel::from_si(r.v_a)),
                f_e: protocol::Vec3::along_x(Force::from_si(r.f_sensor)),
            },
        };
        HostToMaster {
            seq: self.seq,
            t_echo_us: self.t_master_us & ECHO_MASK,
            feedback,
        }
    }

    /// One millisecond with the device at `x_m` and `rx` from the host
    /// (`None`: nothing arrived); returns the newest task.
    pub fn tick(&mut self, x_m: f64, rx: Option<HostToMaster>) -> Option<MasterSample> {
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
                x_task: m.x_task.x.to_si(),
                f_task: m.f_task.x.to_si(),
                x_m: m.x_m.x.to_si(),
                v_m: m.v_m.x.to_si(),
            });
        }
        self.task
    }

    /// No delay: the slave's previous tick reaches the core, its task the
    /// slave, within the same millisecond.
    pub fn follow(&mut self, x_m: f64, last: Option<&Rec>) -> Option<MasterSample> {
        let rx = last.map(|r| self.host_packet(r));
        self.tick(x_m, rx)
    }
}

/// Smooth hand motion from `x0` to `x1` starting at `t0`, taking `dur`.
pub fn move_to(t: f64, t0: f64, dur: f64, x0: f64, x1: f64) -> f64 {
    let u = ((t - t0) / dur).clamp(0.0, 1.0);
    x0 + (x1 - x0) * 0.5 * (1.0 - (std::f64::consts::PI * u).cos())
}

pub fn with_cfg(f: impl FnOnce(&mut Config)) -> Config {
    let mut c = Config::default();
    f(&mut c);
    c.validate().unwrap();
    c
}

pub const WALL: f64 = 0.05;

/// The operator moves to a hard wall at 5 cm in 1.5 s and presses (hand
/// 4.5 mm past the wall, about 11 N); the object vanishes at `remove_at`
/// if given.
pub fn press_wall(cfg: &Config, seed: u64, duration: f64, remove_at: Option<f64>) -> Vec<Rec> {
    let mut slave = Slave::wall(WALL, remove_at, seed);
    let mut master = Master::new(cfg);
    run(cfg, &mut slave, duration, |t, last| {
        master.follow(move_to(t, 0.0, 1.5, 0.0, WALL + 0.0045), last)
    })
}

/// A hand pushing with `f` into the model: it is held `f / Kp_m` beyond
/// the object the master renders (the model as the wire carries it), so
/// the master's `F_task` is `f`. Without a model it stays at `free`.
pub fn pushing(cfg: &Config, f: f64, last: Option<&Rec>, free: f64) -> f64 {
    last.and_then(|r| r.out.model.x_obj())
        .map_or(free, |x| Pos::from_si(x).to_si() + f / cfg.kp_m)
}

/// Largest per-tick change of the force command within `[t0, t1]`, N.
pub fn max_step_in(recs: &[Rec], t0: f64, t1: f64) -> f64 {
    recs.windows(2)
        .filter(|w| w[1].t >= t0 && w[1].t <= t1)
        .map(|w| (w[1].out.f_cmd - w[0].out.f_cmd).abs())
        .fold(0.0, f64::max)
}

pub fn jump_times(recs: &[Rec], kind: Jump) -> Vec<f64> {
    recs.iter()
        .filter(|r| r.out.jump == Some(kind))
        .map(|r| r.t)
        .collect()
}

/// A light (0.1 kg) object with 6 N of friction: pressed lightly (3 N, it
/// sticks) until 2 s, then pushed with a force-mode task `F_task` = 8 N.
pub fn push_sliding(cfg: &Config, seed: u64, duration: f64) -> (Vec<Rec>, f64) {
    let obj = facing_minus_x(WALL)
        .sliding(SlidingObject {
            mass_kg: 0.1,
            friction_n: 6.0,
            friction_static_n: 6.0,
        })
        .expect("valid object");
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
