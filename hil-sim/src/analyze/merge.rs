//! One [`Trace`] from the logs of a real run, on the host's clock (the
//! slave side's), with the master's state put back at the time it was
//! made:
//! - one PC: a master packet acted on at host time `t` arrived there
//!   `master_age_us` earlier (the artificial `delay_up` and the wait for
//!   the tick), which is when it left the board, to within the serial
//!   transfer (well under a tick);
//! - two sites, the slave site's log alone: the link's measured one-way
//!   delay (`link_delay_back_us`, RFC 5905 section 8) is subtracted too;
//! - two sites with the master site's log: each board packet carries the
//!   master site's clock, mapped onto the slave site's by the measured
//!   offset (`link_offset_us`, master site minus slave site) logged nearest
//!   in time, so a drift between the machines' clocks is followed.
//!
//! The arrivals jitter with the port reads, so each packet is then placed
//! by the board's own clock stamp (`place_on_host_clock`). A sample
//! is one master packet with the newest slave side at or before it (a
//! zero-order hold; the lockstep trace samples both at one instant).

use firmware::master::{jump_start, JumpStart};
use protocol::Architecture;
use slave_core::config::Config;
use slave_core::log::{LogRow, MasterLogRow};
use slave_core::slave::Mode;

use super::logs::RunLogs;
use crate::metrics::{median, Input};
use crate::trace::{JumpLog, RunInfo, Sample, Trace};

/// A master state older than this at a sample is no state (the link was
/// down), s.
pub const MASTER_STALE: f64 = 0.1;

/// The model delivered to the master board (not the path it renders
/// between two models, paper 4.2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Delivered {
    x_obj: Option<f64>,
    k: Option<f64>,
    epoch: u8,
}

/// One task packet of the master board: when it reached the first host
/// (s, that host's clock), the board's own stamp, and what it carried.
#[derive(Debug, Clone, Copy)]
struct MasterPoint {
    arrival: f64,
    t_master_us: u32,
    /// Placed on the host clock by [`place_on_host_clock`], s.
    t: f64,
    x_task: f64,
    f_task: f64,
    x_m: f64,
    v_m: f64,
    arch: Architecture,
    model: Option<Delivered>,
}

/// The trace of a real run, what it lacks, and how it was put together.
#[derive(Debug, Clone)]
pub struct Merged {
    pub trace: Trace,
    pub missing: Vec<Input>,
    pub notes: Vec<String>,
}

/// Whether a host log is a slave site's with a clock estimate: the slave
/// site fills its five link columns together, from one estimate, once a
/// probe came back.
fn has_link_clock(rows: &[LogRow]) -> bool {
    rows.iter().any(|r| r.link_offset_us.is_some())
}

/// Master states from the host log's own columns, one per packet acted on,
/// arrival on the host clock less the link's measured delay (two sites).
fn from_host_log(rows: &[LogRow]) -> Vec<MasterPoint> {
    let mut out = Vec::new();
    let mut last_stamp: Option<u32> = None;
    // A slave site's rows before its first clock probe came back have no
    // link delay to take off: left out rather than placed up to one
    // one-way delay late.
    let two_site = has_link_clock(rows);
    for r in rows
        .iter()
        .filter(|r| !two_site || r.link_delay_back_us.is_some())
    {
        let (Some(x_task), Some(f_task), Some(x_m), Some(v_m), Some(arch), Some(age), Some(stamp)) = (
            r.x_task,
            r.f_task,
            r.x_m,
            r.v_m,
            r.architecture,
            r.master_age_us,
            r.t_master_us,
        ) else {
            continue;
        };
        // The same packet stays acted on over several ticks.
        if last_stamp == Some(stamp) {
            continue;
        }
        last_stamp = Some(stamp);
        let link_us = r.link_delay_back_us.unwrap_or(0.0);
        let arrival = r.t - (age as f64 + link_us) * 1e-6;
        out.push(MasterPoint {
            arrival,
            t_master_us: stamp,
            t: arrival,
            x_task,
            f_task,
            x_m,
            v_m,
            arch,
            model: None,
        });
    }
    out
}

/// Master states from the master log: on the host's own clock (one PC),
/// or from the master site's clock mapped onto the slave site's by the
/// offset measured nearest in time.
fn from_master_log(rows: &[MasterLogRow], host: &[LogRow]) -> Result<Vec<MasterPoint>, String> {
    same_run(rows, host)?;
    let offsets: Vec<(f64, f64)> = host
        .iter()
        .filter_map(|r| Some((r.t, r.link_offset_us? * 1e-6)))
        .collect();
    if offsets.is_empty() {
        same_clock(rows, host)?;
        return Ok(rows.iter().filter_map(|r| master_point(r, 0.0)).collect());
    }
    let typical = median(offsets.iter().map(|o| o.1)).unwrap_or(0.0);
    let offset_near = |t_slave: f64| {
        let i = offsets
            .partition_point(|o| o.0 < t_slave)
            .min(offsets.len() - 1);
        let before = offsets[i.saturating_sub(1)];
        let after = offsets[i];
        if (before.0 - t_slave).abs() <= (after.0 - t_slave).abs() {
            before.1
        } else {
            after.1
        }
    };
    Ok(rows
        .iter()
        .filter_map(|r| master_point(r, offset_near(r.t - typical)))
        .collect())
}

/// A master log row as a packet that arrived `offset` s later on the
/// master log's clock than on the host log's.
fn master_point(r: &MasterLogRow, offset: f64) -> Option<MasterPoint> {
    let arrival = r.t - offset;
    Some(MasterPoint {
        arrival,
        t_master_us: r.t_master_us,
        t: arrival,
        x_task: r.x_task,
        f_task: r.f_task,
        x_m: r.x_m,
        v_m: r.v_m,
        arch: r.architecture?,
        model: r.jump_epoch.map(|epoch| Delivered {
            x_obj: r.x_obj,
            k: r.k_obj,
            epoch,
        }),
    })
}

/// A host log without a link clock is on the master log's clock only if
/// it is the one-PC host's: there both stamp a packet's arrival on one
/// clock, and the host's arrival (`t - master_age_us`) is the master log's
/// `t` to within a tick. A slave site's log from before any probe came
/// back has no offset to cross the two sites' clocks with: refused.
fn same_clock(master: &[MasterLogRow], host: &[LogRow]) -> Result<(), String> {
    let logged: std::collections::HashMap<u32, f64> =
        master.iter().map(|r| (r.t_master_us, r.t)).collect();
    let apart = median(host.iter().filter_map(|r| {
        let at = r.t - r.master_age_us? as f64 * 1e-6;
        Some((at - logged.get(&r.t_master_us?)?).abs())
    }));
    match apart {
        Some(d) if d <= SAME_CLOCK => Ok(()),
        _ => Err(format!(
            "the host log has no link_offset_us, yet the master log's clock is not the \
             host's (arrivals {} apart): a slave site's log whose clock probe never came \
             back cannot be merged with the master site's",
            apart.map_or("not comparable".to_string(), |d| format!(
                "{:.1} ms",
                d * 1e3
            ))
        )),
    }
}

/// Largest median gap between the host's arrival of a packet and the
/// master log's, on one PC, s: both are read after the same port read.
const SAME_CLOCK: f64 = 2e-3;

/// The packets the host acted on must be in the master log: logs of two
/// different runs are refused, not merged.
fn same_run(master: &[MasterLogRow], host: &[LogRow]) -> Result<(), String> {
    let logged: std::collections::HashSet<u32> = master.iter().map(|r| r.t_master_us).collect();
    let mut acted: Vec<u32> = host.iter().filter_map(|r| r.t_master_us).collect();
    acted.dedup();
    let found = acted.iter().filter(|s| logged.contains(s)).count();
    // Packets lost on a two-site link reach the master log only.
    if acted.is_empty() || found * 10 < acted.len() * 9 {
        return Err(format!(
            "the master log and the host log are not of one run: {found} of the {} master \
             packets the host acted on are in the master log",
            acted.len()
        ));
    }
    Ok(())
}

/// A board clock jump (a restarted board) larger than this starts a new
/// stretch of the clock fit, s.
const CLOCK_BREAK: f64 = 0.1;

/// Put each packet at the time the board made it, on the host clock: its
/// arrival jitters with the reads of the port, so the board's own stamps
/// (`t_master_us`, 1 kHz) give the spacing, and a straight line fitted to
/// `arrival - stamp` (offset and drift of the two clocks, under the
/// jitter, see [`fit_lower_line`]) the placement. Stretches between board
/// clock jumps are fitted apart.
fn place_on_host_clock(points: &mut [MasterPoint]) {
    let mut start = 0;
    while start < points.len() {
        let mut end = start + 1;
        let mut stamp = 0.0;
        let mut stamps = vec![0.0];
        while end < points.len() {
            let d = points[end]
                .t_master_us
                .wrapping_sub(points[end - 1].t_master_us) as f64
                * 1e-6;
            let da = points[end].arrival - points[end - 1].arrival;
            if (d - da).abs() > CLOCK_BREAK {
                break;
            }
            stamp += d;
            stamps.push(stamp);
            end += 1;
        }
        let seg = &mut points[start..end];
        let pts: Vec<(f64, f64)> = seg
            .iter()
            .zip(&stamps)
            .map(|(p, &x)| (x, p.arrival - x))
            .collect();
        if let Some((a, b)) = fit_lower_line(&pts) {
            for (p, &x) in seg.iter_mut().zip(&stamps) {
                p.t = x + a + b * x;
            }
        }
        start = end;
    }
}

/// Fraction of the arrivals taken as on time: the line is moved down to
/// pass under all but these.
const ON_TIME_QUANTILE: f64 = 0.05;

/// Least-squares line `y = a + b x` (offset and drift), moved down to its
/// [`ON_TIME_QUANTILE`] lowest residual: jitter only ever delays a packet,
/// so the earliest arrivals are the ones on time.
fn fit_lower_line(p: &[(f64, f64)]) -> Option<(f64, f64)> {
    let k = p.len() as f64;
    if p.len() < 2 {
        return p.first().map(|&(_, y)| (y, 0.0));
    }
    let mx = p.iter().map(|q| q.0).sum::<f64>() / k;
    let my = p.iter().map(|q| q.1).sum::<f64>() / k;
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let a = my - b * mx;
    let mut residual: Vec<f64> = p.iter().map(|&(x, y)| y - a - b * x).collect();
    let i = ((residual.len() as f64 * ON_TIME_QUANTILE) as usize).min(residual.len() - 1);
    residual.select_nth_unstable_by(i, f64::total_cmp);
    Some((a + residual[i], b))
}

/// Board ticks, us: the master sends one task packet per tick.
const TICK_US: u32 = 1000;
/// Gaps of up to this many ticks between logged packets are filled.
const FILL_TICKS: u32 = 5;

/// The host acts on the newest packet of each read of its port, so a
/// host log lacks the packets that arrived two to a read. Gaps of up to
/// [`FILL_TICKS`] board ticks are filled by linear interpolation between
/// the packets around them (the metrics assume a uniform 1 kHz; a longer
/// gap, a link outage, stays a gap). Returns the points and how many were
/// filled in.
fn fill_gaps(points: Vec<MasterPoint>) -> (Vec<MasterPoint>, usize) {
    let mut out = Vec::with_capacity(points.len() + points.len() / 4);
    let mut filled = 0;
    for (i, &p) in points.iter().enumerate() {
        if let Some(&q) = i.checked_sub(1).and_then(|j| points.get(j)) {
            let ticks = (p.t_master_us.wrapping_sub(q.t_master_us) + TICK_US / 2) / TICK_US;
            if (2..=FILL_TICKS).contains(&ticks) {
                for k in 1..ticks {
                    let w = f64::from(k) / f64::from(ticks);
                    let mix = |a: f64, b: f64| a + (b - a) * w;
                    out.push(MasterPoint {
                        t_master_us: q.t_master_us.wrapping_add(k * TICK_US),
                        arrival: mix(q.arrival, p.arrival),
                        t: mix(q.t, p.t),
                        x_task: mix(q.x_task, p.x_task),
                        f_task: mix(q.f_task, p.f_task),
                        x_m: mix(q.x_m, p.x_m),
                        v_m: mix(q.v_m, p.v_m),
                        ..q
                    });
                    filled += 1;
                }
            }
        }
        out.push(p);
    }
    (out, filled)
}

/// The architecture most master states report.
fn architecture(points: &[MasterPoint]) -> Option<Architecture> {
    Architecture::ALL
        .into_iter()
        .max_by_key(|a| points.iter().filter(|p| p.arch == *a).count())
        .filter(|a| points.iter().any(|p| p.arch == *a))
}

/// One PC or the slave site alone: the model delivered to the master is
/// the slave's, `down` s earlier (the measured way back).
fn deliver_from_host(points: &mut [MasterPoint], rows: &[LogRow], down: f64) {
    let mut k = 0;
    for p in points.iter_mut() {
        while k + 1 < rows.len() && rows[k + 1].t <= p.t - down {
            k += 1;
        }
        let r = &rows[k];
        if r.t <= p.t - down && r.master_session {
            p.model = Some(Delivered {
                x_obj: r.x_obj,
                k: r.k_obj,
                epoch: r.jump_epoch,
            });
        }
    }
}

/// Whether the master renders a jump at each point, by the firmware's own
/// rule ([`jump_start`], paper 4.2): where the delivered jump epoch or the
/// model's structure changes, a detection renders for `t_move` and a
/// removal for `t_fade` when the hand is in contact, and the object is
/// placed at once when it is not; none without model mediation. The object
/// rendered until the jump is the one delivered before it.
fn jump_rendering(points: &[MasterPoint], cfg: &Config, mmt: bool) -> Vec<bool> {
    let nm = |x: f64| (x * 1e9).round() as i32;
    let mut until = f64::NEG_INFINITY;
    let mut last: Option<Delivered> = None;
    points
        .iter()
        .map(|p| {
            if let (Some(m), Some(prev), true) = (p.model, last, mmt) {
                let structure = m.x_obj.is_some() != prev.x_obj.is_some()
                    || (m.x_obj.is_some() && m.k.is_some() != prev.k.is_some());
                if m.epoch != prev.epoch || structure {
                    let (old, new) = (prev.x_obj.map(nm), m.x_obj.map(nm));
                    until = match jump_start(nm(p.x_m), old, new, |&x| x) {
                        JumpStart::Move { .. } => p.t + cfg.t_move,
                        JumpStart::Fade { .. } => p.t + cfg.t_fade,
                        JumpStart::AtOnce => f64::NEG_INFINITY,
                    };
                }
            }
            last = p.model.or(last);
            p.t < until
        })
        .collect()
}

/// The samples, one per master packet: its state, and the newest slave
/// side (a host row with a stepped controller) at or before it; also the
/// count of packets left out for want of a fresh slave side.
fn samples(
    rows: &[LogRow],
    master: &[MasterPoint],
    mmt: bool,
    cfg: &Config,
) -> (Vec<Sample>, usize) {
    let stepped: Vec<&LogRow> = rows
        .iter()
        .filter(|r| r.x_s.is_some() && r.v_s.is_some() && r.f_e_filtered.is_some())
        .collect();
    let rendering = jump_rendering(master, cfg, mmt);
    let mut out = Vec::with_capacity(master.len());
    let mut skipped = 0;
    let mut k = 0;
    for (m, &jump) in master.iter().zip(&rendering) {
        while k + 1 < stepped.len() && stepped[k + 1].t <= m.t {
            k += 1;
        }
        let Some(r) = stepped
            .get(k)
            .filter(|r| r.t <= m.t && m.t - r.t <= MASTER_STALE)
        else {
            skipped += 1;
            continue;
        };
        let model = m.model.unwrap_or_default();
        out.push(Sample {
            t: m.t,
            x_hand_ref: f64::NAN,
            f_hand: f64::NAN,
            x_m: m.x_m,
            v_m: m.v_m,
            // Paper 2.4: the model-mediated master displays -F_task.
            f_m: if mmt { -m.f_task } else { 0.0 },
            x_proxy: m.x_task,
            x_obj_master: model.x_obj,
            k_master: model.k,
            jump_rendering: jump,
            x_s: r.x_s.unwrap_or_default(),
            v_s: r.v_s.unwrap_or_default(),
            // Out of the detector's contact the estimate is sensor noise
            // and what is left of the tool's inertia (up to about 0.3 N
            // at 0.17 m/s in the SIL), not a contact force.
            f_e: if r.in_contact {
                r.f_e_filtered.unwrap_or_default()
            } else {
                0.0
            },
            f_sensor: r.f_sensor.unwrap_or_default(),
            x_obj_slave: r.x_obj,
            k_estimate: r.k_obj,
            x_task: m.x_task,
            f_task: m.f_task,
            force_mode: r.mode == Some(Mode::Force),
            f_cmd: r.f_cmd,
            detections: r.detections,
            removals: r.removals,
            ..Sample::default()
        });
    }
    (out, skipped)
}

/// The one-way delays of the run, s: master to slave side (the packet's
/// age plus the link's) and back (the host's round trip plus the link's,
/// less the way up).
fn delays(rows: &[LogRow]) -> (f64, f64) {
    let us = 1e-6;
    let up = median(rows.iter().filter_map(|r| {
        Some((r.master_age_us? as f64 + r.link_delay_back_us.unwrap_or(0.0)) * us)
    }));
    let round_trip = median(
        rows.iter()
            .filter_map(|r| Some((r.rtt_us? as f64 + r.link_round_trip_us.unwrap_or(0.0)) * us)),
    );
    let up = up.unwrap_or(0.0);
    (up, round_trip.map_or(0.0, |rt| (rt - up).max(0.0)))
}

/// The master's packets from the master site's log, or else from the
/// host log, placed on the host clock, with the model delivered to it.
fn master_points(
    logs: &RunLogs,
    down: f64,
    notes: &mut Vec<String>,
) -> Result<Vec<MasterPoint>, String> {
    let rows = &logs.host;
    let two_site = has_link_clock(rows);
    let mut master = match &logs.master {
        Some((m, path)) => {
            notes.push(format!(
                "master state and the model delivered to the board from {} (every task \
                 packet as it came off the board){}",
                path.display(),
                if two_site {
                    ", mapped from the master site's clock onto the slave site's by the \
                     offset it measured (link_offset_us, nearest in time)"
                } else {
                    ", on the host's own clock (one PC)"
                }
            ));
            from_master_log(m, rows)?
        }
        None => {
            notes.push(format!(
                "master state from the packets {} acted on, put back at their arrival \
                 (master_age_us earlier{}); the model delivered to the board is the slave's, \
                 the measured way back earlier",
                logs.host_path.display(),
                if two_site {
                    ", less the link's measured one-way delay link_delay_back_us"
                } else {
                    ""
                }
            ));
            from_host_log(rows)
        }
    };
    place_on_host_clock(&mut master);
    let logged = master.len();
    let (mut master, filled) = fill_gaps(master);
    if filled > 0 {
        notes.push(format!(
            "{filled} master packets missing between {logged} logged ones (the host acts on \
             the newest of each read) filled in by linear interpolation over gaps of at most \
             {FILL_TICKS} ms"
        ));
    }
    master.sort_by(|a, b| a.t.total_cmp(&b.t));
    if logs.master.is_none() {
        deliver_from_host(&mut master, rows, down);
    }
    notes.push(
        "each sample is one master packet, at the time the board made it: the board's own \
         clock stamps (t_master_us) give the spacing, a line fitted to the arrivals the \
         placement on the host clock"
            .to_string(),
    );
    Ok(master)
}

/// The trace of the run in `logs`, named `id`; `cfg` is the host
/// configuration the run used (the session's `t_fade`, `t_move`, `Kp_m`
/// and force limits are not in the logs).
pub fn merge(logs: &RunLogs, cfg: &Config, id: &str) -> Result<Merged, String> {
    let rows = &logs.host;
    let mut notes = Vec::new();
    let (up, down) = delays(rows);
    let master = master_points(logs, down, &mut notes)?;
    let arch = architecture(&master).ok_or_else(|| {
        format!(
            "{}: no master packet in the logs (the master link was never up)",
            logs.host_path.display()
        )
    })?;
    let mmt = arch == Architecture::ModelMediated;
    let (samples, skipped) = samples(rows, &master, mmt, cfg);
    if samples.len() < 2 {
        return Err(format!(
            "{}: fewer than 2 master packets with a slave state beside them",
            logs.host_path.display()
        ));
    }
    if skipped > 0 {
        notes.push(format!(
            "{skipped} master packets left out: no slave state from the last {:.0} ms",
            MASTER_STALE * 1e3
        ));
    }
    notes.push(
        "contact force f_e: the slave's estimate f_e_filtered (the wrist sensor low-passed, \
         the tool's inertia taken off) while its detector is in contact (in_contact), 0 \
         otherwise; the true contact force is known only in simulation. \
         Jump rendering (felt_stiffness leaves it out): t_move after a new model is \
         delivered, t_fade after a removal (paper 4.2)"
            .to_string(),
    );
    let trace = trace(id, arch, (up, down), rows, samples, cfg);
    let mut missing = vec![
        Input::HandForce,
        Input::TrueSurface,
        Input::TrueStiffness,
        Input::RenderedModel,
        Input::StructureCount,
        Input::FrameBytes,
        Input::SimulatedTime,
    ];
    if !mmt {
        missing.push(Input::MasterForce);
    }
    Ok(Merged {
        trace,
        missing,
        notes,
    })
}

/// Run-level facts from the logs and the configuration.
fn trace(
    id: &str,
    arch: Architecture,
    (up, down): (f64, f64),
    rows: &[LogRow],
    samples: Vec<Sample>,
    cfg: &Config,
) -> Trace {
    let mut jumps = JumpLog::default();
    for s in &samples {
        jumps.record(s);
    }
    let span = match (samples.first(), samples.last()) {
        (Some(a), Some(b)) => b.t - a.t,
        _ => 0.0,
    };
    let last = rows.last().copied().unwrap_or_default();
    let info = RunInfo {
        id: id.to_string(),
        architecture: arch.name().to_string(),
        round_trip_delay: up + down,
        transition_render_time: down + cfg.t_fade.max(cfg.t_move),
        true_stiffness: None,
        kp_m: cfg.kp_m,
        master_force_limit: cfg.master_force_limit,
        slave_force_limit: cfg.slave_force_limit,
        // Both links, as the simulated runs count them.
        frames_up: last.master_in + last.slave_in,
        frames_down: last.master_out + last.slave_out,
        frames_lost: u64::from(last.master_lost) + u64::from(last.slave_lost),
        frames_bad: u64::from(last.master_bad) + u64::from(last.slave_bad),
        detection_events: jumps.events,
        sim_time: span,
        wall_time: span,
        from_logs: true,
        ..RunInfo::default()
    };
    Trace { info, samples }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A packet made at `t` s with board stamp `stamp_us`, arriving `late`
    /// s after it.
    fn point(t: f64, stamp_us: u32, late: f64) -> MasterPoint {
        MasterPoint {
            arrival: t + late,
            t_master_us: stamp_us,
            t: t + late,
            x_task: 0.0,
            f_task: 0.0,
            x_m: t,
            v_m: 0.0,
            arch: Architecture::ModelMediated,
            model: None,
        }
    }

    /// Arrivals late by 0 to 2 ms (a fixed pseudo-random sequence), on a
    /// host clock 5 s ahead of the board's and 50 ppm fast, with the board
    /// stamp wrapping past `u32::MAX` and the board restarted half way
    /// (its stamps from 0 again): every packet is placed within 0.15 ms of
    /// when it was made, where the raw arrival is up to 2 ms off.
    #[test]
    fn packets_are_placed_within_0_15_ms_despite_jitter_drift_wrap_and_restart() {
        let mut seed = 12345u32;
        let mut jitter = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            f64::from(seed >> 8) / f64::from(1u32 << 24) * 2e-3
        };
        let mut pts = Vec::new();
        let mut truth = Vec::new();
        for k in 0..20_000u32 {
            let board_s = f64::from(k) * 1e-3;
            let host_s = 5.0 + board_s * (1.0 + 50e-6);
            let stamp = if k < 10_000 {
                (u32::MAX - 3_000_000).wrapping_add(k * 1000)
            } else {
                (k - 10_000) * 1000
            };
            pts.push(point(host_s, stamp, jitter()));
            truth.push(host_s);
        }
        let raw_worst = pts
            .iter()
            .zip(&truth)
            .map(|(p, t)| (p.arrival - t).abs())
            .fold(0.0, f64::max);
        place_on_host_clock(&mut pts);
        let worst = pts
            .iter()
            .zip(&truth)
            .map(|(p, t)| (p.t - t).abs())
            .fold(0.0, f64::max);
        assert!(raw_worst > 1.9e-3, "{raw_worst}");
        assert!(worst < 0.15e-3, "placed {worst} s from the truth");
    }

    /// A gap of three ticks gets the two packets between, on the straight
    /// line between its ends; a 10-tick outage stays a gap.
    #[test]
    fn short_gaps_are_filled_on_the_line_and_outages_are_not() {
        let stamps = [0u32, 1000, 4000, 5000, 15_000];
        let pts: Vec<MasterPoint> = stamps
            .iter()
            .map(|&s| point(f64::from(s) * 1e-6, s, 0.0))
            .collect();
        let (out, filled) = fill_gaps(pts);
        assert_eq!(filled, 2);
        let got: Vec<u32> = out.iter().map(|p| p.t_master_us).collect();
        assert_eq!(got, [0, 1000, 2000, 3000, 4000, 5000, 15_000]);
        for p in &out {
            assert!((p.x_m - f64::from(p.t_master_us) * 1e-6).abs() < 1e-12);
        }
    }

    /// The firmware's rule: a removal while the hand presses the object
    /// fades over `t_fade`, a removal out of contact and a detection in
    /// front of the new surface render nothing, a detection with the hand
    /// beyond the new surface moves over `t_move`.
    #[test]
    fn only_jumps_in_contact_are_rendered() {
        let cfg = Config::default();
        let wall = |x: f64, epoch: u8| {
            Some(Delivered {
                x_obj: Some(x),
                k: None,
                epoch,
            })
        };
        let gone = |epoch: u8| {
            Some(Delivered {
                x_obj: None,
                k: None,
                epoch,
            })
        };
        let at = |t: f64, x_m: f64, model: Option<Delivered>| MasterPoint {
            x_m,
            model,
            ..point(t, 0, 0.0)
        };
        // Hand at 3.2 cm pressing a wall at 3 cm, which is removed at 1 s.
        let pressed = [at(0.0, 0.032, wall(0.03, 1)), at(1.0, 0.032, gone(2))];
        let r = jump_rendering(&pressed, &cfg, true);
        assert_eq!(r, [false, true]);
        // The same removal with the hand in front of the wall, and a new
        // wall beyond the hand: placed at once.
        let free = [
            at(0.0, 0.02, wall(0.03, 1)),
            at(1.0, 0.02, gone(2)),
            at(2.0, 0.02, wall(0.03, 3)),
        ];
        assert_eq!(jump_rendering(&free, &cfg, true), [false; 3]);
        // A detection with the hand already beyond the new surface.
        let beyond = [at(0.0, 0.032, gone(1)), at(1.0, 0.032, wall(0.03, 2))];
        assert_eq!(jump_rendering(&beyond, &cfg, true), [false, true]);
        // Without model mediation nothing is rendered as a jump.
        assert_eq!(jump_rendering(&pressed, &cfg, false), [false, false]);
    }
}
