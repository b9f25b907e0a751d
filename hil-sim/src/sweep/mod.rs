//! `hil-sim sweep SWEEP.toml --out DIR`: a base
//! scenario run over a grid of one to three axes, every point in lockstep
//! on all cores, written as `sweep.csv`, `sweep.json`, heatmap PNGs and
//! `report.md` with the envelope verdict.

pub mod columns;
pub mod heatmap;
pub mod report;
pub mod run;
pub mod spec;
pub mod table;

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

pub use run::{run_all, Outcome};
pub use spec::{Axis, Point, Sweep, SweepError, MAX_AXES, MAX_POINTS};

/// Arguments of `hil-sim sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Sweep file (TOML, see hil-sim/scenarios/sweeps/).
    #[arg(value_name = "SWEEP.toml")]
    pub file: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "sweep-out")]
    pub out: PathBuf,
    /// Worker threads (default: the available cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What a sweep wrote, relative to its output directory.
#[derive(Debug, Clone)]
pub struct Written {
    pub maps: Vec<String>,
    /// Wall time of writing everything, s.
    pub wall: f64,
}

/// Write `sweep.csv`, `sweep.json`, the maps and `report.md` into `dir`.
pub fn write_all(sweep: &Sweep, out: &Outcome, dir: &Path) -> Result<Written, String> {
    let start = Instant::now();
    std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let rows: Vec<table::Row> = (0..sweep.points.len())
        .map(|i| table::row(sweep, i, &out.results[i]))
        .collect();
    table::write_csv(&dir.join("sweep.csv"), &rows)?;
    let speed = serde_json::json!({
        "points": rows.len(),
        "threads": out.workers,
        "wall_time": out.wall,
        "points_per_second": out.points_per_second(),
        "sim_time": out.sim_time,
    });
    table::write_json(&dir.join("sweep.json"), sweep, &rows, &speed)?;

    let jobs: Vec<(String, heatmap::Layout)> = sweep
        .metrics
        .iter()
        .flat_map(|m| {
            heatmap::Layout::all(sweep.axes.len())
                .into_iter()
                .map(move |l| (m.clone(), l))
        })
        .collect();
    let maps: Vec<String> = jobs
        .iter()
        .map(|(m, l)| heatmap::file_name(sweep, m, *l))
        .collect();
    let errors: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .zip(&maps)
            .map(|((m, l), name)| {
                let rows = &rows;
                scope.spawn(move || heatmap::draw(&dir.join(name), sweep, rows, m, *l))
            })
            .collect();
        handles
            .into_iter()
            .filter_map(|h| match h.join() {
                Ok(Ok(())) => None,
                Ok(Err(e)) => Some(e.to_string()),
                Err(_) => Some("a map writer panicked".into()),
            })
            .collect()
    });
    if let Some(e) = errors.first() {
        return Err(e.clone());
    }
    let md = report::markdown(sweep, &rows, out, &maps);
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(|e| format!("writing {}: {e}", path.display()))?;
    Ok(Written {
        maps,
        wall: start.elapsed().as_secs_f64(),
    })
}

/// The `sweep` subcommand.
pub fn cli_main(a: SweepArgs) -> Result<(), String> {
    let t0 = Instant::now();
    let sweep = Sweep::load(&a.file).map_err(|e| e.to_string())?;
    let build = t0.elapsed().as_secs_f64();
    if let Some(0) = a.jobs {
        return Err("--jobs must be at least 1".into());
    }
    let out = run_all(&sweep, a.jobs, a.quiet);
    let w = write_all(&sweep, &out, &a.out)?;
    let failed_runs = out.results.iter().filter(|r| r.is_err()).count();
    let ok = out
        .results
        .iter()
        .zip(&sweep.points)
        .filter(|(r, p)| {
            r.as_ref()
                .is_ok_and(|m| table::failures(m, &p.scenario).is_empty())
        })
        .count();
    println!(
        "{} points in {:.2} s on {} threads: {:.1} points/s ({:.0} simulated s per wall s); \
         building the grid {:.2} s, writing {:.2} s",
        out.results.len(),
        out.wall,
        out.workers,
        out.points_per_second(),
        out.sim_time / out.wall.max(1e-9),
        build,
        w.wall
    );
    println!(
        "Envelope: {ok} of {} points meet every requirement{}",
        out.results.len(),
        if failed_runs > 0 {
            format!("; {failed_runs} runs stopped with an error (column `error`)")
        } else {
            String::new()
        }
    );
    println!(
        "Wrote {}/{{sweep.csv, sweep.json, report.md}} and {} maps",
        a.out.display().to_string().trim_end_matches('/'),
        w.maps.len()
    );
    Ok(())
}
