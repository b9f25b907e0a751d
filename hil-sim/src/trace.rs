//! What a run records: one [`Sample`] per 1 kHz control tick, in SI units,
//! plus run-level facts. The runners (lockstep and real time) fill it; the
//! metrics, CSV and plots read it.

use serde::{Deserialize, Serialize};

/// One control tick of a run. Signs: `x` grows toward the object, contact
/// forces along `x` are `>= 0` for the paper's objects (facing `-x`), `f_m`
/// is signed along `x`; the `_y` and `_z` columns are the device frame's
/// other components (z up) of the same vectors.
/// The serde names are the CSV columns (the `csv` module), SI unit in the name.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct Sample {
    /// Simulated time, s.
    #[serde(rename = "t_s")]
    pub t: f64,
    /// Scripted hand target position, m (NaN when the hand presses by force).
    #[serde(rename = "x_hand_ref_m")]
    pub x_hand_ref: f64,
    /// Force the operator's hand applies to the device along `x`, N.
    #[serde(rename = "f_hand_N")]
    pub f_hand: f64,
    /// Master device position and velocity along the rendered axis.
    #[serde(rename = "x_m_m")]
    pub x_m: f64,
    #[serde(rename = "v_m_m_per_s")]
    pub v_m: f64,
    /// Master motor force along `x` actually applied to the device, N.
    #[serde(rename = "f_m_N")]
    pub f_m: f64,
    /// Firmware proxy position, m.
    #[serde(rename = "x_proxy_m")]
    pub x_proxy: f64,
    /// Object location rendered at the master; None = no object.
    #[serde(rename = "x_obj_master_m")]
    pub x_obj_master: Option<f64>,
    /// Stiffness of the spring rendered at the master (the spring model),
    /// N/m; None = a wall (the proxy, `Kp_m`) or no object.
    #[serde(rename = "k_master_N_per_m")]
    pub k_master: Option<f64>,
    /// The master is rendering a model jump (detection, removal or change
    /// of structure, paper 4.2).
    #[serde(with = "slave_core::log::bit")]
    pub jump_rendering: bool,
    /// Slave tool position and velocity, m and m/s.
    #[serde(rename = "x_s_m")]
    pub x_s: f64,
    #[serde(rename = "v_s_m_per_s")]
    pub v_s: f64,
    /// True contact force between tool and environment, N (>= 0).
    #[serde(rename = "f_e_N")]
    pub f_e: f64,
    /// Wrist sensor reading (with noise), N.
    #[serde(rename = "f_sensor_N")]
    pub f_sensor: f64,
    /// Object location estimated on the slave; None = no object.
    #[serde(rename = "x_obj_slave_m")]
    pub x_obj_slave: Option<f64>,
    /// Online stiffness estimate on the slave, N/m (model `spring`/`auto`).
    #[serde(rename = "k_estimate_N_per_m")]
    pub k_estimate: Option<f64>,
    /// True surface location of the environment object; None = none there.
    #[serde(rename = "x_env_m")]
    pub x_env: Option<f64>,
    /// Task as sent by the master.
    #[serde(rename = "x_task_m")]
    pub x_task: f64,
    #[serde(rename = "f_task_N")]
    pub f_task: f64,
    /// Slave task-execution mode: false = position, true = force.
    #[serde(with = "slave_core::log::bit")]
    pub force_mode: bool,
    /// Slave actuator force command, N.
    #[serde(rename = "f_cmd_N")]
    pub f_cmd: f64,
    /// Cumulative model jumps counted on the slave.
    pub detections: u32,
    pub removals: u32,
    /// Cumulative changes of model structure (wall to spring) on the slave.
    pub structure_changes: u32,
    /// Master link watchdog has faded the force out.
    #[serde(with = "slave_core::log::bit")]
    pub watchdog: bool,
    // The device frame's y and z components of the vectors above (their
    // columns keep the x component; all are 0 in a 1-D run).
    /// Scripted hand target, along y and z.
    #[serde(rename = "x_hand_ref_y_m", default)]
    pub x_hand_ref_y: f64,
    #[serde(rename = "x_hand_ref_z_m", default)]
    pub x_hand_ref_z: f64,
    /// Hand force on the device, along y and z.
    #[serde(rename = "f_hand_y_N", default)]
    pub f_hand_y: f64,
    #[serde(rename = "f_hand_z_N", default)]
    pub f_hand_z: f64,
    /// Master device position, along y and z.
    #[serde(rename = "x_m_y_m", default)]
    pub x_m_y: f64,
    #[serde(rename = "x_m_z_m", default)]
    pub x_m_z: f64,
    /// Master device velocity, along y and z.
    #[serde(rename = "v_m_y_m_per_s", default)]
    pub v_m_y: f64,
    #[serde(rename = "v_m_z_m_per_s", default)]
    pub v_m_z: f64,
    /// Master motor force, along y and z.
    #[serde(rename = "f_m_y_N", default)]
    pub f_m_y: f64,
    #[serde(rename = "f_m_z_N", default)]
    pub f_m_z: f64,
    /// Slave arm position, along y and z.
    #[serde(rename = "x_s_y_m", default)]
    pub x_s_y: f64,
    #[serde(rename = "x_s_z_m", default)]
    pub x_s_z: f64,
    /// Slave arm velocity, along y and z.
    #[serde(rename = "v_s_y_m_per_s", default)]
    pub v_s_y: f64,
    #[serde(rename = "v_s_z_m_per_s", default)]
    pub v_s_z: f64,
    /// Contact force (of the tool on the environment), along y and z.
    #[serde(rename = "f_e_y_N", default)]
    pub f_e_y: f64,
    #[serde(rename = "f_e_z_N", default)]
    pub f_e_z: f64,
    /// Wrist sensor reading, along y and z.
    #[serde(rename = "f_sensor_y_N", default)]
    pub f_sensor_y: f64,
    #[serde(rename = "f_sensor_z_N", default)]
    pub f_sensor_z: f64,
    /// Task position, along y and z.
    #[serde(rename = "x_task_y_m", default)]
    pub x_task_y: f64,
    #[serde(rename = "x_task_z_m", default)]
    pub x_task_z: f64,
    /// Task force, along y and z.
    #[serde(rename = "f_task_y_N", default)]
    pub f_task_y: f64,
    #[serde(rename = "f_task_z_N", default)]
    pub f_task_z: f64,
    /// Slave actuator force command, along y and z.
    #[serde(rename = "f_cmd_y_N", default)]
    pub f_cmd_y: f64,
    #[serde(rename = "f_cmd_z_N", default)]
    pub f_cmd_z: f64,
    /// The first scenario surface where it is now: its offset `n . p`, m
    /// (free space is `n . x >= offset`; the paper's `-x_env`), empty once
    /// it is taken away.
    #[serde(rename = "true_offset_m", default)]
    pub true_offset: Option<f64>,
    /// The slave's model slot by slot: each surface's outward normal and
    /// offset, m (empty for a free slot).
    #[serde(default)]
    pub s0_nx: Option<f64>,
    #[serde(default)]
    pub s0_ny: Option<f64>,
    #[serde(default)]
    pub s0_nz: Option<f64>,
    #[serde(rename = "s0_offset_m", default)]
    pub s0_offset: Option<f64>,
    #[serde(default)]
    pub s1_nx: Option<f64>,
    #[serde(default)]
    pub s1_ny: Option<f64>,
    #[serde(default)]
    pub s1_nz: Option<f64>,
    #[serde(rename = "s1_offset_m", default)]
    pub s1_offset: Option<f64>,
    #[serde(default)]
    pub s2_nx: Option<f64>,
    #[serde(default)]
    pub s2_ny: Option<f64>,
    #[serde(default)]
    pub s2_nz: Option<f64>,
    #[serde(rename = "s2_offset_m", default)]
    pub s2_offset: Option<f64>,
}

/// A surface of the slave's model: outward unit normal and offset, m.
pub type EstimatedSurface = ([f64; 3], f64);

impl Sample {
    /// The slave's surfaces, slot by slot.
    pub fn estimated_surfaces(&self) -> [Option<EstimatedSurface>; 3] {
        let slot = |nx: Option<f64>, ny, nz, offset| Some(([nx?, ny?, nz?], offset?));
        [
            slot(self.s0_nx, self.s0_ny, self.s0_nz, self.s0_offset),
            slot(self.s1_nx, self.s1_ny, self.s1_nz, self.s1_offset),
            slot(self.s2_nx, self.s2_ny, self.s2_nz, self.s2_offset),
        ]
    }

    /// Sets the slave's surfaces, slot by slot.
    pub fn set_estimated_surfaces(&mut self, slots: [Option<EstimatedSurface>; 3]) {
        let cols = [
            (
                &mut self.s0_nx,
                &mut self.s0_ny,
                &mut self.s0_nz,
                &mut self.s0_offset,
            ),
            (
                &mut self.s1_nx,
                &mut self.s1_ny,
                &mut self.s1_nz,
                &mut self.s1_offset,
            ),
            (
                &mut self.s2_nx,
                &mut self.s2_ny,
                &mut self.s2_nz,
                &mut self.s2_offset,
            ),
        ];
        for (slot, (nx, ny, nz, offset)) in slots.into_iter().zip(cols) {
            *nx = slot.map(|s| s.0[0]);
            *ny = slot.map(|s| s.0[1]);
            *nz = slot.map(|s| s.0[2]);
            *offset = slot.map(|s| s.1);
        }
    }
}

/// A surface of the scenario as it was given: outward unit normal, a
/// point on it (m), when it is taken away (s) and a spring's stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrueSurface {
    pub normal: [f64; 3],
    pub point: [f64; 3],
    pub removed_at: Option<f64>,
    pub stiffness: Option<f64>,
}

impl TrueSurface {
    /// `n . p`, m.
    pub fn offset(&self) -> f64 {
        (0..3).map(|i| self.normal[i] * self.point[i]).sum()
    }
}

/// One detection jump as seen on the slave.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct JumpEvent {
    pub t: f64,
    pub x_m: f64,
    pub x_s: f64,
}

/// Run-level facts.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RunInfo {
    pub id: String,
    /// "model-mediated", "position-position" or "position-force".
    pub architecture: String,
    /// Round-trip delay, s.
    pub round_trip_delay: f64,
    /// Time after a contact transition before the master has rendered the
    /// jump it causes: the host-to-master delay plus the longer of `t_fade`
    /// (removal) and `t_move` (detection), s.
    pub transition_render_time: f64,
    /// Stiffness of the environment where it is a spring (soft object), N/m.
    pub true_stiffness: Option<f64>,
    /// The master's proxy stiffness `Kp_m`, N/m (the wall model's energy).
    pub kp_m: f64,
    /// Actuator force limits, to detect saturation.
    pub master_force_limit: f64,
    pub slave_force_limit: f64,
    pub frame_bytes_max_up: usize,
    pub frame_bytes_max_down: usize,
    pub frames_up: u64,
    pub frames_down: u64,
    pub frames_lost: u64,
    pub frames_bad: u64,
    pub detection_events: Vec<JumpEvent>,
    pub sim_time: f64,
    pub wall_time: f64,
    /// The trace comes from a real run's logs (`hil-sim analyze`): `f_e` is
    /// the slave's estimate and `x_obj_master` the model delivered to the
    /// board, not the path it renders.
    pub from_logs: bool,
    /// The scenario's surfaces (empty for a trace from logs).
    pub surfaces: Vec<TrueSurface>,
}

/// A whole run.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub info: RunInfo,
    pub samples: Vec<Sample>,
}

/// Detection jumps as the samples show them: one event where the slave's
/// detection count grows.
#[derive(Debug, Default)]
pub struct JumpLog {
    last: u32,
    pub events: Vec<JumpEvent>,
}

impl JumpLog {
    pub fn record(&mut self, s: &Sample) {
        if s.detections > self.last {
            self.events.push(JumpEvent {
                t: s.t,
                x_m: s.x_m,
                x_s: s.x_s,
            });
        }
        self.last = s.detections;
    }
}
