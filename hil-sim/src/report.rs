//! The paper's claims (DESIGN.md section 4; paper section 5) judged on
//! measured metrics, and `report.md`: claims, per-scenario metrics, metric
//! definitions, the stability rule and the plots.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use serde::Serialize;

use crate::metrics::{Metrics, DEFINITIONS, STABILITY_RULE};
use crate::plot;
use crate::trace::Trace;

/// "Clearly above": position-position free-space force at least this many
/// times model-mediated's at 0 ms.
pub const CLEARLY_ABOVE: f64 = 3.0;
/// Position-force at alpha 0.1: force scale within this fraction of 0.1.
pub const PF_SCALE_TOL: f64 = 0.2;
/// Model-mediated force scale tolerance at 0 ms and at 150 ms round trip.
pub const MMT_SCALE_TOL_0: f64 = 0.10;
pub const MMT_SCALE_TOL_150: f64 = 0.15;
/// Model-mediated free-space force bound, N rms.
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
    let r = Results(
        results
            .iter()
            .map(|(id, m)| (id.as_ref(), m))
            .collect::<Vec<_>>(),
    );
    let mut out = architectures_claims(&r);
    out.extend(hard_object_claims(&r));
    out.extend(soft_and_sliding_claims(&r));
    out
}

/// The metrics of a `paper` run by scenario id.
struct Results<'a>(Vec<(&'a str, &'a Metrics)>);

impl<'a> Results<'a> {
    fn get(&self, id: &str) -> Option<&'a Metrics> {
        self.0.iter().find(|(k, _)| *k == id).map(|(_, m)| *m)
    }

    fn need(&self, id: &str) -> Result<&'a Metrics, String> {
        self.get(id)
            .ok_or_else(|| format!("scenario `{id}` missing"))
    }

    fn val(&self, id: &str, name: &str, v: Option<f64>) -> Result<f64, String> {
        v.ok_or_else(|| format!("`{name}` of {id} has no samples"))
    }
}

impl Claim {
    /// A claim judged by `r`: the measured text and whether it held, or
    /// why it could not be judged (then not held).
    fn judge(key: &'static str, text: String, r: Result<(String, bool), String>) -> Claim {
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

fn stable_text(m: &Metrics) -> &'static str {
    if m.stable {
        "stable"
    } else {
        "unstable"
    }
}

fn ratio(a: f64, b: f64) -> String {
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

/// A report: what `hil-sim paper` writes as `report.md`. Extra sections
/// (a real-time against lockstep comparison, say) go in `sections`.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub title: String,
    /// Paragraph under the title (how it was produced).
    pub intro: String,
    pub results: Vec<(String, Metrics)>,
    pub claims: Vec<Claim>,
    /// Per scenario id, plot files relative to the report.
    pub plots: Vec<(String, Vec<String>)>,
    /// Extra `(heading, markdown body)` sections, placed after the metrics.
    pub sections: Vec<(String, String)>,
}

impl Report {
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# {}\n", self.title);
        if !self.intro.is_empty() {
            let _ = writeln!(s, "{}\n", self.intro);
        }
        if !self.claims.is_empty() {
            let held = self.claims.iter().filter(|c| c.held).count();
            let _ = writeln!(
                s,
                "## The paper's claims\n\n{held} of {} claims held.\n",
                self.claims.len()
            );
            s.push_str("| # | claim | measured | result |\n| --- | --- | --- | --- |\n");
            for (i, c) in self.claims.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} |",
                    i + 1,
                    cell(&c.text),
                    cell(&c.measured),
                    if c.held { "held" } else { "**not held**" }
                );
            }
            s.push('\n');
        }
        if !self.results.is_empty() {
            s.push_str("## Metrics per scenario\n\n");
            s.push_str(&metric_tables(&self.results));
        }
        for (h, body) in &self.sections {
            let _ = writeln!(s, "## {h}\n\n{body}\n");
        }
        let _ = writeln!(s, "## How `stable` is decided\n\n{STABILITY_RULE}");
        let _ = writeln!(s, "## Metric definitions\n\n{DEFINITIONS}");
        if !self.plots.is_empty() {
            s.push_str("## Plots\n\n");
            s.push_str(
                "Per scenario, as in the paper's figures: (a) position against time, master blue, \
                 slave green, object location estimated on the slave and rendered at the master \
                 dashed, true surface grey; (b) displayed master force `-F_m` (blue) and contact force \
                 `f_e` (green) against time; (c) force against position.\n\n",
            );
            for (id, files) in &self.plots {
                let _ = writeln!(s, "### {id}\n");
                for f in files {
                    let _ = writeln!(s, "![{id}]({f})\n");
                }
            }
        }
        s
    }

    /// Write `dir/report.md`.
    pub fn write(&self, dir: &Path) -> io::Result<()> {
        std::fs::write(dir.join("report.md"), self.to_markdown())
    }
}

fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("n/a".into(), |x| format!("{:.*}", digits, x * scale))
}

/// Detection lags listed per scenario in the metrics table.
const LAGS_SHOWN: usize = 3;

/// Two Markdown tables: control metrics and link/run metrics.
pub fn metric_tables<S: AsRef<str>>(results: &[(S, Metrics)]) -> String {
    let mut s = String::new();
    s.push_str(
        "| scenario | architecture | round trip (ms) | stable | free-space force rms (N) | \
         force_scale | force_scale_hand | contact force error rms (N) | contact force oscillation (N) | \
         felt stiffness (N/m) | position error rms (mm) | detections / contacts | \
         removals / objects removed | detection lag (mm) |\n",
    );
    s.push_str(
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for (id, m) in results {
        // Escalating runs jump hundreds of times: show the first few.
        let mut lag: Vec<String> = m
            .detection_lag
            .iter()
            .take(LAGS_SHOWN)
            .map(|l| format!("{:.1}", l * 1e3))
            .collect();
        if m.detection_lag.len() > LAGS_SHOWN {
            lag.push(format!("... ({} in all)", m.detection_lag.len()));
        }
        let _ = writeln!(
            s,
            "| {} | {} | {:.0} | {} | {} | {} | {} | {} | {} | {} | {} | {} / {} | {} / {} | {} |",
            id.as_ref(),
            m.architecture,
            m.round_trip_delay * 1e3,
            if m.stable { "yes" } else { "**no**" },
            opt(m.free_space_force_rms, 1.0, 3),
            opt(m.force_scale, 1.0, 3),
            opt(m.force_scale_hand, 1.0, 3),
            opt(m.contact_force_error_rms, 1.0, 3),
            opt(m.contact_force_oscillation, 1.0, 3),
            opt(m.felt_stiffness, 1.0, 0),
            opt(m.position_error_rms, 1e3, 2),
            m.detections,
            m.contacts,
            m.removals,
            m.objects_removed,
            if lag.is_empty() {
                "none".into()
            } else {
                lag.join(", ")
            },
        );
    }
    s.push('\n');
    s.push_str(
        "| scenario | max master force (N) | max force rate (N/s) | saturation max (s) | \
         oscillation rms max, master / contact (N) | frame bytes max up / down | frames up / down | \
         frames lost / bad | sim time (s) | sim speed (x real time) |\n",
    );
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (id, m) in results {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.0} | {:.3} | {} / {} | {} / {} | {} / {} | {} / {} | {:.1} | {} |",
            id.as_ref(),
            m.max_master_force,
            m.max_force_rate,
            m.saturation_max,
            opt(m.oscillation_rms_max, 1.0, 3),
            opt(m.slave_oscillation_rms_max, 1.0, 3),
            m.frame_bytes_max_up,
            m.frame_bytes_max_down,
            m.frames_up,
            m.frames_down,
            m.frames_lost,
            m.frames_bad,
            m.sim_time,
            opt(m.sim_speed, 1.0, 0),
        );
    }
    s.push('\n');
    s
}

/// Files written for one run, relative to its directory.
#[derive(Debug, Clone, Default)]
pub struct RunFiles {
    pub csv: String,
    pub plots: Vec<String>,
}

/// Write the CSV and the plots of one run into `dir` as `<id>.csv` and
/// `<id>.png`. Shared by every subcommand that runs a scenario.
pub fn write_run(dir: &Path, trace: &Trace) -> Result<RunFiles, String> {
    let id = &trace.info.id;
    let csv = format!("{id}.csv");
    crate::csv::write_file(&dir.join(&csv), &trace.samples)
        .map_err(|e| format!("writing {}: {e}", dir.join(&csv).display()))?;
    let png = plot::file_name(id);
    plot::plot_run(&dir.join(&png), trace)
        .map_err(|e| format!("writing {}: {e}", dir.join(&png).display()))?;
    Ok(RunFiles {
        csv,
        plots: vec![png],
    })
}

/// Unit of a metric key, for text output.
pub fn unit(key: &str) -> &'static str {
    match key {
        "round_trip_delay" | "sim_time" | "wall_time" | "saturation_max" => "s",
        "free_space_force_rms"
        | "contact_force_error_rms"
        | "contact_force_oscillation"
        | "max_master_force"
        | "oscillation_rms_max"
        | "slave_oscillation_rms_max" => "N",
        "felt_stiffness" | "true_stiffness" => "N/m",
        "position_error_rms" | "detection_lag" => "m",
        "max_force_rate" => "N/s",
        "frame_bytes_max_up" | "frame_bytes_max_down" => "bytes",
        "sim_speed" => "x real time",
        _ => "",
    }
}

/// The metrics of one run as aligned `key: value unit` lines, in the
/// order of the JSON object.
pub fn metrics_text(m: &Metrics) -> String {
    metrics_text_except(m, &[])
}

/// [`metrics_text`], with each metric of `not_available` (key, why) shown
/// as not available for that reason instead of its value.
pub fn metrics_text_except(m: &Metrics, not_available: &[(&str, &str)]) -> String {
    let mut s = String::new();
    let Ok(serde_json::Value::Object(map)) = serde_json::to_value(m) else {
        return s;
    };
    // The map is sorted by key; the pretty JSON text keeps the struct's
    // order, so take the order of its top-level keys from there.
    let pretty = serde_json::to_string_pretty(m).unwrap_or_default();
    let order = pretty
        .lines()
        .filter_map(|l| l.strip_prefix("  \""))
        .filter_map(|l| l.split('"').next());
    let width = map.keys().map(String::len).max().unwrap_or(0);
    for k in order {
        let Some(v) = map.get(k) else { continue };
        if let Some((_, why)) = not_available.iter().find(|(key, _)| *key == k) {
            let _ = writeln!(s, "{k:width$}  not available: {why}");
            continue;
        }
        let val = match v {
            serde_json::Value::Null => "n/a (no samples)".to_string(),
            serde_json::Value::String(t) => t.clone(),
            serde_json::Value::Number(n) => match n.as_f64() {
                Some(x) if !n.is_u64() && !n.is_i64() => format!("{x:.6}"),
                _ => n.to_string(),
            },
            other => other.to_string(),
        };
        let u = if v.is_null() { "" } else { unit(k) };
        let _ = writeln!(
            s,
            "{k:width$}  {val}{}{u}",
            if u.is_empty() { "" } else { " " }
        );
    }
    s
}

/// Side-by-side table of two runs of the same scenario (say real time
/// against lockstep): every numeric metric, both values and the difference
/// `b - a`, for a [`Report`] section.
pub fn compare_table(a_name: &str, a: &Metrics, b_name: &str, b: &Metrics) -> String {
    let (Ok(serde_json::Value::Object(va)), Ok(serde_json::Value::Object(vb))) =
        (serde_json::to_value(a), serde_json::to_value(b))
    else {
        return String::new();
    };
    let pretty = serde_json::to_string_pretty(a).unwrap_or_default();
    let mut s = format!(
        "| metric | {a_name} | {b_name} | {b_name} - {a_name} |\n| --- | --- | --- | --- |\n"
    );
    let show = |v: &serde_json::Value| match v {
        serde_json::Value::Null => "n/a".to_string(),
        serde_json::Value::Number(n) => n
            .as_f64()
            .filter(|_| !n.is_u64() && !n.is_i64())
            .map_or(n.to_string(), |x| format!("{x:.4}")),
        other => other.to_string(),
    };
    for k in pretty
        .lines()
        .filter_map(|l| l.strip_prefix("  \""))
        .filter_map(|l| l.split('"').next())
    {
        let (Some(x), Some(y)) = (va.get(k), vb.get(k)) else {
            continue;
        };
        if x.is_string() || x.is_array() || y.is_array() {
            continue;
        }
        let diff = match (x.as_f64(), y.as_f64()) {
            (Some(p), Some(q)) => format!("{:.4}", q - p),
            _ if x == y => "same".into(),
            _ => "differs".into(),
        };
        let _ = writeln!(s, "| `{k}` | {} | {} | {diff} |", show(x), show(y));
    }
    s
}
