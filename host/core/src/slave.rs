//! The slave-side controller as a pure core: model estimation (paper 2.2,
//! 4.1, [`crate::estimator`]) and task execution (paper 2.5, 4.3, and the
//! slave sides of the baselines of 5.2, [`crate::executor`]). No I/O, no
//! clock: the caller passes time, the newest (delayed) master task and the
//! arm's state, and gets the actuator force back. SI units, f64.
//!
//! The model estimator runs in every architecture (its jumps are counted in
//! the baselines too); only model-mediated execution uses it.

use protocol::{Force, Pos};

use crate::config::Config;
pub use crate::config::NOMINAL_DT;
pub use crate::estimator::Jump;
use crate::estimator::ModelEstimator;
use crate::executor::{Arm, TaskExecutor};
pub use crate::executor::{MasterSample, MasterSample3, Mode};
use crate::model::{Model3, ObjectModel, MAX_SURFACES};
use crate::vec3::Vec3;

/// Inputs of one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlaveInput {
    /// Time of this tick, s (recorded with jumps; the law uses `dt`).
    pub t: f64,
    /// Time since the previous tick, s (nominally 0.001).
    pub dt: f64,
    /// Newest master task after the delay line; `None` = master link down:
    /// the arm holds where it was when the link went down.
    pub master: Option<MasterSample>,
    /// Arm (tool) position and velocity, m and m/s.
    pub x_s: f64,
    pub v_s: f64,
    /// Wrist force sensor along `x`, N (push on the object > 0).
    pub f_sensor: f64,
}

/// Inputs of one control tick in 3-D, in the device frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlaveInput3 {
    /// Time of this tick, s, and since the previous, s.
    pub t: f64,
    pub dt: f64,
    /// Newest master task after the delay line; `None` = master link down.
    pub master: Option<MasterSample3>,
    /// Arm (tool) position and velocity, m and m/s.
    pub x_s: Vec3,
    pub v_s: Vec3,
    /// Wrist force sensor, N (the tool's push on the environment).
    pub f_sensor: Vec3,
}

impl From<&SlaveInput> for SlaveInput3 {
    fn from(i: &SlaveInput) -> Self {
        SlaveInput3 {
            t: i.t,
            dt: i.dt,
            master: i.master.map(MasterSample3::from),
            x_s: Vec3::along_x(i.x_s),
            v_s: Vec3::along_x(i.v_s),
            f_sensor: Vec3::along_x(i.f_sensor),
        }
    }
}

/// Outputs of one control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlaveOutput {
    /// Actuator force command, N, clamped to `slave_force_limit`.
    pub f_cmd: f64,
    /// The slave's model of the object after this tick.
    pub model: ObjectModel,
    /// Newest online stiffness estimate, N/m (`model` = `spring` or `auto`).
    pub k_estimate: Option<f64>,
    /// Incremented (wrapping) on every jump.
    pub jump_epoch: u8,
    /// Force mode (paper 2.5 grey zone) this tick.
    pub force_mode: bool,
    /// Position command of the position law (task + offsets), m; in force
    /// mode the task position.
    pub x_cmd: f64,
    /// Low-passed sensor force `F_e` used by the detector and the force law.
    pub f_e_filtered: f64,
    /// Contact detector output (paper eq. 1).
    pub in_contact: bool,
    /// Jumps so far.
    pub detections: u32,
    pub removals: u32,
    /// Changes of model structure (wall to spring) so far.
    pub structure_changes: u32,
    /// The jump of this tick, if any.
    pub jump: Option<Jump>,
    /// The law in charge.
    pub mode: Mode,
    /// The 3-D model: every slot's surface (normal, offset, structure) and
    /// its epoch.
    pub model3: Model3,
    /// The jump of each slot this tick.
    pub jumps: [Option<Jump>; MAX_SURFACES],
    /// The slots under force control along their normal.
    pub force_slots: [bool; MAX_SURFACES],
    /// Actuator force command and position command as vectors, N and m.
    pub f_cmd3: Vec3,
    pub x_cmd3: Vec3,
}

/// Slave-side controller state: the estimator and the executor.
#[derive(Debug, Clone)]
pub struct SlaveCore {
    estimator: ModelEstimator,
    executor: TaskExecutor,
    /// Last finite inputs, used when an input is not finite.
    last_x: Vec3,
    last_v: Vec3,
    last_f: Vec3,
}

impl SlaveCore {
    /// A core at rest: no object, position mode, epoch 0. `cfg` should have
    /// passed [`Config::validate`]; out-of-range values are still handled
    /// without panicking.
    pub fn new(cfg: &Config) -> Self {
        SlaveCore {
            estimator: ModelEstimator::new(cfg),
            executor: TaskExecutor::new(cfg),
            last_x: Vec3::ZERO,
            last_v: Vec3::ZERO,
            last_f: Vec3::ZERO,
        }
    }

    /// The present model of the object along `x` (the 1-D object).
    pub fn model(&self) -> ObjectModel {
        self.estimator.model().along_x()
    }

    /// The present model in 3-D.
    pub fn model3(&self) -> Model3 {
        self.estimator.model()
    }

    /// Current jump epoch.
    pub fn jump_epoch(&self) -> u8 {
        self.estimator.jump_epoch()
    }

    /// Time (`SlaveInput::t`) of the latest jump.
    pub fn last_jump_t(&self) -> Option<f64> {
        self.estimator.last_jump_t()
    }

    /// One control tick (1 kHz) along `x` (the paper's 1-DOF case).
    pub fn step(&mut self, input: &SlaveInput) -> SlaveOutput {
        self.step3(&SlaveInput3::from(input))
    }

    /// One control tick (1 kHz) in 3-D.
    pub fn step3(&mut self, input: &SlaveInput3) -> SlaveOutput {
        let dt = if input.dt.is_finite() && input.dt > 0.0 {
            input.dt.min(0.1)
        } else {
            NOMINAL_DT
        };
        // Inputs limited to what the wire can carry (+-134 m, m/s, kN).
        let (x_max, f_max) = (Pos::MAX.to_si(), Force::MAX.to_si());
        let x_s = finite_or(input.x_s, &mut self.last_x).map(|c| c.clamp(-x_max, x_max));
        let v_s = finite_or(input.v_s, &mut self.last_v).map(|c| c.clamp(-x_max, x_max));
        let f_sensor = finite_or(input.f_sensor, &mut self.last_f).map(|c| c.clamp(-f_max, f_max));

        let est = self.estimator.step(input.t, dt, (x_s, v_s), f_sensor);
        let f_e = est.force.f_sensor_filtered;
        // A task that is not finite is treated like a silent link.
        let master = input.master.filter(MasterSample3::is_finite);
        let arm = Arm { x_s, v_s, f_e };
        let cmd = self.executor.step(dt, master, (&est.model, est.jumps), arm);
        let (detections, removals, structure_changes) = self.estimator.jumps();
        SlaveOutput {
            f_cmd: cmd.f_cmd.x(),
            model: est.model.along_x(),
            k_estimate: self.estimator.k_estimate(),
            jump_epoch: self.estimator.jump_epoch(),
            force_mode: cmd.mode == Mode::Force,
            x_cmd: cmd.x_cmd.x(),
            f_e_filtered: f_e.x(),
            in_contact: est.in_contact,
            detections,
            removals,
            structure_changes,
            jump: est.jump(),
            mode: cmd.mode,
            model3: est.model,
            jumps: est.jumps,
            force_slots: cmd.force_slots,
            f_cmd3: cmd.f_cmd,
            x_cmd3: cmd.x_cmd,
        }
    }
}

/// Each component of `v`, or where it is not finite the last finite one.
fn finite_or(v: Vec3, last: &mut Vec3) -> Vec3 {
    for (c, l) in v.0.iter().zip(last.0.iter_mut()) {
        if c.is_finite() {
            *l = *c;
        }
    }
    *last
}
#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn input(x_s: f64, f_sensor: f64, master: Option<MasterSample>) -> SlaveInput {
        SlaveInput {
            t: 0.0,
            dt: NOMINAL_DT,
            master,
            x_s,
            v_s: 0.0,
            f_sensor,
        }
    }

    #[test]
    fn command_is_clamped_to_the_slave_force_limit() {
        let cfg = Config::default();
        let mut core = SlaveCore::new(&cfg);
        let far = MasterSample {
            x_task: 10.0,
            ..Default::default()
        };
        let out = core.step(&input(0.0, 0.0, Some(far)));
        assert_eq!(out.f_cmd, cfg.slave_force_limit);
    }

    #[test]
    fn a_saturated_command_is_handed_over_without_windup() {
        // Saturated toward a task 10 m away, then the link drops: the hold
        // law starts at the limit and the hand-over fades from there.
        let cfg = Config::default();
        let mut core = SlaveCore::new(&cfg);
        let far = MasterSample {
            x_task: 10.0,
            ..Default::default()
        };
        for _ in 0..10 {
            core.step(&input(0.0, 0.0, Some(far)));
        }
        let mut prev = cfg.slave_force_limit;
        let bound = cfg.slave_force_limit * std::f64::consts::FRAC_PI_2 * NOMINAL_DT / cfg.t_switch;
        for i in 0..100 {
            let out = core.step(&input(0.0, 0.0, None));
            if i == 0 {
                assert_eq!(out.f_cmd, prev);
            }
            assert!(
                (out.f_cmd - prev).abs() <= bound + 1e-9,
                "tick {i}: {prev} -> {}",
                out.f_cmd
            );
            prev = out.f_cmd;
        }
        assert!(prev.abs() < 1e-9, "held at rest: {prev}");
    }

    #[test]
    fn jump_epoch_wraps() {
        let mut core = SlaveCore::new(&Config::default());
        // Alternate hard contact far behind the model (detection) and free
        // space far ahead of it (removal): one jump per phase.
        for k in 0..300u32 {
            let x = if k % 2 == 0 { 0.0 } else { 1.0 };
            let f = if k % 2 == 0 { 50.0 } else { 0.0 };
            // The arm arrives, then the force begins (contact onset is
            // where the force rose) or stays away long enough for a removal.
            for i in 0..40 {
                core.step(&input(x, if i < 10 { 0.0 } else { f }, None));
            }
        }
        assert_eq!(core.jump_epoch(), (300u32 % 256) as u8);
    }

    #[test]
    fn a_soft_object_becomes_a_spring_in_one_jump_and_keeps_its_detection_count() {
        use crate::config::ModelChoice;
        let cfg = Config {
            model: ModelChoice::Spring,
            ..Config::default()
        };
        let mut core = SlaveCore::new(&cfg);
        // Free approach, then a 600 N/m object at 30 mm (behind the 10 kN/m
        // mount) pressed 0-15 mm deep at 1 Hz, the task following the arm.
        let (k, mount, surface) = (600.0, cfg.tool_mount_stiffness, 0.03);
        let mut last = SlaveOutput::default();
        let mut epochs = Vec::new();
        for n in 0..3000 {
            let t = n as f64 * NOMINAL_DT;
            let tool = surface - 0.01 + 0.0125 * (1.0 - (std::f64::consts::PI * t).cos());
            let f = k * (tool - surface).max(0.0);
            let v = 0.0125 * std::f64::consts::PI * (std::f64::consts::PI * t).sin();
            let x_s = tool + f / mount;
            let m = MasterSample {
                x_task: x_s,
                f_task: f,
                x_m: x_s,
                v_m: v,
            };
            last = core.step(&SlaveInput {
                t,
                dt: NOMINAL_DT,
                master: Some(m),
                x_s,
                v_s: v,
                f_sensor: f,
            });
            if last.jump.is_some() {
                epochs.push((last.jump, last.jump_epoch));
            }
        }
        assert_eq!(
            epochs,
            vec![(Some(Jump::Detection), 1), (Some(Jump::Structure), 2)]
        );
        assert_eq!((last.detections, last.structure_changes), (1, 1));
        let k_model = last.model.k_obj().expect("a spring");
        assert!((k_model / k - 1.0).abs() < 0.05, "{k_model}");
        let x_obj = last.model.x_obj().expect("an object");
        assert!((x_obj - surface).abs() < 5e-4, "{x_obj}");
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e3..1e3f64,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            Just(1e300),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn any_input_gives_a_finite_bounded_command(
            seq in proptest::collection::vec(
                (any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any_f64(), any::<bool>()),
                1..60,
            )
        ) {
            let cfg = Config::default();
            let mut core = SlaveCore::new(&cfg);
            for (dt, x, v, f, xt, ft, link) in seq {
                let out = core.step(&SlaveInput {
                    t: 0.0,
                    dt,
                    master: link.then_some(MasterSample { x_task: xt, f_task: ft, x_m: xt, v_m: v }),
                    x_s: x,
                    v_s: v,
                    f_sensor: f,
                });
                prop_assert!(out.f_cmd.is_finite());
                prop_assert!(out.f_cmd.abs() <= cfg.slave_force_limit);
                prop_assert!(out.x_cmd.is_finite() && out.f_e_filtered.is_finite());
                prop_assert!(out.model.x_obj().is_none_or(f64::is_finite));
            }
        }
    }
}
