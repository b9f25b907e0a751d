//! The spring model and the per-contact model choice (`model = "spring"`,
//! `"auto"`), which the paper's section 5 discussion and conclusion leave
//! open: their targets judged on measured metrics, and `report.md`'s
//! "Beyond the paper" section, each run beside its wall-only twin.

use std::fmt::Write as _;

use crate::claims::{stable_text, Claim, Judged, Results};
use crate::metrics::Metrics;
use crate::report::{opt, targets_table};

/// `fig3d-spring` felt stiffness tolerance against the true stiffness.
pub const FELT_TOL_FIG3D: f64 = 0.10;
/// `fig3d-spring` oscillation at most this many times `fig3b-spring`'s.
pub const OSC_RATIO_MAX: f64 = 1.2;
/// `fig3d-spring` force scale tolerance around 1.
pub const FORCE_SCALE_TOL: f64 = 0.10;
/// Soft objects: stiffness estimate 0.5 s after contact, tolerance.
pub const ESTIMATE_TOL: f64 = 0.10;
/// Soft objects: felt stiffness tolerance.
pub const FELT_TOL_SOFT: f64 = 0.15;
/// `fig2d-auto` against `fig2d`: every paper metric within this fraction.
pub const AUTO_TOL: f64 = 0.05;
/// Below this a metric counts as zero for the 5% comparison (N, m, J).
pub const AUTO_FLOOR: f64 = 1e-6;
/// Work of the continuous model updates per contact with the spring, J.
pub const ENERGY_UPDATES_MAX: f64 = 0.01;

/// The extra soft objects with the spring model: (id, true stiffness).
pub const SOFT_IDS: [&str; 4] = [
    "soft200-spring",
    "soft200-spring-150ms",
    "soft1500-spring",
    "soft1500-spring-150ms",
];
/// Every run with the spring model.
pub const SPRING_IDS: [&str; 6] = [
    "fig3b-spring",
    "fig3d-spring",
    "soft200-spring",
    "soft200-spring-150ms",
    "soft1500-spring",
    "soft1500-spring-150ms",
];

fn rel(v: f64, want: f64) -> f64 {
    (v / want - 1.0).abs()
}

/// True stiffness of a run, N/m.
fn true_k(id: &str, m: &Metrics) -> Result<f64, String> {
    m.true_stiffness
        .ok_or_else(|| format!("{id} has no spring in its environment"))
}

/// The targets of the spring model and the model choice, each measured.
pub fn targets<S: AsRef<str>>(results: &[(S, Metrics)]) -> Vec<Claim> {
    let r = &Results::new(results);
    let mut out = fig3d_targets(r);
    out.extend(soft_targets(r));
    out.push(Claim::judge(
        "auto-wall-chosen",
        "Hard object with `model = \"auto\"` (fig2d-auto): a wall is chosen (no change of \
         structure, no spring rendered)."
            .into(),
        r.need("fig2d-auto").map(|m| {
            (
                format!(
                    "structure changes {}, spring rendered {:.3} s",
                    m.structure_changes, m.spring_rendered_time
                ),
                m.structure_changes == 0 && m.spring_rendered_time == 0.0,
            )
        }),
    ));
    out.push(Claim::judge(
        "auto-matches-fig2d",
        format!(
            "fig2d-auto: every paper metric within {:.0}% of fig2d.",
            AUTO_TOL * 100.0
        ),
        (|| auto_matches(r.need("fig2d-auto")?, r.need("fig2d")?))(),
    ));
    out.push(Claim::judge(
        "spring-energy-updates",
        format!(
            "Spring model: `model_energy_updates` at most {ENERGY_UPDATES_MAX} J per contact, \
             every spring run."
        ),
        (|| {
            let mut parts = Vec::new();
            let mut held = true;
            for id in SPRING_IDS {
                let e = r.need(id)?.model_energy_updates;
                held &= e <= ENERGY_UPDATES_MAX;
                parts.push(format!("{id} {:.4} J", e));
            }
            Ok((parts.join(", "), held))
        })(),
    ));
    out
}

fn fig3d_targets(r: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    out.push(Claim::judge(
        "spring-fig3d-stiffness",
        format!(
            "fig3d-spring: `felt_stiffness` within {:.0}% of the true stiffness.",
            FELT_TOL_FIG3D * 100.0
        ),
        (|| {
            let m = r.need("fig3d-spring")?;
            let (k, f) = (
                true_k("fig3d-spring", m)?,
                r.val("fig3d-spring", "felt_stiffness", m.felt_stiffness)?,
            );
            Ok((
                format!("true {k:.0} N/m, felt {f:.0} N/m"),
                rel(f, k) <= FELT_TOL_FIG3D,
            ))
        })(),
    ));
    out.push(Claim::judge(
        "spring-fig3d-oscillation",
        format!(
            "fig3d-spring: `contact_force_oscillation` at most {OSC_RATIO_MAX}x fig3b-spring's."
        ),
        (|| {
            let a = r.need("fig3b-spring")?.contact_force_oscillation;
            let b = r.need("fig3d-spring")?.contact_force_oscillation;
            let a = r.val("fig3b-spring", "contact_force_oscillation", a)?;
            let b = r.val("fig3d-spring", "contact_force_oscillation", b)?;
            Ok((
                format!("fig3b-spring {a:.3} N, fig3d-spring {b:.3} N"),
                b <= OSC_RATIO_MAX * a,
            ))
        })(),
    ));
    out.push(Claim::judge(
        "spring-fig3d-scale",
        format!(
            "fig3d-spring: `force_scale` within {:.0}% of 1, stable, one detection.",
            FORCE_SCALE_TOL * 100.0
        ),
        (|| {
            let m = r.need("fig3d-spring")?;
            let fs = r.val("fig3d-spring", "force_scale", m.force_scale)?;
            Ok((
                format!(
                    "force_scale {fs:.3}, {}, {} detection(s)",
                    stable_text(m),
                    m.detections
                ),
                rel(fs, 1.0) <= FORCE_SCALE_TOL && m.stable && m.detections == 1,
            ))
        })(),
    ));
    out
}

fn soft_targets(r: &Results) -> Vec<Claim> {
    let each = |pick: &dyn Fn(&str, &Metrics) -> Judged| {
        let mut parts = Vec::new();
        let mut held = true;
        for id in SOFT_IDS {
            let (t, h) = pick(id, r.need(id)?)?;
            held &= h;
            parts.push(format!("{id} {t}"));
        }
        Ok((parts.join("; "), held))
    };
    vec![
        Claim::judge(
            "spring-soft-estimate",
            format!(
                "Soft objects of 200 and 1500 N/m at 0 and 150 ms: stiffness estimate within {:.0}% \
                 0.5 s after contact.",
                ESTIMATE_TOL * 100.0
            ),
            each(&|id, m| {
                let k = true_k(id, m)?;
                let e = r.val(id, "stiffness_estimate", m.stiffness_estimate)?;
                Ok((format!("{e:.0}/{k:.0} N/m"), rel(e, k) <= ESTIMATE_TOL))
            }),
        ),
        Claim::judge(
            "spring-soft-felt",
            format!(
                "Soft objects of 200 and 1500 N/m at 0 and 150 ms: `felt_stiffness` within {:.0}%.",
                FELT_TOL_SOFT * 100.0
            ),
            each(&|id, m| {
                let k = true_k(id, m)?;
                let f = r.val(id, "felt_stiffness", m.felt_stiffness)?;
                Ok((format!("{f:.0}/{k:.0} N/m"), rel(f, k) <= FELT_TOL_SOFT))
            }),
        ),
    ]
}

/// The metrics `hil-sim paper` reports for the paper's figures, compared
/// between two runs (`fig2d-auto` against `fig2d`).
pub fn paper_metric_values(m: &Metrics) -> Vec<(&'static str, Option<f64>)> {
    let lag_max = m.detection_lag.iter().copied().reduce(f64::max);
    vec![
        ("free_space_force_rms", m.free_space_force_rms),
        ("force_scale", m.force_scale),
        ("force_scale_hand", m.force_scale_hand),
        ("contact_force_error_rms", m.contact_force_error_rms),
        ("contact_force_oscillation", m.contact_force_oscillation),
        ("felt_stiffness", m.felt_stiffness),
        ("position_error_rms", m.position_error_rms),
        ("detections", Some(m.detections as f64)),
        ("removals", Some(m.removals as f64)),
        ("max_master_force", Some(m.max_master_force)),
        ("max_force_rate", Some(m.max_force_rate)),
        ("detection_lag", lag_max),
        ("stable", Some(m.stable as u8 as f64)),
    ]
}

fn auto_matches(a: &Metrics, w: &Metrics) -> Result<(String, bool), String> {
    let mut worst: (f64, &str) = (0.0, "none");
    let mut held = true;
    for ((name, va), (_, vw)) in paper_metric_values(a)
        .into_iter()
        .zip(paper_metric_values(w))
    {
        let d = match (va, vw) {
            (Some(x), Some(y)) if y.abs() < AUTO_FLOOR && x.abs() < AUTO_FLOOR => 0.0,
            (Some(x), Some(y)) => (x - y).abs() / y.abs().max(AUTO_FLOOR),
            (None, None) => 0.0,
            _ => f64::INFINITY,
        };
        held &= d <= AUTO_TOL;
        if d >= worst.0 {
            worst = (d, name);
        }
    }
    Ok((
        format!(
            "largest relative difference {:.2}% ({})",
            worst.0 * 100.0,
            worst.1
        ),
        held,
    ))
}

/// The "Beyond the paper" section: targets, a table of each run beside its
/// wall-only twin, and the plots. `runs` are `(id, twin id)` pairs.
pub fn section<S: AsRef<str>>(
    all: &[(S, Metrics)],
    runs: &[(&str, &str)],
    plots: &[(String, Vec<String>)],
) -> String {
    let mut s = String::new();
    s.push_str(
        "The paper's section 5 and conclusion leave open a spring model for soft objects and \
         several models in one controller. With `model = \"spring\"` the \
         slave estimates stiffness and surface online (recursive least squares with forgetting, \
         Ljung and Soderstrom 1983) in firm contact; each object is a wall until the estimate is \
         trusted, then its structure is chosen once (a model jump); `auto` keeps a wall above \
         `Kp_m`. The master renders the spring locally. Each run is shown beside its wall-only \
         twin (the same scenario with `model = \"wall\"`).\n\n",
    );
    let t = targets(all);
    let r = Results::new(all);
    s.push_str(&targets_table(&t));
    s.push_str(
        "\nEach cell: this run / its wall-only twin.\n\n\
         | scenario | twin | true k (N/m) | k estimate at 0.5 s (N/m) | felt stiffness (N/m) | \
         contact force oscillation (N) | force_scale | stable | detections | structure changes | \
         model_energy_jumps (J) | model_energy_updates (J) |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for &(id, twin) in runs {
        let (Some(m), Some(w)) = (r.get(id), r.get(twin)) else {
            let _ = writeln!(s, "| {id} | {twin} | missing |||||||||||");
            continue;
        };
        let pair = |a: Option<f64>, b: Option<f64>, d: usize| {
            format!("{} / {}", opt(a, 1.0, d), opt(b, 1.0, d))
        };
        let _ = writeln!(
            s,
            "| {id} | {twin} | {} | {} | {} | {} | {} | {} / {} | {} / {} | {} | {} | {} |",
            opt(m.true_stiffness, 1.0, 0),
            opt(m.stiffness_estimate, 1.0, 0),
            pair(m.felt_stiffness, w.felt_stiffness, 0),
            pair(m.contact_force_oscillation, w.contact_force_oscillation, 3),
            pair(m.force_scale, w.force_scale, 3),
            m.stable,
            w.stable,
            m.detections,
            w.detections,
            m.structure_changes,
            pair(Some(m.model_energy_jumps), Some(w.model_energy_jumps), 4),
            pair(
                Some(m.model_energy_updates),
                Some(w.model_energy_updates),
                4
            ),
        );
    }
    s.push_str("\n### Plots\n\n");
    for (id, files) in plots {
        let _ = writeln!(s, "#### {id}\n");
        for f in files {
            let _ = writeln!(s, "![{id}]({f})\n");
        }
    }
    s
}
