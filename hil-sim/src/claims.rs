//! The paper's claims (*Stability of Model-Mediated Teleoperation:
//! Discussion and Experiments*, section 5, figs. 2 and 3) judged on
//! measured metrics: each with its bound, in one place, for `report.md`
//! and for the tests, which assert these same claims.

use serde::Serialize;

use crate::metrics::Metrics;

/// "Clearly above": position-position free-space force at least this many
/// times model-mediated's at 0 ms.
pub const CLEARLY_ABOVE: f64 = 3.0;
/// Position-force at alpha 0.1: force scale within this fraction of 0.1.
pub const PF_SCALE_TOL: f64 = 0.2;
/// Model-mediated force scale tolerance at 0 ms and at 150 ms round trip.
pub const MMT_SCALE_TOL_0: f64 = 0.10;
pub const MMT_SCALE_TOL_150: f64 = 0.15;
/// Model-mediated free-space force bound, N rms: free space feels free
/// (paper section 5.2). The sweeps' envelope requires the same.
pub const MMT_FREE_FORCE: f64 = 0.3;
/// Soft object: oscillation at 150 ms at least this many times that at 0 ms.
pub const SOFT_OSC_RATIO: f64 = 1.5;
/// True stiffness of the soft object when the run does not report it, N/m.
pub const SOFT_STIFFNESS: f64 = 600.0;

/// Model-mediated scenarios, whose slave counts model jumps.
pub const MMT_IDS: [&str; 6] = ["fig2c", "fig2d", "fig3a", "fig3b", "fig3c", "fig3d"];

/// One claim of the paper with what was measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short stable key, e.g. `mmt-force-scale-0ms`.
    pub key: &'static str,
    /// The claim as the paper makes it, with the bound used.
    pub text: String,
    /// The numbers measured.
    pub measured: String,
    pub held: bool,
}

/// Judge every claim on the results of a `paper` run, given as
/// `(scenario id, metrics)`. A missing scenario or a metric without
/// samples makes its claim not held, saying which.
pub fn claims<S: AsRef<str>>(results: &[(S, Metrics)]) -> Vec<Claim> {
    let r = Results::new(results);
    let mut out = architectures_claims(&r);
    out.extend(hard_object_claims(&r));
    out.extend(soft_and_sliding_claims(&r));
    out
}

/// The metrics of a run of several scenarios by scenario id.
pub(crate) struct Results<'a>(Vec<(&'a str, &'a Metrics)>);

impl<'a> Results<'a> {
    pub(crate) fn new<S: AsRef<str>>(results: &'a [(S, Metrics)]) -> Self {
        Results(results.iter().map(|(id, m)| (id.as_ref(), m)).collect())
    }

    pub(crate) fn get(&self, id: &str) -> Option<&'a Metrics> {
        self.0.iter().find(|(k, _)| *k == id).map(|(_, m)| *m)
    }

    pub(crate) fn need(&self, id: &str) -> Result<&'a Metrics, String> {
        self.get(id)
            .ok_or_else(|| format!("scenario `{id}` missing"))
    }

    pub(crate) fn val(&self, id: &str, name: &str, v: Option<f64>) -> Result<f64, String> {
        v.ok_or_else(|| format!("`{name}` of {id} has no samples"))
    }
}

/// What was measured and whether it held, or why it could not be judged.
pub(crate) type Judged = Result<(String, bool), String>;

impl Claim {
    /// A claim judged by `r`: the measured text and whether it held, or
    /// why it could not be judged (then not held).
    pub(crate) fn judge(key: &'static str, text: String, r: Judged) -> Claim {
        let (measured, held) = r.unwrap_or_else(|why| (why, false));
        Claim {
            key,
            text,
            measured,
            held,
        }
    }
}

/// Position-position and position-force (paper section 5.2, fig. 2a, 2b).
fn architectures_claims(r: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    out.push(Claim::judge(
        "pp-stable",
        "Position-position (fig2a) is stable.".into(),
        r.need("fig2a")
            .map(|m| (format!("fig2a {}", stable_text(m)), m.stable)),
    ));

    out.push(Claim::judge(
        "pp-feels-arm",
        format!(
            "Position-position lets the operator feel the arm in free space: \
             `free_space_force_rms` of fig2a at least {CLEARLY_ABOVE}x that of model-mediated fig2c."
        ),
        (|| {
            let pp = r.val("fig2a", "free_space_force_rms", r.need("fig2a")?.free_space_force_rms)?;
            let mm = r.val("fig2c", "free_space_force_rms", r.need("fig2c")?.free_space_force_rms)?;
            Ok((
                format!("fig2a {pp:.3} N, fig2c {mm:.3} N ({})", ratio(pp, mm)),
                pp >= CLEARLY_ABOVE * mm,
            ))
        })(),
    ));

    out.push(Claim::judge(
        "pf-unstable-alpha1",
        "Position-force with alpha 1.0 (fig2b-unstable) is unstable on the hard object.".into(),
        r.need("fig2b-unstable")
            .map(|m| (format!("fig2b-unstable {}", stable_text(m)), !m.stable)),
    ));

    out.push(Claim::judge(
        "pf-stable-alpha0.1",
        format!(
            "Position-force with alpha 0.1 (fig2b) is stable with `force_scale` within {:.0}% of 0.1.",
            PF_SCALE_TOL * 100.0
        ),
        (|| {
            let m = r.need("fig2b")?;
            let k = r.val("fig2b", "force_scale", m.force_scale)?;
            Ok((
                format!("fig2b {}, force_scale {k:.3}", stable_text(m)),
                m.stable && (k - 0.1).abs() <= PF_SCALE_TOL * 0.1,
            ))
        })(),
    ));
    out
}

/// Model-mediated on the hard object: stability, force scale, free space,
/// one model jump per event and the master's lead at contact (paper
/// sections 4.2 and 5.2, fig. 2c, 2d).
fn hard_object_claims(r: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    out.push(Claim::judge(
        "mmt-hard-stable",
        "Model-mediated on the hard object is stable at 0 ms (fig2c) and 150 ms (fig2d) round trip.".into(),
        (|| {
            let (a, b) = (r.need("fig2c")?, r.need("fig2d")?);
            Ok((
                format!("fig2c {}; fig2d {}", stable_text(a), stable_text(b)),
                a.stable && b.stable,
            ))
        })(),
    ));

    for (key, id, tol) in [
        ("mmt-force-scale-0ms", "fig2c", MMT_SCALE_TOL_0),
        ("mmt-force-scale-150ms", "fig2d", MMT_SCALE_TOL_150),
    ] {
        out.push(Claim::judge(
            key,
            format!(
                "Model-mediated {id} ({} ms) renders contact force near 1:1: `force_scale` within {:.0}% of 1.",
                if id == "fig2c" { 0 } else { 150 },
                tol * 100.0
            ),
            (|| {
                let m = r.need(id)?;
                let k = r.val(id, "force_scale", m.force_scale)?;
                let hand = m
                    .force_scale_hand
                    .map_or("n/a".to_string(), |h| format!("{h:.3}"));
                Ok((
                    format!("{id} force_scale {k:.3} (hand {hand})"),
                    (k - 1.0).abs() <= tol,
                ))
            })(),
        ));
    }

    out.push(Claim::judge(
        "mmt-free-space",
        format!(
            "Model-mediated free space feels free: `free_space_force_rms` under {MMT_FREE_FORCE} N \
             at 0 ms (fig2c) and 150 ms (fig2d)."
        ),
        (|| {
            let a = r.val(
                "fig2c",
                "free_space_force_rms",
                r.need("fig2c")?.free_space_force_rms,
            )?;
            let b = r.val(
                "fig2d",
                "free_space_force_rms",
                r.need("fig2d")?.free_space_force_rms,
            )?;
            Ok((
                format!("fig2c {a:.3} N, fig2d {b:.3} N"),
                a < MMT_FREE_FORCE && b < MMT_FREE_FORCE,
            ))
        })(),
    ));

    out.push(Claim::judge(
        "one-detection-per-contact",
        "Exactly one detection per contact (no escalation), in every model-mediated scenario."
            .into(),
        per_mmt(r, |m| (m.detections, m.contacts)),
    ));

    out.push(Claim::judge(
        "one-removal-per-removed-object",
        "Exactly one removal per removed object (no escalation), in every model-mediated scenario."
            .into(),
        per_mmt(r, |m| (m.removals, m.objects_removed)),
    ));
    out.push(Claim::judge(
        "master-leads-at-detection",
        "At first contact the master leads the slave, more with delay (paper: about 5 mm at 0 ms, \
         15 mm at 150 ms): first `detection_lag` of fig2c > 0 and fig2d's larger."
            .into(),
        (|| {
            let first = |id: &'static str| -> Result<f64, String> {
                r.need(id)?
                    .detection_lag
                    .first()
                    .copied()
                    .ok_or_else(|| format!("{id} has no detection"))
            };
            let (a, b) = (first("fig2c")?, first("fig2d")?);
            Ok((
                format!("fig2c {:.1} mm, fig2d {:.1} mm", a * 1e3, b * 1e3),
                a > 0.0 && b > a,
            ))
        })(),
    ));

    out
}

/// Soft and sliding objects under delay (paper section 5.3, fig. 3).
fn soft_and_sliding_claims(r: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    out.push(Claim::judge(
        "soft-oscillation",
        format!(
            "Soft object at 150 ms (fig3d) clearly worse than at 0 ms (fig3b): \
             `contact_force_oscillation` at least {SOFT_OSC_RATIO}x."
        ),
        (|| {
            let a = r.val(
                "fig3b",
                "contact_force_oscillation",
                r.need("fig3b")?.contact_force_oscillation,
            )?;
            let b = r.val(
                "fig3d",
                "contact_force_oscillation",
                r.need("fig3d")?.contact_force_oscillation,
            )?;
            Ok((
                format!("fig3b {a:.3} N, fig3d {b:.3} N ({})", ratio(b, a)),
                b >= SOFT_OSC_RATIO * a,
            ))
        })(),
    ));

    out.push(Claim::judge(
        "soft-stiffness",
        "Soft object: `felt_stiffness` at 150 ms (fig3d) further from the true stiffness than at 0 ms (fig3b).".into(),
        (|| {
            let (mb, md) = (r.need("fig3b")?, r.need("fig3d")?);
            let a = r.val("fig3b", "felt_stiffness", mb.felt_stiffness)?;
            let b = r.val("fig3d", "felt_stiffness", md.felt_stiffness)?;
            let k = md.true_stiffness.or(mb.true_stiffness).unwrap_or(SOFT_STIFFNESS);
            Ok((
                format!("true {k:.0} N/m; fig3b {a:.0} N/m, fig3d {b:.0} N/m"),
                (b - k).abs() > (a - k).abs(),
            ))
        })(),
    ));
    out.push(Claim::judge(
        "sliding-worse",
        "Sliding object at 150 ms (fig3c) worse than at 0 ms (fig3a) in `contact_force_error_rms` \
         or `contact_force_oscillation`."
            .into(),
        (|| {
            let (ma, mc) = (r.need("fig3a")?, r.need("fig3c")?);
            let ea = r.val(
                "fig3a",
                "contact_force_error_rms",
                ma.contact_force_error_rms,
            )?;
            let ec = r.val(
                "fig3c",
                "contact_force_error_rms",
                mc.contact_force_error_rms,
            )?;
            let oa = r.val(
                "fig3a",
                "contact_force_oscillation",
                ma.contact_force_oscillation,
            )?;
            let oc = r.val(
                "fig3c",
                "contact_force_oscillation",
                mc.contact_force_oscillation,
            )?;
            Ok((
                format!(
                    "error fig3a {ea:.3} N, fig3c {ec:.3} N; oscillation fig3a {oa:.3} N, fig3c {oc:.3} N"
                ),
                ec > ea || oc > oa,
            ))
        })(),
    ));
    out
}

/// `stable` or `unstable`.
pub(crate) fn stable_text(m: &Metrics) -> &'static str {
    if m.stable {
        "stable"
    } else {
        "unstable"
    }
}

/// `a / b` as text, or why there is none.
pub(crate) fn ratio(a: f64, b: f64) -> String {
    if b > 0.0 {
        format!("{:.1}x", a / b)
    } else if a > 0.0 {
        "the second is zero".into()
    } else {
        "both zero".into()
    }
}

/// Per model-mediated scenario, compare (jumps counted, events in the run).
fn per_mmt(r: &Results, pick: impl Fn(&Metrics) -> (u32, u32)) -> Result<(String, bool), String> {
    let mut parts = Vec::new();
    let mut held = true;
    for id in MMT_IDS {
        let m = r.need(id)?;
        let (jumps, events) = pick(m);
        held &= jumps == events;
        parts.push(format!("{id} {jumps}/{events}"));
    }
    Ok((parts.join(", "), held))
}
