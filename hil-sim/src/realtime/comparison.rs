//! The real-time run against a lockstep run of the same scenario, and the
//! link figures, as report sections.

use serde::Serialize;

use super::links::Spread;
use super::run::RealtimeRun;
use crate::faults::FaultStats;
use crate::link::Dir;
use crate::metrics::Metrics;

/// One metric of the realtime-against-lockstep comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Agreement {
    pub key: &'static str,
    pub realtime: Option<f64>,
    pub lockstep: Option<f64>,
    /// Largest accepted `|realtime - lockstep|`, in the metric's unit.
    pub bound: f64,
    pub held: bool,
}

/// Compare the metrics of a real-time run with a lockstep run of the same
/// scenario. The bounds allow for what real time adds: the host ticks on
/// its own clock, so each hop gains up to one tick (1 ms) of latency and
/// the loops meet at a phase the lockstep runner does not have.
pub fn compare(rt: &Metrics, ls: &Metrics) -> Vec<Agreement> {
    let b = |v: bool| Some(if v { 1.0 } else { 0.0 });
    let rows: [(&'static str, Option<f64>, Option<f64>, f64); 9] = [
        ("stable", b(rt.stable), b(ls.stable), 0.0),
        ("force_scale", rt.force_scale, ls.force_scale, 0.05),
        (
            "free_space_force_rms",
            rt.free_space_force_rms,
            ls.free_space_force_rms,
            0.1,
        ),
        (
            "contact_force_error_rms",
            rt.contact_force_error_rms,
            ls.contact_force_error_rms,
            0.3,
        ),
        (
            "position_error_rms",
            rt.position_error_rms,
            ls.position_error_rms,
            0.002,
        ),
        (
            "detections",
            Some(rt.detections as f64),
            Some(ls.detections as f64),
            0.0,
        ),
        (
            "removals",
            Some(rt.removals as f64),
            Some(ls.removals as f64),
            0.0,
        ),
        (
            "max_master_force",
            Some(rt.max_master_force),
            Some(ls.max_master_force),
            1.0,
        ),
        (
            "detection_lag_mean",
            mean(&rt.detection_lag),
            mean(&ls.detection_lag),
            0.003,
        ),
    ];
    rows.into_iter()
        .map(|(key, r, l, bound)| Agreement {
            key,
            realtime: r,
            lockstep: l,
            bound,
            held: match (r, l) {
                (Some(r), Some(l)) => (r - l).abs() <= bound + 1e-12,
                (None, None) => true,
                _ => false,
            },
        })
        .collect()
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn num(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{x:.4}"))
}

/// The comparison as a Markdown section body.
pub fn comparison_markdown(rows: &[Agreement]) -> String {
    let held = rows.iter().filter(|r| r.held).count();
    let mut s = format!(
        "{held} of {} metrics agree within their bounds. Same scenario file, same seed; \
         the lockstep run has none of the real-time `[faults]`, so faults that change the \
         course of the run (a link cut, a host restart) show up here as differences. The \
         bounds allow for what real time adds: the host ticks on its own clock, so each hop \
         gains up to one tick (1 ms) of latency and the loops meet at a phase lockstep \
         does not have.\n\n\
         | metric | real time | lockstep | bound | result |\n| --- | --- | --- | --- | --- |\n",
        rows.len()
    );
    for r in rows {
        s += &format!(
            "| `{}` | {} | {} | {} | {} |\n",
            r.key,
            num(r.realtime),
            num(r.lockstep),
            r.bound,
            if r.held { "agrees" } else { "**differs**" }
        );
    }
    s
}

pub(super) fn us(v: Option<f64>) -> String {
    v.map_or("n/a".into(), |x| format!("{:.0}", x))
}

/// A direction as the link table names it.
fn dir_name(d: Dir) -> &'static str {
    match d {
        Dir::Up => "master board -> host",
        Dir::Down => "host -> master board",
        Dir::SlaveUp => "slave board -> host",
        Dir::SlaveDown => "host -> slave board",
    }
}

/// The link figures as a Markdown section body.
pub fn link_markdown(run: &RealtimeRun) -> String {
    let l = &run.link;
    let mut s = String::from(
        "| direction | sent | received valid | bad (refused) | lost (seq gaps) |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    for dir in Dir::ALL {
        let d = l.dirs[dir];
        s += &format!(
            "| {} | {} | {} | {} | {} |\n",
            dir_name(dir),
            d.sent,
            d.received,
            d.bad,
            d.lost
        );
    }
    let sp = |name: &str, x: &Spread| {
        format!(
            "| {name} | {} | {} | {} | {} |\n",
            x.count,
            us(x.p50_us),
            us(x.p99_us),
            us(x.max_us)
        )
    };
    s += "\n| timing (us) | samples | p50 | p99 | max |\n| --- | --- | --- | --- | --- |\n";
    s += &sp("board tick lateness", &l.tick_lateness);
    s += &sp(
        "master link round trip (minus configured delay)",
        &l.round_trip,
    );
    s += &sp(
        "one way up: board write to the host's echo on the line",
        &l.up_one_way,
    );
    s += &sp(
        "one way down: arrival on the line to board decode",
        &l.down_one_way,
    );
    s += &sp("one way down, slave link", &l.slave_down_one_way);
    s += &format!(
        "\nBoard ticks: {} ({} late by more than {} us, {} skipped). mmt-host tick lateness \
         p50/p99/max: {}/{}/{} us. Bytes a pty would not take: {}; pty errors: {}.\n",
        l.ticks,
        l.late_ticks,
        host::pacing::LATE_US,
        l.skipped_ticks,
        us(l.host_lateness_p50_us),
        us(l.host_lateness_p99_us),
        us(l.host_lateness_max_us),
        l.pty_tx_dropped,
        l.pty_errors
    );
    s += "\n| injected | up | down | slave up | slave down |\n| --- | --- | --- | --- | --- |\n";
    let f = &run.faults;
    let row = |name: &str, g: &dyn Fn(&FaultStats) -> u64| {
        let cells: Vec<String> = f.iter().map(|x| g(x).to_string()).collect();
        format!("| {name} | {} |\n", cells.join(" | "))
    };
    s += &row("frames in", &|x| x.frames_in);
    s += &row("dropped (random)", &|x| x.dropped_random);
    s += &row("dropped (burst)", &|x| x.dropped_burst);
    s += &row("dropped (cut)", &|x| x.dropped_cut);
    s += &row("frames corrupted", &|x| x.frames_corrupted);
    s += &row("bytes corrupted", &|x| x.bytes_corrupted);
    s += &row("garbage bursts", &|x| x.garbage_bursts);
    s += &row("frames intact", &|x| x.frames_intact);
    if run.hosts.iter().any(|h| h.killed_at.is_some()) {
        s += "\nThe host-side counts (sent down, received up) are those of the mmt-host \
              processes that exited normally: a killed process takes its counters with it.\n";
    }
    for (i, h) in run.hosts.iter().enumerate() {
        s += &format!(
            "\nmmt-host process {i}: started at t = {:.3} s{}, {}.",
            h.started_at,
            h.killed_at
                .map_or(String::new(), |t| format!(", killed at t = {t:.3} s")),
            h.exit
        );
    }
    s.push('\n');
    s
}
