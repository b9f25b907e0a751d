//! The slave arm and its scene as a MuJoCo model (cargo feature `mujoco`):
//! physics nobody in this repository wrote, driven through the same slave
//! board as the built-in plant.
//!
//! Each physics step the host's Cartesian force command `F` (world frame,
//! within `[slave] force_limit`) becomes joint torques
//!
//! `tau = J^T F + c(q, qdot) + N (-D qdot - K (q - q_start))`
//!
//! with `J` the translational Jacobian of the tool site over the driven
//! joints, `c` MuJoCo's bias forces (gravity, Coriolis: the arm is
//! gravity-compensated, as the paper's PR2 is), and
//! `N = I - J^T (J J^T)^-1 J` the projection onto torques that put no
//! static force on the tool: a joint damping `D` and a light posture
//! spring `K` that hold the redundant joints and leave the tool to `F`.
//! The controller therefore sees what it expects of a slave: a mass that
//! moves under the commanded force, with the arm's friction.
//!
//! The reported state is the tool site's position and velocity, in the
//! scene's world frame shifted to the tool site's start (no rotation: the
//! scene's x is toward the objects and z up, as the device's). The wrist
//! force is a MuJoCo `force` sensor rotated into the world frame, with the
//! weight of the tool beyond it removed (MuJoCo reports the force of the
//! parent body on the sensor's body: in static contact, the force on the
//! environment plus the tool's weight), or, without a sensor, the sum of
//! the contact forces on the tool's geoms. `[slave] sensor_noise` adds the
//! built-in plant's seeded white noise to either.

pub mod check;
mod scene;

use std::fmt;
use std::path::Path;

use mujoco_rs::prelude::*;

use crate::plant::{limited_force, Gaussian, SlaveArmParams, Surface, Vec3};
use crate::scenario::{MujocoSpec, ScenarioError};
use crate::slave_robot::SlaveRobot;

/// Null-space joint damping, Nms/rad: damps the redundant joints'
/// motion within a second without a force at the tool.
pub const NULL_DAMPING_NMS: f64 = 2.0;
/// Null-space posture stiffness, Nm/rad: without it the redundant joints
/// drift away under the commanded forces' dynamic coupling.
pub const NULL_STIFFNESS_NM: f64 = 5.0;
/// Seeds of the sensor noise's y and z streams (the built-in arm's).
const NOISE_SEEDS: [u64; 3] = [0, 0x9E37_79B9_7F4A_7C15, 0xC2B2_AE3D_27D4_EB4F];

/// Why a MuJoCo slave could not be built: the key of `[slave.mujoco]` it
/// concerns and the reason.
#[derive(Debug, Clone, PartialEq)]
pub struct MujocoError {
    pub key: &'static str,
    pub reason: String,
}

impl fmt::Display for MujocoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "slave.mujoco.{}: {}", self.key, self.reason)
    }
}

impl std::error::Error for MujocoError {}

impl From<MujocoError> for ScenarioError {
    fn from(e: MujocoError) -> Self {
        ScenarioError::Invalid {
            key: format!("slave.mujoco.{}", e.key),
            reason: e.reason,
        }
    }
}

fn err(key: &'static str, reason: impl Into<String>) -> MujocoError {
    MujocoError {
        key,
        reason: reason.into(),
    }
}

/// A joint the force command drives: its velocity and position addresses.
#[derive(Debug, Clone, Copy)]
struct Driven {
    dof: usize,
    qpos: usize,
    q_start: f64,
}

/// The MuJoCo arm and scene of one run.
pub struct MujocoSlave {
    data: MjData<Box<MjModel>>,
    site: usize,
    sensor: Option<(usize, usize)>,
    driven: Vec<Driven>,
    /// Geoms of the tool site's body and the bodies below it.
    tool_geoms: Vec<usize>,
    /// World position of the tool site at the start: the task frame's
    /// origin, m.
    origin_m: Vec3,
    /// What the force sensor reads of the tool's weight, world frame, N.
    weight_n: Vec3,
    /// `(t, geoms)`: the geoms leave the scene at `t`, in time order.
    removals: Vec<(f64, Vec<usize>)>,
    removed: usize,
    physics_dt_s: f64,
    t_target_s: f64,
    f_cmd_n: Vec3,
    force_limit_n: f64,
    sensor_noise_n: f64,
    noise: [Gaussian; 3],
    /// Cached after each step (MuJoCo's contact forces are valid between
    /// the solver and the next collision pass).
    contact_on_tool_n: Vec3,
    wrist_n: Vec3,
    truth: Vec<Surface>,
}

impl MujocoSlave {
    /// Load `spec.model` and set the arm at its start pose (keyframe
    /// `home`, else `qpos0`).
    pub fn load(spec: &MujocoSpec, arm: &SlaveArmParams, seed: u64) -> Result<Self, MujocoError> {
        let model = load_model(&spec.model)?;
        let site = model
            .name_to_id(MjtObjBase::mjOBJ_SITE, &spec.tool_site)
            .ok_or_else(|| {
                err(
                    "tool_site",
                    format!("the model has no site `{}`", spec.tool_site),
                )
            })?;
        let physics_dt_s = model.opt().timestep;
        let steps = 1e-3 / physics_dt_s;
        if !(physics_dt_s > 0.0 && (steps - steps.round()).abs() < 1e-6 && steps.round() >= 1.0) {
            return Err(err(
                "model",
                format!(
                    "the model's timestep must divide the 1 ms control tick (got {physics_dt_s} s)"
                ),
            ));
        }
        let sensor = match &spec.force_sensor {
            Some(name) => Some(scene::force_sensor(&model, name)?),
            None => None,
        };
        let joints = scene::driven_joints(&model, site, spec.joints.as_deref())?;
        let tool_geoms = scene::subtree_geoms(&model, model.site_bodyid()[site] as usize);
        let removals = scene::removals(&model, &spec.remove)?;
        let weight_n = match sensor {
            Some((_, sensor_site)) => scene::weight_beyond(&model, sensor_site),
            None => Vec3::ZERO,
        };
        let mut data = MjData::new(Box::new(model));
        scene::start_pose(&mut data);
        // Kinematics of the start state (each step ends with the next one's).
        data.step1();
        let origin_m = Vec3::from(data.site_xpos()[site]);
        let driven = joints
            .iter()
            .map(|&(dof, qpos)| Driven {
                dof,
                qpos,
                q_start: data.qpos()[qpos],
            })
            .collect();
        let truth = scene::truth_surfaces(&data, site, &tool_geoms, origin_m, &removals)?;
        Ok(Self {
            data,
            site,
            sensor,
            driven,
            tool_geoms,
            origin_m,
            weight_n,
            removals,
            removed: 0,
            physics_dt_s,
            t_target_s: 0.0,
            f_cmd_n: Vec3::ZERO,
            force_limit_n: arm.force_limit,
            sensor_noise_n: arm.sensor_noise,
            noise: NOISE_SEEDS.map(|s| Gaussian::new(seed ^ s)),
            contact_on_tool_n: Vec3::ZERO,
            wrist_n: Vec3::ZERO,
            truth,
        })
    }

    /// The scene's surfaces in the task frame (the truth of the metrics).
    pub fn truth(&self) -> &[Surface] {
        &self.truth
    }

    /// The actuator force being applied, N.
    pub fn f_cmd_n(&self) -> Vec3 {
        self.f_cmd_n
    }

    /// Whether MuJoCo found the accelerations unstable and reset the model
    /// (it does so itself, which would jump the arm back to its start).
    pub fn mujoco_reset(&self) -> bool {
        self.data.warning()[MjtWarning::mjWARN_BADQACC as usize].number > 0
    }

    /// The contact forces of the scene on the tool's geoms in the last
    /// step, world frame, N.
    pub fn contact_force_on_tool_n(&self) -> Vec3 {
        self.contact_on_tool_n
    }

    /// Advance the physics by `dt_s` (whole model steps, so the steps stay
    /// on the model's timestep grid).
    pub fn step(&mut self, dt_s: f64) {
        self.t_target_s += dt_s;
        while self.data.time() + 0.5 * self.physics_dt_s <= self.t_target_s {
            self.remove_due();
            self.physics_step();
        }
    }

    /// Take the bodies due by now out of the scene: their geoms stop
    /// colliding.
    fn remove_due(&mut self) {
        let t = self.data.time();
        while let Some((t_remove, geoms)) = self.removals.get(self.removed) {
            if *t_remove > t + 0.5 * self.physics_dt_s {
                break;
            }
            // SAFETY: contact filtering reads geom_contype/conaffinity at
            // each collision pass; changing them between steps is one of
            // MuJoCo's documented run-time model changes, and the data
            // holds the only reference to the model.
            let model = unsafe { self.data.model_mut() };
            for &g in geoms {
                model.geom_contype_mut()[g] = 0;
                model.geom_conaffinity_mut()[g] = 0;
            }
            self.removed += 1;
        }
    }

    /// One model step: torques from the kinematics of the current state
    /// (computed by the last `step1`), the rest of the step, then the
    /// kinematics of the new state.
    fn physics_step(&mut self) {
        let tau = self.joint_torques();
        let applied = self.data.qfrc_applied_mut();
        applied.fill(0.0);
        for (d, t) in self.driven.iter().zip(tau) {
            applied[d.dof] = t;
        }
        self.data.step2();
        self.contact_on_tool_n = self.tool_contacts();
        if let Some((adr, sensor_site)) = self.sensor {
            let s = &self.data.sensordata()[adr..adr + 3];
            let r = self.data.site_xmat()[sensor_site];
            self.wrist_n = mat_vec(&r, [s[0], s[1], s[2]]) + self.weight_n;
        }
        self.data.step1();
    }

    /// `J^T F + c + N (-D qdot - K (q - q_start))` on the driven joints.
    fn joint_torques(&self) -> Vec<f64> {
        let (jacp, _) = self.data.jac_site(true, false, self.site);
        let nv = self.data.model().ffi().nv as usize;
        let (qpos, qvel, bias) = (self.data.qpos(), self.data.qvel(), self.data.qfrc_bias());
        let f = self.f_cmd_n.to_array();
        let j: Vec<[f64; 3]> = self
            .driven
            .iter()
            .map(|d| [jacp[d.dof], jacp[nv + d.dof], jacp[2 * nv + d.dof]])
            .collect();
        let posture: Vec<f64> = self
            .driven
            .iter()
            .map(|d| {
                -NULL_DAMPING_NMS * qvel[d.dof] - NULL_STIFFNESS_NM * (qpos[d.qpos] - d.q_start)
            })
            .collect();
        let null = null_space(&j, &posture);
        self.driven
            .iter()
            .zip(&j)
            .zip(null)
            .map(|((d, jc), n)| jc[0] * f[0] + jc[1] * f[1] + jc[2] * f[2] + bias[d.dof] + n)
            .collect()
    }

    /// The contact forces on the tool's geoms from everything else, world
    /// frame, N.
    fn tool_contacts(&self) -> Vec3 {
        let mut sum = Vec3::ZERO;
        for (i, c) in self.data.contact().iter().enumerate() {
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let on_tool = self.tool_geoms.contains(&g1);
            if on_tool == self.tool_geoms.contains(&g2) {
                continue;
            }
            // The force in the contact frame (normal first); the frame's
            // rows are its axes in world coordinates.
            let fc = self.data.contact_force(i);
            let f = c.frame;
            let world = Vec3::new(
                f[0] * fc[0] + f[3] * fc[1] + f[6] * fc[2],
                f[1] * fc[0] + f[4] * fc[1] + f[7] * fc[2],
                f[2] * fc[0] + f[5] * fc[1] + f[8] * fc[2],
            );
            // The normal points from geom 1 to geom 2, and the force acts
            // on geom 2 along it: on the tool as geom 2, +; as geom 1, -.
            sum += if on_tool { world * -1.0 } else { world };
        }
        sum
    }
}

impl SlaveRobot for MujocoSlave {
    fn command(&mut self, f_n: Vec3) {
        self.f_cmd_n = limited_force(f_n, self.force_limit_n);
    }

    fn sensor(&mut self) -> Vec3 {
        let s = self.sensor_noise_n;
        let [nx, ny, nz] = &mut self.noise;
        let noise = Vec3::new(nx.sample(), ny.sample(), nz.sample()) * s;
        let wrist = match self.sensor {
            Some(_) => self.wrist_n,
            // Without a sensor: the tool's push on the scene.
            None => Vec3::ZERO - self.contact_on_tool_n,
        };
        wrist + noise
    }

    fn position_m(&self) -> Vec3 {
        Vec3::from(self.data.site_xpos()[self.site]) - self.origin_m
    }

    fn velocity_m_s(&self) -> Vec3 {
        let v = self
            .data
            .object_velocity(MjtObjBase::mjOBJ_SITE, self.site, false);
        Vec3::new(v[3], v[4], v[5])
    }
}

/// Load an MJCF file, naming the file in the error.
fn load_model(path: &Path) -> Result<MjModel, MujocoError> {
    if !path.is_file() {
        return Err(err("model", format!("no MJCF file at {}", path.display())));
    }
    MjModel::from_xml(path)
        .map_err(|e| err("model", format!("MuJoCo refused {}: {e}", path.display())))
}

/// A 3x3 row-major matrix times a vector.
fn mat_vec(r: &[f64; 9], v: [f64; 3]) -> Vec3 {
    Vec3::new(
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    )
}

/// `(I - J^T (J J^T)^-1 J) tau` for the columns `j` of a 3 x n Jacobian:
/// `tau` without the part that would push on the tool. Near a singular
/// `J J^T` the projection is skipped (the posture term is small).
fn null_space(j: &[[f64; 3]], tau: &[f64]) -> Vec<f64> {
    let mut a = [[0.0; 3]; 3];
    let mut jt = [0.0; 3];
    for (c, t) in j.iter().zip(tau) {
        for r in 0..3 {
            jt[r] += c[r] * t;
            for k in 0..3 {
                a[r][k] += c[r] * c[k];
            }
        }
    }
    let Some(y) = solve3(a, jt) else {
        return tau.to_vec();
    };
    j.iter()
        .zip(tau)
        .map(|(c, t)| t - (c[0] * y[0] + c[1] * y[1] + c[2] * y[2]))
        .collect()
}

/// `a x = b` by Cramer's rule; None when `a` is (near) singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    let scale = a[0][0] * a[1][1] * a[2][2];
    if d.is_nan() || d.abs() <= 1e-9 * scale.abs().max(1e-12) {
        return None;
    }
    let mut x = [0.0; 3];
    for (i, xi) in x.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][i] = b[r];
        }
        *xi = det(m) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_space_torques_put_no_static_force_on_the_tool() {
        let j = [
            [0.1, 0.5, -0.2],
            [0.4, 0.0, 0.3],
            [-0.3, 0.2, 0.1],
            [0.05, -0.1, 0.4],
            [0.2, 0.2, 0.2],
        ];
        let tau = [1.0, -2.0, 0.5, 3.0, -1.0];
        let n = null_space(&j, &tau);
        // J N tau = 0: no force at the tool in statics.
        for r in 0..3 {
            let f: f64 = j.iter().zip(&n).map(|(c, t)| c[r] * t).sum();
            assert!(f.abs() < 1e-12, "row {r}: {f}");
        }
        // And it is a projection: applying it twice changes nothing.
        let nn = null_space(&j, &n);
        assert!(n.iter().zip(&nn).all(|(a, b)| (a - b).abs() < 1e-12));
    }
}
