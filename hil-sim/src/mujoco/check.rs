//! `hil-sim mujoco-check`: a static press test of a MuJoCo slave, to see
//! that a model (yours, or one from MuJoCo Menagerie) reads right before a
//! teleoperation run: for each surface of its scene, the tool is pushed
//! into it with open-loop forces and the contact stiffness, the wrist
//! sensor against the contact forces, and the sensor's offset in free
//! space are measured.

use std::fmt::Write as _;

use super::{MujocoError, MujocoSlave};
use crate::plant::{SlaveArmParams, Surface, SurfaceKind, Vec3};
use crate::scenario::MujocoSpec;
use crate::slave_robot::SlaveRobot;

/// Forces the tool presses with, N.
pub const PRESS_FORCES_N: [f64; 4] = [5.0, 10.0, 15.0, 20.0];
/// Settling time of each press, s.
const SETTLE_S: f64 = 0.8;
/// Longest approach to a surface, s.
const APPROACH_S: f64 = 3.0;
/// Force of the approach, N: well above the joints' friction felt at the
/// tool, which at a few N only creeps.
const APPROACH_N: f64 = 8.0;

/// One press: commanded force, the tool site's depth past the surface,
/// the contact force and the sensor along the normal (into the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Press {
    pub force_n: f64,
    pub depth_m: f64,
    pub contact_n: f64,
    pub sensor_n: f64,
}

/// The presses against one surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceCheck {
    pub surface: Surface,
    /// None when the tool never reached it.
    pub presses: Option<Vec<Press>>,
    /// Least-squares slope of contact force over depth, N/m.
    pub stiffness_n_per_m: Option<f64>,
    /// Largest `|sensor - contact|` along the normal over the presses, N.
    pub sensor_error_n: Option<f64>,
}

/// The whole check of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// The sensor's reading at rest in free space (its offset), N.
    pub free_space_sensor_n: Vec3,
    /// The tool site's drift over the rest, m.
    pub free_space_drift_m: f64,
    pub surfaces: Vec<SurfaceCheck>,
}

/// A slave of `spec` without sensor noise (the check measures offsets).
fn quiet_slave(spec: &MujocoSpec, arm: &SlaveArmParams) -> Result<MujocoSlave, MujocoError> {
    let quiet = SlaveArmParams {
        sensor_noise: 0.0,
        ..*arm
    };
    MujocoSlave::load(spec, &quiet, 0)
}

/// Hold `f_n` for `secs` in 1 ms ticks.
fn hold(m: &mut MujocoSlave, f_n: Vec3, secs: f64) {
    for _ in 0..(secs * 1000.0).round() as usize {
        m.command(f_n);
        m.step(1e-3);
    }
}

/// Run the press test on every surface of `spec`'s scene.
pub fn check(spec: &MujocoSpec, arm: &SlaveArmParams) -> Result<Check, MujocoError> {
    let mut m = quiet_slave(spec, arm)?;
    let x0 = m.position_m();
    hold(&mut m, Vec3::ZERO, 0.5);
    let free_space_sensor_n = m.sensor();
    let free_space_drift_m = (m.position_m() - x0).norm();
    let mut surfaces = Vec::new();
    for s in m.truth().to_vec() {
        surfaces.push(press_surface(spec, arm, s)?);
    }
    Ok(Check {
        free_space_sensor_n,
        free_space_drift_m,
        surfaces,
    })
}

/// Approach surface `s` along its normal, then press it with each of
/// [`PRESS_FORCES_N`].
fn press_surface(
    spec: &MujocoSpec,
    arm: &SlaveArmParams,
    s: Surface,
) -> Result<SurfaceCheck, MujocoError> {
    let mut m = quiet_slave(spec, arm)?;
    let n = s.normal();
    let into = n * -1.0;
    let mut reached = false;
    for _ in 0..(APPROACH_S * 1000.0) as usize {
        hold(&mut m, into * APPROACH_N, 1e-3);
        if m.contact_force_on_tool_n().dot(n) > 0.5 * APPROACH_N {
            reached = true;
            break;
        }
    }
    let mut out = SurfaceCheck {
        surface: s,
        presses: None,
        stiffness_n_per_m: None,
        sensor_error_n: None,
    };
    if !reached {
        return Ok(out);
    }
    let presses: Vec<Press> = PRESS_FORCES_N
        .iter()
        .map(|&f| {
            hold(&mut m, into * f, SETTLE_S);
            Press {
                force_n: f,
                depth_m: s.depth_m(m.position_m()),
                contact_n: m.contact_force_on_tool_n().dot(n),
                sensor_n: m.sensor().dot(into),
            }
        })
        .collect();
    out.stiffness_n_per_m = slope(&presses);
    out.sensor_error_n = presses
        .iter()
        .map(|p| (p.sensor_n - p.contact_n).abs())
        .reduce(f64::max);
    out.presses = Some(presses);
    Ok(out)
}

/// Least-squares slope of contact force over depth, N/m.
fn slope(p: &[Press]) -> Option<f64> {
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.depth_m).sum::<f64>() / n,
        p.iter().map(|q| q.contact_n).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.depth_m - mx).powi(2)).sum();
    let sxy: f64 = p
        .iter()
        .map(|q| (q.depth_m - mx) * (q.contact_n - my))
        .sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// The check as the command prints it.
pub fn render(c: &Check) -> String {
    let mut s = String::new();
    let f = c.free_space_sensor_n;
    let _ = writeln!(
        s,
        "free space, at rest 0.5 s: sensor [{:.3}, {:.3}, {:.3}] N (its offset), tool drift {:.3} mm",
        f.x,
        f.y,
        f.z,
        c.free_space_drift_m * 1e3
    );
    for (i, sc) in c.surfaces.iter().enumerate() {
        let (n, p) = (sc.surface.normal(), sc.surface.point_m);
        let kind = match sc.surface.kind {
            SurfaceKind::Spring => format!("spring {:.0} N/m", sc.surface.stiffness_n_per_m),
            _ => "wall".into(),
        };
        let _ = writeln!(
            s,
            "surface {i} ({kind}): normal [{:.3}, {:.3}, {:.3}], {:.1} mm from the start",
            n.x,
            n.y,
            n.z,
            n.dot(p).abs() * 1e3
        );
        let Some(presses) = &sc.presses else {
            let _ = writeln!(
                s,
                "  not reached: the tool found no contact in {APPROACH_S} s"
            );
            continue;
        };
        for p in presses {
            let _ = writeln!(
                s,
                "  press {:4.1} N: depth {:7.3} mm, contact {:6.2} N, sensor {:6.2} N",
                p.force_n,
                p.depth_m * 1e3,
                p.contact_n,
                p.sensor_n
            );
        }
        if let Some(k) = sc.stiffness_n_per_m {
            let _ = writeln!(s, "  contact stiffness {k:.0} N/m (slope over the presses)");
        }
        if let Some(e) = sc.sensor_error_n {
            let _ = writeln!(s, "  sensor - contact force: at most {e:.3} N");
        }
    }
    s
}
