//! The simulated bench both runners drive: the plants (hand, master
//! device, slave arm, environment), the emulated master board (the real
//! firmware on simulated encoders, motors and serial) and the emulated
//! slave board, with one physics step and one way to record a tick. The
//! lockstep runner (the `runner` module) connects the boards to the host
//! engine in memory; the real-time runner (the `realtime` module) connects
//! them to `mmt-host` over pseudo-terminals. The host side is theirs.

use std::fmt;

use firmware::master::Telemetry;
use firmware::BoardConfig;

use crate::boards::{master_board, motor_torques, SimMasterBoard, SlaveBoard};
use crate::plant::{
    Environment3, Hand3, MasterDevice, MasterDevice3, MasterPlant, OutOfWorkspace, Rail, SlaveArm3,
    Surface, Vec3,
};
use crate::scenario::{Scenario, ScenarioError};
use crate::slave_plant::SlavePlant;
use crate::trace::Sample;

/// Why a run could not be completed.
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The scenario does not validate.
    Scenario(ScenarioError),
    /// The master device left the reachable workspace (inverse kinematics
    /// has no solution).
    Workspace { t: f64, x: f64 },
    /// A plant state became non-finite.
    Diverged { t: f64, what: &'static str },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Scenario(e) => write!(f, "{e}"),
            SimError::Workspace { t, x } => write!(
                f,
                "master device out of its workspace at t = {t:.3} s (x = {x:.4} m)"
            ),
            SimError::Diverged { t, what } => {
                write!(f, "simulation diverged at t = {t:.3} s: {what} not finite")
            }
        }
    }
}

impl std::error::Error for SimError {}

impl From<ScenarioError> for SimError {
    fn from(e: ScenarioError) -> Self {
        SimError::Scenario(e)
    }
}

/// Plants and boards of one run.
pub struct Rig {
    pub hand: Hand3,
    pub master: MasterPlant,
    pub board: SimMasterBoard,
    pub arm: SlavePlant,
    pub slave_board: SlaveBoard,
    /// The built-in arm's physics; with a MuJoCo arm only the truth the
    /// metrics compare with (the scene's surfaces, present or removed).
    pub env: Environment3,
    /// The environment's surfaces as built (the run's truth).
    truth: Vec<Surface>,
    substeps: u32,
}

fn workspace(e: OutOfWorkspace, t: f64) -> SimError {
    SimError::Workspace { t, x: e.x }
}

fn finite(t: f64, v: f64, what: &'static str) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::Diverged { t, what })
    }
}

impl Rig {
    /// The bench of scenario `s` (already validated), master board built
    /// from `bcfg`, everything at rest at `t = 0`.
    pub fn new(s: &Scenario, bcfg: &BoardConfig) -> Result<Self, SimError> {
        let geom = Rail::from_board(bcfg);
        let hand = s.operator.hand();
        let to_err = |e| workspace(e, 0.0);
        let master = if s.on_x_axis() {
            MasterPlant::Rail(MasterDevice::new(s.master, geom, hand.mass()).map_err(to_err)?)
        } else {
            MasterPlant::Free(MasterDevice3::new(s.master, geom, hand.mass()).map_err(to_err)?)
        };
        let (arm, truth) = slave_plant(s)?;
        Ok(Self {
            hand,
            master,
            board: master_board(bcfg),
            arm,
            slave_board: SlaveBoard::new(s.slave.command_timeout),
            env: Environment3::new(&truth),
            truth,
            substeps: s.substeps,
        })
    }

    /// The surfaces of the run's environment, as built (removed ones too).
    pub fn truth(&self) -> &[Surface] {
        &self.truth
    }

    /// One master board tick at `now_us` (run time `t`): encoders from the
    /// plant, `rx` into its serial line, the firmware tick, the motor
    /// torques back to the plant. The bytes the board wrote are appended
    /// to `tx` (a buffer the caller may keep from tick to tick).
    pub fn master_tick(
        &mut self,
        now_us: u64,
        t: f64,
        rx: &[u8],
        tx: &mut Vec<u8>,
    ) -> Result<(), SimError> {
        self.master.update_joints().map_err(|e| workspace(e, t))?;
        self.board.encoders_mut().counts = self.master.encoder_counts();
        self.board.serial_mut().rx.push(rx);
        // The emulated parts are infallible.
        let _ = self.board.tick(now_us as u32);
        self.master.set_torques(motor_torques(&mut self.board));
        let serial = self.board.serial_mut();
        tx.extend_from_slice(serial.tx.as_slice());
        serial.tx.clear();
        Ok(())
    }

    /// One slave board tick: command watchdog, sensor sample, state frame
    /// appended to `out`. Returns the sensor reading, N.
    pub fn slave_tick(&mut self, now_us: u64, out: &mut Vec<u8>) -> Vec3 {
        self.slave_board.tick(now_us, self.arm.robot(), out)
    }

    /// Bytes from the host reach the slave board; replies go to `out`.
    pub fn slave_receive(&mut self, now_us: u64, bytes: &[u8], out: &mut Vec<u8>) {
        self.slave_board
            .receive(now_us, bytes, self.arm.robot(), out);
    }

    /// Firmware telemetry of the master board.
    pub fn telemetry(&self) -> Telemetry {
        self.board.core().telemetry()
    }

    /// The plant side of the sample of `t` (master device, firmware
    /// telemetry, arm, environment) with the wrist sensor's reading
    /// `f_sensor`; the slave-controller fields stay at their defaults for
    /// the runner to fill.
    pub fn sample(&self, t: f64, f_sensor: Vec3) -> Sample {
        let tel = self.telemetry();
        let (x_m, v_m, f_m) = self.master.state();
        let (x_ref, f_hand) = (self.hand.target(t), self.hand_force(t));
        let f_e = on_environment(self.arm.contact_force_on_tool_n(&self.env));
        let (x_s, v_s, f_cmd) = self.arm.state();
        Sample {
            t,
            x_hand_ref: x_ref.x,
            f_hand: f_hand.x,
            x_m: x_m.x,
            v_m: v_m.x,
            f_m: f_m.x,
            x_proxy: tel.x_proxy().to_si(),
            x_obj_master: tel.x_obj().map(|p| p.to_si()),
            k_master: tel.model_stiffness().map(|k| k.to_si()),
            jump_rendering: tel.jump_in_progress(),
            x_s: x_s.x,
            v_s: v_s.x,
            f_e: f_e.x,
            f_sensor: f_sensor.x,
            x_env: self.nearest_surface_x(),
            x_task: tel.x_proxy().to_si(),
            f_task: tel.f_task().to_si(),
            f_cmd: f_cmd.x,
            watchdog: tel.watchdog,
            x_hand_ref_y: x_ref.y,
            x_hand_ref_z: x_ref.z,
            f_hand_y: f_hand.y,
            f_hand_z: f_hand.z,
            x_m_y: x_m.y,
            x_m_z: x_m.z,
            v_m_y: v_m.y,
            v_m_z: v_m.z,
            f_m_y: f_m.y,
            f_m_z: f_m.z,
            x_s_y: x_s.y,
            x_s_z: x_s.z,
            v_s_y: v_s.y,
            v_s_z: v_s.z,
            f_e_y: f_e.y,
            f_e_z: f_e.z,
            f_sensor_y: f_sensor.y,
            f_sensor_z: f_sensor.z,
            f_cmd_y: f_cmd.y,
            f_cmd_z: f_cmd.z,
            x_task_y: tel.space.x_proxy_nm[1] as f64 * 1e-9,
            x_task_z: tel.space.x_proxy_nm[2] as f64 * 1e-9,
            f_task_y: tel.space.f_task_un[1] as f64 * 1e-6,
            f_task_z: tel.space.f_task_un[2] as f64 * 1e-6,
            true_offset: self.env.surface(0).map(|s| s.normal().dot(s.point_m)),
            ..Sample::default()
        }
    }

    /// Physics over `[t, t + 1 ms)` in `substeps` steps, torques and
    /// actuator force held (zero-order hold); refuses a non-finite state.
    pub fn step(&mut self, t: f64) -> Result<(), SimError> {
        let n_sub = self.substeps.max(1);
        let dt = 1e-3 / n_sub as f64;
        for i in 0..n_sub {
            let ts = t + i as f64 * dt;
            self.env.update_presence(ts);
            let f_hand = self.hand_force(ts);
            self.master.step(dt, f_hand);
            self.arm.step(dt, &mut self.env);
        }
        finite(t, self.master.state().0.norm(), "master position")?;
        match self.arm.diverged() {
            Some(what) => Err(SimError::Diverged { t, what }),
            None => Ok(()),
        }
    }

    /// The hand's force on the master device, N.
    fn hand_force(&self, t: f64) -> Vec3 {
        let (x_m, v_m, _) = self.master.state();
        self.hand.force(t, x_m, v_m)
    }

    /// Where the device's x axis enters the nearest object present, m (the
    /// paper's `x` of an object facing `-x`); None when no surface present
    /// faces the approach along `+x`.
    fn nearest_surface_x(&self) -> Option<f64> {
        self.env
            .present()
            .filter(|s| s.normal().x < 0.0)
            .map(|s| s.point_m.dot(s.normal()) / s.normal().x)
            .min_by(f64::total_cmp)
    }
}

/// The slave arm of `s` and the surfaces of its environment: the built-in
/// plants, or the MuJoCo model of `[slave.mujoco]` and the surfaces of its
/// scene.
fn slave_plant(s: &Scenario) -> Result<(SlavePlant, Vec<Surface>), SimError> {
    match &s.mujoco {
        None => Ok((
            SlavePlant::Builtin(Box::new(SlaveArm3::new(s.slave, s.seed))),
            s.surfaces(),
        )),
        #[cfg(feature = "mujoco")]
        Some(spec) => {
            let m = crate::mujoco::MujocoSlave::load(spec, &s.slave, s.seed)
                .map_err(|e| SimError::Scenario(e.into()))?;
            let truth = m.truth().to_vec();
            Ok((SlavePlant::Mujoco(Box::new(m)), truth))
        }
        #[cfg(not(feature = "mujoco"))]
        Some(_) => Err(SimError::Scenario(ScenarioError::Invalid {
            key: crate::scenario::mujoco::TABLE.into(),
            reason: crate::scenario::mujoco::HOW_TO_ENABLE.into(),
        })),
    }
}

/// The force of the tool on the environment from the environment's force
/// on the tool, N: along `x`, the paper's contact force (`>= 0` on an
/// object facing `-x`; `0 - f` keeps a zero force +0, as a sum of contacts
/// starts).
fn on_environment(f_on_tool_n: Vec3) -> Vec3 {
    Vec3::ZERO - f_on_tool_n
}
