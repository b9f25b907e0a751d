//! `report.md` of a sweep: what was swept, how fast, the envelope verdict
//! (which points miss which requirement) and the maps.

use std::fmt::Write;

use super::run::Outcome;
use super::spec::Sweep;
use super::table::{verdict_rule, Row};
use crate::metrics::{definitions, stability_rule};

/// Failing points listed one by one at most.
const MAX_LISTED: usize = 60;

/// The report text; `maps` are the PNG file names, in order.
pub fn markdown(sweep: &Sweep, rows: &[Row], out: &Outcome, maps: &[String]) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Sweep `{}`\n", sweep.id);
    if !sweep.description.is_empty() {
        let _ = writeln!(md, "{}\n", sweep.description);
    }
    let _ = writeln!(
        md,
        "Base scenario `{}`; {} points in lockstep on {} threads in {:.1} s wall clock: \
         {:.1} points/s, {:.0} simulated seconds per wall second. Every row is in `sweep.csv` \
         and `sweep.json`.\n",
        sweep.base.display(),
        rows.len(),
        out.workers,
        out.wall,
        out.points_per_second(),
        out.sim_time / out.wall.max(1e-9)
    );
    let _ = writeln!(md, "| axis | keys | values |\n| --- | --- | --- |");
    for a in &sweep.axes {
        let _ = writeln!(
            md,
            "| {} | `{}` | {} |",
            a.name,
            a.keys.join("`, `"),
            a.labels.join(", ")
        );
    }
    md.push('\n');
    verdict(&mut md, sweep, rows);
    md.push_str("## Maps\n\n");
    for m in maps {
        let _ = writeln!(md, "![{m}]({m})\n");
    }
    md.push_str("## How points are judged\n\n");
    md.push_str(&verdict_rule());
    md.push_str("\n### Metric definitions\n\n");
    md.push_str(&definitions());
    md.push_str("\n### Stability\n\n");
    md.push_str(&stability_rule());
    md
}

fn verdict(md: &mut String, sweep: &Sweep, rows: &[Row]) {
    let fails = |r: &Row| -> Vec<String> {
        r.get("envelope_failures")
            .and_then(|v| v.as_str())
            .filter(|s| !s.is_empty())
            .map(|s| s.split(';').map(str::to_string).collect())
            .unwrap_or_default()
    };
    let failing: Vec<&Row> = rows.iter().filter(|r| !fails(r).is_empty()).collect();
    let _ = writeln!(
        md,
        "## Envelope verdict\n\n{} of {} points meet every requirement.\n",
        rows.len() - failing.len(),
        rows.len()
    );
    if failing.is_empty() {
        return;
    }
    let _ = writeln!(md, "| requirement | points missing it |\n| --- | --- |");
    for req in [
        "stable",
        "detections",
        "removals",
        "free_space_force",
        "detection_place",
        "run",
    ] {
        let n = failing
            .iter()
            .filter(|r| fails(r).iter().any(|f| f == req))
            .count();
        if n > 0 {
            let _ = writeln!(md, "| `{req}` | {n} |");
        }
    }
    let _ = writeln!(
        md,
        "\n| point | where | misses | detections / real contacts | removals / real removals | \
         free-space force rms (N) | detection surface error (mm) |\n\
         | --- | --- | --- | --- | --- | --- | --- |"
    );
    let num = |r: &Row, k: &str| r.get(k).and_then(|v| v.as_f64());
    for r in failing.iter().take(MAX_LISTED) {
        let i = r.get("point").and_then(|v| v.as_u64()).unwrap_or(0) as usize;
        let idx = sweep.points.get(i).map_or(&[][..], |p| &p.index[..]);
        let _ = writeln!(
            md,
            "| {i} | {} | {} | {} / {} | {} / {} | {} | {} |",
            sweep.describe(idx),
            fails(r).join(", "),
            num(r, "detections").unwrap_or(f64::NAN),
            num(r, "real_contacts").unwrap_or(f64::NAN),
            num(r, "removals").unwrap_or(f64::NAN),
            num(r, "objects_removed").unwrap_or(f64::NAN),
            num(r, "free_space_force_rms").map_or("-".into(), |v| format!("{v:.3}")),
            num(r, "detection_surface_error").map_or("-".into(), |v| format!("{:.1}", v * 1e3)),
        );
    }
    if failing.len() > MAX_LISTED {
        let _ = writeln!(
            md,
            "\n... and {} more failing points (see `sweep.csv`, column `envelope_failures`).",
            failing.len() - MAX_LISTED
        );
    }
    md.push('\n');
}
