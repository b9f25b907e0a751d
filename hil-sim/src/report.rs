//! `report.md`: the claims judged ([`crate::claims`]), per-scenario metrics,
//! metric definitions, the stability rule and the plots; and the text forms
//! of one run's metrics.

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use crate::claims::Claim;
use crate::metrics::{definitions, spatial, stability_rule, Metrics};
use crate::trace::Trace;
use crate::{path_plot, plot};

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
        let _ = writeln!(s, "## How `stable` is decided\n\n{}", stability_rule());
        let _ = writeln!(s, "## Metric definitions\n\n{}", definitions());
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

/// Text for a Markdown table cell.
/// How many of `targets` held, and a table of them: each with what was
/// measured and its result.
pub(crate) fn targets_table(targets: &[Claim]) -> String {
    let held = targets.iter().filter(|c| c.held).count();
    let mut s = format!("{held} of {} targets held.\n\n", targets.len());
    s.push_str("| target | measured | result |\n| --- | --- | --- |\n");
    for c in targets {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            cell(&c.text),
            cell(&c.measured),
            if c.held { "held" } else { "**not held**" }
        );
    }
    s
}

pub(crate) fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// A metric that may have no samples, times `scale`, to `digits` places.
pub(crate) fn opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("n/a".into(), |x| format!("{:.*}", digits, x * scale))
}

/// Detection lags listed per scenario in the metrics table.
const LAGS_SHOWN: usize = 3;

/// A section's plots as Markdown image links, one paragraph each.
pub fn plot_links(plots: &[(String, Vec<String>)]) -> String {
    let mut s = String::new();
    for (id, files) in plots {
        for f in files {
            let _ = writeln!(s, "\n![{id}]({f})");
        }
    }
    s
}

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
         impact speed (m/s) | actuator saturated (s) | \
         oscillation rms max, master / contact (N) | frame bytes max up / down | frames up / down | \
         frames lost / bad | sim time (s) | sim speed (x real time) |\n",
    );
    s.push_str("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (id, m) in results {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.0} | {:.3} | {} | {:.3} | {} / {} | {} / {} | {} / {} | {} / {} | {:.1} | {} |",
            id.as_ref(),
            m.max_master_force,
            m.max_force_rate,
            m.saturation_max,
            opt(m.impact_speed, 1.0, 3),
            m.actuator_saturated_time,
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
    let written = |f: &str, r: Result<(), plot::PlotError>| {
        r.map_err(|e| format!("writing {}: {e}", dir.join(f).display()))
    };
    // Three axes: the panels along the first surface's normal, and the path.
    let Some(n) = spatial::measuring_normal(trace) else {
        written(&png, plot::plot_run(&dir.join(&png), trace))?;
        return Ok(RunFiles {
            csv,
            plots: vec![png],
        });
    };
    let along = spatial::along_normal(trace, n);
    written(&png, plot::plot_run(&dir.join(&png), &along))?;
    let paths = path_plot::file_name(id);
    written(&paths, path_plot::plot_paths(&dir.join(&paths), trace))?;
    Ok(RunFiles {
        csv,
        plots: vec![png, paths],
    })
}

/// Unit of a metric key, for text output.
pub fn unit(key: &str) -> &'static str {
    match key {
        "round_trip_delay"
        | "sim_time"
        | "wall_time"
        | "saturation_max"
        | "actuator_saturated_time" => "s",
        "impact_speed" => "m/s",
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
