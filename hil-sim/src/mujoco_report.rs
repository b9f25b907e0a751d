//! The claims on physics nobody here wrote: the shipped MuJoCo runs
//! (`scenarios/mujoco/`, a 7-DOF arm in MuJoCo scenes), their targets
//! judged on measured metrics and `report.md`'s "MuJoCo" section. The runs
//! need hil-sim built with the cargo feature `mujoco`; this module only
//! reads their metrics.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::claims::{stable_text, Claim, Judged, Results, MMT_FREE_FORCE};
use crate::metrics::Metrics;
use crate::report::{opt, plot_links, targets_table};
use crate::spatial_report::{each_of, one_per_surface, NORMAL_ERROR_MAX_DEG};

/// Force scale along the normal within this of 1 on MuJoCo.
pub const FORCE_SCALE_TOL: f64 = 0.10;
/// Felt stiffness of the spring plate within this of its spring's `k`.
pub const SPRING_TOL: f64 = 0.15;

/// The shipped MuJoCo runs: id and scenario file (in `scenarios/mujoco/`).
pub const MUJOCO_RUNS: [(&str, &str); 4] = [
    ("mujoco-wall-removed-150ms", "wall-removed-150ms.toml"),
    ("mujoco-table-stroke", "table-stroke.toml"),
    ("mujoco-corner", "corner.toml"),
    ("mujoco-spring-plate", "spring-plate.toml"),
];

/// The scenario file of each shipped MuJoCo run (its MJCF scene lies
/// beside it).
pub fn scenario_files() -> Vec<(&'static str, PathBuf)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/mujoco");
    MUJOCO_RUNS
        .iter()
        .map(|(id, file)| (*id, dir.join(file)))
        .collect()
}

/// Whether `id` is one of the MuJoCo runs.
pub fn is_mujoco(id: &str) -> bool {
    MUJOCO_RUNS.iter().any(|(i, _)| *i == id)
}

/// A target over every MuJoCo run there is.
fn each(r: &Results, pick: &dyn Fn(&str, &Metrics) -> Judged) -> Judged {
    each_of(MUJOCO_RUNS.iter().map(|(id, _)| *id), "MuJoCo", r, pick)
}

/// The MuJoCo targets, each measured.
pub fn targets<S: AsRef<str>>(results: &[(S, Metrics)]) -> Vec<Claim> {
    let r = &Results::new(results);
    vec![
        Claim::judge(
            "mujoco-stable",
            "Every MuJoCo run is stable.".into(),
            each(r, &|_, m| Ok((stable_text(m).into(), m.stable))),
        ),
        Claim::judge(
            "mujoco-one-detection-per-surface",
            "One detection per real surface and one removal per real removal \
             (`surfaces_detected` = `surfaces_touched` = `detections`, `removals` = \
             `objects_removed`)."
                .into(),
            each(r, &|_, m| Ok(one_per_surface(m))),
        ),
        Claim::judge(
            "mujoco-free-space",
            format!("Free space feels free: master force under {MMT_FREE_FORCE} N rms."),
            each(r, &|id, m| {
                let f = r.val(id, "free_space_force_rms", m.free_space_force_rms)?;
                Ok((format!("{f:.3} N"), f < MMT_FREE_FORCE))
            }),
        ),
        Claim::judge(
            "mujoco-force-scale",
            format!(
                "Force scale along the normal within {:.0}% of 1.",
                FORCE_SCALE_TOL * 100.0
            ),
            each(r, &|id, m| {
                let k = r.val(id, "force_scale", m.force_scale)?;
                Ok((format!("{k:.3}"), (k - 1.0).abs() <= FORCE_SCALE_TOL))
            }),
        ),
        Claim::judge(
            "mujoco-normal-error",
            format!("The slave's normals within {NORMAL_ERROR_MAX_DEG} deg of the scene's."),
            each(r, &|id, m| {
                let e = r.val(id, "normal_error_deg", m.normal_error_deg)?;
                Ok((format!("{e:.2} deg"), e < NORMAL_ERROR_MAX_DEG))
            }),
        ),
        Claim::judge(
            "mujoco-spring-stiffness",
            format!(
                "Felt stiffness of the spring plate within {:.0}% of its spring's k.",
                SPRING_TOL * 100.0
            ),
            spring_stiffness(r),
        ),
    ]
}

/// Felt stiffness of each MuJoCo run on a spring against its `k`.
fn spring_stiffness(r: &Results) -> Judged {
    let mut parts = Vec::new();
    let mut held = true;
    for (id, _) in MUJOCO_RUNS {
        let Some(m) = r.get(id) else { continue };
        let Some(k) = m.true_stiffness else { continue };
        let f = r.val(id, "felt_stiffness", m.felt_stiffness)?;
        held &= (f / k - 1.0).abs() <= SPRING_TOL;
        parts.push(format!("{id} {f:.0}/{k:.0} N/m"));
    }
    if parts.is_empty() {
        return Err("no MuJoCo run on a spring".into());
    }
    Ok((parts.join("; "), held))
}

/// The "MuJoCo" section of `report.md`: the targets, a table of the runs
/// and their plots.
pub fn section<S: AsRef<str>>(all: &[(S, Metrics)], plots: &[(String, Vec<String>)]) -> String {
    let mut s = String::from(
        "The same controller against physics written elsewhere: the slave is a MuJoCo model of \
         a 7-DOF arm with a PR2 arm's proportions (about 7 kg at the tool, joint friction, a \
         wrist force sensor) in MuJoCo scenes. The arm is driven by joint torques `J^T F` plus \
         MuJoCo's bias forces and a null-space joint damping; contact is MuJoCo's soft \
         contact model. Metrics are those of the three-axis runs.\n\n",
    );
    s.push_str(&targets_table(&targets(all)));
    s.push_str(
        "\n| scenario | stable | surfaces detected / touched | removals | normal error (deg) | \
         felt stiffness (N/m) | force_scale | free-space force (N) |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let r = Results::new(all);
    for (id, _) in MUJOCO_RUNS {
        let Some(m) = r.get(id) else {
            let _ = writeln!(s, "| {id} | missing |||||||");
            continue;
        };
        let _ = writeln!(
            s,
            "| {id} | {} | {} / {} | {} / {} | {} | {} | {} | {} |",
            m.stable,
            m.surfaces_detected,
            m.surfaces_touched,
            m.removals,
            m.objects_removed,
            opt(m.normal_error_deg, 1.0, 2),
            opt(m.felt_stiffness, 1.0, 0),
            opt(m.force_scale, 1.0, 3),
            opt(m.free_space_force_rms, 1.0, 3),
        );
    }
    s.push_str(&plot_links(plots));
    s
}
