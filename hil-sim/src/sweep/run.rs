//! Every grid point in lockstep, on all cores: a shared work queue (an
//! atomic counter) feeds one worker per core; each run is reduced to its
//! metrics at once, so memory stays one trace per worker.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::spec::Sweep;
use crate::metrics::{self, Metrics};
use crate::runner;

/// Metrics of each point (or why its run stopped), with the speed.
pub struct Outcome {
    pub results: Vec<Result<Metrics, String>>,
    pub workers: usize,
    /// Wall time of all runs, s.
    pub wall: f64,
    /// Simulated seconds of all runs.
    pub sim_time: f64,
}

impl Outcome {
    pub fn points_per_second(&self) -> f64 {
        self.results.len() as f64 / self.wall.max(1e-9)
    }
}

/// Run every point on `jobs` threads (default: the available cores), with a
/// progress bar on stderr unless `quiet`.
pub fn run_all(sweep: &Sweep, jobs: Option<usize>, quiet: bool) -> Outcome {
    let n = sweep.points.len();
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    let workers = jobs.unwrap_or(cores).clamp(1, n.max(1));
    let bar = if quiet {
        ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::hidden())
    } else {
        ProgressBar::new(n as u64)
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed:>4} [{bar:30}] {pos}/{len} points {per_sec} eta {eta} {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(format!("on {workers} threads"));

    let start = Instant::now();
    let next = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<Metrics, String>>>> = Mutex::new(vec![None; n]);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(p) = sweep.points.get(i) else { break };
                let r = runner::run_lockstep(&p.scenario)
                    .map(|t| metrics::compute(&t))
                    .map_err(|e| e.to_string());
                bar.inc(1);
                if let Ok(mut v) = slots.lock() {
                    v[i] = Some(r);
                }
            });
        }
    });
    let wall = start.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let results: Vec<Result<Metrics, String>> = slots
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("the worker running it panicked".into())))
        .collect();
    let sim_time = results
        .iter()
        .filter_map(|r| r.as_ref().ok())
        .map(|m| m.sim_time)
        .sum();
    Outcome {
        results,
        workers,
        wall,
        sim_time,
    }
}
