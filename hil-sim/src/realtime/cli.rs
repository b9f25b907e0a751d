//! `hil-sim realtime FILE.toml`: the command line and its output files.

use std::io::{self, Write};
use std::path::PathBuf;

use clap::Args;

use super::comparison::{compare, comparison_markdown, link_markdown, us, Agreement};
use super::host_process::find_host_bin;
use super::run::run_realtime;
use super::run::{RealtimeOptions, RealtimeRun};
use super::scenario::RealtimeScenario;
use crate::metrics::{self, Metrics};
use crate::report;
use crate::runner;

/// Arguments of `hil-sim realtime`.
#[derive(Debug, Clone, Args)]
pub struct RealtimeArgs {
    /// Real-time scenario file (TOML: a lockstep scenario plus optional
    /// `[faults]` and `[realtime]` tables, see hil-sim/scenarios/realtime/).
    /// `[realtime] deployment = "two-site"` runs `mmt-host master-site` and
    /// `mmt-host slave-site` with a UDP relay on 127.0.0.1 between them,
    /// impaired by the `[network]` table (two-site-*.toml).
    #[arg(value_name = "FILE.toml")]
    pub file: PathBuf,
    /// Cut the scenario to at most this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Output directory: metrics, CSV, plots, report and the host's logs.
    #[arg(long, value_name = "DIR", default_value = "out/realtime")]
    pub out: PathBuf,
    /// Run the board emulators and mmt-host under SCHED_FIFO with this
    /// priority (1-99; needs root or CAP_SYS_NICE), so other load on the
    /// machine does not show up as tick lateness. If refused, a warning is
    /// printed and the run goes on at normal priority.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,
}

/// `hil-sim realtime FILE.toml [--duration S] [--out DIR]`: run the
/// scenario in real time against `mmt-host`, then the same scenario in
/// lockstep, and write `DIR/<id>.json` (metrics and link figures),
/// `<id>.csv` (and the same samples as `<id>.mcap`), `<id>.png`,
/// `report.md` and the host's files (each host's logs also as MCAP).
pub fn cli_main(args: RealtimeArgs) -> Result<(), String> {
    let mut rs = RealtimeScenario::load(&args.file).map_err(|e| e.to_string())?;
    rs.scenario.cut_to(args.duration)?;
    let host_bin = find_host_bin().map_err(|e| format!("mmt-host: {e}"))?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("creating {}: {e}", args.out.display()))?;
    let opts = RealtimeOptions {
        host_bin,
        work_dir: args.out.clone(),
        rt_priority: args.rt_priority,
        mcap: true,
        foxglove: None,
    };
    eprintln!(
        "hil-sim realtime: {} for {} s at 1 kHz against {}",
        rs.scenario.id,
        rs.scenario.duration,
        opts.host_bin.display()
    );
    let run = run_realtime(&rs, &opts).map_err(|e| e.to_string())?;
    let m = metrics::compute(&run.trace);
    let files = report::write_run(&args.out, &run.trace)?;
    let mcap = args.out.join(format!("{}.mcap", rs.scenario.id));
    crate::recording::write_file(&mcap, &run.trace.samples)?;

    let lock = runner::run_lockstep(&rs.lockstep_twin()).map_err(|e| format!("lockstep: {e}"))?;
    let lm = metrics::compute(&lock);
    let agreement = compare(&m, &lm);

    let json = serde_json::json!({
        "metrics": m,
        "link": run.link,
        "faults": run.faults,
        "hosts": run.hosts,
        "network": run.network,
        "lockstep": lm,
        "agreement": agreement,
    });
    let json_path = args.out.join(format!("{}.json", rs.scenario.id));
    std::fs::write(
        &json_path,
        serde_json::to_string_pretty(&json).map_err(|e| e.to_string())? + "\n",
    )
    .map_err(|e| format!("writing {}: {e}", json_path.display()))?;

    write_report(&args, &rs, &run, (&m, &lm), &agreement, &files.plots)?;
    print_summary(&args, &run, &m, &agreement);
    Ok(())
}

/// `DIR/report.md`: the metrics, the link figures and the comparison.
fn write_report(
    args: &RealtimeArgs,
    rs: &RealtimeScenario,
    run: &RealtimeRun,
    (m, lm): (&Metrics, &Metrics),
    agreement: &[Agreement],
    plots: &[String],
) -> Result<(), String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let rep = report::Report {
        title: format!("hil-sim realtime: {}", rs.scenario.id),
        intro: format!(
            "Real-time run of `{}` at 1 kHz on the wall clock against the `mmt-host` binary \
             over pseudo-terminals, {:.1} s, on a machine with {cores} cores shared with \
             other work (timing figures depend on its load).",
            args.file.display(),
            rs.scenario.duration
        ),
        results: vec![(rs.scenario.id.clone(), m.clone())],
        claims: Vec::new(),
        plots: vec![(rs.scenario.id.clone(), plots.to_vec())],
        sections: [("Link figures".to_string(), link_markdown(run))]
            .into_iter()
            .chain(
                run.network
                    .as_ref()
                    .map(|n| ("Network between the sites".to_string(), n.markdown())),
            )
            .chain([
                (
                    "Real time against lockstep".into(),
                    comparison_markdown(agreement),
                ),
                (
                    "Every metric, real time and lockstep".into(),
                    report::compare_table("real time", m, "lockstep", lm),
                ),
            ])
            .collect(),
    };
    rep.write(&args.out)
        .map_err(|e| format!("writing {}: {e}", args.out.join("report.md").display()))?;

    Ok(())
}

/// The console lines: metrics, link counts, timing, agreement.
fn print_summary(args: &RealtimeArgs, run: &RealtimeRun, m: &Metrics, agreement: &[Agreement]) {
    print!("{}", report::metrics_text(m));
    let l = &run.link;
    println!(
        "link: up {}/{} (bad {}, lost {}), down {}/{} (bad {}, lost {}), slave up {}/{} \
         (bad {}, lost {}), slave down {}/{} (bad {}, lost {})",
        l.dirs.up.received,
        l.dirs.up.sent,
        l.dirs.up.bad,
        l.dirs.up.lost,
        l.dirs.down.received,
        l.dirs.down.sent,
        l.dirs.down.bad,
        l.dirs.down.lost,
        l.dirs.slave_up.received,
        l.dirs.slave_up.sent,
        l.dirs.slave_up.bad,
        l.dirs.slave_up.lost,
        l.dirs.slave_down.received,
        l.dirs.slave_down.sent,
        l.dirs.slave_down.bad,
        l.dirs.slave_down.lost
    );
    println!(
        "tick lateness p50/p99/max {}/{}/{} us ({} late, {} skipped); round trip p50/p99/max \
         {}/{}/{} us",
        us(l.tick_lateness.p50_us),
        us(l.tick_lateness.p99_us),
        us(l.tick_lateness.max_us),
        l.late_ticks,
        l.skipped_ticks,
        us(l.round_trip.p50_us),
        us(l.round_trip.p99_us),
        us(l.round_trip.max_us)
    );
    if let Some(n) = &run.network {
        let (rs, rm) = n.kind("received");
        let (a_s, a_m) = n.kind("accepted");
        println!(
            "network: slave site {a_s}/{rs} datagrams accepted, master site {a_m}/{rm}; \
             injected {} toward the slave site, {} toward the master site; round trip {} us \
             (injected {:.0}); offset {} us (true {})",
            n.relay.injected_up.total(),
            n.relay.injected_down.total(),
            us(n.round_trip_measured_us),
            n.round_trip_injected_us,
            us(n.offset_estimate_us),
            us(n.offset_true_us)
        );
        let k = &n.rekeys;
        if let Some(across) = k.step_across_n {
            println!(
                "re-keys: {} inside the run; largest master force step across one {across:.4} N, \
                 between any two other ticks {:.4} N",
                k.at_s.len(),
                k.step_elsewhere_n
            );
        }
    }
    let agree = agreement.iter().filter(|a| a.held).count();
    println!(
        "agreement with lockstep: {agree} of {} metrics; wrote {}",
        agreement.len(),
        args.out.join("report.md").display()
    );
    let _ = io::stdout().flush();
}
