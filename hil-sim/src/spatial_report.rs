//! Three axes, beyond the paper's one-degree-of-freedom study: surfaces of
//! any orientation, a rough table stroked, a corner, a removal and a soft
//! tilted surface. Their targets judged on measured metrics (taken along
//! each run's first surface normal), and `report.md`'s "Three axes"
//! section.

use std::fmt::Write as _;

use crate::claims::{stable_text, Claim, Judged, Results, MMT_FREE_FORCE};
use crate::metrics::Metrics;
use crate::report::{opt, plot_links, targets_table};

/// Largest angle between a slave surface's normal and the truth, deg.
pub const NORMAL_ERROR_MAX_DEG: f64 = 5.0;
/// Felt stiffness along the normal against the same wall along `x` in
/// one axis (the paper's fig2c at 0 ms, fig2d at 150 ms), or against the
/// spring's `k`.
pub const FELT_TOL: f64 = 0.10;
/// Force scale along the normal within this of 1.
pub const FORCE_SCALE_TOL: f64 = 0.05;
/// Work of jump rendering on the rendered model per contact, J.
pub const ENERGY_JUMPS_MAX: f64 = 0.1;

/// The shipped three-axis runs, each with the one-axis run its felt
/// stiffness is held against (`None`: a spring, held against its `k`; or
/// several surfaces, no single normal to compare along).
pub const SPATIAL_RUNS: [(&str, Option<&str>); 13] = [
    ("wall30", Some("fig2c")),
    ("wall30-150ms", Some("fig2d")),
    ("wall60", Some("fig2c")),
    ("wall60-150ms", Some("fig2d")),
    ("table-stroke", Some("fig2c")),
    ("table-stroke-150ms", Some("fig2d")),
    ("corner", None),
    ("corner-150ms", None),
    ("corner-500ms", None),
    ("box-top-removed", Some("fig2c")),
    ("box-top-removed-150ms", Some("fig2d")),
    ("soft-tilted-spring", None),
    ("soft-tilted-spring-150ms", None),
];

/// Whether `id` is one of the three-axis runs.
pub fn is_spatial(id: &str) -> bool {
    SPATIAL_RUNS.iter().any(|(i, _)| *i == id)
}

fn rel(v: f64, want: f64) -> f64 {
    (v / want - 1.0).abs()
}

/// A target over every three-axis run there is: each run's text and
/// verdict (not held without any).
fn each(r: &Results, pick: &dyn Fn(&str, &Metrics) -> Judged) -> Judged {
    each_of(
        SPATIAL_RUNS.iter().map(|(id, _)| *id),
        "three-axis",
        r,
        pick,
    )
}

/// A target over the runs `ids` there are in `r`: each run's text and
/// verdict; not held without any (`kind` names them in the message).
pub(crate) fn each_of<'a>(
    ids: impl Iterator<Item = &'a str>,
    kind: &str,
    r: &Results,
    pick: &dyn Fn(&str, &Metrics) -> Judged,
) -> Judged {
    let mut parts = Vec::new();
    let mut held = true;
    for (id, m) in ids.filter_map(|id| Some((id, r.get(id)?))) {
        let (t, h) = pick(id, m)?;
        held &= h;
        parts.push(format!("{id} {t}"));
    }
    if parts.is_empty() {
        return Err(format!("no {kind} run"));
    }
    Ok((parts.join("; "), held))
}

/// The slave's model took on one surface per surface pressed, and one
/// removal per removed surface.
pub fn one_per_surface(m: &Metrics) -> (String, bool) {
    (
        format!(
            "{}/{}/{} surfaces, {}/{} removals",
            m.surfaces_detected, m.surfaces_touched, m.detections, m.removals, m.objects_removed
        ),
        m.surfaces_detected == m.surfaces_touched
            && m.detections == m.surfaces_touched
            && m.removals == m.objects_removed,
    )
}

/// The three-axis targets, each measured.
pub fn targets<S: AsRef<str>>(results: &[(S, Metrics)]) -> Vec<Claim> {
    let r = &Results::new(results);
    let mut out = vec![
        Claim::judge(
            "3d-stable",
            "Every three-axis run is stable.".into(),
            each(r, &|_, m| Ok((stable_text(m).into(), m.stable))),
        ),
        Claim::judge(
            "3d-one-detection-per-surface",
            "One detection per real surface, and one removal per removed surface: the slave's \
             model takes on as many surfaces as the arm pressed (`surfaces_detected` = \
             `surfaces_touched` = `detections`), `removals` = `objects_removed`."
                .into(),
            each(r, &|_, m| Ok(one_per_surface(m))),
        ),
        Claim::judge(
            "3d-normal-error",
            format!(
                "The slave's normals within {NORMAL_ERROR_MAX_DEG} deg of the truth \
                 (`normal_error_deg`, from 0.5 s after each detection)."
            ),
            each(r, &|id, m| {
                let e = r.val(id, "normal_error_deg", m.normal_error_deg)?;
                Ok((format!("{e:.2} deg"), e < NORMAL_ERROR_MAX_DEG))
            }),
        ),
    ];
    out.extend(contact_targets(r));
    out
}

/// Felt stiffness, force scale, free space and jump energy.
fn contact_targets(r: &Results) -> Vec<Claim> {
    vec![
        Claim::judge(
            "3d-felt-stiffness",
            format!(
                "Felt stiffness along the normal within {:.0}% of the same wall felt along `x` \
                 in one axis (fig2c at 0 ms, fig2d at 150 ms), or of `k` for the spring; \
                 runs with one surface.",
                FELT_TOL * 100.0
            ),
            felt_stiffness(r),
        ),
        Claim::judge(
            "3d-force-scale",
            format!(
                "Force scale along the normal within {:.0}% of 1.",
                FORCE_SCALE_TOL * 100.0
            ),
            each(r, &|id, m| {
                let k = r.val(id, "force_scale", m.force_scale)?;
                Ok((format!("{k:.3}"), rel(k, 1.0) <= FORCE_SCALE_TOL))
            }),
        ),
        Claim::judge(
            "3d-free-space",
            format!(
                "Free space feels free: the master force's magnitude under {MMT_FREE_FORCE} N rms \
                 in free motion."
            ),
            each(r, &|id, m| {
                let f = r.val(id, "free_space_force_rms", m.free_space_force_rms)?;
                Ok((format!("{f:.3} N"), f < MMT_FREE_FORCE))
            }),
        ),
        Claim::judge(
            "3d-energy-jumps",
            format!(
                "Jump rendering adds at most {ENERGY_JUMPS_MAX} J per contact \
                 (`model_energy_jumps`)."
            ),
            each(r, &|_, m| {
                Ok((
                    format!("{:.4} J", m.model_energy_jumps),
                    m.model_energy_jumps <= ENERGY_JUMPS_MAX,
                ))
            }),
        ),
    ]
}

/// Felt stiffness of each one-surface run against its reference.
fn felt_stiffness(r: &Results) -> Judged {
    let mut parts = Vec::new();
    let mut held = true;
    for (id, twin) in SPATIAL_RUNS {
        let Some(m) = r.get(id) else { continue };
        let want = match twin {
            Some(t) => r.val(t, "felt_stiffness", r.need(t)?.felt_stiffness)?,
            None => match m.true_stiffness {
                Some(k) => k,
                None => continue,
            },
        };
        let f = r.val(id, "felt_stiffness", m.felt_stiffness)?;
        held &= rel(f, want) <= FELT_TOL;
        parts.push(format!("{id} {f:.0}/{want:.0} N/m"));
    }
    if parts.is_empty() {
        return Err("no one-surface three-axis run".into());
    }
    Ok((parts.join("; "), held))
}

/// The "Three axes" section of `report.md`: the targets, a table of the
/// runs and their plots.
pub fn section<S: AsRef<str>>(all: &[(S, Metrics)], plots: &[(String, Vec<String>)]) -> String {
    let mut s = String::from(
        "The device is a 3-DOF haptic interface; the paper's study is one axis. Here the model is \
         up to three half-space surfaces of any orientation. The slave estimates each surface's \
         normal from its contact force, corrected by the sliding motion, the line a stroke's \
         contact points draw and a plane fitted to them, and its offset by eq. (2) along the normal. The master renders the \
         point of free space closest to the hand (a plane, the line two surfaces make, or their \
         vertex) with jump rendering per surface. Metrics are taken along each run's first \
         surface normal; the free-space force is the magnitude of the master force.\n\n",
    );
    let t = targets(all);
    s.push_str(&targets_table(&t));
    s.push_str(
        "\n| scenario | stable | surfaces detected / touched | normal error (deg) | felt \
         stiffness (N/m) | force_scale | free-space force (N) | model_energy_jumps (J) |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let r = Results::new(all);
    for (id, _) in SPATIAL_RUNS {
        let Some(m) = r.get(id) else {
            let _ = writeln!(s, "| {id} | missing |||||||");
            continue;
        };
        let _ = writeln!(
            s,
            "| {id} | {} | {} / {} | {} | {} | {} | {} | {:.4} |",
            m.stable,
            m.surfaces_detected,
            m.surfaces_touched,
            opt(m.normal_error_deg, 1.0, 2),
            opt(m.felt_stiffness, 1.0, 0),
            opt(m.force_scale, 1.0, 3),
            opt(m.free_space_force_rms, 1.0, 3),
            m.model_energy_jumps,
        );
    }
    s.push_str(&plot_links(plots));
    s
}
