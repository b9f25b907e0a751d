//! `hil-sim analyze LOG.csv [MORE.csv] --out DIR` (one PC or two sites;
//! `mmt-host --mcap` recordings in place of the CSV logs give the same):
//! the metrics and plots of `hil-sim run` from the logs of a real run, so
//! a hardware experiment reads like the paper's figures. Metrics a log
//! cannot give (the hand force, the true surface, the model rendered on
//! the board) are reported as not available, with the reason, never
//! guessed ([`crate::metrics::NEEDS`]).
//!
//! Modules: [`logs`] (reading and telling the logs apart), [`merge`] (one
//! trace on one clock).

pub mod logs;
pub mod merge;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use slave_core::config::Config;

use crate::metrics::{self, Metrics};
use crate::report;
use crate::trace::Trace;

#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The host's `--log` (one-PC `mmt-host`, or `mmt-host slave-site`),
    /// and optionally the master log of the same run (`mmt-host
    /// --master-log`, or `mmt-host master-site --log`), in either order;
    /// or the `--mcap` recordings of the same runs (a one-PC recording
    /// holds both logs).
    #[arg(value_name = "LOG.csv|LOG.mcap", required = true, num_args = 1..=2)]
    pub logs: Vec<PathBuf>,
    /// Output directory (created if missing; the default keeps clear of
    /// `hil-sim paper`'s report in out/).
    #[arg(long, value_name = "DIR", default_value = "out/analyze")]
    pub out: PathBuf,
    /// The mmt-host configuration the run used (its t_fade, t_move, Kp_m
    /// and force limits are not in the logs); default: the built-in one.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Name of the run in the output files (default: the host log's name).
    #[arg(long, value_name = "ID")]
    pub id: Option<String>,
    /// Print the metrics as JSON (the object of DIR/metrics.json).
    #[arg(long)]
    pub json: bool,
}

/// A real run, analyzed.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub trace: Trace,
    pub metrics: Metrics,
    /// Metrics the logs cannot give: (JSON key, why).
    pub not_available: Vec<(&'static str, &'static str)>,
    /// How the trace was put together from the logs.
    pub notes: Vec<String>,
}

impl Analysis {
    /// The metrics as JSON: those not available are `null`, and listed
    /// with their reasons under `not_available`; `notes` says how the logs
    /// were merged.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(&self.metrics).unwrap_or_default();
        if let serde_json::Value::Object(map) = &mut v {
            let mut na = serde_json::Map::new();
            for (k, why) in &self.not_available {
                map.insert((*k).to_string(), serde_json::Value::Null);
                na.insert((*k).to_string(), serde_json::Value::from(*why));
            }
            map.insert("not_available".into(), serde_json::Value::Object(na));
            map.insert("notes".into(), serde_json::Value::from(self.notes.clone()));
        }
        v
    }
}

/// Analyze the logs at `paths` of a run made with host configuration
/// `cfg`, naming it `id`.
pub fn analyze(paths: &[PathBuf], cfg: &Config, id: &str) -> Result<Analysis, String> {
    let logs = logs::load(paths)?;
    let m = merge::merge(&logs, cfg, id)?;
    Ok(Analysis {
        metrics: metrics::compute(&m.trace),
        not_available: metrics::not_available(&m.missing),
        notes: m.notes,
        trace: m.trace,
    })
}

/// The run's name: `--id`, else the host log's file stem.
fn run_id(a: &AnalyzeArgs) -> String {
    a.id.clone().unwrap_or_else(|| {
        a.logs
            .first()
            .and_then(|p| p.file_stem())
            .map_or("run".into(), |s| s.to_string_lossy().into_owned())
    })
}

/// `hil-sim analyze`.
pub fn cli_main(a: AnalyzeArgs) -> Result<(), String> {
    let cfg = match &a.config {
        Some(p) => Config::load(p).map_err(|e| e.to_string())?,
        None => Config::default(),
    };
    cfg.validate().map_err(|e| {
        format!(
            "{}: {e}",
            a.config.as_deref().unwrap_or(Path::new("")).display()
        )
    })?;
    let id = run_id(&a);
    refuse_overwriting_inputs(&a, &id)?;
    let an = analyze(&a.logs, &cfg, &id)?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("creating {}: {e}", a.out.display()))?;
    let files = report::write_run(&a.out, &an.trace)?;
    let json = serde_json::to_string_pretty(&an.to_json()).map_err(|e| e.to_string())?;
    let json_path = a.out.join("metrics.json");
    std::fs::write(&json_path, json.clone() + "\n")
        .map_err(|e| format!("writing {}: {e}", json_path.display()))?;
    let md_path = a.out.join("report.md");
    std::fs::write(&md_path, markdown(&a, &an, &files.plots))
        .map_err(|e| format!("writing {}: {e}", md_path.display()))?;
    eprintln!(
        "wrote {}/{{{}, {}, metrics.json, report.md}}",
        a.out.display().to_string().trim_end_matches('/'),
        files.csv,
        files.plots.join(", ")
    );
    if a.json {
        println!("{json}");
    } else {
        print!(
            "{}",
            report::metrics_text_except(&an.metrics, &an.not_available)
        );
    }
    Ok(())
}

/// An output file that is one of the logs read would destroy the run's
/// data (say `hil-sim analyze run.csv --out .`, whose `<id>.csv` is
/// `run.csv`): refused, naming both.
fn refuse_overwriting_inputs(a: &AnalyzeArgs, id: &str) -> Result<(), String> {
    let outputs = [
        format!("{id}.csv"),
        crate::plot::file_name(id),
        "metrics.json".to_string(),
        "report.md".to_string(),
    ];
    let dir = a.out.canonicalize().unwrap_or_else(|_| a.out.clone());
    for log in &a.logs {
        let Ok(input) = log.canonicalize() else {
            continue;
        };
        if let Some(name) = outputs.iter().find(|o| dir.join(o) == input) {
            return Err(format!(
                "writing {name} into {} would overwrite the log {}; choose another --out \
                 or --id",
                a.out.display(),
                log.display()
            ));
        }
    }
    Ok(())
}

/// `report.md`: where the numbers come from, the metrics, what the logs
/// cannot give, the plot and the definitions.
fn markdown(a: &AnalyzeArgs, an: &Analysis, plots: &[String]) -> String {
    let mut s = format!("# hil-sim analyze: {}\n\n", an.trace.info.id);
    let files: Vec<String> = a
        .logs
        .iter()
        .map(|p| format!("`{}`", p.display()))
        .collect();
    let _ = writeln!(
        s,
        "From the logs {} of a real run: {} samples over {:.1} s, {} architecture, \
         measured round trip {:.1} ms. Every number below is computed from the logs by the \
         same code as `hil-sim run`; the merged samples are in `{}.csv`.\n",
        files.join(" and "),
        an.trace.samples.len(),
        an.trace.info.sim_time,
        an.trace.info.architecture,
        an.trace.info.round_trip_delay * 1e3,
        an.trace.info.id
    );
    s.push_str("## How the logs were read\n\n");
    for n in &an.notes {
        let _ = writeln!(s, "- {n}");
    }
    s.push_str("\n## Metrics\n\n```\n");
    s.push_str(&report::metrics_text_except(&an.metrics, &an.not_available));
    s.push_str("```\n\n## Not available from logs\n\n| metric | why |\n|---|---|\n");
    for (k, why) in &an.not_available {
        let _ = writeln!(s, "| `{k}` | {why} |");
    }
    s.push('\n');
    for p in plots {
        let _ = writeln!(s, "![{p}]({p})\n");
    }
    s.push_str("## Metric definitions\n\n");
    s.push_str(&metrics::definitions());
    s.push('\n');
    s.push_str(&metrics::stability_rule());
    s
}
