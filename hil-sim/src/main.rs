//! `hil-sim`: runs the paper's experiments in lockstep simulation and
//! reports them (`run`, `paper`, `sweep`, `realtime`, `analyze`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use hil_sim::metrics::{self, Metrics};
use hil_sim::report::{self, Report};
use hil_sim::runner;
use hil_sim::scenario::{Scenario, ScenarioError};

#[derive(Parser)]
#[command(
    name = "hil-sim",
    version,
    about = "Software-in-the-loop simulation of model-mediated teleoperation",
    long_about = "Software-in-the-loop simulation of model-mediated teleoperation.\n\n\
        The real firmware core (master board) and the real host slave controller run \
        against simulated plants, exchanging real protocol frames through the host's \
        delay line. `hil-sim paper --out out/` reproduces the paper's experiments \
        (figures 2 and 3), measures them and writes a report."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every shipped scenario of the paper (fig2a ... fig3d) and write
    /// summary.json, report.md, a CSV and a PNG per scenario.
    #[command(
        long_about = "Run every shipped scenario of the paper (section 5, figs. 2 and 3: \
        fig2a, fig2b, fig2b-unstable, fig2c, fig2d, fig3a-fig3d) and the runs beyond the \
        paper (the spring model its section 5 leaves open: fig3b-spring, fig3d-spring, fig2d-auto and soft objects \
        of 200 and 1500 N/m with the spring model and their wall-only twins) and the \
        three-axis runs (hil-sim/scenarios/3d/: tilted walls, a rough table, a corner, a \
        removal, a soft tilted spring) in lockstep, in parallel threads, and write into DIR:\n  \
        summary.json  an array with one object per scenario: its metrics plus id, \
        architecture, round_trip_delay\n  \
        report.md     the paper's claims, each measured and marked held or not held, \
        metric definitions, the metrics table and the plots; then a \"Beyond the \
        paper\" section with the spring model's targets beside the wall-only runs, a \
        \"Three axes\" section with the 3-D targets and, built with --features mujoco, a \
        \"MuJoCo\" section: the runs of hil-sim/scenarios/mujoco/ (a 7-DOF arm in MuJoCo \
        scenes) with their targets\n  \
        <id>.csv      every sample of the run, one row per 1 kHz tick\n  \
        <id>.png      (a) position, (b) force against time, (c) force against position \
        (a 3-D run: along its first surface's normal)\n  \
        <id>-paths.png  a 3-D run's path in x-z and x-y with its surfaces\n\n\
        Exits non-zero when a scenario fails to run; claims not held are reported, \
        not an error."
    )]
    Paper(PaperArgs),
    /// Run one scenario file in lockstep and print its metrics.
    #[command(
        long_about = "Run one scenario file (TOML, see hil-sim/scenarios/) in lockstep \
        and print its metrics, as text or as JSON with --json (the same object as one \
        entry of summary.json). An invalid file is reported with the key and the reason, \
        with a non-zero exit."
    )]
    Run(RunArgs),
    /// Run a scenario in real time against the mmt-host binary over
    /// pseudo-terminals, with the link faults of its [faults] table.
    #[command(
        long_about = "Run a scenario in real time (1 kHz, wall clock): the master board (real firmware core) and the slave board (emulated arm and environment) each on their own pseudo-terminal pair, with the real mmt-host binary started as a child process on the other ends, exactly as against hardware. The [faults] table of the file injects delay jitter, loss, bursts, corruption, garbage, link cuts and host kills (see hil-sim/scenarios/realtime/). Writes the lockstep metrics and plots plus link figures and a realtime-versus-lockstep comparison into DIR, with every CSV also recorded as MCAP (<id>.mcap, and each host's --mcap).\n\nmmt-host is looked for next to this executable (cargo build --release -p host) or at $MMT_HOST_BIN."
    )]
    Realtime(hil_sim::realtime::RealtimeArgs),
    /// Run a base scenario over a grid of one to three axes (a sweep file)
    /// and map the metrics and the envelope verdict.
    #[command(
        long_about = "Run a sweep file (TOML, see hil-sim/scenarios/sweeps/): a base scenario and one to three axes, each setting one or more scenario keys (dotted paths such as slave.damping or operator.trajectory.2.0) to each of its values. Every grid point runs in lockstep, in parallel on all cores, and DIR gets:\n  sweep.csv   one row per point: axis values, every metric, the envelope verdict\n  sweep.json  the same rows with the axes and the speed\n  map-*.png   a heatmap per mapped metric and pair of axes (a sheet per value of a third axis)\n  report.md   the verdict (which points miss which requirement) and the maps\n\nA bad sweep file or a grid point that is not a valid scenario is refused before anything runs, naming the key or the point. Points whose run stops with an error are reported in the `error` column, not as a failure of the command."
    )]
    Sweep(hil_sim::sweep::SweepArgs),
    /// Compute the metrics and draw the plots of `hil-sim run` from the
    /// mmt-host logs of a real run.
    #[command(
        long_about = "Compute the metrics and draw the plots of `hil-sim run` from the logs of a real run, so a hardware experiment reads like the paper's figures (one PC or two sites).\n\nOne PC: give the --log of mmt-host, and its --master-log for every master sample (the host acts only on the newest packet of each port read, so its own log lacks some). Two sites: give the --log of mmt-host slave-site and the --log of mmt-host master-site (the master's packets on that PC's clock), merged on the clock offset the slave site measured; the slave site's log alone also works. Either order. Logs of two different runs are refused (the packets the host acted on must be in the master log). Pass the mmt-host --config the run used with --config (t_fade, t_move, Kp_m and the force limits are not in the logs).\n\nWrites into DIR:\n  <id>.csv      the merged samples, the columns of `hil-sim run`\n  <id>.png      (a) position, (b) force against time, (c) force against position\n  metrics.json  the metrics of `hil-sim run`; those a log cannot give (the hand force, the true surface, the model rendered on the board, and F_m outside the model-mediated architecture) are null and listed with the reason under not_available\n  report.md     how the logs were merged, the metrics, what is not available and why, the plot\n\nA file that is neither log, two host logs, or logs without a master state are refused with the reason."
    )]
    Analyze(hil_sim::analyze::AnalyzeArgs),
    /// Press the tool of a MuJoCo scenario into each surface of its scene
    /// and print the contact stiffness and the wrist sensor's readings.
    #[command(
        name = "mujoco-check",
        long_about = "A static press test of a [slave.mujoco] scenario's model, to check a \
        robot and scene before a teleoperation run (needs hil-sim built with --features mujoco). \
        The arm is loaded at its start pose with the same joint torques as in a run (J^T F plus \
        MuJoCo's bias forces and the null-space damping), left at rest for 0.5 s in free space \
        (the wrist sensor's reading there is its offset: near 0 when the tool's weight is \
        removed right), then, for each surface of the scene, pushed into it along its normal \
        with 5, 10, 15 and 20 N. Printed per press: the tool site's depth past the surface, \
        the contact force and the sensor along the normal; per surface: the contact stiffness \
        (the slope of force over depth) and the largest difference between sensor and contact \
        force (near 0 when the sensor is named and rotated right)."
    )]
    MujocoCheck(MujocoCheckArgs),
}

#[derive(Args)]
struct PaperArgs {
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Worker threads (default: the available cores).
    #[arg(long, value_name = "N")]
    jobs: Option<usize>,
    /// Run only these scenario ids (comma separated), for quick checks.
    #[arg(long, value_name = "IDS", value_delimiter = ',', hide = true)]
    only: Vec<String>,
    /// Cut every scenario to at most this many simulated seconds, for quick
    /// checks.
    #[arg(long, value_name = "S", hide = true)]
    duration: Option<f64>,
}

#[derive(Args)]
struct MujocoCheckArgs {
    /// A scenario file with a [slave.mujoco] table.
    #[arg(value_name = "SCENE.toml")]
    file: PathBuf,
}

#[derive(Args)]
struct RunArgs {
    /// Scenario file (TOML).
    #[arg(value_name = "FILE.toml")]
    file: PathBuf,
    /// Print the metrics as one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Also write <id>.csv and <id>.png into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Cut the scenario to at most this many simulated seconds.
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Also record every sample as MCAP (Foxglove, PlotJuggler) to this
    /// file: topics /master, /slave, /task, /model and /jumps, on the
    /// simulated clock.
    #[arg(long, value_name = "FILE.mcap")]
    mcap: Option<PathBuf>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Paper(a) => paper(a),
        Command::Run(a) => run(a),
        Command::Realtime(a) => hil_sim::realtime::cli_main(a).map(|()| ExitCode::SUCCESS),
        Command::Sweep(a) => hil_sim::sweep::cli_main(a).map(|()| ExitCode::SUCCESS),
        Command::Analyze(a) => hil_sim::analyze::cli_main(a).map(|()| ExitCode::SUCCESS),
        Command::MujocoCheck(a) => mujoco_check(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn create_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))
}

/// A scenario's metrics and plot files, or why it failed.
type Outcome = Result<(Metrics, Vec<String>), String>;

/// Run one scenario and write its CSV and plot into `dir`.
fn run_one(s: &Scenario, dir: &Path) -> Outcome {
    let trace = runner::run_lockstep(s).map_err(|e| format!("{}: {e}", s.id))?;
    let m = metrics::compute(&trace);
    let files = report::write_run(dir, &trace).map_err(|e| format!("{}: {e}", s.id))?;
    Ok((m, files.plots))
}

/// The shipped scenarios `--only` selects, cut to `--duration`.
fn paper_scenarios(a: &PaperArgs) -> Result<Vec<Scenario>, String> {
    let mut scenarios = Vec::new();
    let beyond = Scenario::beyond().into_iter().map(|(i, t, _)| (i, t));
    let shipped = Scenario::builtin()
        .into_iter()
        .chain(beyond)
        .chain(Scenario::spatial());
    for (id, text) in shipped {
        if !a.only.is_empty() && !a.only.iter().any(|o| o == id) {
            continue;
        }
        let mut s =
            Scenario::from_toml_str(text).map_err(|e| format!("shipped scenario {id}: {e}"))?;
        s.cut_to(a.duration)?;
        scenarios.push(s);
    }
    #[cfg(feature = "mujoco")]
    for (id, path) in hil_sim::mujoco_report::scenario_files() {
        if !a.only.is_empty() && !a.only.iter().any(|o| o == id) {
            continue;
        }
        let mut s = Scenario::load(&path).map_err(|e| format!("shipped scenario {id}: {e}"))?;
        s.cut_to(a.duration)?;
        scenarios.push(s);
    }
    if scenarios.is_empty() {
        let beyond = Scenario::beyond().into_iter().map(|(i, _, _)| i);
        let ids: Vec<_> = Scenario::builtin()
            .into_iter()
            .map(|(i, _)| i)
            .chain(beyond)
            .chain(Scenario::spatial().into_iter().map(|(i, _)| i))
            .chain(
                hil_sim::mujoco_report::MUJOCO_RUNS
                    .iter()
                    .filter(|_| cfg!(feature = "mujoco"))
                    .map(|(i, _)| *i),
            )
            .collect();
        return Err(format!(
            "--only matched no scenario; known ids: {}",
            ids.join(", ")
        ));
    }
    Ok(scenarios)
}

/// Run `scenarios` on `workers` threads with a progress bar; one outcome
/// per scenario, in order (None if its worker panicked).
fn run_all(
    scenarios: &[Scenario],
    workers: usize,
    out: &Path,
) -> Result<Vec<Option<Outcome>>, String> {
    let bar = ProgressBar::new(scenarios.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed:>4} [{bar:30}] {pos}/{len} scenarios {msg}")
            .map_err(|e| e.to_string())?
            .progress_chars("=> "),
    );
    bar.set_message(format!("on {workers} threads"));

    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Outcome>>> = Mutex::new(vec![None; scenarios.len()]);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(s) = scenarios.get(i) else { break };
                let r = run_one(s, out);
                bar.inc(1);
                bar.set_message(format!("{} done", s.id));
                if let Ok(mut v) = results.lock() {
                    v[i] = Some(r);
                }
            });
        }
    });
    bar.finish_and_clear();
    results
        .into_inner()
        .map_err(|_| "a worker panicked".to_string())
}

/// Print a section's targets, if it has any.
fn print_targets(heading: &str, targets: &[hil_sim::claims::Claim]) {
    if targets.is_empty() {
        return;
    }
    let held = targets.iter().filter(|c| c.held).count();
    println!("{heading}: {held} of {} targets held", targets.len());
    for c in targets {
        let mark = if c.held { "held" } else { "NOT HELD" };
        println!("  {:9} {:32} {}", mark, c.key, c.measured);
    }
}

/// Print the claims and what was written where.
fn print_claims(claims: &[hil_sim::claims::Claim], out: &Path, n_results: usize, wall: f64) {
    let held = claims.iter().filter(|c| c.held).count();
    println!("Claims: {held} of {} held", claims.len());
    for c in claims {
        println!(
            "  {:9} {:32} {}",
            if c.held { "held" } else { "NOT HELD" },
            c.key,
            c.measured
        );
    }
    println!(
        "Wrote {}/{{summary.json, report.md, <id>.csv, <id>.png}} for {n_results} scenarios in {wall:.1} s",
        out.display().to_string().trim_end_matches('/'),
    );
}

fn paper(a: PaperArgs) -> Result<ExitCode, String> {
    let start = Instant::now();
    let scenarios = paper_scenarios(&a)?;
    create_dir(&a.out)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let workers = a.jobs.unwrap_or(cores).clamp(1, scenarios.len());
    let results = run_all(&scenarios, workers, &a.out)?;

    let mut ok: Vec<(String, Metrics)> = Vec::new();
    let mut plots = Vec::new();
    let mut failures = Vec::new();
    for (s, r) in scenarios.iter().zip(results) {
        match r {
            Some(Ok((m, p))) => {
                plots.push((s.id.clone(), p));
                ok.push((s.id.clone(), m));
            }
            Some(Err(e)) => failures.push(e),
            None => failures.push(format!("{}: the worker running it panicked", s.id)),
        }
    }

    let summary: Vec<&Metrics> = ok.iter().map(|(_, m)| m).collect();

    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    let summary_path = a.out.join("summary.json");
    std::fs::write(&summary_path, json + "\n")
        .map_err(|e| format!("writing {}: {e}", summary_path.display()))?;
    let n_results = ok.len();
    let (ok, mujoco_section, mujoco_targets) = split_mujoco(ok, &mut plots);
    let (ok, spatial_section, spatial_targets) = split_spatial(ok, &mut plots);
    let (ok, beyond_section, beyond_targets) = split_beyond(ok, &mut plots);

    let claims = hil_sim::claims::claims(&ok);
    let wall = start.elapsed().as_secs_f64();
    let mut intro = format!(
        "Produced by `hil-sim paper`: {n_results} scenarios ({} of the paper, the rest \
         beyond it) in lockstep on {workers} threads, {wall:.1} s wall clock. Every number \
         below is measured from the runs; the raw samples are in `<id>.csv`, the metrics in \
         `summary.json`.",
        ok.len()
    );
    if a.duration.is_some() || !a.only.is_empty() {
        intro.push_str(" This was a shortened run (--only/--duration): claims may not apply.");
    }
    if !failures.is_empty() {
        intro.push_str(&format!(
            "\n\nScenarios that failed to run: {}",
            failures.join("; ")
        ));
    }
    let rep = Report {
        title: "hil-sim: the paper's experiments reproduced".into(),
        intro,
        results: ok,
        claims: claims.clone(),
        plots,
        sections: beyond_section
            .into_iter()
            .chain(spatial_section)
            .chain(mujoco_section)
            .collect(),
    };
    rep.write(&a.out)
        .map_err(|e| format!("writing {}: {e}", a.out.join("report.md").display()))?;
    print_claims(&claims, &a.out, n_results, wall);
    print_targets("Beyond the paper", &beyond_targets);
    print_targets("Three axes", &spatial_targets);
    print_targets("MuJoCo", &mujoco_targets);
    if failures.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        for f in &failures {
            eprintln!("error: scenario failed: {f}");
        }
        Ok(ExitCode::FAILURE)
    }
}

/// The runs but the three-axis ones, and the "Three axes" section
/// ([`hil_sim::spatial_report`]) with its targets when any of its runs is
/// there; their plots move into the section.
fn split_spatial(all: Vec<(String, Metrics)>, plots: &mut Vec<(String, Vec<String>)>) -> Split {
    use hil_sim::spatial_report as r;
    split_section(
        all,
        plots,
        "Three axes",
        r::is_spatial,
        r::section,
        r::targets,
    )
}

/// The runs but the MuJoCo ones, and the "MuJoCo" section
/// ([`hil_sim::mujoco_report`]) with its targets when any of its runs is
/// there (a build with the `mujoco` feature); their plots move into it.
fn split_mujoco(all: Vec<(String, Metrics)>, plots: &mut Vec<(String, Vec<String>)>) -> Split {
    use hil_sim::mujoco_report as r;
    split_section(all, plots, "MuJoCo", r::is_mujoco, r::section, r::targets)
}

/// A report section's text from the runs and their plots.
type SectionFn = fn(&[(String, Metrics)], &[(String, Vec<String>)]) -> String;

/// The runs `is_in` does not select, and the section `heading` of those
/// it does (with its targets) when there are any; their plots move into
/// the section.
fn split_section(
    all: Vec<(String, Metrics)>,
    plots: &mut Vec<(String, Vec<String>)>,
    heading: &str,
    is_in: fn(&str) -> bool,
    section: SectionFn,
    targets: fn(&[(String, Metrics)]) -> Vec<hil_sim::claims::Claim>,
) -> Split {
    let (section_plots, rest) = std::mem::take(plots)
        .into_iter()
        .partition(|(id, _)| is_in(id));
    *plots = rest;
    if !all.iter().any(|(id, _)| is_in(id)) {
        return (all, None, Vec::new());
    }
    let body = section(&all, &section_plots);
    let t = targets(&all);
    let rest = all.into_iter().filter(|(id, _)| !is_in(id)).collect();
    (rest, Some((heading.to_string(), body)), t)
}

/// The paper's runs, the "Beyond the paper" section (heading, body) and its
/// targets.
type Split = (
    Vec<(String, Metrics)>,
    Option<(String, String)>,
    Vec<hil_sim::claims::Claim>,
);

/// The paper's runs, and the "Beyond the paper" section (the spring model,
/// [`hil_sim::spring_report`]) with its targets when any of its runs is
/// there; the beyond plots move into the section.
fn split_beyond(all: Vec<(String, Metrics)>, plots: &mut Vec<(String, Vec<String>)>) -> Split {
    let beyond = Scenario::beyond();
    let is_beyond = |id: &str| beyond.iter().any(|(i, _, _)| *i == id);
    let runs: Vec<(&str, &str)> = beyond
        .iter()
        .filter_map(|(i, _, twin)| Some((*i, (*twin)?)))
        .filter(|(i, _)| all.iter().any(|(id, _)| id == i))
        .collect();
    let (extra_plots, paper_plots) = std::mem::take(plots)
        .into_iter()
        .partition(|(id, _)| is_beyond(id));
    *plots = paper_plots;
    if runs.is_empty() {
        let paper = all.into_iter().filter(|(id, _)| !is_beyond(id)).collect();
        return (paper, None, Vec::new());
    }
    let body = hil_sim::spring_report::section(&all, &runs, &extra_plots);
    let targets = hil_sim::spring_report::targets(&all);
    let paper = all.into_iter().filter(|(id, _)| !is_beyond(id)).collect();
    (paper, Some(("Beyond the paper".to_string(), body)), targets)
}

#[cfg(feature = "mujoco")]
fn mujoco_check(a: MujocoCheckArgs) -> Result<ExitCode, String> {
    let s = Scenario::load(&a.file).map_err(|e| format!("{}: {e}", a.file.display()))?;
    let Some(spec) = &s.mujoco else {
        return Err(format!(
            "{}: has no [slave.mujoco] table: nothing to check",
            a.file.display()
        ));
    };
    println!("{}: model {}", s.id, spec.model.display());
    let c = hil_sim::mujoco::check::check(spec, &s.slave).map_err(|e| e.to_string())?;
    print!("{}", hil_sim::mujoco::check::render(&c));
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "mujoco"))]
fn mujoco_check(a: MujocoCheckArgs) -> Result<ExitCode, String> {
    Err(format!(
        "{}: {}",
        a.file.display(),
        hil_sim::scenario::mujoco::HOW_TO_ENABLE
    ))
}

fn run(a: RunArgs) -> Result<ExitCode, String> {
    let mut s = Scenario::load(&a.file).map_err(|e| match e {
        // Parse and I/O errors already name the file.
        ScenarioError::Invalid { .. } => format!("{}: {e}", a.file.display()),
        e => e.to_string(),
    })?;
    s.cut_to(a.duration)?;
    let trace = runner::run_lockstep(&s).map_err(|e| format!("{}: {e}", s.id))?;
    let m = metrics::compute(&trace);
    if let Some(dir) = &a.out {
        create_dir(dir)?;
        let files = report::write_run(dir, &trace)?;
        eprintln!(
            "wrote {} and {}",
            dir.join(&files.csv).display(),
            files
                .plots
                .iter()
                .map(|p| dir.join(p).display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(path) = &a.mcap {
        hil_sim::recording::write_file(path, &trace.samples)?;
        eprintln!("wrote {}", path.display());
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&m).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", report::metrics_text(&m));
    }
    Ok(ExitCode::SUCCESS)
}
